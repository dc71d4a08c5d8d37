"""Regenerate every simulated figure panel of the paper and write a gallery page.

    python examples/make_all.py --out figures/ [--fast] [--only fig3_kymograph ...]

Runs ``main(out, fast=...)`` of each figure script in this folder [Owens 2025,
Figs. 1b, 1d, 2a, 2b, 3, 4b-c, end matter, SI] and writes ``<out>/gallery.md``:
Markdown with each image, its one-line caption (which states the choices made)
and links to the CSVs behind it. ``--fast`` runs the CI resolution (fewer points,
the "fast" accuracy level, 50 dpi). A script that fails is reported; the others
still run, the gallery lists the failure and the exit status is 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # the scripts import _common from this folder
    sys.path.insert(0, str(HERE))

#: the figure scripts, in the paper's order
SCRIPTS = (
    "fig1b_snapshots",
    "fig1d_reading",
    "fig2a_flow_curves",
    "fig2b_collapse",
    "fig3_kymograph",
    "fig4_directionality",
    "em_carbopol",
    "em_three_part_flow_curve",
    "si_startup",
    "si_sweeps",
    "si_directionality",
    "oscillatory_annealing",
)

CONVENTIONS = """\
Conventions (see `examples/_common.py`): time in seconds, `t_s = t_model * tau0` with
tau0 = 22 s (foam) and 44 s (Carbopol) from the paper's parameter table; stress as
sigma/sigma_y with sigma_y = `analytic.yield_stress(l0)` (exact for eps = 0, the plateau
of the same well for eps > 0); flow curves collapsed by their own Herschel-Bulkley fit;
strain one to one (a 1 % step is a model step of 0.01); conditioning at 0.01 until
steady and training for t_train = 1 at zero stress. Where the paper leaves a choice
open, the panel shows the other choice (dashed curves or an extra panel) and the
caption says which. Every PNG has a CSV beside it (long format: panel, series, x, y;
`# panel` lines say what x and y are)."""


def run(out, *, fast=False, only=None):
    """Run the scripts into `out`; return [(name, result dict or error, seconds)]."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = SCRIPTS if not only else tuple(only)
    unknown = [n for n in names if n not in SCRIPTS]
    if unknown:
        msg = f"unknown script(s) {', '.join(unknown)}; known: {', '.join(SCRIPTS)}"
        raise ValueError(msg)
    done = []
    for name in names:
        mod = importlib.import_module(name)
        start = time.perf_counter()
        try:
            res = mod.main(out, fast=fast)
        except Exception as err:  # report and go on with the other figures
            res = err
            traceback.print_exc()
        took = time.perf_counter() - start
        status = "FAILED" if isinstance(res, Exception) else "ok"
        print(f"{name:28s} {status:6s} {took:6.1f} s", flush=True)
        done.append((name, mod, res, took))
    return done


def gallery(out, done, *, fast, total):
    """Write ``<out>/gallery.md`` for the results of :func:`run`."""
    from epply_pde.atomic import write_text

    out = Path(out)
    lines = [
        "# Gallery: the simulated figures of Owens 2025, regenerated",
        "",
        "C. E. Owens, *Anomalous shear stress growth during relaxation of a soft "
        "glass*. Regenerate with",
        "",
        "<!-- slow -->",  # tests/test_docs.py runs it only with -m slow
        "```bash",
        f"python examples/make_all.py --out {out.as_posix()}" + (" --fast" * fast),
        "```",
        "",
        f"({'fast CI resolution' if fast else 'full resolution'}; {total:.0f} s on "
        "the machine that wrote this page.)",
        "",
        CONVENTIONS,
        "",
    ]
    for name, mod, res, took in done:
        summary = " ".join((mod.__doc__ or name).strip().split("\n\n")[0].split())
        lines += [f"## {mod.FIGURE}: `examples/{name}.py`", "", f"*{summary}*", ""]
        if isinstance(res, Exception):
            lines += [f"**Failed**: `{type(res).__name__}: {res}`", ""]
            continue
        files = [Path(p) for p in res["files"]]
        png = [p for p in files if p.suffix == ".png"]
        csvs = [p for p in files if p.suffix == ".csv"]
        lines += [f"![{mod.FIGURE}, {name}]({p.name})" for p in png]
        lines += ["", res["caption"], ""]
        links = ", ".join(f"[{p.name}]({p.name})" for p in csvs)
        lines += [f"Data: {links}. ({took:.1f} s)", ""]
    return write_text(out / "gallery.md", "\n".join(lines))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="figures", help="output folder")
    parser.add_argument("--fast", action="store_true", help="CI resolution")
    parser.add_argument("--only", nargs="+", metavar="SCRIPT", help="a subset")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    try:
        done = run(args.out, fast=args.fast, only=args.only)
    except (ValueError, NotADirectoryError, FileExistsError) as err:
        print(f"make_all: {err}", file=sys.stderr)
        return 2
    total = time.perf_counter() - start
    page = gallery(args.out, done, fast=args.fast, total=total)
    print(f"wrote {page} ({total:.1f} s)")
    failed = [name for name, _, res, _ in done if isinstance(res, Exception)]
    if failed:
        print(f"make_all: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
