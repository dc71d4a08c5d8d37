"""Fitting any measured curves, alone or jointly: SAOS, start-up, creep,
residual-stress-probe readings and a flow curve, with shared material parameters.

:func:`fit_joint` takes a list of curves (:mod:`.curves`, or
:mod:`epply_pde.datafiles` records) with per-curve weights: the residual blocks
:math:`\\sqrt{w_k}\\,(\\ln m - \\ln d)` of every curve are stacked, and every
parameter (the well, l0, tau0, stress_scale, strain_scale, eta_s) is shared. The
JSON reports the unweighted rms log residual of each curve
(``rms_log_residual_by_curve``). :func:`fit_saos`, :func:`fit_startup`,
:func:`fit_creep` and :func:`fit_probe` are the one-kind fits.

What a fit can determine follows from the curves (the table in :mod:`.curves`):
``strain_scale`` is fitted only when a curve separates S from S/s (a start-up,
a creep, a stress reading after a known step, or a flow curve with any other
curve) and is held at 1 otherwise; ``nu`` is held at 2 (the paper's value)
unless a flow curve, whose shape fixes it, is among the curves, or ``nu=None``.
Time-stepped curves (start-up, creep, a conditioned probe) run at
``options.accuracy`` in the optimiser and are checked at
``options.check_accuracy``, where the errors and the rms are computed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from ..wells import well_parameters
from .curves import (
    CreepCurve,
    FlowCurve,
    RelaxationCurve,
    SAOSCurve,
    StartUpCurve,
    curve_from,
)
from .optimise import (
    distinct_starts,
    multistart,
    refine_to_check,
    resolve_options,
    run_many,
)
from .optimise import screen_one as _profiled
from .problem import Problem, setup
from .readings import accuracy_name
from .uncertainty import assemble

__all__ = ["fit_creep", "fit_joint", "fit_probe", "fit_saos", "fit_startup"]

NU_DEFAULT = 2.0  # [Owens 2025]: the paper's well incline
#: the largest difference of ln model between the optimiser's accuracy and the
#: check accuracy at the optimum that a defect correction is trusted with
COARSE = 0.05
TIME_SPAN = 1e5  # time-stepped data: t/tau0 within [1/TIME_SPAN, TIME_SPAN]


def screen_joint(problem: Problem, x, offset: bool):
    """The cost of a candidate; with `offset` (stress_scale a pure factor of every
    curve) ln S is profiled out first."""
    if offset:
        return _profiled(problem, x)
    try:
        r = problem.residuals(np.asarray(x, float))
    except (ValueError, ArithmeticError) as err:  # pragma: no cover - guarded
        return math.inf, [repr(err)]
    cost = float(0.5 * r @ r)
    return (cost if math.isfinite(cost) else math.inf), list(x)


def _weights(curves, weights):
    if weights is None:
        return curves
    if isinstance(weights, Mapping):
        labels = {c.label for c in curves}
        unknown = [k for k in weights if k not in labels]
        if unknown:
            msg = f"weights for {unknown}: the curves are {sorted(labels)}"
            raise ValueError(msg)
        return [dataclasses.replace(c, weight=weights.get(c.label, c.weight))
                for c in curves]  # fmt: skip
    weights = list(weights)
    if len(weights) != len(curves):
        msg = f"{len(weights)} weights for {len(curves)} curves: give one per curve"
        raise ValueError(msg)
    return [dataclasses.replace(c, weight=w) for c, w in zip(curves, weights)]


def _labels(curves) -> list[str]:
    """Unique keys of the curves for rms_log_residual_by_curve."""
    count = {}
    for c in curves:
        count[c.label] = count.get(c.label, 0) + 1
    seen, out = {}, []
    for c in curves:
        if count[c.label] == 1:
            out.append(c.label)
        else:
            seen[c.label] = seen.get(c.label, 0) + 1
            out.append(f"{c.label}_{seen[c.label]}")
    return out


def _separates_strain(curves, flow) -> bool:
    """Whether the curves see S and s apart (see the module)."""
    for c in curves:
        if isinstance(c, (StartUpCurve, CreepCurve)):
            return True
        if isinstance(c, SAOSCurve) and any(_strains(s) for s in c.prior):
            return True  # a prior at a rate or a stress: tau0/s, S apart from S/s
        if isinstance(c, RelaxationCurve) and c.probe.step is not None:
            if c.kind == "stress" or c.probe.rate != 0:
                return True
    return flow is not None and bool(curves)


def _strains(step) -> bool:
    """Whether a prior step strains the sample (a rate, a stress, a strain)."""
    return any(
        getattr(step, name, 0) not in (0, None)
        for name in ("rate", "stress", "strain", "amplitude")
    )


def _time_span(c) -> tuple[float, float]:
    """(shortest, longest) time [s] a time-stepped curve covers."""
    if isinstance(c, SAOSCurve):
        ends = [getattr(s, "duration", None) for s in c.prior]
        lasting = [float(d) for d in ends if d is not None and math.isfinite(d)]
        if c.times is not None:
            lasting.append(float(c.times.max()))
        return 1.0 / float(c.omega.max()), max([1.0 / float(c.omega.min()), *lasting])
    return float(c.times[0]), float(c.times[-1])


def _scale_guess(c):
    """(modulus [Pa], shortest time [s], longest time [s]) read off a curve."""
    if isinstance(c, SAOSCurve):
        return float(np.max(c.storage)), 1.0 / c.omega.max(), 1.0 / c.omega.min()
    t = c.times
    if isinstance(c, StartUpCurve):
        return abs(c.stress[0] / (c.rate * t[0])), t[0], t[-1]
    if isinstance(c, CreepCurve):
        return abs(c.stress / c.strain[0]), t[0], t[-1]
    first = abs(c.values[0])
    g = (
        first
        if c.kind == "modulus" or c.probe.step is None
        else first / abs(c.probe.step)
    )
    return g, t[0], t[-1]


def _scales(c, curve, modulus, span, rng):
    """Random scales of a candidate `c` consistent with the first curve: the
    modulus S/s it shows, and (start-up, creep) the strain and stress at which
    it yields, about l_y and 0.4 S in model units [Owens 2025, end matter]."""
    u = rng.uniform(-0.7, 0.7)
    if isinstance(curve, StartUpCurve):
        peak = int(np.argmax(np.abs(curve.stress)))
        c["strain_scale"] = abs(curve.rate * curve.times[peak]) * math.exp(u)
        c["stress_scale"] = modulus * c["strain_scale"]
        # a model rate within 1e-2..1e2, where the start-up has its features
        lr = rng.uniform(math.log(1e-2), math.log(1e2))
        c["tau0"] = math.exp(lr) * c["strain_scale"] / abs(curve.rate)
        return
    if isinstance(curve, CreepCurve):
        c["stress_scale"] = abs(curve.stress) / 0.4 * math.exp(u)
        c["strain_scale"] = c["stress_scale"] / modulus
    else:  # the modulus S/s is read off the data
        c["stress_scale"] = modulus * c["strain_scale"]
    t_lo, t_hi = span
    c["tau0"] = math.exp(rng.uniform(math.log(t_lo / 30), math.log(t_hi * 3)))


def fit_joint(
    curves: Sequence,
    *,
    weights=None,
    nu: float | str | None = "auto",
    well: str = "power_law",
    solvent: bool = False,
    fixed: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    options=None,
    posterior=False,
    source: dict | None = None,
):
    """Fit EP-PLY to several measured curves of one material at once.

    Args:
        curves: FlowCurve (at most one), SAOSCurve, StartUpCurve, CreepCurve,
            RelaxationCurve, or the :mod:`epply_pde.datafiles` records they come
            from (:func:`~epply_pde.fitting.curves.curve_from`)
        weights: per-curve weights (a sequence, one per curve, or {label:
            weight}); a curve's residuals count sqrt(weight) times
        nu: the well incline held fixed; None: fitted; "auto" (default): fitted
            with a flow curve, else held at 2
        well: the well name
        solvent: fit a solvent viscosity eta_s (flow curve, SAOS, start-up)
        fixed, bounds: as for :func:`fit_flow_curve`
        options: a :class:`FitOptions`
        posterior: True or a :class:`PosteriorOptions`
        source: where the data came from (written to the JSON)

    Returns:
        FitResult of kind "joint" (or the one kind fitted); ``rms_by_curve`` per
        curve, unweighted; ``curves`` the curves fitted
    """
    from ..units import fit_herschel_bulkley

    opts = resolve_options(options)
    if not curves:
        raise ValueError("give at least one curve to fit")
    curves = _weights([curve_from(c) for c in curves], weights)
    flows = [c for c in curves if isinstance(c, FlowCurve)]
    if len(flows) > 1:
        msg = "give at most one flow curve (they would share tau0 and the scales)"
        raise ValueError(msg)
    flow = flows[0] if flows else None
    others = [c for c in curves if not isinstance(c, FlowCurve)]
    eta_given = float((fixed or {}).get("eta_s", 0.0)) != 0.0
    if (solvent or eta_given) and any(isinstance(c, CreepCurve) for c in others):
        msg = (
            "a creep curve with a solvent term is not supported (eta_s couples to "
            "the creep rate); use solvent=False or fix eta_s=0"
        )
        raise ValueError(msg)
    shape = well_parameters(well)
    fixed = dict(fixed or {})
    if nu == "auto":
        nu = None if flow is not None else NU_DEFAULT
    if nu is not None and "nu" in shape:
        fixed.setdefault("nu", nu)
    strain = _separates_strain(others, flow)
    free = (*shape, "l0", "tau0", "stress_scale")
    free += (("strain_scale",) if strain else ()) + (("eta_s",) if solvent else ())
    bounds = dict(bounds or {})
    stepped = [c for c in others if c.time_stepped]
    if stepped and "tau0" not in fixed and "tau0" not in bounds:
        # a time-stepped run costs ~ its model duration: keep the data within
        # TIME_SPAN model times of one tau0 (the default, wide, tau0 bounds
        # would let a search wander into runs of 1e12 model times)
        t_lo = min(_time_span(c)[0] for c in stepped)
        t_hi = max(_time_span(c)[1] for c in stepped)
        bounds["tau0"] = (t_hi / TIME_SPAN, t_lo * TIME_SPAN)
    names, fixedd, lo, hi = setup(well, free, {"strain_scale": 1.0, "eta_s": 0.0},
                                  bounds, fixed)  # fmt: skip
    n_data = sum(c.data.size for c in curves)
    if n_data < len(names) + 2:
        msg = (
            f"{n_data} points for {len(names)} free parameters; measure more "
            "points or fix parameters"
        )
        raise ValueError(msg)
    problem = Problem(
        well, names, tuple(fixedd.items()), lo, hi,
        flow=None if flow is None else (flow.rates, flow.stress),
        accuracy=opts.accuracy, nodes_per_decade=opts.nodes_per_decade,
        curves=tuple(others), flow_weight=1.0 if flow is None else flow.weight,
        rtol=opts.rtol or 1e-6,
    )  # fmt: skip
    t0 = time.perf_counter()
    rng = np.random.default_rng(opts.seed)
    guess = {"nu": NU_DEFAULT, "l0": 0.65, "eps": 0.01, "tau": 1.0, "width": 0.05,
             "eta_s": 0.0, "strain_scale": 1.0}  # fmt: skip
    hb = None
    if flow is not None:
        hb = fit_herschel_bulkley(flow.rates, flow.stress)
        guess["nu"] = float(np.clip(1.0 / hb.n - 1.0, 0.15, 5.0))
        guess["tau0"] = 1.0 / hb.rate_scale
        guess["stress_scale"] = hb.sigma_y / 0.4
        t_lo, t_hi = 0.01 * guess["tau0"], 100 * guess["tau0"]
    if others:
        modulus, t_lo, t_hi = _scale_guess(others[0])
        if flow is None:
            guess["stress_scale"] = modulus
            guess["tau0"] = 0.1 * t_hi * guess["eps"]
    guess.update(fixedd)
    cands = [guess]
    for _ in range(opts.screen_size(16) - 1):
        c = dict(guess)
        c["l0"] = math.exp(rng.uniform(math.log(0.2), math.log(1.5)))
        c["eps"] = math.exp(rng.uniform(math.log(1e-4), math.log(0.3)))
        c["nu"] = guess["nu"] * math.exp(rng.uniform(-0.3, 0.3))
        c["tau"] = math.exp(rng.uniform(math.log(0.1), math.log(10)))
        c["width"] = math.exp(rng.uniform(math.log(0.01), math.log(0.3)))
        if strain:
            c["strain_scale"] = math.exp(rng.uniform(math.log(0.01), math.log(1.0)))
        if flow is None:
            _scales(c, others[0], guess["stress_scale"], (t_lo, t_hi), rng)
        else:  # the flow curve sees tau0/s
            c["tau0"] = guess["tau0"] * c["strain_scale"]
        c.update(fixedd)
        cands.append(c)
    offset = flow is None and not strain and not solvent
    xs = [problem.transformed(c) for c in cands]
    ts = time.perf_counter()
    screened = run_many(screen_joint, [(problem, x, offset) for x in xs],
                        opts.executor)  # fmt: skip
    chosen = distinct_starts(screened, opts.starts)
    opts.say(f"screened {len(xs)} candidates in {time.perf_counter() - ts:.1f} s; "
             f"polishing {len(chosen)}")  # fmt: skip
    x, polished, best = multistart(problem, chosen, opts)
    stepped = bool(stepped)
    check = dataclasses.replace(problem, accuracy=opts.check_accuracy)
    refine_note = None
    if stepped and accuracy_name(opts.accuracy) != accuracy_name(opts.check_accuracy):
        # time-stepped curves: the optimum at the optimiser's accuracy moves to
        # the check accuracy's by a defect correction (two check evaluations)
        x, polished, best, refine_note = refine_to_check(
            check, problem, x, polished, opts, warn_above=COARSE
        )
    r = check.residuals(x, exact=True)
    J = check.jacobian(x, exact=True, central=not stepped)
    vals = problem.natural(x)
    rms_by, blocks = {}, []
    if flow is not None:
        rf = check.flow_parts(vals, True)[0]
        rms_by["flow_curve"] = float(np.sqrt(np.mean(rf**2)))
        blocks.append(rf)
    for key, c in zip(_labels(others), others):
        rc = check.curve_residuals(c, vals)
        rms_by[key] = float(np.sqrt(np.mean(rc**2)))
        blocks.append(rc)
    notes = [_what(c) for c in curves]
    if "nu" in fixedd:
        notes.append(f"nu is fixed to {fixedd['nu']:g}")
    if not strain:
        notes.append(
            "strain_scale is fixed to 1: these curves see S/s (or S and tau0/s), "
            "not S and s apart, so the yield stress sigma_y is not determined"
        )
    if stepped:
        notes.append(
            f"time-stepped curves fitted at accuracy {accuracy_name(opts.accuracy)!r}"
            f", errors and rms at {accuracy_name(opts.check_accuracy)!r}"
        )
    if refine_note:
        notes.append(refine_note)
    kinds = {c.label for c in curves}
    kind = next(iter(kinds)) if len(curves) == 1 else "joint"
    result = assemble(
        problem, kind, x, polished, best, time.perf_counter() - t0, r=r, J=J,
        rms_by_curve=rms_by, hb=hb, seed=opts.seed, notes=notes, source=source,
    )  # fmt: skip
    derived = dict(result.derived)
    if not strain and flow is None:  # S and s are not seen apart
        for name in ("sigma_y", "rate_scale"):
            derived.pop(name, None)
    data = dict(result.data)
    for key, c in zip(_labels(others), others):
        data[key] = c.data
    overall = np.concatenate(blocks)
    result = dataclasses.replace(
        result, rms_log_residual=float(np.sqrt(np.mean(overall**2))), data=data,
        curves=tuple(curves), derived=derived,
    )  # fmt: skip
    if posterior:
        from .posterior import attach_posterior

        result = attach_posterior(result, posterior, opts, problem=check)
    each = ", ".join(f"{k} {v:.4g}" for k, v in rms_by.items())
    opts.say(f"done in {result.runtime:.1f} s: rms log residual "
             f"{result.rms_log_residual:.4g} ({each})")  # fmt: skip
    return result


def _what(c) -> str:
    """One note: the curve and what it determines."""
    d = c.describe()
    head = f"{d['curve']}: {d['points']} points, weight {d['weight']:g}"
    what = {
        "flow_curve": "determines S, tau0/s and the well's shape",
        "saos": (
            f"after {'; '.join(d['prior'])}; determines G = S/s, tau0/eps, l0"
            if d.get("prior")
            else "determines G = S/s, tau0/eps and l0; not S and s apart"
        ),
        "startup": f"at {d.get('rate_per_s', 0):g} 1/s; determines G = S/s and l0; "
        "S, s and tau0 along one valley",
        "creep": f"at {d.get('stress_pa', 0):g} Pa; determines G = S/s and, above "
        "yield, S, s, tau0, l0, eps",
        "relaxation": f"after {d.get('probe', '')}; determines G = S/s, tau0/eps, l0",
    }[d["curve"]]
    return f"{head}; {what}"


def fit_saos(omega, storage, loss, *, weight: float = 1.0, prior=(), times=None, **kw):
    """Fit the linear moduli to G'(omega), G''(omega) [Pa] at omega [rad/s], of
    the rest state or after a stated `prior` protocol (SI units), each point
    measured `times` [s] after it (see :class:`~.curves.SAOSCurve`). From rest
    it determines G = S/s, tau0/eps (the in-well lifetime) and l0; nu is held
    at 2 and s at 1 (SAOS of the rest state sees only S/s; a prior at a rate or
    stress sees s too). See
    :func:`fit_joint` for `kw`."""
    curve = SAOSCurve(omega, storage, loss, weight, prior, times)
    if curve.prior and kw.get("options") is None:
        from .optimise import FitOptions

        # after a prior the state is time-stepped: 'fast' is off by more than a
        # 1 % noise there (docs/fitting.md), so the optimiser runs at 'default'
        kw["options"] = FitOptions(accuracy="default")
    return fit_joint([curve], **kw)


def fit_startup(times, stress, *, rate: float, **kw):
    """Fit a start-up from rest: stress [Pa] at times [s] at `rate` [1/s].
    Determines G = S/s and l0 (the overshoot); at one rate S, s and tau0 slide
    along one valley (reported as correlated), which a flow curve
    (:func:`fit_joint`) removes; nu is held at 2, eps is weakly determined.
    See :func:`fit_joint` for `kw`."""
    return fit_joint([StartUpCurve(times, stress, rate)], **kw)


def fit_creep(times, strain, *, stress: float, **kw):
    """Fit a creep from rest: strain at times [s] under `stress` [Pa] (the elastic
    jump included). Above the yield stress it determines G = S/s, S, s, tau0,
    l0 and eps (the delayed yielding and the flow); below it the creep is a
    slow fluidity-limited rise, and S, s are poorly determined. nu is held at
    2. See :func:`fit_joint` for `kw`."""
    return fit_joint([CreepCurve(times, strain, stress)], **kw)


def fit_probe(readings, *, rate: float, t_train: float, **kw):
    """Fit residual-stress-probe readings: each (times [s], stress [Pa], step,
    conditioning sign +1/-1/0) after conditioning at ``sign * rate`` [1/s] and
    training for `t_train` [s]; the readings share every parameter. Accepts
    the :class:`~epply_pde.datafiles.ProbeReading` of a probe file too."""
    from ..protocols import ResidualStressProbe

    curves = []
    for item in readings:
        if hasattr(item, "times") and hasattr(item, "conditioning"):
            t, s, step, sign = item.times, item.stress, item.step, item.conditioning
        else:
            t, s, step, sign = item
        if step is None or sign is None:
            msg = (
                f"a reading without its step strain or conditioning direction "
                f"(step={step}, direction={sign}); state them in the file or "
                "the flags"
            )
            raise ValueError(msg)
        r = float(sign) * float(rate)
        probe = ResidualStressProbe(r, float(t_train) if r else 0.0, float(step),
                                    float(np.max(t)))  # fmt: skip
        curves.append(RelaxationCurve(t, s, probe, "stress"))
    return fit_joint(curves, **kw)
