"""The one fit pipeline: :func:`fit` takes any measured curves and one
:class:`~.options.FitOptions`, and every per-kind fit function and ``epply fit``
command is a thin wrapper over it.

The stages, for every variant the options compare (:mod:`.choice`):

1. the curves are binned where dense (:meth:`~.curves.Curve.binned`) and the
   parameters they determine are freed (:func:`free_parameters`);
2. a seeded screen of candidates with the cheap scales profiled out
   (:mod:`.start`) gives the starts, which are polished at the optimiser's
   accuracy (:func:`~.optimise.multistart`);
3. time-stepped curves: the optimum is moved to the check accuracy by a defect
   correction (:func:`~.optimise.refine_to_check`);
4. the final check: residuals of every row at the check accuracy (exact flow
   curves), errors from the Jacobian (:mod:`.uncertainty`).

Then the variant of lowest BIC is kept, a parameter pressed against a bound that
the physics allows to move is refitted once with the bound widened
(:func:`retry_wider`), and the field's closed-form models are fitted to the same
points for comparison (:mod:`.reference`). The caches of one fit
(:class:`~epply_pde.cache.ResultCache`: trained probe states, creep runs, flow
tables) live for that call only.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence

import numpy as np

from ..cache import ResultCache
from ..wells import well_parameters
from .choice import VariantSpec, ages, information_criteria, nu_freed, variants
from .curves import Curve, FlowCurve, curve_from
from .optimise import multistart, polish, refine_to_check, run_many, seconds
from .options import NU_DEFAULT, FitOptions, resolve_options, statistical_ftol
from .parameters import NEAR_BOUND, PARAMETERS, Space, widened
from .problem import Problem
from .readings import accuracy_name, fit_accuracy
from .start import (
    base_guess,
    candidates,
    distinct_starts,
    flow_table,
    screen,
    screen_size,
    shape_key,
)

__all__ = ["fit"]

#: the largest difference of ln model between the optimiser's accuracy and the
#: check accuracy at the optimum that a defect correction is trusted with
COARSE = 0.05
TIME_SPAN = 1e5  # time-stepped data: t/tau0 within [1/TIME_SPAN, TIME_SPAN]


@dataclasses.dataclass
class FitContext:
    """The state one fit call shares between its variants (its lifetime)."""

    options: FitOptions
    raw: tuple[Curve, ...]
    curves: tuple[Curve, ...]
    keys: tuple[str, ...]
    hb: object
    cache: ResultCache
    tables: dict
    started: float

    @property
    def flow(self) -> Curve | None:
        return next((c for c in self.curves if c.label == "flow_curve"), None)

    @property
    def rows(self) -> int:
        return sum(c.raw.data.size for c in self.curves)

    def say(self, line: str) -> None:
        self.options.say(line)


@dataclasses.dataclass
class VariantFit:
    """One variant's fit: its problem, optimum, residuals and notes."""

    spec: VariantSpec
    problem: Problem
    check: Problem
    x: np.ndarray
    polished: list
    best: int
    r: np.ndarray
    J: np.ndarray
    raw_residuals: list
    predictions: list
    notes: list
    bic: float = math.nan
    aic: float = math.nan

    @property
    def k(self) -> int:
        return len(self.problem.names) + 1

    @property
    def curves(self) -> tuple:
        """The curves of every row, bound to the optimum (a fitted t_wait set)."""
        vals = self.problem.natural(self.x)
        return tuple(c.bound_to(vals).raw for c in self.problem.curves)

    @property
    def cost(self) -> float:
        return float(0.5 * self.r @ self.r)


