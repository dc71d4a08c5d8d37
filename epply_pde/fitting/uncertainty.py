"""Linearised uncertainties, derived quantities, and what the data determine.

At the optimum :math:`\\hat x`, with the Jacobian :math:`J` of the residuals in the
transformed coordinates, :math:`\\mathrm{cov}(x) = s^2 (J^TJ)^{-1}` with
:math:`s^2 = \\sum r_i^2/(N - p)`: the 1-sigma errors for independent errors of
equal variance in :math:`\\ln d`. The variance is infinite along directions the
data do not see (their parameters get no error); a log-transformed parameter
:math:`q` gets :math:`\\delta q = q\\,\\delta\\ln q`. Parameters at a bound (within
0.1 % of the search range) are excluded (their error is None) and flagged.

What the data determine. A parameter is *undetermined* (printed and written as
such, never as a number, :class:`~.result.FitParameter`) when its relative error
exceeds 100 %, when it sits at a bound (after the retry with the bound widened,
:func:`~.pipeline.retry_wider`), or when the data do not see it at all (a singular
Jacobian). A derived quantity is undetermined when it depends on an undetermined
parameter, when its own relative error exceeds 100 %, or when the data kind cannot
see it (a flow curve alone sees tau0/s and S, so neither the modulus S/s nor the
relaxation time tau0/eps; SAOS or a relaxation from rest see S/s, not the yield
stress). A parameter is *poorly determined* (``poorly_determined``, with the
reason) when it is undetermined, when its relative error exceeds 50 %, or when it
is correlated with another at :math:`|\\rho| > 0.99`. Correlated residuals make
these errors too small; a valley as long as l0-tau0-stress_scale is better read
from the posterior (``posterior=True``).
"""

from __future__ import annotations

import math

import numpy as np

from ..analytic import yield_stress
from ..wells import well_parameters
from .parameters import MODEL_ORDER, PARAMETERS, SCALES
from .result import FitParameter

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable, Mapping, Sequence

    from .curves import Curve
    from .problem import Problem

POOR_RELATIVE = 0.5
UNDETERMINED_RELATIVE = 1.0
POOR_CORRELATION = 0.99

DERIVED_INFO = {
    "sigma_y": (
        "Pa",
        "stress_scale*sigma_y(l0) [Owens 2025, end matter]: the eps -> 0 plateau",
    ),
    "modulus": (
        "Pa",
        "elastic modulus stress_scale/strain_scale (G = 1 in model units)",
    ),
    "rate_scale": ("1/s", "physical rate of one model rate unit, strain_scale/tau0"),
    "relaxation_time": (
        "s",
        "tau0/eps: the lifetime 1/eps of elements inside the well, in seconds",
    ),
    "solvent_stress_at_max_rate": (
        "Pa",
        "eta_s times the highest measured rate: the linear high-rate term there",
    ),
}


def derived_values(v: dict, max_rate: float | None = None) -> dict[str, float]:
    """The derived quantities of natural parameters `v` (cheap: no model curve)."""
    out = {
        "sigma_y": v["stress_scale"] * float(yield_stress(v["l0"])),
        "modulus": v["stress_scale"] / v["strain_scale"],
        "rate_scale": v["strain_scale"] / v["tau0"],
    }
    if v.get("eps", 0) > 0:
        out["relaxation_time"] = v["tau0"] / v["eps"]
    if max_rate is not None and v.get("eta_s", 0) != 0:
        out["solvent_stress_at_max_rate"] = v["eta_s"] * max_rate
    return out


def max_rate(problem: Problem) -> float | None:
    """The highest rate of a flow curve whose eta_s is free (None otherwise)."""
    if "eta_s" not in problem.names:
        return None
    rates = [c.raw.rates for c in problem.curves if c.label == "flow_curve"]
    return float(np.max(rates[0])) if rates else None


def unseen(curves: Iterable[Curve]) -> dict[str, str]:
    """{derived quantity: why} of those the curves cannot see at all."""
    kinds = sorted({c.label for c in curves})
    flow = "flow_curve" in kinds
    others = [c for c in curves if c.label != "flow_curve"]
    apart = flow or any(c.separates_strain for c in others)
    what = " and ".join(k.replace("_", " ") for k in kinds)
    out = {}
    if not apart:
        why = f"a {what} sees S/s, not S and s apart"
        out["sigma_y"] = why
        out["rate_scale"] = why
    if not others:
        why = "a flow curve sees S and tau0/s only, not the strain scale"
        out["modulus"] = why
        out["relaxation_time"] = why
    return out


def covariance(problem: Problem, x: np.ndarray, r: np.ndarray, J: np.ndarray):
    """Covariance of the free parameters not at a bound (see the module)."""
    names = problem.names
    at = problem.space.at_bound(x)
    keep = np.nonzero(~at)[0]
    n, p = len(r), len(keep)
    dof = max(1, n - p)
    s2 = float(r @ r) / dof
    cov = np.full((len(names), len(names)), np.nan)
    if p:
        Jk = J[:, keep]
        _, sv, vt = np.linalg.svd(Jk, full_matrices=False)
        tiny = sv.max() * 1e-10 if sv.size else 0.0
        inv = np.where(sv > tiny, 1.0 / np.maximum(sv, tiny) ** 2, 0.0)
        ck = (vt.T * inv) @ vt
        # a direction the data do not see makes the parameters along it undetermined
        null = vt[sv <= tiny]
        if null.size:
            hit = np.any(np.abs(null) > 1e-6, axis=0)
            ck[hit, :] = np.inf
            ck[:, hit] = np.inf
        cov[np.ix_(keep, keep)] = ck * s2
    return cov, at


