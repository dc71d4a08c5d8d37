"""What starting the package costs, paired with Python and py-pde in the same run.

Each repeat runs, in fresh interpreters and interleaved (so that a noisy machine
loads every row alike): ``python -c pass`` and ``python -c "import pde"`` (the
baselines), ``import epply_pde``, ``epply --help``, ``epply materials``, two
subcommands' ``--help``, and the README's main job (``epply rsp`` for the young
foam, the paper's probe) from an empty numba cache (a fresh ``NUMBA_CACHE_DIR``),
without and with its ``--plot``, then once more from the cache it left. Medians
over the repeats, and each figure above its baseline; the targets (issue 22) are
checked at the end. The cold run's CSV is compared with the same probe computed
in this process at the ``accurate`` level (the converged reference, error in
units of G l_y) and with the warm run's (bit for bit).

Run: ``python benchmarks/startup_time.py [--repeats 5]`` (about a minute).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

EPPLY = [
    sys.executable,
    "-c",
    "import sys; from epply_pde.cli import main; sys.exit(main())",
]
README_JOB = (
    "rsp --well power_law --nu 2 --eps 0.007 --l0 0.8 --rate 0.01 --t-train 1 "
    "--step 0.01 --t-read 1e4 --force"
).split()
TARGETS = (
    ("epply --help", "python -c pass", 0.15),
    ("epply materials", "python -c pass", 0.15),
    ("epply rsp --help", "python -c pass", 0.15),
    ("epply fit joint --help", "python -c pass", 0.15),
    ("import epply_pde", "import pde", 0.15),
)
COLD_TARGET = 3.0
COLD = "rsp, empty numba cache"


def _commands(tmp: Path) -> list[tuple[str, list[str], dict | None]]:
    """(label, argv, extra environment) of one repeat; None: the inherited one."""
    csv = ["--csv", str(tmp / "rsp.csv")]
    return [
        ("python -c pass", [sys.executable, "-c", "pass"], None),
        ("import pde", [sys.executable, "-c", "import pde"], None),
        ("import epply_pde", [sys.executable, "-c", "import epply_pde"], None),
        ("epply --help", [*EPPLY, "--help"], None),
        ("epply materials", [*EPPLY, "materials"], None),
        ("epply rsp --help", [*EPPLY, "rsp", "--help"], None),
        ("epply fit joint --help", [*EPPLY, "fit", "joint", "--help"], None),
        (COLD, [*EPPLY, *README_JOB, *csv], "cold"),
        (
            "rsp --plot, empty numba cache",
            [*EPPLY, *README_JOB, *csv, "--plot", str(tmp / "rsp.png")],
            "cold",
        ),
        (
            "rsp, the cache it left",
            [*EPPLY, *README_JOB, "--csv", str(tmp / "w.csv")],
            "warm",
        ),
    ]


def _run(argv, env) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, env=env, check=True, capture_output=True)
    return time.perf_counter() - t0


def measure(repeats: int) -> tuple[dict[str, list[float]], Path]:
    """Wall times of every command over `repeats` interleaved rounds."""
    times: dict[str, list[float]] = {}
    keep = Path(tempfile.mkdtemp(prefix="epply_startup_"))
    for k in range(repeats):
        tmp = keep / f"round{k}"
        tmp.mkdir()
        for label, argv, kind in _commands(tmp):
            env = dict(os.environ)
            if kind is not None:  # cold: an empty cache of its own; warm: COLD's
                source = label if kind == "cold" else COLD
                env["NUMBA_CACHE_DIR"] = str(tmp / source.replace(" ", "_"))
            times.setdefault(label, []).append(_run(argv, env))
    return times, keep


def check_csv(folder: Path) -> tuple[float, bool]:
    """Error of the cold run's reading against the accurate level (units of G
    l_y; the step's stress is 0.01), and whether the warm run wrote the same
    bytes."""
    import epply_pde as ep
    from epply_pde.protocols import ResidualStressProbe

    cold = folder / "round0" / "rsp.csv"
    warm = folder / "round0" / "w.csv"
    t, s = np.loadtxt(cold, delimiter=",", skiprows=1, unpack=True)
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    probe = ResidualStressProbe(0.01, 1.0, 0.01, 1e4)
    ref = probe.reading_stress(model, t, accuracy="accurate")
    return float(np.max(np.abs(s - ref))), cold.read_bytes() == warm.read_bytes()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    times, folder = measure(args.repeats)
    med = {k: statistics.median(v) for k, v in times.items()}
    base = med["python -c pass"]
    print(f"{args.repeats} interleaved repeats, medians [s] (min-max)")
    pde = med["import pde"]
    print(
        f"{'command':34s} {'median':>8s} {'above pass':>11s} {'above pde':>10s}   range"
    )
    for label, v in times.items():
        print(
            f"{label:34s} {med[label]:8.3f} {med[label] - base:11.3f} "
            f"{med[label] - pde:10.3f}   {min(v):.3f}-{max(v):.3f}"
        )
    print("\ntargets (issue 22):")
    ok = True
    for label, ref, margin in TARGETS:
        above = med[label] - med[ref]
        met = above <= margin
        ok &= met
        print(
            f"  {label} - {ref} = {above:.3f} s <= {margin} s: {'met' if met else 'NOT met'}"
        )
    cold = med[COLD]
    met = cold <= COLD_TARGET
    ok &= met
    print(
        f"  cold first result {cold:.3f} s <= {COLD_TARGET} s: "
        f"{'met' if met else 'NOT met'} ({cold - pde:.3f} s above import pde; "
        "issue 22 measured import pde at 0.88 s on a quiet machine)"
    )
    err, same = check_csv(folder)
    print(
        f"\nthe cold run's reading against the accurate level: max |sigma - sigma_ref| "
        f"= {err:.2e} G l_y (the step's stress is 0.01); warm run's CSV identical: {same}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
