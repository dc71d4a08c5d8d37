"""EP-PLY beside the field's closed-form models, fitted to the same rows.

Every fit reports the standard models of its data kind (:mod:`.reference`) on the
same rows and the same criterion (rms of ln residuals, k, BIC), and says in a
sentence how EP-PLY compares. Where a closed-form model wins, the sentence names
the likely reason: the data kind, the state of the sample before the test, or the
range where EP-PLY's residuals are largest.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .choice import information_criteria

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Mapping

    from .curves import Curve
    from .pipeline import FitContext, VariantFit
    from .reference import ReferenceFit
    from .result import FitResult

__all__ = ["attach_references", "likely_reason"]

#: EP-PLY's rms within this factor of a closed-form model's is a tie: a BIC loss
#: is then the parameter count, not a misfit worth a reason
TIE = 1.05


def attach_references(result: FitResult, ctx: FitContext, chosen: VariantFit):
    """`result` with ``references`` (best BIC first) and ``comparison``."""
    from .reference import fit_references

    refs, failed = {}, []
    for key, c in zip(ctx.keys, ctx.raw):
        kind, data = c.reference_data()
        try:
            fits = fit_references(kind, data)
        except (ValueError, RuntimeError, ArithmeticError) as err:
            failed.append(f"reference models of {key} not fitted: {err}")
            continue
        refs[key] = tuple(sorted(fits, key=lambda f: f.bic))
    sentences = comparison(ctx, chosen, refs) + failed
    return dataclasses.replace(result, references=refs, comparison=tuple(sentences))


def comparison(
    ctx: FitContext, chosen: VariantFit, refs: Mapping[str, tuple[ReferenceFit, ...]]
) -> list[str]:
    """One sentence per curve: EP-PLY against the best closed-form model."""
    out = []
    joint = len(ctx.raw) > 1
    for key, c, r in zip(ctx.keys, ctx.raw, chosen.raw_residuals):
        fits = refs.get(key)
        if not fits:
            continue
        best = fits[0]
        rms = float(np.sqrt(np.mean(r**2)))
        if joint:
            if best.rms_log_residual < rms:
                out.append(
                    f"on {key}, {best.name} alone fits closer (rms "
                    f"{best.rms_log_residual:.3g}) than the joint EP-PLY fit "
                    f"({rms:.3g}), which shares its parameters with the other curves"
                )
            continue
        bic = information_criteria(r, chosen.k)[0]
        if best.bic < bic and rms <= TIE * best.rms_log_residual:
            out.append(
                f"{best.name} and EP-PLY fit {key} as closely (rms "
                f"{best.rms_log_residual:.3g} against {rms:.3g}); BIC prefers "
                f"{best.name} ({best.bic:.1f} against {bic:.1f}) for its "
                f"{best.k} parameters against EP-PLY's {chosen.k}"
            )
        elif best.bic < bic:
            out.append(
                f"EP-PLY loses to {best.name} on {key}: BIC {bic:.1f} against "
                f"{best.bic:.1f}, rms {rms:.3g} against {best.rms_log_residual:.3g} "
                f"with {chosen.k} against {best.k} parameters; likely reason: "
                + likely_reason(c, r)
            )
        else:
            out.append(
                f"EP-PLY fits {key} closer than every closed-form model: BIC "
                f"{bic:.1f} against {best.bic:.1f} for {best.name} (rms {rms:.3g} "
                f"against {best.rms_log_residual:.3g})"
            )
    return out


def where_worst(curve: Curve, r: np.ndarray) -> str:
    """ "low", "middle" or "high": the third of the curve's log range where the
    mean squared residual is largest."""
    lx = np.log(curve.x)
    n = curve.x.size
    r = np.asarray(r)[:n] ** 2 + (np.asarray(r)[n : 2 * n] ** 2 if r.size > n else 0)
    edges = np.linspace(lx.min(), lx.max(), 4)
    parts = [r[(lx >= a) & (lx <= b)] for a, b in zip(edges[:-1], edges[1:])]
    means = [float(np.mean(p)) if p.size else 0.0 for p in parts]
    return ("low", "middle", "high")[int(np.argmax(means))]


def likely_reason(curve: Curve, r: np.ndarray) -> str:
    """Why a homogeneous EP-PLY state may not represent this curve (a sentence)."""
    from .curves import StartUpCurve

    where = where_worst(curve, r)
    kind = curve.label
    if kind == "flow_curve":
        return {
            "low": "the misfit is at the lowest rates: wall slip, shear banding or "
            "a yield-stress plateau the data do not reach, which a homogeneous "
            "steady flow curve does not have",
            "middle": "the misfit is around the yield bend: the data bend more "
            "sharply or more gradually than a power-law well gives (try "
            "--compare-nu, or another well)",
            "high": "the misfit is at the highest rates: a solvent or inertia term "
            "(compare --solvent yes)",
        }[where]
    if isinstance(curve, StartUpCurve):
        t = curve.times
        peak = float(t[int(np.argmax(np.abs(curve.stress)))])
        if t[-1] > 100 * peak:
            return (
                "the stress keeps changing for decades of time after the overshoot "
                f"(peak at {peak:.3g} s, data to {t[-1]:.3g} s): thixotropy or "
                "aging, structure that breaks and rebuilds, which EP-PLY at one "
                "state and rate does not have"
            )
        return f"the misfit is at the {where} times of the start-up"
    if kind in ("saos", "relaxation"):
        return (
            "the state before the test: a sample that aged at rest (a gel) has "
            "long-lived elements the rest state of the power-law well does not "
            "make; state the prior protocol, or give the waiting time"
            + (f" (the misfit is at the {where} end)" if where != "middle" else "")
        )
    if kind == "creep":
        return (
            f"the misfit is at the {where} times: delayed yielding or aging at a "
            "stress near the yield stress, or a creep far below it where EP-PLY "
            "sees only its in-well fluidity"
        )
    return f"the misfit is at the {where} end of the data"