def parameter_table(
    problem: Problem,
    x: np.ndarray,
    cov: np.ndarray,
    at: np.ndarray,
    bound_notes: Sequence[str] = (),
):
    """(parameters, poorly determined {name: reason}, correlation) at `x`."""
    vals = problem.natural(x)
    names = problem.names
    params, poor = {}, {}
    listed = (*well_parameters(problem.well), "l0", *SCALES)
    for n in (*listed, *(n for n in names if n not in listed)):
        tr, _, _, unit, desc = PARAMETERS[n]
        if n not in names:
            params[n] = FitParameter(n, vals[n], None, unit, True, False, desc)
            continue
        i = names.index(n)
        err = None
        if not at[i] and np.isfinite(cov[i, i]):
            err = math.sqrt(cov[i, i]) * (vals[n] if tr == "log" else 1.0)
        why = _why(problem, x, i, err, vals[n], bound_notes)
        params[n] = FitParameter(n, vals[n], err, unit, False, bool(at[i]), desc,
                                 why=why)  # fmt: skip
        if why is not None:
            poor[n] = why
        elif err is not None and abs(err) > POOR_RELATIVE * abs(vals[n]):
            poor[n] = f"relative error {abs(err / vals[n]):.0%}"
    cnames, corr = correlation(names, cov, at)
    for a in range(len(cnames)):
        for b in range(a + 1, len(cnames)):
            if abs(corr[a, b]) > POOR_CORRELATION:
                for n, m in ((cnames[a], cnames[b]), (cnames[b], cnames[a])):
                    why = f"correlated with {m} (rho = {corr[a, b]:+.3f})"
                    poor[n] = f"{poor[n]}; {why}" if n in poor else why
    return params, poor, (cnames, corr)


def _why(problem, x, i, err, value, bound_notes) -> str | None:
    """Why a free parameter is undetermined (None: it is determined)."""
    name = problem.names[i]
    if problem.space.at_bound(x)[i]:
        side, b = problem.space.bound_of(x, i)
        verdict = [n for n in bound_notes if n.startswith(f"bound: {name} ")]
        tail = "; " + verdict[-1].split("; ")[-1] if verdict else ""
        return f"at its {side} bound {b:.3g}{tail}"
    if err is None:
        return "the data do not see it (singular Jacobian)"
    rel = abs(err / value) if value else math.inf
    if rel > UNDETERMINED_RELATIVE:
        return f"relative error {rel:.0%}"
    return None


def correlation(names: Sequence[str], cov: np.ndarray, at: np.ndarray):
    """(names, matrix) of the correlations of the parameters with finite errors."""
    ok = [i for i in range(len(names)) if not at[i] and np.isfinite(cov[i, i])]
    sub = cov[np.ix_(ok, ok)]
    d = np.sqrt(np.diag(sub))
    corr = sub / np.outer(d, d) if len(ok) else np.zeros((0, 0))
    return tuple(names[i] for i in ok), corr


def derived(
    problem: Problem, x: np.ndarray, cov: np.ndarray, params: Mapping[str, FitParameter]
) -> dict[str, FitParameter]:
    """Derived quantities with errors propagated from the covariance, each
    undetermined where the data cannot see it or its parameters are."""
    names = problem.names
    top = max_rate(problem)
    base = derived_values(problem.natural(x), top)
    blind = unseen(problem.curves)
    out = {}
    for k, v in base.items():
        g = _gradient(problem, x, k, v, top)
        err = _propagated(g, cov, v)
        needs = [names[i] for i in np.nonzero(np.abs(g) > 1e-12 * abs(v))[0]]
        # a parameter at a bound or unseen carries no covariance: what depends
        # on it is undetermined (a large error propagates, correlations and all)
        vague = [n for n in needs if not params[n].determined
                 and (params[n].at_bound or params[n].error is None)]  # fmt: skip
        why = blind.get(k)
        if why is None and vague:
            why = f"it depends on {', '.join(vague)}, undetermined"
        if (
            why is None
            and err is not None
            and abs(err) > UNDETERMINED_RELATIVE * abs(v)
        ):
            why = f"relative error {abs(err / v):.0%}"
        if why is None and err is None and needs:
            why = "its error is not determined"
        unit, desc = DERIVED_INFO[k]
        out[k] = FitParameter(k, v, err, unit, description=desc, why=why)
    return out


def _gradient(problem, x, key, value, top) -> np.ndarray:
    g = np.zeros(len(problem.names))
    for i in range(len(problem.names)):
        xs = np.array(x, float)
        xs[i] += 1e-6
        g[i] = (derived_values(problem.natural(xs), top)[key] - value) / 1e-6
    return g


def _propagated(g, cov, value) -> float | None:
    dep = g != 0
    if not dep.any():
        return None
    sub = cov[np.ix_(dep, dep)]
    if not np.all(np.isfinite(sub)):
        return None
    var = float(g[dep] @ sub @ g[dep])
    return math.sqrt(var) if var >= 0 else None


__all__ = [
    "MODEL_ORDER",
    "covariance",
    "derived",
    "derived_values",
    "parameter_table",
    "unseen",
]
