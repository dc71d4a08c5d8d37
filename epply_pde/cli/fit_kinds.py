"""Fitting commands for the other data kinds: ``epply fit saos``, ``startup``,
``creep``, ``probe`` and ``joint`` (several curves of one material, shared
parameters)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from . import datasource
from .common import CLIError, add_accuracy_options
from .fit import (
    _check_outputs,
    _close,
    _parse_fix,
    _posterior,
    _print,
    _source,
    _write_outputs,
    fit_options,
)

if TYPE_CHECKING:
    import argparse
    import os
    from collections.abc import Callable


def _finite(args, *flags):
    for flag in flags:
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            raise CLIError(f"--{flag.replace('_', '-')} {v!r} must be a finite number")


def _weights(items) -> dict:
    out = {}
    for name, value in _parse_fix(items).items():
        if not (math.isfinite(value) and value > 0):
            raise CLIError(f"--weight {name}={value:g} must be a positive number")
        out[name] = value
    return out


def _read(kind, path, args, sample=None):
    """(curve, source, description) of one data file of `kind`."""
    import numpy as np

    from ..fitting import curves as fc

    own = path == getattr(args, "data", None)

    def load(k: str, **kw):  # the command's own file at its --step, or a joint's file
        """The record of kind `k`: the command's own file at ``--step``, or a joint's
        file."""
        return datasource.read(k, args, None if own else path, sample=sample, **kw)

    if kind == "flow_curve":
        d = load("flow_curve")
        return fc.FlowCurve(d.rates, d.stress), d, f"{len(d.rates)} rates"
    if kind == "saos":
        d = load("saos")
        w = d.omega
        text = f"{len(w)} frequencies, {w.min():.3g} to {w.max():.3g} rad/s"
        pargs = _prior_flags(args)
        prior = saos_prior(pargs)
        times = None
        if prior:
            text += "; after " + "; ".join(fc.describe_prior(prior))
            wait = pargs.wait or 0.0
            if d.times is not None:
                times = wait + d.times - float(d.times.min())
                span = wait + float(np.ptp(d.times))
                text += f", measured {wait:g} s to {span:g} s after"
            elif wait:
                times = wait + 0.0 * w
                text += f", measured {wait:g} s after"
        curve = fc.curve_from(d, prior=prior, times=times)
        return curve, d, text
    if kind == "startup":
        d = load("startup", rate=args.rate)
        return fc.curve_from(d), d, f"{len(d.times)} points at {d.rate:g} 1/s"
    if kind == "creep":
        d = load("creep", stress=args.stress)
        return fc.curve_from(d), d, f"{len(d.times)} points under {d.stress:g} Pa"
    raise CLIError(f"unknown data kind {kind!r}")  # pragma: no cover


def _prior_flags(args):
    """The SAOS prior's flags: those of ``epply fit saos``, or ``--saos-prior``
    and ``--saos-wait`` of ``epply fit joint`` (whose --rate is the start-up's)."""
    from types import SimpleNamespace

    if getattr(args, "kind", None) == "saos":
        return args
    return SimpleNamespace(prior=getattr(args, "saos_prior", None), rate=None,
                           t_train=None, scene=None,
                           wait=getattr(args, "saos_wait", None))  # fmt: skip


def saos_prior(args: argparse.Namespace) -> tuple:
    """The protocol before a frequency sweep, from ``--prior``, ``--rate`` with
    ``--t-train``, or ``--scene`` (steps in SI units); () for the rest state."""
    from ..protocols.grammar import parse_step
    from ..units import Scaling

    given = [f for f in ("prior", "rate", "scene") if getattr(args, f, None)]
    if len(given) > 1:
        flags = " and ".join(f"--{f}" for f in given)
        raise CLIError(f"{flags}: state the prior protocol once")
    if getattr(args, "t_train", None) is not None and not getattr(args, "rate", None):
        raise CLIError("--t-train T needs --rate R (the conditioning before it)")
    if getattr(args, "wait", None) is not None:
        if not (math.isfinite(args.wait) and args.wait >= 0):
            raise CLIError(f"--wait {args.wait!r} must be a time >= 0 [s]")
        if not given:
            raise CLIError(
                "--wait W needs the prior protocol (--prior, --rate, --scene)"
            )
    if not given:
        return ()
    if args.rate:
        from ..protocols import ResidualStressProbe

        _finite(args, "rate", "t_train")
        t_train = args.t_train or 0.0
        if t_train < 0:
            raise CLIError(f"--t-train {t_train:g} must be a time >= 0 [s]")
        probe = ResidualStressProbe(args.rate, t_train, None, 1.0)
        return tuple(probe.before_step)
    if args.scene:
        return _scene_steps(args.scene)
    steps = []
    for i, text in enumerate(t.strip() for t in args.prior.split(";")):
        if not text:
            continue
        try:  # a unit scaling: the numbers stay in SI
            steps.append(
                parse_step(text, scaling=Scaling(), where=f"--prior step {i + 1}")
            )
        except ValueError as err:
            raise CLIError(str(err)) from None
    if not steps:
        raise CLIError(
            "--prior '' has no steps: give e.g. 'shear at 10 1/s until steady'"
        )
    return tuple(steps)


def _scene(path):
    from ..scenes import SceneError, load_scene

    try:
        return load_scene(path)
    except (SceneError, OSError) as err:
        raise CLIError(f"--scene {path}: {err}") from None


def _scene_steps(path) -> tuple:
    """A scene's protocol steps in SI units (its own scaling, converted once)."""
    scene = _scene(path)
    if scene.initial != "rest":
        raise CLIError(f"--scene {path}: its protocol starts from {scene.initial!r}; "
                       "a prior starts from rest")  # fmt: skip
    return tuple(scene.scaling.si_units(s) for s in scene.steps)


def scene_probe(path: str | os.PathLike[str]) -> dict:
    """rate [1/s, magnitude], t_train [s] and step [strain] of a scene whose
    protocol is a residual stress probe (``Scene.probe_parameters``)."""
    scene = _scene(path)
    params = scene.probe_parameters()
    if "rate" not in params:
        msg = (
            f"--scene {path}: its protocol is not a conditioned residual stress "
            "probe (shear until steady, [hold stress 0], step, relax); give "
            "--rate and --t-train"
        )
        raise CLIError(msg)
    out = {}
    for name, (i, key, dim) in params.items():
        out[name] = float(scene.scaling.to_si(getattr(scene.steps[i], key), dim))
    out["rate"] = abs(out["rate"])
    out.setdefault("t_train", 0.0)
    return out


def _announce(path, data, text):
    label = f" [{data.sample}]" if getattr(data, "sample", None) else ""
    dropped = len(data.dropped_lines)
    _print(f"{path}{label}: {text}" + (f"; {dropped} rows dropped" if dropped else ""))
    for line in data.dropped_rows():
        _print(f"  dropped {path} {line}")


def _fit(args, curves, source, title, fit=None, **kw):
    if fit is None:
        from ..fitting import fit_joint as fit
    options = fit_options(args)
    post = _posterior(args)
    try:
        result = fit(curves, options=options, posterior=post, source=source, **kw)
    finally:
        _close(post)
    _write_outputs(args, result, title)
    _print(result.summary())
    return 0


def cmd_fit_kind(args: argparse.Namespace) -> int:
    """``epply fit saos|startup|creep FILE``: read, fit, write the JSON."""
    _check_outputs(args)
    _finite(args, "nu", *(f for f in ("rate", "stress") if hasattr(args, f)))
    curve, data, text = _read(args.kind, args.data, args, args.sample)
    _announce(args.data, data, text)
    return _fit(args, [curve], _source(data), str(args.data))


def cmd_fit_probe(args: argparse.Namespace) -> int:
    """``epply fit probe FILE --rate R --t-train T``: every reading, one fit."""
    _check_outputs(args)
    _finite(args, "nu", "rate", "t_train")
    if args.scene:
        if args.rate is not None or args.t_train is not None:
            raise CLIError("--scene and --rate/--t-train: state the probe once")
        stated = scene_probe(args.scene)
        args.rate, args.t_train = stated["rate"], stated["t_train"]
        if args.step is None:
            args.step = stated.get("step")
        _print(f"{args.scene}: conditioning at {args.rate:g} 1/s, training "
               f"{args.t_train:g} s, step {args.step}")  # fmt: skip
    if args.rate is None or args.rate <= 0:
        msg = (
            "--rate R (the conditioning rate magnitude [1/s], > 0) is needed: each "
            "reading is conditioned at +R or -R by its direction"
        )
        raise CLIError(msg)
    if args.t_train is None or args.t_train < 0:
        raise CLIError("--t-train T (the training time [s], >= 0) is needed")
    data = datasource.read("probe", args)
    readings = list(data.readings)
    if args.step is not None:  # the flags state what the file does not
        import dataclasses

        readings = [r if r.step is not None else dataclasses.replace(r, step=args.step)
                    for r in readings]  # fmt: skip
    _announce(args.data, data, f"{len(readings)} readings")
    for r in readings:
        _print(f"  {r.label}: {len(r.times)} points, step {r.step}, "
               f"conditioning {r.notation}")  # fmt: skip
    return _fit(args, readings, _source(data), str(args.data), fit=_probe_fit,
                rate=args.rate, t_train=args.t_train)  # fmt: skip


def _probe_fit(readings, **kw):
    from ..fitting import fit_probe

    return fit_probe(readings, **kw)


def cmd_fit_joint(args: argparse.Namespace) -> int:
    """``epply fit joint --flow-curve F --saos S ...``: one fit of every curve."""
    _check_outputs(args)
    _finite(args, "nu", "rate", "stress")
    files = [(k, getattr(args, k)) for k in ("flow_curve", "saos", "startup", "creep")]
    files = [(k, p) for k, p in files if p]
    if len(files) < 1:
        msg = "give the curves: --flow-curve F, --saos F, --startup F, --creep F"
        raise CLIError(msg)
    if args.startup and args.rate is None:
        raise CLIError("--startup needs --rate R (the start-up's shear rate, 1/s)")
    if args.creep and args.stress is None:
        raise CLIError("--creep needs --stress S (the creep stress, Pa)")
    curves, source = [], {}
    for kind, path in files:
        curve, data, text = _read(kind, path, args)
        _announce(path, data, text)
        curves.append(curve)
        source[kind] = _source(data)
    weights = _weights(args.weight)
    if weights:
        labels = [c.label for c in curves]
        unknown = [k for k in weights if k not in labels]
        if unknown:
            msg = f"--weight {unknown[0]}=...: the curves are {', '.join(labels)}"
            raise CLIError(msg)
    return _fit(args, curves, source, "joint fit", weights=weights or None)


def add_commands(sub: argparse._SubParsersAction, common: Callable[..., None]) -> None:
    """Register saos, startup, creep, probe and joint under ``epply fit``."""
    _add_saos(sub, common)
    _add_startup_and_creep(sub, common)
    _add_probe(sub, common)
    _add_joint(sub, common)


def _add_saos(sub: argparse._SubParsersAction, common: Callable) -> None:
    """Register ``epply fit saos``; `common` adds the options fits share."""
    p = sub.add_parser(
        "saos", help="fit G', G'' against omega or f (rest, or after a protocol)"
    )
    common(p)
    p.add_argument(
        "--prior",
        help="the protocol before the sweep, steps in SI units separated by ';', "
        "e.g. 'shear at 10 1/s until steady; hold stress 0 Pa for 60 s'",
    )
    p.add_argument(
        "--rate", type=float, help="before the sweep: conditioning at R [1/s] ..."
    )
    p.add_argument(
        "--t-train", dest="t_train", type=float,
        help="... then training at zero stress for T [s]",
    )  # fmt: skip
    p.add_argument("--scene", help="before the sweep: the protocol of this scene file")
    p.add_argument(
        "--wait", type=float,
        help="seconds between the prior's end and the sweep (a time column in the "
        "file is added to it: each point at its own time)",
    )  # fmt: skip
    # the rest state is exact at any level; after a prior 'fast' is off by more
    # than a 1 % noise (docs/fitting.md)
    add_accuracy_options(p, default="default")
    p.set_defaults(func=cmd_fit_kind, kind="saos")


def _add_startup_and_creep(sub: argparse._SubParsersAction, common: Callable) -> None:
    """Register ``epply fit startup`` and ``epply fit creep``."""
    p = sub.add_parser("startup", help="fit a start-up from rest at a stated rate")
    common(p)
    p.add_argument("--rate", type=float, help="the shear rate [1/s] (or a rate column)")
    add_accuracy_options(p, default="fast")
    p.set_defaults(func=cmd_fit_kind, kind="startup")

    p = sub.add_parser("creep", help="fit a creep from rest at a stated stress")
    common(p)
    p.add_argument("--stress", type=float, help="the creep stress [Pa] (or a column)")
    add_accuracy_options(p, default="fast")
    p.set_defaults(func=cmd_fit_kind, kind="creep")


def _add_probe(sub: argparse._SubParsersAction, common: Callable) -> None:
    """Register ``epply fit probe``."""
    p = sub.add_parser("probe", help="fit residual-stress-probe readings")
    common(p)
    p.add_argument("--rate", type=float, help="conditioning rate magnitude [1/s]")
    p.add_argument("--t-train", dest="t_train", type=float, help="training time [s]")
    datasource.add_step_strain(p, "the step strain, if the file lacks it")
    p.add_argument(
        "--scene",
        help="a scene file whose protocol is the probe: its rate, training and step "
        "(instead of --rate, --t-train, --step)",
    )
    add_accuracy_options(p, default="fast")
    p.set_defaults(func=cmd_fit_probe)


def _add_joint(sub: argparse._SubParsersAction, common: Callable) -> None:
    """Register ``epply fit joint``."""
    p = sub.add_parser("joint", help="fit several curves of one material at once")
    common(p, data=False)
    p.add_argument("--flow-curve", help="a steady flow curve file")
    p.add_argument("--saos", help="a frequency sweep file (G', G'')")
    p.add_argument(
        "--saos-prior",
        help="the protocol before the sweep (as `epply fit saos --prior`)",
    )
    p.add_argument(
        "--saos-wait", type=float, help="seconds between that protocol and the sweep"
    )
    p.add_argument("--startup", help="a start-up file (with --rate)")
    p.add_argument("--rate", type=float, help="the start-up's shear rate [1/s]")
    p.add_argument("--creep", help="a creep file (with --stress)")
    p.add_argument("--stress", type=float, help="the creep stress [Pa]")
    p.add_argument(
        "--weight",
        action="append",
        metavar="CURVE=W",
        help="weight of a curve, e.g. --weight saos=2 (repeatable)",
    )
    add_accuracy_options(p, default="fast")
    p.set_defaults(func=cmd_fit_joint)
