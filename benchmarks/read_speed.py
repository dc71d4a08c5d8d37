"""Reading a long CSV: rows, seconds and peak memory of ``read_flow_curve``, the
package beside the code it replaced (commit 34b74f6, read from git), in the same
run.

For 1e4, 1e5 and 1e6 rows of ``Shear rate [1/s],Stress [Pa]`` (``%.6g``
numbers, a machine export), each reader runs in a fresh process:

* ``old``: the reader at the baseline commit (every row split and parsed in
  Python);
* ``careful``: today's reader with its fast path off (the rows the fast path does
  not take go this way: quoted cells, grouped thousands, text columns);
* ``fast``: today's default (numpy's C reader for runs of clean numeric rows).

It prints the wall and CPU seconds of the read, the peak resident memory it adds
to the process (``ru_maxrss`` after the read minus before it), and the error: the
number of values that differ from the numbers written (0 for an exact reader).
Timings on shared cores are noisy: read the CPU seconds, and compare the columns
of one run, not runs.

Run ``nice python benchmarks/read_speed.py [--rows 1e4 1e5 1e6] [--baseline REV]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, resource, sys, time
import numpy as np
import epply_pde
from epply_pde.datafiles import read_flow_curve
if sys.argv[2] == "careful":
    from epply_pde.datafiles import fast
    fast.MIN_RUN = 10**12
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t, c = time.perf_counter(), time.process_time()
d = read_flow_curve(sys.argv[1])
t, c = time.perf_counter() - t, time.process_time() - c
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
ref = np.loadtxt(sys.argv[1], delimiter=",", skiprows=1)
bad = int(np.sum(d.rates != ref[:, 0]) + np.sum(d.stress != ref[:, 1]))
print(json.dumps({"rows": len(d.rates), "wall": t, "cpu": c,
                  "mb": (peak - before) / 1024, "bad": bad,
                  "package": epply_pde.__file__}))
"""


def write_csv(path: Path, n: int) -> None:
    """`n` rows of a Herschel-Bulkley flow curve with 1 % noise, as ``%.6g``."""
    rng = np.random.default_rng(0)
    rates = np.geomspace(1e-3, 1e3, n)
    stress = 12 + 4 * rates**0.45 * (1 + 0.01 * rng.standard_normal(n))
    with open(path, "w") as f:
        f.write("Shear rate [1/s],Stress [Pa]\n")
        np.savetxt(f, np.column_stack([rates, stress]), fmt="%.6g", delimiter=",")


def baseline(rev: str, where: Path) -> Path:
    """The package at `rev`, exported from git into `where`."""
    archive = where / "base.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "archive", rev, "epply_pde"], cwd=ROOT, stdout=f,
                       check=True)  # fmt: skip
    with tarfile.open(archive) as tar:
        tar.extractall(where / "base", filter="data")
    return where / "base"


def run(path: Path, mode: str, package: Path) -> dict:
    """One read in a fresh process: its rows, seconds, peak memory, error."""
    env = {"PYTHONPATH": str(package), "OPENBLAS_NUM_THREADS": "1",
           "PATH": "/usr/bin:/bin"}  # fmt: skip
    out = subprocess.run(  # in the file's folder: not this checkout's package
        [sys.executable, "-c", CHILD, str(path), mode], env=env, capture_output=True,
        text=True, check=True, cwd=path.parent,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    """Print the table: rows, reader, wall and CPU seconds, peak MB, error."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", nargs="+", type=float, default=[1e4, 1e5, 1e6])
    ap.add_argument("--baseline", default="34b74f6", help="the commit to compare")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        old = baseline(args.baseline, tmp)
        print(f"{'rows':>9} {'reader':>8} {'wall s':>8} {'cpu s':>8} {'peak MB':>8} "
              f"{'error':>6}")  # fmt: skip
        for n in (int(r) for r in args.rows):
            path = tmp / f"flow_{n}.csv"
            write_csv(path, n)
            for mode, package in (("old", old), ("careful", ROOT), ("fast", ROOT)):
                r = run(path, mode, package)
                assert r["package"].startswith(str(package)), r["package"]
                print(f"{r['rows']:>9} {mode:>8} {r['wall']:8.2f} {r['cpu']:8.2f} "
                      f"{r['mb']:8.0f} {r['bad']:>6}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
