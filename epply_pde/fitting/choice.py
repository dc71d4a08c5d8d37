"""The model choice: which variants of EP-PLY a fit compares, and which it keeps.

By default a fit compares EP-PLY without and with the solvent term
:math:`\\eta_s\\dot\\gamma` wherever a curve sees it (a flow curve, SAOS as
:math:`\\eta_s\\omega` in G'', a start-up), and, if asked, with nu free against nu
held at a given value, and keeps the variant of lowest BIC,
:math:`N\\ln(\\mathrm{RSS}/N) + k\\ln N`, on the log residuals: the -2 log-likelihood
of Gaussian errors in ln(data) with one fitted variance, plus k ln N for the k free
parameters (the variance included). BIC rather than AIC: the question is which
physical terms the data need (is there a solvent?), not the best predictor, and
BIC picks the true variant with a probability that grows to 1 with N, while AIC
adds an unneeded term in about 8 % of nested comparisons with one extra bounded
parameter. Dense rheometer data with smooth misfit have correlated residuals;
BIC's heavier penalty leans against over-reading them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .result import ModelChoice, Variant

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ..units import HBFit
    from .curves import Curve
    from .options import FitOptions
    from .result import Variant

__all__ = ["VariantSpec", "choose", "information_criteria", "variants"]

STRENGTH = ((2, "weak"), (6, "positive"), (10, "strong"), (math.inf, "very strong"))


def information_criteria(
    r: np.ndarray, k: int, rss: float | None = None
) -> tuple[float, float]:
    """(BIC, AIC) of log residuals `r` (N = len(r)) with k free parameters, the
    variance included; `rss`: the (weighted) residual sum of squares if it is not
    r @ r."""
    n = len(r)
    rss = max(float(r @ r) if rss is None else float(rss), 1e-300)
    base = n * math.log(rss / n)
    return base + k * math.log(n), base + 2 * k


@dataclasses.dataclass(frozen=True)
class VariantSpec:
    """One variant a fit makes: its name, what it adds or holds, the parameters it
    holds beyond the user's, whether eta_s is free, and whether the SAOS and
    relaxation curves from rest are taken as aged instead (a fitted waiting time
    after a rejuvenation, ``t_wait``)."""

    name: str
    description: str
    held: dict
    solvent: bool
    aged: bool = False
    nu_free: bool = False


def nu_freed(spec: VariantSpec) -> VariantSpec:
    """The variant with nu free (where "auto" holds it at 2)."""
    return dataclasses.replace(spec, name=f"{spec.name}_nu_free",
                               description=f"{spec.description}, nu free",
                               nu_free=True)  # fmt: skip


def ages(curve: Curve) -> bool:
    """Whether a curve's state before the test may be an aged one: SAOS of the
    rest state or a relaxation after a step from rest, the state not stated."""
    from .curves import RelaxationCurve, SAOSCurve

    if isinstance(curve, SAOSCurve):
        return not curve.prior and curve.aged is None
    if isinstance(curve, RelaxationCurve):
        return curve.probe.rate == 0 and curve.aged is None
    return False


def variants(
    curves: Sequence[Curve], options: FitOptions
) -> tuple[list[VariantSpec], str | None]:
    """The variants of these curves under `options`, and a note on the solvent
    when it is not compared (None when it is)."""
    fixed = options.fixed
    sees = any(c.takes_solvent for c in curves)
    note = None
    if "eta_s" in fixed:
        base = [("solvent_given", f"eta_s held at {fixed['eta_s']:g} Pa s", False)]
    elif options.solvent is True:
        base = [("solvent", "EP-PLY + eta_s*rate, eta_s free", True)]
    elif options.solvent is False:
        base = [("no_solvent", "EP-PLY alone", False)]
    elif not sees:
        base = [("no_solvent", "EP-PLY alone", False)]
        kinds = ", ".join(sorted({c.label for c in curves}))
        note = (
            f"the solvent term is not compared: no curve here ({kinds}) sees it "
            "(a creep couples it to the rate; a relaxation is at zero rate)"
        )
    else:
        base = [("no_solvent", "EP-PLY alone", False),
                ("solvent", "EP-PLY + eta_s*rate, eta_s free", True)]  # fmt: skip
    out = [VariantSpec(n, d, {}, eta) for n, d, eta in base]
    if options.state in ("compare", "aged") and any(ages(c) for c in curves):
        aged = [
            VariantSpec(f"{v.name}_aged", f"{v.description}; aged: rejuvenated, "
                        "then at rest for a fitted t_wait", v.held, v.solvent, True)
            for v in out
        ]  # fmt: skip
        out = out + aged if options.state == "compare" else aged
    if options.compare_nu is not None:
        nu = options.compare_nu
        out += [
            VariantSpec(
                f"{v.name}_nu{nu:g}",
                f"{v.description}, nu held at {nu:g}",
                {"nu": nu},
                v.solvent,
            )
            for v in list(out)
        ]
    return out, note


def choose(
    fits: dict, specs: Sequence[VariantSpec], n: int, reference: Variant | None = None
) -> ModelChoice:
    """The variant of lowest BIC among `fits` ({name: (FitResult, bic, aic, k)}),
    with the sentence that says why; `reference`: a closed-form model's Variant
    shown beside them (not a choice)."""
    table = {}
    for spec in specs:
        fit, bic, aic, free = fits[spec.name]
        table[spec.name] = Variant(spec.name, spec.description, free, n,
                                   fit.rms_log_residual, bic, aic, fit)  # fmt: skip
    chosen = min(table, key=lambda k: (table[k].bic, k))
    best = table[chosen]
    others = sorted((v for k, v in table.items() if k != chosen), key=lambda v: v.bic)
    if others:
        d = others[0].bic - best.bic
        strength = next(w for lim, w in STRENGTH if d < lim)
        why = (
            f"lowest BIC, {d:.1f} below {others[0].name} ({strength} evidence on the "
            f"Kass-Raftery scale); rms log residual {best.rms_log_residual:.4g} "
            f"against {others[0].rms_log_residual:.4g} with {best.k - others[0].k:+d} "
            "parameters"
        )
    else:
        why = "the only variant asked for"
    return ModelChoice("BIC", chosen, why, table, reference)


def hb_reference(hb: HBFit, rates: np.ndarray, stress: np.ndarray) -> Variant:
    """The Herschel-Bulkley fit of a flow curve as a Variant on the same criterion."""
    r = np.log(hb(rates) / stress)
    bic, aic = information_criteria(r, 4)
    return Variant("herschel_bulkley", "sigma_y + k rate^n (reference)",
                   ("sigma_y", "k", "n"), len(r), hb.rms_log_residual, bic,
                   aic)  # fmt: skip
