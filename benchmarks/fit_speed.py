"""Fit CPU and wall time on the shipped data: this checkout beside the package at a
pinned commit (before the one fit pipeline), each in a fresh process, warm (every
case runs once before it is timed), best of N.

Cases (examples/data/README.md):

* Carbopol in glycerin (T_20, 51 points): the default flow-curve fit (no_solvent
  and solvent compared by BIC);
* shaving-foam G(t), 1692 points: the linear response of the rest state (nu held
  at 2 in both);
* the same after an assumed conditioning at 10 1/s and 100 s of training.

The CPU time is the figure to read on shared cores (the fits run in one thread,
BLAS held to one too). The old path is ``--before`` (default 50a1240), checked
out in a git worktree by :mod:`pinned`.

    python benchmarks/fit_speed.py [--repeat 2] [--before 50a1240]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import pinned

SNIPPET = """
import json, time, numpy as np
from pathlib import Path
from epply_pde.datafiles import read_flow_curve, read_relaxation
from epply_pde.fitting import FitOptions, fit_flow_curve, fit_relaxation
from epply_pde.protocols import ResidualStressProbe
DATA = Path({data!r})
new = {new}
def cases():
    d = read_flow_curve(DATA / "carbopol_glycerin_flow_curves.csv", sample="T_20")
    r = read_relaxation(DATA / "shaving_foam_relaxation.tsv")
    extra = dict(options=FitOptions(references=False)) if new else {{}}
    held = dict(nu=2.0) if not new else dict(options=FitOptions(nu=2.0, references=False, state="rest"))
    probe = ResidualStressProbe(10.0, 100.0, None, float(r.times[-1]))
    return {{
        "Carbopol T_20 flow curve": lambda: fit_flow_curve(d.rates, d.stress, **extra),
        "foam G(t), rest": lambda: fit_relaxation(r.times, r.values, **held),
        "foam G(t), conditioned": lambda: fit_relaxation(r.times, r.values, probe=probe, **held),
    }}
out = {{}}
for name, fn in cases().items():
    fn()
    best = (float("inf"), float("inf"), None)
    for _ in range({repeat}):
        c0, w0 = time.process_time(), time.perf_counter()
        fit = fn()
        best = min(best, (time.process_time() - c0, time.perf_counter() - w0, fit.rms_log_residual))
    out[name] = best
print(json.dumps(out))
"""


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--before", default="50a1240", help="the pinned old commit")
    args = p.parse_args(argv)
    data = str(pinned.ROOT / "examples" / "data")
    old_tree = pinned.worktree(args.before)
    new = pinned.run(SNIPPET.format(data=data, new=True, repeat=args.repeat))
    old = pinned.run(SNIPPET.format(data=data, new=False, repeat=args.repeat),
                     old_tree)  # fmt: skip
    print(
        f"| case | CPU s (now) | CPU s ({args.before}) | wall s (now) | wall s "
        f"({args.before}) | rms (now) | rms ({args.before}) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in new:
        (c1, w1, r1), (c0, w0, r0) = new[name], old[name]
        print(
            f"| {name} | {c1:.2f} | {c0:.2f} | {w1:.2f} | {w0:.2f} | {r1:.5g} | "
            f"{r0:.5g} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
