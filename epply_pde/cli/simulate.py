"""The simulating commands: flow-curve, rsp, startup, creep, saos and laos."""

from __future__ import annotations

import time

from .common import (
    CLIError,
    add_model_options,
    add_run_options,
    check_outputs,
    increasing_times,
    model_from_args,
    positive_rates,
    run_kwargs,
    write_table,
)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import argparse


def cmd_flow_curve(args: argparse.Namespace) -> int:
    """``epply flow-curve``: the exact steady flow curve at ``--rates`` (model
    units)."""
    from .. import atomic
    from ..steady import flow_curve

    model = model_from_args(args)
    rates = positive_rates(args.rates)
    check_outputs(args, "csv", "plot")
    stress = flow_curve(model, rates)
    atomic.write_csv(
        args.csv,
        ["shear_rate", "stress"],
        zip(rates.tolist(), stress.tolist()),
        force=args.force,
    )
    if args.plot:
        from ..plotting import plot_flow_curve

        fig = plot_flow_curve(rates, stress, model)
        atomic.save_figure(fig, args.plot, force=args.force)
    for g, s in zip(rates, stress):
        print(f"{g:.6g},{s:.12g}")
    return 0


def cmd_rsp(args: argparse.Namespace) -> int:
    """``epply rsp``: a residual stress probe (training, step, relaxation)."""
    import numpy as np

    from .. import atomic
    from ..protocols import ResidualStressProbe
    from ..protocols.steps import Record

    model = model_from_args(args)
    for name in ("t_train", "t_read"):
        v = getattr(args, name)
        if not (np.isfinite(v) and v >= 0) or (name == "t_read" and v == 0):
            raise CLIError(
                f"--{name.replace('_', '-')} {v!r} must be a positive number"
            )
    if not np.isfinite(args.rate) or not np.isfinite(args.step):
        raise CLIError("--rate and --step must be finite numbers")
    times = increasing_times(args.times) if args.times else None
    if times is not None and times[-1] > args.t_read:
        raise CLIError(f"--times go beyond --t-read {args.t_read:g}")
    check_outputs(args, "csv", "plot", "kymograph")
    reading = Record(times=tuple(times)) if times is not None else Record()
    probe = ResidualStressProbe(
        args.rate, args.t_train, args.step, args.t_read, reading=reading
    )
    kw = run_kwargs(args)
    start = time.perf_counter()
    if args.kymograph or not model.well.symmetric:
        result = probe.run(model, kymograph="memory" if args.kymograph else None, **kw)
        tab = result.step_table("relax")  # from the step itself, t = 0
        t, s = tab["step_time"], tab["stress"]
        cells = result.info["cells"]
    else:
        # The reading needs no time-stepping: at rest the survivors decay exactly
        # and the reborn part, symmetric, carries no stress. The exact survivor sum
        # on the run's own grid equals the time-stepped reading to round-off (tests/
        # test_protocols.py) and spares the relaxation kernel's compilation.
        result = None
        grid = probe.protocol.grid_for(model, kw["accuracy"])
        t = reading.offsets(args.t_read)
        s = probe.reading_stress(model, t, grid=grid, accuracy=kw["accuracy"])
        cells = grid.num_cells
    wall = time.perf_counter() - start
    if times is not None:
        keep = np.isin(t, times)
        t, s = t[keep], s[keep]
    atomic.write_csv(
        args.csv, ["time", "stress"], zip(t.tolist(), s.tolist()), force=args.force
    )
    if args.plot:
        from ..plotting import plot_reading

        fig = plot_reading(t, s, title=f"{probe.notation} {model.describe()}")
        atomic.save_figure(fig, args.plot, force=args.force)
    if result is not None and args.kymograph:
        result.kymograph(args.kymograph)
    print(
        f"{probe.notation} probe: {len(t)} points, stress {s[0]:.6g} -> {s[-1]:.6g}, "
        f"max {s.max():.6g} at t={t[np.argmax(s)]:.4g}; {cells} cells, {wall:.3f} s"
    )
    return 0


