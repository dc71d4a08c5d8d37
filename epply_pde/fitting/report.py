"""The report of a fit: the :class:`~.result.FitResult` built from the pipeline's
chosen variant, its notes, the comparison with the field's closed-form models, and
the printout.

Every figure printed says what it is: the screening and polishing rms values are
at the optimiser's accuracy (they rank starts), the reported rms is at the check
accuracy on every row read, and the parameters printed are those of the reported
rms. Digits follow the uncertainty; an undetermined quantity is printed as such
(:mod:`.uncertainty`).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from .choice import choose, hb_reference
from .readings import accuracy_name
from .result import FitResult
from .uncertainty import covariance, derived, parameter_table

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from .choice import VariantSpec
    from .pipeline import FitContext, VariantFit

__all__ = ["build_result", "summary_lines"]


def build_result(
    ctx: FitContext,
    chosen: VariantFit,
    fits: Mapping[str, VariantFit],
    specs: Sequence[VariantSpec],
    solvent_note: str | None,
    source: dict | None,
) -> FitResult:
    """The FitResult of the chosen variant, with the model choice, the notes, the
    rows accounted for and the reference models."""
    flow = ctx.flow
    reference = None
    if flow is not None and len(ctx.curves) == 1:
        reference = hb_reference(ctx.hb, flow.raw.rates, flow.raw.stress)  # type: ignore[arg-type, attr-defined]
    table = {n: (variant_result(ctx, v, source), v.bic, v.aic, v.problem.names)
             for n, v in fits.items()}  # fmt: skip
    choice = choose(table, specs, ctx.rows, reference)
    result = table[chosen.spec.name][0]
    notes = list(result.notes)
    if len(specs) > 1:
        notes.append(f"model choice by BIC: {choice.chosen}; {choice.why}")
    if solvent_note:
        notes.append(solvent_note)
    eta = solvent_implication(result) if flow is not None else None
    if eta:
        notes.append(eta)
    result = dataclasses.replace(
        result,
        model_choice=dataclasses.replace(choice, solvent=eta),
        notes=tuple(notes),
        options=ctx.options.record(),
        runtime=time.perf_counter() - ctx.started,
    )
    if ctx.options.references:
        from .compare import attach_references

        result = attach_references(result, ctx, chosen)
    return result


def variant_result(ctx: FitContext, vf: VariantFit, source: dict | None) -> FitResult:
    """The FitResult of one variant at its optimum (see :mod:`.uncertainty`)."""
    from .curves import RelaxationCurve

    problem, x = vf.check, vf.x
    cov, at = covariance(problem, x, vf.r, vf.J)
    params, poor, corr = parameter_table(problem, x, cov, at, vf.notes)
    rms_by = {
        k: float(np.sqrt(np.mean(r**2))) for k, r in zip(ctx.keys, vf.raw_residuals)
    }
    every = np.concatenate(vf.raw_residuals)
    single = ctx.raw[0] if len(ctx.raw) == 1 else None
    relax = single if isinstance(single, RelaxationCurve) else None
    return FitResult(
        kind=single.label if single is not None else "joint",
        well=problem.well,
        parameters=params,
        derived=derived(problem, x, cov, params),
        rms_log_residual=float(np.sqrt(np.mean(every**2))),
        rms_by_curve=rms_by,
        correlation=corr,
        poorly_determined=poor,
        herschel_bulkley=ctx.hb,  # type: ignore[arg-type]  # FitContext.hb: an HBFit
        starts=tuple(_starts(problem, vf)),
        data=_data(ctx),
        probe=None if relax is None else relax.probe,
        kind_of_values=None if relax is None else relax.kind,
        notes=tuple(_notes(ctx, vf)),
        seed=ctx.options.seed,
        runtime=time.perf_counter() - ctx.started,
        source=source,
        covariance=(problem.names, cov),
        curves=vf.curves,
        predictions=dict(zip(ctx.keys, vf.predictions)),
        rows=_rows(ctx),
    )


def _starts(problem, vf) -> list[dict]:
    out = []
    for i, s in enumerate(vf.polished):
        out.append({
            "start": i + 1,
            "best": i == vf.best,
            "rms_log_residual": math.sqrt(2 * s["cost"] / problem.total_weight),
            "rms_at": s.get("accuracy") or accuracy_name(vf.problem.accuracy),
            "from": {n: v for n, v in problem.natural(s["x0"]).items()
                     if n in problem.names},
            "to": {n: v for n, v in problem.natural(s["x"]).items()
                   if n in problem.names},
            "evaluations": s["nfev"] + s["njev"],
            "seconds": round(s["seconds"], 4),
            "accuracy": s.get("accuracy"),
        })  # fmt: skip
    return out


def _data(ctx) -> dict:
    data = {}
    for key, c in zip(ctx.keys, ctx.raw):
        if c.label == "flow_curve":
            data["rates"], data["stress"] = c.rates, c.stress
        elif c.label == "relaxation" and len(ctx.raw) == 1:
            data["times"], data["values"] = c.times, c.values
        else:
            data[key] = c.data
    return data


def _rows(ctx) -> dict:
    """Every row of every curve: read, used (binned or not), dropped with why."""
    out = {}
    for key, c in zip(ctx.keys, ctx.raw):
        binned = next(b for b in ctx.curves if b.raw is c).binning()
        used = int(c.x.size)
        dropped = [{"line": int(n), "reason": r} for n, r in c.dropped]
        out[key] = {"read": used + len(dropped), "used": used, "dropped": dropped,
                    "binned": binned}  # fmt: skip
    return out


def _notes(ctx, vf) -> list[str]:
    """What each curve determines, what is held, how it was computed."""
    opts = ctx.options
    held = dict(vf.problem.space.fixed)
    notes = [f"{c.label}: {c.x.size} points, weight {c.weight:g}; {c.what()}"
             for c in vf.curves]  # fmt: skip
    if "nu" in held:
        notes.append(f"nu is fixed to {held['nu']:g}")
    if "strain_scale" not in vf.problem.names:
        notes.append(
            "strain_scale is fixed to 1: these curves see S/s (or S and tau0/s), "
            "not S and s apart"
        )
    for c in ctx.curves:
        if c.counts is not None:
            b = c.binning()
            notes.append(f"{c.label}: {b['rows']} rows fitted as {b['bins']} "
                         "log-spaced bins weighted by their rows; the rms uses "
                         "every row")  # fmt: skip
    if any(c.time_stepped for c in vf.problem.curves):
        notes.append(
            "time-stepped curves fitted at accuracy "
            f"{accuracy_name(vf.problem.accuracy)!r}"
            f", the rms at {accuracy_name(opts.check_accuracy)!r}"
        )
    if ctx.hb is not None:
        notes += _flow_notes(ctx, vf)
    if vf.problem.failures:
        notes.append(
            f"{len(vf.problem.failures)} model evaluations in the search could not be "
            f"computed (first: {vf.problem.failures[0]}); the search stepped around "
            "them"
        )
    return notes + vf.notes


def _flow_notes(ctx, vf) -> list[str]:
    hb = ctx.hb
    nu = 1.0 / hb.n - 1.0
    out = [f"Herschel-Bulkley n = {hb.n:.4g} gives nu = 1/n - 1 = {nu:.4g} "
           "[Owens 2025, end matter]"]  # fmt: skip
    vals = vf.problem.natural(vf.x)
    xlo = ctx.flow.raw.rates.min() * vals["tau0"] / vals["strain_scale"]
    if vals.get("eps", 0) > 0:
        where = (
            ": inside the data"
            if vals["eps"] > xlo
            else ": below the data, so eps is an upper-limit-type estimate"
        )
        out.append(
            f"the lowest measured rate is {xlo:.3g} in model units; eps = "
            f"{vals['eps']:.3g} bends the curve down (sigma ~ rate) below rates ~ eps"
            + where
        )
    return out


def solvent_implication(fit: FitResult) -> str | None:
    """What a fitted eta_s implies: the linear high-rate term, where it takes over."""
    eta = fit.parameters["eta_s"]
    if eta.value <= 0 or "rates" not in fit.data:
        return None
    data = np.asarray(fit.data["rates"], float)
    # the curve, not its rows: 200 log-spaced rates over the data's range (a
    # 1e5-row curve would cost 1e5 exact steady states)
    g = np.geomspace(data.min(), data.max(), min(data.size, 200))
    total = fit.flow_stress(g)
    solvent = eta.value * g
    ratio = solvent / np.maximum(total - solvent, 1e-300)
    share = float(solvent[np.argmax(g)] / total[np.argmax(g)])
    nu = fit.parameters.get("nu")
    slope = 1.0 / (1.0 + nu.value) if nu is not None else None
    if np.any(ratio >= 1):
        i = int(np.argmax(ratio >= 1))
        where = f"it exceeds the EP-PLY stress above about {g[i]:.3g} 1/s (in the data)"
    elif slope is not None and slope < 1:
        # beyond the data the EP-PLY part grows about as rate^(1/(1+nu))
        gc = g.max() * ratio.max() ** (-1.0 / (1.0 - slope))
        where = (
            f"it would exceed the EP-PLY stress above about {gc:.3g} 1/s (extrapolated)"
        )
    else:
        where = "it stays below the EP-PLY stress"
    tail = (
        f", where the curve tends to slope 1 instead of 1/(1+nu) = {slope:.3g}"
        if slope is not None
        else ""
    )
    return (
        f"eta_s = {eta.value:.4g} Pa s is a linear high-rate term eta_s*rate: at the "
        f"highest measured rate ({g.max():.3g} 1/s) it is "
        f"{eta.value * g.max():.3g} Pa, "
        f"{share:.0%} of the fitted stress; {where}{tail}"
    )


# ------------------------------------------------------------------ printout


def summary_lines(fit: FitResult) -> list[str]:
    """The printout of :meth:`FitResult.summary`."""
    rows = sum(v["used"] for v in fit.rows.values()) if fit.rows else None
    head = f"EP-PLY {fit.kind} fit ({fit.well})"
    lines = [head + (f", {rows} rows:" if rows else ":")]
    lines += _choice_lines(fit)
    lines += [f"  {p}" for p in fit.parameters.values()]
    lines += [f"  {p}  [derived]" for p in fit.derived.values()]
    at = (fit.options or {}).get("check_accuracy", "default")
    each = ", ".join(f"{k} {v:.4g}" for k, v in fit.rms_by_curve.items())
    lines.append(
        f"  rms log residual {fit.rms_log_residual:.4g} at {at!r} on every "
        f"row ({each}): the reported fit, of the parameters above"
    )
    hb = fit.herschel_bulkley
    if hb is not None and not fit.references:
        lines.append(
            f"  Herschel-Bulkley: sigma_y = {hb.sigma_y:.4g} Pa, k = {hb.k:.4g} "
            f"Pa s^n, n = {hb.n:.4g}; rms log residual {hb.rms_log_residual:.4g}"
        )
    lines += _reference_lines(fit)
    for name, why in fit.poorly_determined.items():
        lines.append(f"  poorly determined: {name}: {why}")
    for key, r in fit.rows.items():
        for d in r["dropped"]:
            lines.append(f"  dropped ({key}) line {d['line']}: {d['reason']}")
    lines += [f"  {n}" for n in fit.notes if "WARNING" in n or n.startswith("bound:")]
    if fit.posterior is not None:
        lines.append(f"  {fit.posterior.summary()}")
    return lines


def _choice_lines(fit) -> list[str]:
    mc = fit.model_choice
    if mc is None or (len(mc.variants) < 2 and mc.reference is None):
        return []
    best = mc.variants[mc.chosen].bic
    out = [f"  models compared by {mc.criterion} (lowest wins):"]
    for name, v in mc.variants.items():
        mark = "*" if name == mc.chosen else " "
        out.append(f"  {mark} {name:<22} rms {v.rms_log_residual:.4g}  k {v.k}  "
                   f"BIC {v.bic:.1f} (+{v.bic - best:.1f})")  # fmt: skip
    if mc.reference is not None and not fit.references:
        ref = mc.reference
        out.append(f"    {'Herschel-Bulkley':<22} rms {ref.rms_log_residual:.4g}  "
                   f"k {ref.k}  BIC {ref.bic:.1f} (reference)")  # fmt: skip
    if len(mc.variants) > 1:
        out.append(f"  chose {mc.chosen}: {mc.why}")
    if mc.solvent:
        out.append(f"  {mc.solvent}")
    return out


def _reference_lines(fit) -> list[str]:
    if not fit.references:
        return []
    out = ["  closed-form models fitted to the same rows (rms ln, k, BIC):"]
    for key, fits in fit.references.items():
        ep = fit.rms_by_curve[key]
        out.append(f"    {key}: EP-PLY rms {ep:.4g}")
        for f in fits:
            out.append(f"      {f.name:<24} rms {f.rms_log_residual:.4g}  k {f.k}  "
                       f"BIC {f.bic:.1f}")  # fmt: skip
    out += [f"  {s}" for s in fit.comparison]
    return out