def fit(
    curves: Sequence,
    options: FitOptions | None = None,
    *,
    weights=None,
    posterior=False,
    source: dict | None = None,
    **changes,
):
    """Fit EP-PLY to measured curves of one material: one curve, or several
    sharing every parameter.

    Args:
        curves: :class:`~.curves.FlowCurve` (at most one), :class:`~.curves.SAOSCurve`,
            :class:`~.curves.StartUpCurve`, :class:`~.curves.CreepCurve`,
            :class:`~.curves.RelaxationCurve`, or the :mod:`epply_pde.datafiles`
            records they come from (:func:`~.curves.curve_from`)
        options: a :class:`FitOptions` (the model and the search); `changes` are
            applied to it (``fit(curves, well="top_hat")``)
        weights: per-curve weights (a sequence, one per curve, or {label:
            weight}); a curve's residuals count sqrt(weight) times
        posterior: True or a :class:`~.posterior.PosteriorOptions`: sample the
            posterior of the chosen variant with emcee
        source: where the data came from (written to the JSON)

    Returns:
        FitResult of the one curve's kind, or "joint"; the variants compared in
        ``model_choice``, the closed-form models in ``references``
    """
    opts = resolve_options(options, **changes)
    ctx = _context(curves, weights, opts)
    specs, solvent_note = variants(ctx.raw, opts)
    check_enough(ctx, specs)
    fits: dict[str, VariantFit] = {}
    for spec in specs:
        label = f"{spec.name}: " if len(specs) > 1 else ""
        fits[spec.name] = fit_variant(ctx, spec, list(fits.values()), label)
    chosen = min(fits.values(), key=lambda v: (v.bic, v.spec.name))
    if frees_nu(ctx, chosen):
        spec = nu_freed(chosen.spec)
        specs = [*specs, spec]
        fits[spec.name] = fit_variant(ctx, spec, list(fits.values()), f"{spec.name}: ")
        chosen = min(fits.values(), key=lambda v: (v.bic, v.spec.name))
    if opts.widen_bounds:
        fits[chosen.spec.name] = chosen = retry_wider(ctx, chosen)
    converge_predictions(ctx, chosen)
    from .report import build_result

    result = build_result(ctx, chosen, fits, specs, solvent_note, source)
    if posterior:
        from .posterior import attach_posterior

        result = attach_posterior(result, posterior, opts, problem=chosen.check)
    ctx.say(f"done in {seconds(result.runtime)}: rms log residual "
            f"{result.rms_log_residual:.4g} at "
            f"{accuracy_name(opts.check_accuracy)!r} on all rows")  # fmt: skip
    return result


# ------------------------------------------------------------------ preparing


def _context(curves, weights, opts) -> FitContext:
    raw = prepare(curves, weights, opts)
    binned = tuple(c.binned(opts.points_per_decade) for c in raw)
    for c in binned:
        if c.counts is not None:
            opts.say(f"{c.label}: {c.rows} rows binned into {c.x.size} log-spaced "
                     f"points ({opts.points_per_decade:g} per decade)")  # fmt: skip
    flow = next((c for c in raw if c.label == "flow_curve"), None)
    hb = None
    if flow is not None:
        from ..units import fit_herschel_bulkley

        hb = fit_herschel_bulkley(flow.rates, flow.stress)
    return FitContext(opts, raw, binned, tuple(curve_keys(raw)), hb,
                      ResultCache(size=32), {}, time.perf_counter())  # fmt: skip


def prepare(curves, weights, opts) -> tuple[Curve, ...]:
    """The curves as fit curves, weighted and checked (one flow curve at most, no
    solvent with a creep, a flow curve alone over a range of rates)."""
    if (
        isinstance(curves, (Curve,))
        or not isinstance(curves, Sequence)
        or (hasattr(curves, "dtype"))
    ):
        msg = f"curves={curves!r}: give a list of curves (FlowCurve(...), ...)"
        raise TypeError(msg)
    if not curves:
        raise ValueError("give at least one curve to fit")
    out = _weighted([curve_from(c) for c in curves], weights)
    if sum(c.label == "flow_curve" for c in out) > 1:
        msg = "give at most one flow curve (they would share tau0 and the scales)"
        raise ValueError(msg)
    creep = any(c.label == "creep" for c in out)
    if creep and (opts.solvent is True or opts.fixed.get("eta_s", 0.0) != 0.0):
        msg = (
            "a creep curve with a solvent term is not supported (eta_s couples to "
            "the creep rate); use solvent=False or fix eta_s=0"
        )
        raise ValueError(msg)
    if opts.solvent is True and not any(c.takes_solvent for c in out):
        kinds = ", ".join(sorted({c.label for c in out}))
        msg = (
            "the solvent term needs a flow curve (or SAOS, or a start-up): no curve "
            f"here ({kinds}) sees eta_s*rate; use solvent='compare' or False"
        )
        raise ValueError(msg)
    if len(out) == 1 and isinstance(out[0], FlowCurve):
        if np.ptp(np.log(out[0].rates)) < math.log(3.0):
            msg = (
                "the rates span less than a factor 3; a flow-curve fit needs a "
                "range of rates"
            )
            raise ValueError(msg)
    return tuple(out)


