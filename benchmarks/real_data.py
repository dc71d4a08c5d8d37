"""Every real measurement shipped in the project, fitted by default as a user would.

Each file is fitted by the ``epply fit`` command a rheologist would type, with no
option beyond what the data need (the step of an export, a start-up's rate), in a
fresh process, timed as a whole (wall and CPU, interpreter start and numba's
cache load included). Printed for each: rows, wall and CPU seconds, EP-PLY's rms
log residual on every row, the field's closed-form models fitted to the same rows
(rms, k, BIC), the best of them, and whether EP-PLY is at least as close.

The files are the real curves in ``tests/data/real/`` (emulsions, Laponite, a waxy
crude oil, a TA TRIOS export; their provenance in its README) and
``examples/data/`` (Carbopol in glycerin, a shaving foam).

Usage::

    python benchmarks/real_data.py                 # every file; a Markdown table
    python benchmarks/real_data.py --out docs/fitting/real   # keep JSON and plots
    python benchmarks/real_data.py --only waxy     # the cases whose name has it

Timings on a shared 2-core machine are noisy: the CPU seconds are the steadier
figure. The baseline in the same run is a process that only imports the package
and reads the file (``epply_pde.datafiles``), so a fit's own cost is the
difference.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REAL = ROOT / "tests" / "data" / "real"
EXAMPLES = ROOT / "examples" / "data"

#: (name, fit command, file, extra flags)
CASES = [
    ("emulsion phi 0.69", "flow-curve", REAL / "emulsion_flow_phi0.69.csv", []),
    ("emulsion phi 0.72", "flow-curve", REAL / "emulsion_flow_phi0.72.csv", []),
    ("emulsion phi 0.76", "flow-curve", REAL / "emulsion_flow_phi0.76.csv", []),
    ("Carbopol T_20", "flow-curve", EXAMPLES / "carbopol_glycerin_flow_curves.csv",
     ["--sample", "T_20"]),
    ("Carbopol T_40", "flow-curve", EXAMPLES / "carbopol_glycerin_flow_curves.csv",
     ["--sample", "T_40"]),
    ("Laponite tw 1200 s", "relaxation", REAL / "laponite_relaxation_tw1200.csv", []),
    ("Laponite tw 3600 s", "relaxation", REAL / "laponite_relaxation_tw3600.csv", []),
    ("shaving foam G(t)", "relaxation", EXAMPLES / "shaving_foam_relaxation.tsv", []),
    ("waxy crude 2.5/s", "startup", REAL / "waxy_startup_2p5.csv", ["--rate", "2.5"]),
    ("waxy crude 5/s", "startup", REAL / "waxy_startup_5p0.csv", ["--rate", "5"]),
    ("TRIOS frequency sweep", "saos", REAL / "trios_multi_technique.txt",
     ["--step", "Frequency sweep"]),
]  # fmt: skip


def run(argv, timeout=900):
    """(exit code, wall s, CPU s of the child, stdout, stderr) of a command."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONHASHSEED": "0"})  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return proc.returncode, wall, cpu, proc.stdout, proc.stderr


def epply(*args) -> list[str]:
    return [sys.executable, "-m", "epply_pde.cli", *map(str, args)]


def baseline(path) -> tuple[float, float]:
    """(wall, CPU) of importing the package and reading the file in a process."""
    code = f"import epply_pde, epply_pde.datafiles as d; d.read_table({str(path)!r})"
    _, wall, cpu, _, _ = run([sys.executable, "-c", code])
    return wall, cpu


def case(name, command, path, flags, out: Path) -> dict:
    stem = out / name.replace(" ", "_").replace("/", "per")
    js, png = stem.with_suffix(".json"), stem.with_suffix(".png")
    argv = epply("fit", command, path, *flags, "--json", js, "--plot", png, "--force")
    code, wall, cpu, _, stderr = run(argv)
    row = {"name": name, "command": " ".join(argv[3:]).replace(str(ROOT) + "/", ""),
           "code": code, "wall": wall, "cpu": cpu}  # fmt: skip
    if code != 0:
        row["error"] = (stderr.strip().splitlines() or ["?"])[-1]
        return row
    fit = json.loads(js.read_text())
    row["rows"] = sum(r["used"] for r in fit["rows"].values())
    row["rms"] = fit["rms_log_residual"]
    row["chosen"] = fit.get("model_choice", {}).get("chosen")
    refs = [f for fs in fit.get("references", {}).values() for f in fs]
    row["references"] = [(f["name"], f["rms_log_residual"], f["k"], f["bic"])
                         for f in refs]  # fmt: skip
    row["comparison"] = fit.get("comparison", [])
    best = min(refs, key=lambda f: f["rms_log_residual"], default=None)
    row["best"] = None if best is None else (best["name"], best["rms_log_residual"])
    row["wins"] = best is None or fit["rms_log_residual"] <= best["rms_log_residual"]
    return row


def table(rows) -> str:
    head = (
        "| data | rows | wall s | CPU s | EP-PLY rms | variant | best closed form "
        "(rms) | EP-PLY at least as close |\n|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    for r in rows:
        if r["code"] != 0:
            lines.append(f"| {r['name']} | | {r['wall']:.1f} | {r['cpu']:.1f} | "
                         f"failed: {r['error']} | | | |")  # fmt: skip
            continue
        best = "" if r["best"] is None else f"{r['best'][0]} ({r['best'][1]:.4g})"
        lines.append(
            f"| {r['name']} | {r['rows']} | {r['wall']:.1f} | {r['cpu']:.1f} | "
            f"{r['rms']:.4g} | {r['chosen']} | {best} | "
            f"{'yes' if r['wins'] else 'no'} |"
        )
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", help="keep each fit's JSON and plot here")
    p.add_argument("--only", help="the cases whose name contains this")
    args = p.parse_args(argv)
    cases = [c for c in CASES if not args.only or args.only.lower() in c[0].lower()]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out) if args.out else Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        rows = []
        for c in cases:
            bw, bc = baseline(c[2])
            r = case(*c, out)
            r["baseline"] = (bw, bc)
            rows.append(r)
            print(f"{r['name']}: exit {r['code']}, {r['wall']:.1f} s wall, "
                  f"{r['cpu']:.1f} s CPU (import and read alone: {bw:.1f} s wall, "
                  f"{bc:.1f} s CPU)", flush=True)  # fmt: skip
            for ref in r.get("references", []):
                print(
                    f"    {ref[0]:<30} rms {ref[1]:.4g}  k {ref[2]}  BIC {ref[3]:.1f}"
                )
            for s in r.get("comparison", []):
                print(f"    {s}")
            if r["code"] != 0:
                print(f"    {r['error']}")
        print()
        print(table(rows))
    return 0 if all(r["code"] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
