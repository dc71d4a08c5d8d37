"""The creep fit's wall time beside the old path, in the same run.

The data are fit_kinds.py's creep (the same material, 22 strains from 0.1 s to
2000 s under 25 Pa, 1 % seeded log-normal noise); the fit is
``fit_creep(t, strain, stress=25.0)`` with the default ``FitOptions`` (3 starts).

The old path is the package as it was at ``--old-rev`` (default: where this
branch left main), unpacked by ``git archive`` into a cache directory and run in a
subprocess; the new path is this checkout, in a subprocess too. Each subprocess
first runs one creep at the "fast" and the "default" accuracy (the engine's
compiled kernels loaded), then times the fit: wall and CPU time (the machine is
shared: read the paired ratio), the rms log residual (at the check accuracy) and
each fitted parameter with its error. The runs alternate old, new, old, new...

Run ``python benchmarks/creep_speed.py [--repeat 2] [--old-rev REV]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("eps", "l0", "tau0", "stress_scale", "strain_scale")
DERIVED = ("modulus", "relaxation_time")


def worker(path):
    """Time one fit on the data at `path` with the package on sys.path."""
    import time

    import epply_pde as ep
    from epply_pde.fitting import fit_creep
    from epply_pde.protocols import Creep

    d = np.load(path)
    t, strain, stress = d["t"], d["strain"], float(d["stress"])
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.01, l0=0.6)
    for acc in ("fast", "default"):  # warm: the engine's kernels loaded
        Creep(0.5, 10.0).run(m, accuracy=acc)
    w0, c0 = time.perf_counter(), time.process_time()
    fit = fit_creep(t, strain, stress=stress)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    out = {"wall": wall, "cpu": cpu, "rms": fit.rms_by_curve["creep"]}
    for k in NAMES + DERIVED:
        p = fit.parameters.get(k) or fit.derived.get(k)
        out[k] = (p.value, p.error)
    print(json.dumps(out))


def old_tree(rev) -> Path:
    """The package at `rev`, unpacked once (its numba cache then persists)."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev],
                         check=True, capture_output=True, text=True).stdout.strip()  # fmt: skip
    where = Path(tempfile.gettempdir()) / f"epply-old-{sha}"
    if not (where / "epply_pde").is_dir():
        where.mkdir(parents=True, exist_ok=True)
        tar = subprocess.run(["git", "-C", str(ROOT), "archive", sha, "epply_pde"],
                             check=True, capture_output=True).stdout  # fmt: skip
        subprocess.run(["tar", "-x", "-C", str(where)], input=tar, check=True)
    return where


def run(tree: Path, data: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    res = subprocess.run([sys.executable, __file__, "--worker", str(data)], env=env,
                         check=True, capture_output=True, text=True)  # fmt: skip
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(repeat=1, old_rev=None):
    sys.path.insert(0, str(ROOT / "benchmarks"))
    sys.path.insert(0, str(ROOT))
    from fit_kinds import TRUTH, data

    import epply_pde as ep

    if old_rev is None:
        old_rev = subprocess.run(["git", "-C", str(ROOT), "merge-base", "HEAD", "main"],
                                 check=True, capture_output=True,
                                 text=True).stdout.strip()  # fmt: skip
    material = ep.EPPLY.from_params(
        "power_law", nu=TRUTH["nu"], eps=TRUTH["eps"], l0=TRUTH["l0"]
    )
    t, strain, stress = data(material)["creep"]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "creep.npz"
        np.savez(path, t=t, strain=strain, stress=stress)
        trees = {"old": old_tree(old_rev), "new": ROOT}
        results = {"old": [], "new": []}
        for _ in range(repeat):
            for label, tree in trees.items():
                results[label].append(run(tree, path))
    print(f"creep fit, 22 points, 1 % noise; old = {old_rev[:10]}, new = this tree")
    for i in range(repeat):
        o, n = results["old"][i], results["new"][i]
        print(f"  run {i + 1}: old {o['wall']:.2f} s wall ({o['cpu']:.2f} s CPU), "
              f"new {n['wall']:.2f} s wall ({n['cpu']:.2f} s CPU): "
              f"x{o['wall'] / n['wall']:.1f} wall, x{o['cpu'] / n['cpu']:.1f} CPU")  # fmt: skip
    o, n = results["old"][-1], results["new"][-1]
    print(f"  rms log residual: old {o['rms']:.6f}, new {n['rms']:.6f}")
    truth = {**TRUTH, "modulus": TRUTH["stress_scale"] / TRUTH["strain_scale"],
             "relaxation_time": TRUTH["tau0"] / TRUTH["eps"]}  # fmt: skip
    print(f"  {'':16s} {'truth':>8s} {'old':>20s} {'new':>20s}  (new - old)/err_old")
    for k in NAMES + DERIVED:
        (vo, eo), (vn, en) = o[k], n[k]
        print(f"  {k:16s} {truth[k]:8.4g} {vo:10.5g} +/- {eo:<7.3g} "
              f"{vn:10.5g} +/- {en:<7.3g}  {(vn - vo) / eo:+.3f}")  # fmt: skip


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="paired runs (default 1)")
    ap.add_argument("--old-rev", help="the old path's commit (default: merge-base "
                    "of HEAD and main)")  # fmt: skip
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        worker(a.worker)
    else:
        main(a.repeat, a.old_rev)
