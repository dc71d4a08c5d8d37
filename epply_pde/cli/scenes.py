"""Scene commands: ``epply run``, ``epply materials`` and ``epply sweep``."""

from __future__ import annotations

import sys

from .common import (
    CLIError,
    accuracy_from_args,
    add_accuracy_options,
    check_outputs,
    note,
)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import argparse


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``run``, ``materials`` (and its old name ``presets``), ``sweep``."""
    from ..notation import GRID_SYNTAX

    p = sub.add_parser(
        "run", help="run a scene file (or one of the paper's materials) in units"
    )
    p.add_argument("scene", help="a scene .toml file or a material name (materials)")
    p.add_argument("--out", help="output folder (default: the scene's [output] folder)")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.add_argument(
        "--resume", action="store_true", help="continue an interrupted run in --out"
    )
    add_accuracy_options(p, default=None)
    p.add_argument("--progress", action="store_true", help="show a progress bar")
    p.set_defaults(func=cmd_run)

    for name in ("materials", "presets"):
        p = sub.add_parser(
            name,
            help="list the paper's materials (shipped scenes)"
            if name == "materials"
            else "old name of `epply materials`",
        )
        p.add_argument("--show", metavar="NAME", help="print the TOML of one")
        p.set_defaults(func=cmd_materials, old_name=name == "presets")

    p = sub.add_parser(
        "sweep", help="evaluate a scene over a parameter grid (local or Dask)"
    )
    p.add_argument("scene", help="a scene .toml file or a material name")
    p.add_argument(
        "--grid",
        nargs="+",
        required=True,
        metavar="SPEC",
        help=GRID_SYNTAX.replace("%", "%%"),
    )
    p.add_argument("--out", help="output folder (default: <scene>_sweep)")
    p.add_argument(
        "--workers", type=int, help="local worker processes (default: the CPU count)"
    )
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on a Dask scheduler at ADDRESS, or 'local' for a LocalCluster",
    )
    p.add_argument(
        "--times",
        type=float,
        nargs="+",
        help="times since the step [s] (default: the step's record)",
    )
    p.add_argument("--parquet", action="store_true", help="also write sweep.parquet")
    p.add_argument("--force", action="store_true", help="overwrite sweep.csv")
    add_accuracy_options(p, default=None)
    p.set_defaults(func=cmd_sweep)


def cmd_run(args: argparse.Namespace) -> int:
    """``epply run``: run a scene, print a summary per step and the files written."""
    from pathlib import Path

    import numpy as np

    from ..scenes import UNFINISHED, load_scene, run_scene

    level, rtol = accuracy_from_args(args)
    if args.resume and args.force:
        raise CLIError("give --resume or --force, not both")
    scene = load_scene(args.scene)
    folder = Path(args.out or scene.output["folder"])
    check_outputs(args, folder=folder)  # run_scene checks the rest before it runs
    print(f"{scene.name}: {scene.model.describe()}")
    print(
        f"  tau0 {scene.scaling.tau0:g} s, stress scale "
        f"{scene.scaling.stress_scale:.6g} Pa, strain scale "
        f"{scene.scaling.strain_scale:g}"
    )
    try:
        res = run_scene(
            scene,
            folder,
            force=args.force,
            resume=args.resume,
            accuracy=level,
            rtol=rtol,
            progress=args.progress or None,
            log=print,
        )
    except KeyboardInterrupt:
        staging = folder / UNFINISHED
        print(
            f"epply: interrupted; the completed steps and the HDF5 data so far are "
            f"in {staging}; continue with: epply run {args.scene} --out {folder} "
            "--resume",
            file=sys.stderr,
        )
        return 130
    info = res.result.info
    if any(r.kind == "relax" for r in res.result.steps):
        t, s = res.reading()
        k = int(np.argmax(s))
        print(
            f"  reading: {s[0]:.6g} Pa at {t[0]:.3g} s, max {s[k]:.6g} Pa at "
            f"{t[k]:.3g} s, {s[-1]:.6g} Pa at {t[-1]:.3g} s"
        )
    print(
        f"  {info['cells']} cells, accuracy {info['accuracy']}, "
        f"{info['wall_time']:.2f} s"
    )
    print("wrote " + ", ".join(str(p) for p in res.files.values()))
    return 0


def cmd_materials(args: argparse.Namespace) -> int:
    """``epply materials``: list the materials, or print one (``--show NAME``)."""
    from ..scenes import available_materials, material_text

    if args.old_name:
        note("`epply presets` is now `epply materials`; the old name goes in 0.3")
    if args.show:
        print(material_text(args.show), end="")
        return 0
    presets = available_materials()
    width = max(len(n) for n in presets)
    for name, desc in presets.items():
        print(f"{name:<{width}}  {desc}")
    print("run one: epply run NAME [--out DIR]; see one: epply materials --show NAME")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """``epply sweep``: run the grid, print one line per point, write the tables."""
    from pathlib import Path

    from ..scenes import load_scene
    from ..sweeps import dask_executor, sweep

    level, rtol = accuracy_from_args(args)
    if args.workers is not None and args.workers < 1:
        raise CLIError(f"--workers {args.workers} must be at least 1")
    scene = load_scene(args.scene)
    out = Path(args.out or f"{scene.name}_sweep")
    check_outputs(args, folder=out)  # sweep checks the rest before it runs
    kw = {
        "out": out,
        "workers": args.workers,
        "accuracy": level,
        "rtol": rtol,
        "times": args.times,
        "force": args.force,
        "parquet": args.parquet,
        "log": print,
    }
    try:
        if args.dask:
            with dask_executor(args.dask, workers=args.workers) as ex:
                res = sweep(scene, args.grid, executor=ex, **kw)
        else:
            res = sweep(scene, args.grid, **kw)
    except KeyboardInterrupt:
        done = len(list((out / "points").glob("*.json"))) if out.is_dir() else 0
        print(
            f"epply: interrupted; {done} finished points are kept in {out / 'points'};"
            " run the same command again to continue",
            file=sys.stderr,
        )
        return 130
    print(
        f"{len(res.points)} points ({res.computed} computed, {res.reused} reused); "
        f"{len(res.table['point'])} rows"
    )
    print("wrote " + ", ".join(str(p) for p in res.files.values()))
    return 0