def cmd_startup(args: argparse.Namespace) -> int:
    """``epply startup``: the stress growth under a constant rate from rest."""
    import numpy as np

    from .. import atomic
    from ..plotting import _pyplot
    from ..protocols import StartUp

    model = model_from_args(args)
    if not (np.isfinite(args.rate) and args.rate != 0):
        raise CLIError("--rate must be a non-zero finite number")
    if not (np.isfinite(args.strain) and args.strain > 0):
        raise CLIError("--strain must be a positive number")
    check_outputs(args, "csv", "plot")
    su = StartUp(args.rate, args.strain)
    res = su.run(model, **run_kwargs(args))
    tab = res.step_table("shear")
    strain = tab["strain"] - tab["strain"][0]
    write_table(
        args, ["strain", "stress", "time"], [strain, tab["stress"], tab["step_time"]]
    )
    o = StartUp.overshoot(res)
    if args.plot:
        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
        ax.plot(strain, tab["stress"])
        ax.axhline(o["stress_steady"], ls=":", c="k")
        ax.set_xlabel("strain")
        ax.set_ylabel("stress")
        atomic.save_figure(fig, args.plot, force=args.force)
    print(
        f"start-up at {args.rate:g}: max stress {o['stress_max']:.6g} at strain "
        f"{o['strain_at_max']:.4g}; steady {o['stress_steady']:.6g}; "
        f"overshoot {100 * o['overshoot']:.2f} %"
    )
    return 0


def cmd_creep(args: argparse.Namespace) -> int:
    """``epply creep``: the strain under a held stress from rest."""
    import numpy as np

    from .. import atomic
    from ..protocols import Creep

    model = model_from_args(args)
    if not (np.isfinite(args.stress) and args.stress != 0):
        raise CLIError("--stress must be a non-zero finite number")
    if not (np.isfinite(args.duration) and args.duration > 0):
        raise CLIError("--duration must be a positive number")
    check_outputs(args, "csv", "plot")
    creep = Creep(args.stress, args.duration)
    res = creep.run(model, **run_kwargs(args))
    t, J = creep.compliance(res)
    write_table(args, ["time", "compliance"], [t, J])
    if args.plot:
        from ..plotting import _pyplot

        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
        ax.loglog(t, np.abs(J))
        ax.set_xlabel("time")
        ax.set_ylabel("|J(t)|")
        atomic.save_figure(fig, args.plot, force=args.force)
    hold = res.steps[0]
    steady = (
        f"; steady flow at rate {res['shear_rate'][-1]:.6g} from t = "
        f"{hold.steady_from - hold.t_start:.4g}, continued exactly"
        if hold.steady_from is not None
        else ""
    )
    print(f"creep at {args.stress:g}: J({t[-1]:.4g}) = {J[-1]:.6g}{steady}")
    return 0


def cmd_saos(args: argparse.Namespace) -> int:
    """``epply saos``: the linear moduli G', G'' at ``--omegas``."""
    import numpy as np

    from .. import atomic
    from ..protocols import saos

    model = model_from_args(args)
    w = increasing_times(args.omegas, "--omegas")
    check_outputs(args, "csv", "plot")
    _, g1, g2 = saos(model, w)
    write_table(args, ["omega", "storage_modulus", "loss_modulus"], [w, g1, g2])
    if args.plot:
        from ..plotting import _pyplot

        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
        ax.loglog(w, g1, "o-", label="G'")
        ax.loglog(w, np.abs(g2), "s-", label="G''")
        ax.set_xlabel("omega")
        ax.legend()
        atomic.save_figure(fig, args.plot, force=args.force)
    print(f"SAOS of the rest state at {len(w)} frequencies")
    return 0