def _weighted(curves, weights):
    if weights is None:
        return curves
    if isinstance(weights, Mapping):
        labels = {c.label for c in curves}
        unknown = [k for k in weights if k not in labels]
        if unknown:
            msg = f"weights for {unknown}: the curves are {sorted(labels)}"
            raise ValueError(msg)
        return [_reweighted(c, weights.get(c.label, c.weight)) for c in curves]
    weights = list(weights)
    if len(weights) != len(curves):
        msg = f"{len(weights)} weights for {len(curves)} curves: give one per curve"
        raise ValueError(msg)
    return [_reweighted(c, w) for c, w in zip(curves, weights)]


def _reweighted(curve, w):
    out = dataclasses.replace(curve, weight=w)
    object.__setattr__(out, "dropped", curve.dropped)
    return out


def curve_keys(curves) -> list[str]:
    """Unique keys of the curves (rms_log_residual_by_curve): the label, numbered
    where a kind occurs more than once."""
    count: dict[str, int] = {}
    for c in curves:
        count[c.label] = count.get(c.label, 0) + 1
    seen: dict[str, int] = {}
    out = []
    for c in curves:
        if count[c.label] == 1:
            out.append(c.label)
        else:
            seen[c.label] = seen.get(c.label, 0) + 1
            out.append(f"{c.label}_{seen[c.label]}")
    return out


def frees_nu(ctx: FitContext, chosen: VariantFit) -> bool:
    """Whether to try the chosen variant once more with nu free: "auto" holds nu
    at 2 without a flow curve, and curves that are exact (SAOS, a relaxation from
    rest or aged) are cheap to refit from the optimum; time-stepped ones keep 2
    (their cost, and nu shows little in a start-up or a creep)."""
    opts = ctx.options
    return (
        opts.nu == "auto"
        and opts.compare_nu is None
        and "nu" in dict(chosen.problem.space.fixed)
        and "nu" not in opts.fixed
        and ctx.flow is None
        and not stepped(chosen.problem)
    )


def stepped(problem) -> bool:
    """Whether any of the problem's curves is time-stepped."""
    return any(c.time_stepped for c in problem.curves)


def curves_for(ctx: FitContext, spec: VariantSpec) -> tuple:
    """The variant's curves: an aged variant takes the SAOS and relaxation curves
    from rest as aged, with a fitted waiting time (:func:`~.choice.ages`)."""
    if not spec.aged:
        return ctx.curves
    return tuple(c.with_fields(aged="fit") if ages(c) else c for c in ctx.curves)


def free_parameters(curves, opts, spec) -> tuple[tuple[str, ...], dict, bool]:
    """(the parameters to free, the held values, whether s is freed): the well's
    shape, l0, tau0 and S; s when a curve sees S and s apart; eta_s in a solvent
    variant; the curves' own (a fitted waiting time). nu "auto" is fitted with a
    flow curve (its shape fixes it) and held at 2, the paper's value, otherwise
    (see :func:`frees_nu` for the one refit with it free)."""
    shape = well_parameters(opts.well)
    held = {**opts.fixed, **spec.held}
    flow = any(c.label == "flow_curve" for c in curves)
    if "nu" in shape and "nu" not in held:
        if opts.nu not in ("auto", None):
            held["nu"] = opts.nu
        elif opts.nu == "auto" and not flow and not spec.nu_free:
            held["nu"] = NU_DEFAULT
    flow = any(c.label == "flow_curve" for c in curves)
    others = [c for c in curves if c.label != "flow_curve"]
    strain = any(c.separates_strain for c in others) or (flow and bool(others))
    free = (*shape, "l0", "tau0", "stress_scale")
    free += ("strain_scale",) * strain + ("eta_s",) * spec.solvent
    free += tuple(sorted({n for c in curves for n in c.takes}))
    return free, held, strain


