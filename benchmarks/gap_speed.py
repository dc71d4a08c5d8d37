"""A 64-layer gap against one material point, at the same accuracy, in one run.

The protocol is a start-up of the young foam (nu = 2, eps = 0.007, l0 = 0.8) at
rate 0.1 to a strain of 5, recorded at 100 points. The material point is
``StartUp.run(model, accuracy=acc)``; the gap is the same with
``gap=Gap(cells=64, geometry="couette", radius_ratio=1.2, perturbation=1e-3)``
(an inhomogeneous flow: the layers shear at their own rates), and a homogeneous
planar gap of 64 layers beside it. Each is timed after a warm-up (compiled
kernels loaded) and its error measured against its own converged reference
(the same run at rtol = --reference): the largest wall-stress difference over the
recorded points. The runs alternate, `--repeat` times; read the ratio of the
medians (the machine is shared).

Run ``python benchmarks/gap_speed.py [--repeat 3] [--accuracy fast default]
[--reference 1e-9]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import epply_pde as ep
from epply_pde.protocols import StartUp

MODEL = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
PROTOCOL = StartUp(0.1, 5.0, points=100)
GAPS = {
    "point": None,
    "planar64": ep.Gap(cells=64),
    "couette64": ep.Gap(
        cells=64, geometry="couette", radius_ratio=1.2, perturbation=1e-3
    ),
}


def run(name, accuracy):
    """(wall time, result) of one run."""
    t0 = time.perf_counter()
    res = PROTOCOL.run(MODEL, accuracy=accuracy, gap=GAPS[name])
    return time.perf_counter() - t0, res


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--accuracy", nargs="+", default=["fast", "default"])
    ap.add_argument("--reference", type=float, default=1e-9, help="its rtol")
    args = ap.parse_args()
    for name in GAPS:  # warm-up: every kernel compiled or loaded
        run(name, "fast")
    for level in args.accuracy:
        acc = ep.LEVELS[level]
        ref = {n: run(n, acc.replace(rtol=args.reference))[1]["stress"] for n in GAPS}
        times = {n: [] for n in GAPS}
        errors, steps = {}, {}
        for _ in range(args.repeat):
            for n in GAPS:
                wall, res = run(n, acc)
                times[n].append(wall)
                errors[n] = float(np.abs(res["stress"] - ref[n]).max())
                steps[n] = res.info["solver_steps"]
        base = statistics.median(times["point"])
        print(f"accuracy {level} (rtol {acc.rtol:g}), {args.repeat} runs each:")
        for n in GAPS:
            med = statistics.median(times[n])
            print(
                f"  {n:10s} wall {med:8.3f} s  x{med / base:6.1f} of one point  "
                f"steps {steps[n]:6d}  stress error {errors[n]:.2e}"
            )


if __name__ == "__main__":
    main()