def cmd_laos(args: argparse.Namespace) -> int:
    """``epply laos``: the stress under a large-amplitude oscillation."""
    import numpy as np

    from .. import atomic
    from ..protocols import LAOS

    model = model_from_args(args)
    if not (np.isfinite(args.amplitude) and args.amplitude > 0):
        raise CLIError("--amplitude must be a positive number")
    if not (np.isfinite(args.omega) and args.omega > 0):
        raise CLIError("--omega must be a positive number")
    if not (np.isfinite(args.cycles) and args.cycles >= 1):
        raise CLIError("--cycles must be at least 1")
    check_outputs(args, "csv", "plot")
    laos = LAOS(args.amplitude, args.omega, args.cycles)
    res = laos.run(model, **run_kwargs(args))
    tab = res.step_table("oscillate")
    write_table(
        args,
        ["time", "strain", "shear_rate", "stress"],
        [
            tab["step_time"],
            tab["strain"] - tab["strain"][0],
            tab["shear_rate"],
            tab["stress"],
        ],
    )
    lj = laos.lissajous(res)
    if args.plot:
        from ..plotting import _pyplot

        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
        ax.plot(lj["strain"], lj["stress"])
        ax.set_xlabel("strain")
        ax.set_ylabel("stress")
        atomic.save_figure(fig, args.plot, force=args.force)
    print(f"LAOS: last cycle I3/I1 = {lj['I3/I1']:.4g}")
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register the simulating commands."""
    p = sub.add_parser("flow-curve", help="exact steady flow curve")
    add_model_options(p)
    p.add_argument("--rates", type=float, nargs="+", required=True, help="shear rates")
    p.add_argument("--csv", required=True, help="output CSV: shear_rate,stress")
    p.add_argument("--plot", help="optional PNG of the flow curve")
    p.add_argument("--force", action="store_true", help="overwrite outputs")
    p.set_defaults(func=cmd_flow_curve)

    p = sub.add_parser(
        "rsp", help="the residual stress probe (conditioning, training, step, reading)"
    )
    add_model_options(p)
    p.add_argument(
        "--rate", type=float, required=True, help="conditioning rate; 0: (0,+)"
    )
    p.add_argument(
        "--t-train",
        dest="t_train",
        type=float,
        required=True,
        help="training time at zero stress",
    )
    p.add_argument("--step", type=float, required=True, help="step strain")
    p.add_argument(
        "--t-read",
        dest="t_read",
        type=float,
        required=True,
        help="reading time after the step",
    )
    p.add_argument(
        "--times",
        type=float,
        nargs="+",
        help="reading times since the step (default: log-spaced over the reading)",
    )
    p.add_argument("--kymograph", help="optional PNG of the reading kymograph")
    add_run_options(p)
    p.set_defaults(func=cmd_rsp)

    p = sub.add_parser("startup", help="start-up of steady shear from rest")
    add_model_options(p)
    p.add_argument("--rate", type=float, required=True, help="shear rate")
    p.add_argument("--strain", type=float, required=True, help="total strain")
    add_run_options(p)
    p.set_defaults(func=cmd_startup)

    p = sub.add_parser("creep", help="creep under a constant stress from rest")
    add_model_options(p)
    p.add_argument("--stress", type=float, required=True, help="creep stress")
    p.add_argument("--duration", type=float, required=True, help="creep time")
    add_run_options(p)
    p.set_defaults(func=cmd_creep)

    p = sub.add_parser(
        "saos", help="linear moduli G'(omega), G''(omega) of the rest state"
    )
    add_model_options(p)
    p.add_argument(
        "--omegas", type=float, nargs="+", required=True, help="angular frequencies"
    )
    add_run_options(p)
    p.set_defaults(func=cmd_saos)

    p = sub.add_parser("laos", help="large-amplitude oscillation from rest")
    add_model_options(p)
    p.add_argument("--amplitude", type=float, required=True, help="strain amplitude")
    p.add_argument("--omega", type=float, required=True, help="angular frequency")
    p.add_argument("--cycles", type=float, default=10.0, help="number of cycles")
    add_run_options(p)
    p.set_defaults(func=cmd_laos)