def _space(ctx: FitContext, spec: VariantSpec) -> tuple[Space, bool]:
    curves = curves_for(ctx, spec)
    free, held, strain = free_parameters(curves, ctx.options, spec)
    bounds = {k: v for k, v in ctx.options.bounds.items() if k not in spec.held}
    stepped = [c for c in curves if c.time_stepped]
    if stepped and "tau0" not in held and "tau0" not in bounds:
        # a time-stepped run costs ~ its model duration: keep the data within
        # TIME_SPAN model times of one tau0 (the default, wide, tau0 bounds would
        # let a search wander into runs of 1e12 model times)
        t_lo = min(c.span()[0] for c in stepped)
        t_hi = max(c.span()[1] for c in stepped)
        bounds["tau0"] = (t_hi / TIME_SPAN, t_lo * TIME_SPAN)
    space = Space.build(ctx.options.well, free, bounds, held)
    return space, strain


def check_enough(ctx: FitContext, specs) -> None:
    """Every variant needs two more points than it has free parameters."""
    p = max(len(_space(ctx, s)[0].names) for s in specs)
    if ctx.rows < p + 2:
        msg = (
            f"need at least {p + 2} points to fit {p} free parameters, got "
            f"{ctx.rows}; measure more points or fix parameters"
        )
        raise ValueError(msg)


# ------------------------------------------------------------------ one variant


def fit_variant(ctx: FitContext, spec: VariantSpec, previous, label="") -> VariantFit:
    """Screen, polish, refine and check one variant (see the module)."""
    opts = ctx.options
    space, strain = _space(ctx, spec)
    rtol = opts.rtol or (
        float(np.clip(1e-3 * ctx.hb.rms_log_residual, 1e-8, 1e-5))
        if ctx.hb is not None
        else 1e-6
    )
    curves = curves_for(ctx, spec)
    problem = Problem(space, curves, accuracy=fit_accuracy(opts.accuracy),
                      rtol=rtol, nodes_per_decade=opts.nodes_per_decade,
                      cache=ctx.cache)  # fmt: skip
    twin = next(
        (
            o
            for o in previous
            if spec.aged
            and not o.spec.aged
            and o.spec.name == spec.name.removesuffix("_aged")
        ),
        None,
    )
    if twin is not None:
        chosen = _aged_starts(ctx, problem, twin, label)
    elif previous and stepped(problem) and not spec.aged:
        # a nested variant of a time-stepped fit starts from the optima before it
        # (a screen of its own would cost another round of time-stepped runs)
        held = dict(space.fixed)
        chosen = [problem.transformed({**o.problem.natural(o.x), **held}).tolist()
                  for o in previous]  # fmt: skip
        nested = _stays_nested(ctx, problem, previous[0], chosen[0], label)
        if nested is not None:
            return nested
        ctx.say(f"{label}starting from the optimum of "
                f"{', '.join(o.spec.name for o in previous)}")  # fmt: skip
    else:
        chosen = _starts(ctx, problem, spec, strain, previous, label)
    x, polished, best = multistart(problem, chosen, opts, label=label)
    return finish(ctx, spec, problem, x, polished, best)


#: waiting times an aged variant starts from, in units of the data's longest time
AGES = (0.3, 10.0, 1e3)


def _aged_starts(ctx, problem, twin, label) -> list:
    """An aged variant starts from its rest twin's optimum with a few waiting
    times: short against the data, of their length, and long (the rest limit)."""
    vals = {**twin.problem.natural(twin.x), **dict(problem.space.fixed)}
    t_hi = max(c.span()[1] for c in problem.curves)
    out = [problem.transformed({**vals, "t_wait": f * t_hi}).tolist() for f in AGES]
    ctx.say(f"{label}starting from the optimum of {twin.spec.name} at waiting times "
            f"{', '.join(f'{f * t_hi:.3g}' for f in AGES)} s")  # fmt: skip
    return out


def _stays_nested(ctx, problem, other, x, label) -> VariantFit | None:
    """The solvent variant of a time-stepped fit when its optimum is the variant
    it nests (eta_s = 0): at that point the cost rises with eta_s (the one-sided
    derivative J_eta . r >= 0, the bound's first-order optimality condition), so
    freeing eta_s >= 0 cannot lower it to first order. The variant is then the
    nested fit with one more parameter (BIC + ln N), without a polish of its own;
    None when the derivative says the solvent helps."""
    names = problem.names
    if "eta_s" not in names or set(names) - {"eta_s"} != set(other.problem.names):
        return None
    j = names.index("eta_s")
    skip = np.ones(len(names), bool)
    skip[j] = False
    x = np.asarray(x, float)
    r = problem.residuals(x)
    column = problem.jacobian(x, skip=skip)[:, j]
    slope = float(column @ r)
    if slope < 0:
        return None
    old = other.problem.names
    J = np.column_stack([column if n == "eta_s" else other.J[:, old.index(n)]
                         for n in names])  # fmt: skip
    spec = VariantSpec("solvent", "EP-PLY + eta_s*rate, eta_s free", {}, True)
    vf = dataclasses.replace(other, spec=spec, notes=[
        *other.notes, f"the cost rises with eta_s at eta_s = 0 (d cost/d eta_s = "
        f"{slope:.3g} Pa^-1 s^-1 >= 0): the solvent variant's optimum is eta_s = 0, "
        "the fit without it",
    ])  # fmt: skip
    vf.problem, vf.check = problem, problem.at(accuracy=other.check.accuracy)
    vf.x, vf.J = x, J
    vf.bic, vf.aic = _criteria(ctx, vf)
    ctx.say(f"{label}eta_s stays at 0 (the cost rises with it there): the fit "
            "without the solvent, one parameter more")  # fmt: skip
    return vf


def _starts(ctx, problem, spec, strain, previous, label) -> list:
    """The distinct best screened candidates (and the optima of the variants fitted
    before, which nest in this one)."""
    opts = ctx.options
    t0 = time.perf_counter()
    rng = np.random.default_rng(opts.seed)
    guess = base_guess(ctx.curves, ctx.hb)
    held = dict(problem.space.fixed)
    cands = candidates(ctx.curves, guess, held, screen_size(ctx.curves, opts), rng,
                       strain)  # fmt: skip
    tables = (
        [_table(ctx, problem, c) for c in cands] if ctx.flow else [None] * len(cands)
    )
    args = [(problem, problem.transformed(c), t) for c, t in zip(cands, tables)]
    screened = run_many(screen, args, opts.executor)
    for other in previous:  # a nested variant's optimum is a start too
        v = {**guess, **other.problem.natural(other.x), **held}
        v["eta_s"] = max(v.get("eta_s", 0.0), 0.0)
        screened.append((0.0, problem.transformed(v).tolist()))
    chosen = distinct_starts(screened, opts.starts)
    ctx.say(
        f"{label}screened {len(cands)} candidates in "
        f"{seconds(time.perf_counter() - t0)}; polishing {len(chosen)}"
    )
    return chosen


def _table(ctx, problem, cand):
    """The candidate's tabulated flow curve, shared by the variants."""
    vals = {**cand}
    key = shape_key(vals)
    if key not in ctx.tables:
        ctx.tables[key] = flow_table(problem, vals)
    return ctx.tables[key]


def finish(ctx, spec, problem, x, polished, best, notes=()) -> VariantFit:
    """The defect correction of time-stepped curves, then the final check at the
    check accuracy: every row's residuals, errors from the Jacobian, BIC."""
    opts = ctx.options
    check = problem.at(accuracy=fit_accuracy(opts.check_accuracy))
    notes = list(notes)
    coarse = accuracy_name(opts.accuracy) != accuracy_name(opts.check_accuracy)
    parts = None
    if stepped(problem) and coarse:
        x, polished, best, note, parts = refine_to_check(
            check, problem, x, polished, opts, warn_above=COARSE
        )
        notes.append(note)
    if parts is None:
        parts = check.parts(x, exact=True)
    r = check.stack(parts)
    if stepped(problem):
        # the defect-corrected problem has the optimiser's Jacobian: differences
        # at its accuracy (the check accuracy's residuals above)
        J = problem.jacobian(x)
        if coarse:
            notes.append(
                f"errors from the Jacobian at {accuracy_name(opts.accuracy)!r}"
                f", the rms at {accuracy_name(opts.check_accuracy)!r}"
            )
    else:  # central differences of the optimiser's flow curve (at its rtol)
        J = check.jacobian(x, central=True)
    raw_r, preds = _every_row(ctx, check, x, parts)
    vf = VariantFit(spec, problem, check, np.asarray(x, float), polished, best, r, J,
                    raw_r, preds, notes)  # fmt: skip
    vf.bic, vf.aic = _criteria(ctx, vf)
    return vf


def _every_row(ctx, check, x, parts):
    """Each curve's residuals and prediction at every row it was read with, at
    the check accuracy (a binned curve is evaluated again on its rows)."""
    vals = check.natural(x)
    model, scaling, eta = check.evaluation().material(vals)
    acc = check.accuracy
    residuals, preds = [], []
    for c, (r, _) in zip(check.curves, parts):
        c = c.bound_to(vals)
        if c.counts is None:  # the check's own residuals are every row's
            pred = c.prediction_of(r)
        else:
            pred = c.predict_rows(model, scaling, eta, acc, ctx.cache)
        residuals.append(c.raw.residuals_of(pred))
        preds.append(pred)
    return residuals, preds


def _criteria(ctx, vf) -> tuple[float, float]:
    """(BIC, AIC) on every row's log residuals, weighted by the curves' weights."""
    pairs = zip(vf.problem.curves, vf.raw_residuals)
    rss = sum(c.weight * float(r @ r) for c, r in pairs)
    r = np.concatenate(vf.raw_residuals)
    return information_criteria(r, vf.k, rss=rss)


# ------------------------------------------------------- the curves reported

#: a reported model curve must agree with a finer solve to this fraction of the
#: fit's rms log residual (and to SMOOTH_ABS in ln), else it is refined or flagged
SMOOTH_OF_RMS = 0.1
SMOOTH_ABS = 0.01
#: finer solves tried for a time-stepped curve before it is flagged
REFINEMENTS = 2


def finer(acc):
    """A finer accuracy: a quarter of the step tolerance, 1.5x the cells."""
    return acc.replace(rtol=max(acc.rtol / 4, 1e-12), cells_per_l0=acc.cells_per_l0
                       * 1.5, cells_per_ly=acc.cells_per_ly * 1.5)  # fmt: skip


def converge_predictions(ctx: FitContext, vf: VariantFit) -> None:
    """Check each time-stepped curve's reported prediction (what the plot draws)
    against a finer solve; where they differ by more than a tenth of the rms
    (ringing after an overshoot resolved by too few steps, a grid too coarse),
    take the finer one and check it again, up to :data:`REFINEMENTS` times, and
    flag the curve if it still moves. The notes say what was found."""
    vals = vf.check.natural(vf.x)
    model, scaling, eta = vf.check.evaluation().material(vals)
    for i, c in enumerate(vf.check.curves):
        c = c.bound_to(vals)
        if not c.time_stepped:
            continue
        key = ctx.keys[i]
        tol = max(SMOOTH_OF_RMS * float(np.sqrt(np.mean(vf.raw_residuals[i] ** 2))),
                  SMOOTH_ABS)  # fmt: skip
        acc, pred = vf.check.accuracy, vf.predictions[i]
        for _ in range(REFINEMENTS):
            acc = finer(acc)
            fine = c.predict_rows(model, scaling, eta, acc, ctx.cache)
            change = float(np.max(np.abs(c.raw.residuals_of(fine)
                                         - c.raw.residuals_of(pred))))  # fmt: skip
            if change <= tol:  # the curve before this finer one is converged
                break
            pred = fine
        # the reported curve (and rms) is the coarsest one a finer solve confirms
        vf.predictions[i] = pred
        vf.raw_residuals[i] = c.raw.residuals_of(pred)
        verdict = "converged" if change <= tol else "NOT converged (flagged)"
        vf.notes.append(
            f"{key}: the reported model curve is {verdict}: a finer solve (step "
            f"tolerance {acc.rtol:.2g}, {acc.cells_per_ly:g} cells per l_y) moves it "
            f"by {change:.2g} in ln, against a tolerance of {tol:.2g}"
        )
        if change > tol:
            vf.notes.append(f"WARNING: {key}'s model curve still changes under "
                            "refinement; fit with a finer check_accuracy")  # fmt: skip


# --------------------------------------------------------- bounds that mean it


def retry_wider(ctx: FitContext, vf: VariantFit) -> VariantFit:
    """Refit once with every bound the optimum presses against widened to the
    physics' limit (:func:`~.parameters.widened`), and say which it was: the box
    was too narrow (the optimum moved off the old bound and the fit improved by
    more than one unit of chi^2: the widened fit is kept), or the data do not
    determine the parameter (kept as it was, flagged)."""
    space = vf.problem.space
    at = space.at_bound(vf.x, NEAR_BOUND)
    if not at.any():
        return vf
    # a time-stepped run's grid grows with l0 (its cost with it): not widened
    skip = ("l0",) if stepped(vf.problem) else ()
    wide, moved = widened(space, vf.x, skip)
    for i in np.nonzero(at)[0]:
        n = space.names[i]
        if n in moved:
            continue
        side, b = space.bound_of(vf.x, i)
        why = (
            "not widened for time-stepped curves: their grid and cost grow with "
            "l0; give bounds={'l0': (lo, hi)} to try a wider box"
            if n in skip
            else "the widest the physics allows"
        )
        vf.notes.append(f"bound: {n} is at its {side} bound {b:.3g}; {why}")
    if not moved:
        return vf
    t0 = time.perf_counter()
    problem = vf.problem.at(space=wide)
    ftol = ctx.options.ftol or statistical_ftol(problem.n_residuals, len(wide.names))
    start = polish(problem, vf.x, 60, ftol)
    start["x0"] = list(vf.x)
    new = finish(
        ctx,
        vf.spec,
        problem,
        np.asarray(start["x"]),
        [*vf.polished, start],
        len(vf.polished),
        notes=[n for n in vf.notes if "bound:" in n],
    )
    return _verdict(ctx, vf, new, moved, time.perf_counter() - t0)


def _inside(space, name, value) -> bool:
    """Whether `value` lies inside the space's bounds of `name`, off them."""
    i = space.names.index(name)
    lo, hi = space.lower[i], space.upper[i]
    x = math.log(value) if PARAMETERS[name][0] == "log" else value
    return lo + 1e-3 * (hi - lo) < x < hi - 1e-3 * (hi - lo)


def _verdict(ctx, old: VariantFit, new: VariantFit, moved, spent) -> VariantFit:
    """The note on a widened bound, and the fit kept (see :func:`retry_wider`)."""
    dof = max(1, old.r.size - len(old.problem.names))
    s2 = max(float(old.r @ old.r) / dof, 1e-300)
    gain = (float(old.r @ old.r) - float(new.r @ new.r)) / s2  # chi^2 units
    rms = [math.sqrt(float(v.r @ v.r) / v.problem.total_weight) for v in (old, new)]
    x_old, x_new = old.problem.natural(old.x), new.problem.natural(new.x)
    still = new.problem.space.at_bound(new.x, NEAR_BOUND)
    keep = new if gain > 1.0 else old
    for n, (side, b_old, b_new) in moved.items():
        i = new.problem.names.index(n)
        head = (f"bound: {n} was at its {side} bound {b_old:.3g}; refitted with it "
                f"widened to {b_new:.3g} ({seconds(spent)}): {n} = "
                f"{x_old[n]:.3g} -> {x_new[n]:.3g}, rms {rms[0]:.4g} -> "
                f"{rms[1]:.4g} ({gain:+.1f} in chi^2)")  # fmt: skip
        inside = _inside(old.problem.space, n, x_new[n])
        if gain > 1.0 and inside:
            why = (
                f"the optimum lies inside the original box ({n} = {x_new[n]:.3g}):"
                " the first search had stopped at the bound; the refit is kept"
            )
        elif gain > 1.0 and not still[i]:
            why = "the box was too narrow: the widened fit is kept"
        elif gain > 1.0:
            why = (f"the fit improves but {n} presses against the widened bound too: "
                   f"the data push {n} beyond what the physics allows; the widened "
                   "fit is kept, and the data do not determine it")  # fmt: skip
        else:
            why = f"the fit does not improve: the data do not determine {n}"
        keep.notes.append(f"{head}; {why}")
    ctx.say(keep.notes[-1])
    return keep
