r"""The claims ledger: every quantitative claim of the paper, recomputed with this
package [Owens 2025, main text, figure captions, end matter, SI and its parameter
table].

``python examples/validate_claims.py --out docs/validation.md`` writes a Markdown
table: the claim and where it is, the paper's number, the number this package
computes, and a verdict (*holds*, *does not hold*, *ambiguous* with the reason),
followed by the derivations where a printed formula and the mathematics disagree,
and the statements that are not about the model. It prints the table as well.
``--fast`` runs the same computations with shorter start-up runs; CI compares its
verdicts and numbers with the committed ``docs/validation.md``
(``tests/test_claims.py``), so the document cannot go stale.

Conventions (the same as the figure scripts):

* model units :math:`\ell_y = G = 1`; materials from the SI parameter table
  (:data:`MATERIALS`); :math:`\tau_0` = 22 s (foam) and 44 s (Carbopol);
* the model yield stress is :func:`epply_pde.analytic.yield_stress` of
  :math:`\ell_0`: exact for eps = 0 and, for eps > 0, the height of the plateau the
  flow curve shows above a rate of order eps. Physical stresses use the yield stress
  the captions quote (young foam 12 Pa, old foam 10 Pa, Carbopol 10 Pa):
  ``stress_scale = sigma_y[Pa] / sigma_y[model]``;
* strain one to one (``strain_scale = 1``; a "1 %" step is 0.01);
* conditioning at +-0.01 until steady, training for 1 at zero stress (SI), unless a
  claim is evaluated for several choices.

Importing this module runs nothing; :func:`main` does the work.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq
from scipy.special import erf, gamma

import epply_pde as ep
from epply_pde import analytic, rheology
from epply_pde.io import write_text
from epply_pde.protocols import Hold, Protocol, Record, Shear, StartUp
from epply_pde.units import (
    TAU0_CARBOPOL,
    TAU0_FOAM,
    Scaling,
    fit_herschel_bulkley,
)

HERE = Path(__file__).resolve().parent


def flow_curve(model, rates):
    """The exact flow curve at round-off accuracy (the package default, rtol 1e-7,
    is for plotting and fitting; exactness claims need the last digits)."""
    return ep.flow_curve(model, rates, rtol=1e-14)


DATA = HERE / "data"
HOLDS, FAILS, AMBIGUOUS = "holds", "does not hold", "ambiguous"
VERDICTS = (HOLDS, FAILS, AMBIGUOUS)
CONDITIONING = 0.01
T_TRAIN = 1.0


# ------------------------------------------------------------------ materials


@dataclasses.dataclass(frozen=True)
class Material:
    """A simulated material of the SI parameter table, with its physical scales."""

    name: str
    nu: float
    eps: float
    l0: float
    tau0: float
    sigma_y_pa: float

    def model(self, **changes) -> ep.EPPLY:
        p = {"nu": self.nu, "eps": self.eps, "l0": self.l0, **changes}
        return ep.EPPLY.from_params("power_law", **p)

    @property
    def sigma_y(self) -> float:
        """The model yield stress (plateau height), analytic in l0."""
        return float(analytic.yield_stress(self.l0))

    @property
    def scaling(self) -> Scaling:
        return Scaling(tau0=self.tau0, stress_scale=self.sigma_y_pa / self.sigma_y)


YOUNG_FOAM = Material("young foam", 2, 0.007, 0.8, TAU0_FOAM, 12.0)
OLD_FOAM = Material("old foam", 2, 5e-4, 0.35, TAU0_FOAM, 10.0)
CARBOPOL = Material("standard Carbopol, Fig. 2", 2, 0.0, 0.65, TAU0_CARBOPOL, 10.0)
EM_CARBOPOL = Material("standard Carbopol, EM", 2, 0.01, 0.65, TAU0_CARBOPOL, 10.0)
# its yield stress is 10x lower than the standard sample's (SI materials)
MIXED_CARBOPOL = Material("mixed Carbopol", 2, 0.0034, 0.5, TAU0_CARBOPOL, 1.0)
MATERIALS = (YOUNG_FOAM, OLD_FOAM, CARBOPOL, EM_CARBOPOL, MIXED_CARBOPOL)


# ------------------------------------------------------------------ the ledger


@dataclasses.dataclass(frozen=True)
class Claim:
    """One row of the ledger."""

    key: str
    where: str
    claim: str
    paper: str
    package: str
    verdict: str
    why: str

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"{self.key}: verdict {self.verdict!r} not in {VERDICTS}")
        for f in dataclasses.fields(self):
            if "|" in getattr(self, f.name) or "\n" in getattr(self, f.name):
                raise ValueError(f"{self.key}: {f.name} holds '|' or a newline")


def sig(x, digits=3) -> str:
    """`digits` significant digits, positional between 1e-3 and 1e6 (no '1e+02')."""
    v = float(x)
    if v == 0 or not math.isfinite(v):
        return f"{v:g}"
    if 1e-3 <= abs(v) < 1e6:
        text = np.format_float_positional(
            v, precision=digits, unique=False, fractional=False, trim="k"
        )
        return text.rstrip(".")
    return f"{v:.{digits - 1}e}"


def g3(x) -> str:
    """3 significant digits (the ledger's printed precision)."""
    return sig(x, 3)


def pct(x, digits=3) -> str:
    """A fraction as a percentage with `digits` significant digits."""
    return f"{sig(100 * float(x), digits)} %"


def below(x, limit) -> str:
    """'< limit' for round-off-level values (which differ between machines), else
    the value to 2 digits."""
    return f"< {limit:.0e}" if abs(float(x)) < limit else sig(x, 2)


def peak_position(x, y, mode="max"):
    """The extremum of samples y(x) by a parabola through the extreme sample and its
    neighbours (a smooth quantity, unlike the grid argmax)."""
    y = np.asarray(y, float) if mode == "max" else -np.asarray(y, float)
    i = int(np.clip(np.argmax(y), 1, len(y) - 2))
    a, b, c = y[i - 1], y[i], y[i + 1]
    den = a - 2 * b + c
    shift = 0.5 * (a - c) / den if den != 0 else 0.0
    return float(x[i] + shift * (x[1] - x[0]))


def kpa_s(x) -> str:
    return f"{sig(float(x) / 1e3)} kPa s"


class Ledger:
    def __init__(self):
        self.rows: list[Claim] = []
        self.derivations: list[tuple[str, str]] = []
        self.timings: dict[str, float] = {}

    def add(self, key, where, claim, paper, package, verdict, why):
        self.rows.append(Claim(key, where, claim, paper, package, verdict, why))

    def derive(self, title, text):
        self.derivations.append((title, text.strip()))


def verdict_close(value, target, rtol) -> str:
    return HOLDS if abs(value / target - 1) <= rtol else FAILS


# ------------------------------------------------------------- shared helpers


class Reader:
    """The reading after conditioning and training, for any step, exactly.

    The state at the end of training is computed once (time-stepped training) on a
    grid wide enough for steps up to `max_step`; the reading is then the exact
    survivor sum :math:`\\sigma(t) = \\sum (x+\\gamma) P e^{-r(x+\\gamma)t}\\Delta\\ell`
    [the package's fast path, ResidualStressProbe.reading_stress], so the rise is a
    smooth function of the step (no grid change between steps).
    """

    def __init__(self, model, rate, *, t_train=T_TRAIN, max_step=1.0):
        self.model = model
        steps = []
        if rate != 0:
            steps = [Shear(rate, until_steady=True)]
            if t_train > 0:
                steps.append(Hold(0.0, t_train))
        probe = Protocol(
            [
                *steps,
                ep.protocols.StepStrain(-max_step),
                ep.protocols.StepStrain(2 * max_step),
            ]
        )
        grid = probe.grid_for(model)
        if steps:
            self.lat = Protocol(steps, initial="rest").run(model, grid=grid).final
        else:
            from epply_pde.protocols.runner import initial_lattice

            self.lat = initial_lattice(model, "rest", grid)

    def stress(self, step, times):
        lat = self.lat
        x = lat.x + step
        decay = np.exp(-np.outer(np.asarray(times, float), self.model.rate(x)))
        return self.model.modulus * decay @ (x * lat.P) * lat.dl


def rise(s) -> float:
    """max sigma / sigma(first time) - 1 (0 for a monotonic decay)."""
    return float(max(s.max() / s[0] - 1.0, 0.0))


def threshold_step(reader, times, criterion=0.0, lo=1e-3, hi=0.9):
    """The step above which the reading no longer rises by more than `criterion`
    (relative to its initial stress); bisection in log(step)."""

    def f(lg):
        return rise(reader.stress(math.exp(lg), times)) - criterion - 1e-12

    a, b = math.log(lo), math.log(hi)
    if f(a) <= 0 or f(b) > 0:
        return math.nan
    return math.exp(brentq(f, a, b, xtol=1e-6))


def reading_times(eps, lo=1e-6, per_decade=40, efolds=40.0):
    hi = efolds / eps
    return np.geomspace(lo, hi, int(per_decade * math.log10(hi / lo)) + 1)


def low_rate_limit(model, n):
    """sigma(gdot -> 0) from the exact flow curve: fit sigma_y + a g^n + b g^2n +
    c g^3n at g = 1e-6 ... 1e-4 (n = 1/(1+nu), the approach of the power-law well)."""
    rates = np.geomspace(1e-6, 1e-4, 6)
    s = flow_curve(model, rates)
    A = np.column_stack([rates ** (k * n) for k in range(4)])
    return float(np.linalg.lstsq(A, s, rcond=None)[0][0])


def high_rate_exponent(model, lo=1e3, hi=1e5):
    """n of sigma = A g^n + B + C g^-n fitted on [lo, hi] (the asymptotic form
    of the power-law well: sigma = kappa beta + O(1) + O(1/beta))."""
    rates = np.geomspace(lo, hi, 9)
    s = flow_curve(model, rates)

    def resid(n):
        A = np.column_stack([rates**n, np.ones_like(rates), rates**-n])
        c, *_ = np.linalg.lstsq(A, s, rcond=None)
        return A @ c - s

    from scipy.optimize import minimize_scalar

    sol = minimize_scalar(
        lambda n: float(resid(n) @ resid(n)),
        bounds=(0.05, 1.2),
        method="bounded",
        options={"xatol": 1e-10},
    )
    return float(sol.x)


def local_slope(model, rate, h=1e-3):
    s1, s2 = flow_curve(model, [rate * (1 - h), rate * (1 + h)])
    return float(math.log(s2 / s1) / math.log((1 + h) / (1 - h)))


def kappa(nu):
    m = nu + 1.0
    return m * gamma(2 / m) / gamma(1 / m) ** 2


# ======================================================================= claims


def claims_yield_stress(L: Ledger):
    where = "EM: Analytical yield stress"
    worst = 0.0
    pairs = [(nu, l0) for nu in (0, 0.5, 1, 2, 3) for l0 in (0.35, 0.65, 0.8, 2.0)]
    for nu, l0 in pairs:
        m = ep.EPPLY.from_params("power_law", nu=nu, eps=0.0, l0=l0)
        ext = low_rate_limit(m, 1 / (1 + nu))
        worst = max(worst, abs(ext / float(analytic.yield_stress(l0)) - 1))
    L.add(
        "EM-sy",
        where,
        "sigma_y = (1 - l0^2)/2 + l0 exp(-1/2l0^2)/(sqrt(2pi) erf(1/l0 sqrt2)) at "
        "eps = 0; 'This holds for arbitrary nu'",
        "formula, any nu",
        f"low-rate limit of the exact flow curve vs formula, nu = 0, 0.5, 1, 2, 3 "
        f"x l0 = 0.35, 0.65, 0.8, 2: max rel. dev. {worst:.1e}",
        HOLDS if worst < 1e-4 else FAILS,
        "derived: sigma_y = (1 - <s^2>)/2 over the births inside the well, for any "
        "well that is 0 inside and > 0 outside",
    )
    lo = float(analytic.yield_stress(1e-4))
    hi = float(analytic.yield_stress(1e3))
    m_lo = low_rate_limit(ep.EPPLY.from_params("power_law", nu=2, l0=0.02), 1 / 3)
    m_hi = low_rate_limit(ep.EPPLY.from_params("power_law", nu=2, l0=20.0), 1 / 3)
    ok = abs(lo - 0.5) < 1e-6 and abs(hi - 1 / 3) < 1e-6
    L.add(
        "EM-sy-limits",
        where,
        "limits sigma_y -> 1/2 (l0 -> 0) and 1/3 (l0 -> inf)",
        "1/2, 1/3",
        f"formula at l0 = 1e-4, 1e3: {lo:.6f}, {hi:.6f}; model (nu = 2) at "
        f"l0 = 0.02, 20: {m_lo:.4f}, {m_hi:.4f}",
        HOLDS if ok and abs(m_lo - 0.5) < 1e-3 and abs(m_hi - 1 / 3) < 1e-3 else FAILS,
        "<s^2> over the well -> 0 for a narrow P0 and -> 1/3 for a flat one",
    )


def claims_three_part(L: Ledger):
    where = "EM: Analytical three-component flow curve"
    g = np.geomspace(1e-4, 1e4, 33)
    worst_exact = 0.0
    paper_dev = {}
    for nu in (1.5, 2, 3):
        m = ep.EPPLY.from_params("power_law", nu=nu, eps=0.0, l0=0.02)
        s = flow_curve(m, g)
        worst_exact = max(
            worst_exact,
            float(np.max(np.abs(analytic.flow_curve_l0_zero(g, nu, l0=0.02) / s - 1))),
        )
        paper_dev[nu] = float(np.max(np.abs(analytic.paper_three_part(g, nu) / s - 1)))
    L.add(
        "EM-3curve",
        where + ", eq. (3curve)",
        "sigma = (1/2 + beta + beta^2/(nu+1)^2)/(1 + beta), beta = "
        "(gdot/(nu+1)^nu)^(1/(nu+1)), l0 -> 0, eps = 0, nu > 1",
        "formula",
        "max rel. dev. from the model (l0 = 0.02), gdot 1e-4..1e4: "
        + ", ".join(f"nu = {nu:g}: {pct(d)}" for nu, d in paper_dev.items())
        + f"; derived curve: {below(worst_exact, 1e-12)}",
        FAILS,
        "derived (see Derivations): beta = ((nu+1) gdot)^(1/(nu+1)) Gamma(1+1/(nu+1)),"
        " kappa = (nu+1) Gamma(2/(nu+1))/Gamma(1/(nu+1))^2 instead of 1/(nu+1)^2",
    )
    low = float(analytic.flow_curve_l0_zero(1e-12, 2))
    low_p = float(analytic.paper_three_part(1e-12, 2))
    L.add(
        "EM-3curve-low",
        where,
        "low-rate limit sigma -> 1/2 (= sigma_y at l0 = 0)",
        "1/2",
        f"derived curve {low:.6f}, printed eq. {low_p:.6f} at gdot = 1e-12",
        HOLDS,
        "both forms tend to 1/2; the approach is gdot^(1/(1+nu))",
    )
    G = 1e12
    rows = []
    worst2 = {}
    for nu in (1, 2, 3):
        exact = kappa(nu) * float(analytic.beta(1.0, nu))
        printed = float(analytic.paper_high_rate_limit(1.0, nu))
        model_large = float(analytic.flow_curve_l0_zero(G, nu)) / G ** (1 / (1 + nu))
        worst2[nu] = printed / exact - 1
        rows.append(
            f"nu = {nu}: printed {printed:.4f}, exact {exact:.4f} "
            f"({worst2[nu]:+.1%}), curve at 1e12 {model_large:.4f}"
        )
    m2 = ep.EPPLY.from_params("power_law", nu=2, eps=0.0, l0=0.02)
    pref_model = float(flow_curve(m2, [1e4])[0]) / 1e4 ** (1 / 3)
    L.add(
        "EM-3curve-high",
        where,
        "high-rate limit sigma -> [(nu+1)^-(nu-2)]^(1/(1+nu)) gdot^(1/(1+nu))",
        "prefactor (nu+1)^((2-nu)/(1+nu))",
        "; ".join(rows) + f"; model nu = 2, l0 = 0.02: sigma/gdot^(1/3) at 1e4 = "
        f"{pref_model:.4f}",
        FAILS,
        "exponent right, prefactor wrong: exact kappa Gamma(1+1/m) m^(1/m), m = nu+1; "
        "the printed one is 37 % high at nu = 2, 2.3 % at nu = 3; eq. (3curve) itself "
        f"would give {(3.0 ** (-2 / 3)) / 9:.4f} at nu = 2",
    )
    m1 = ep.EPPLY.from_params("power_law", nu=1, l0=0.02)
    s1 = flow_curve(m1, g)
    dev_exact = float(
        np.max(np.abs(analytic.paper_nu1(g) / analytic.flow_curve_l0_zero(g, 1) - 1))
    )
    dev_model = float(
        np.max(np.abs(analytic.flow_curve_l0_zero(g, 1, l0=0.02) / s1 - 1))
    )
    m1b = ep.EPPLY.from_params("power_law", nu=1, l0=0.002)
    dev_small = float(np.max(np.abs(analytic.paper_nu1(g) / flow_curve(m1b, g) - 1)))
    L.add(
        "EM-nu1",
        where + ", eq. (nu1)",
        "nu = 1: sigma = (1/2 + sqrt(pi gdot/2) + gdot)/(1 + sqrt(pi gdot/2))",
        "formula",
        "gdot 1e-4..1e4: max rel. dev. from the derived l0 -> 0 curve "
        f"{below(dev_exact, 1e-12)}; "
        "that curve (with its -l0^2/2) vs the model at l0 = 0.02: "
        f"{below(dev_model, 1e-12)}; "
        "eq. "
        f"(nu1) vs the model at l0 = 0.002: {dev_small:.0e}",
        HOLDS if dev_exact < 1e-12 and dev_small < 1e-5 else FAILS,
        "the derived general-nu curve at nu = 1 (kappa = 1, beta = sqrt(pi gdot/2)); "
        "finite l0 changes 1/2 into (1 - l0^2)/2",
    )
    L.add(
        "EM-3curve-free",
        where,
        "'The only free parameter is n, or equivalently nu'",
        "n only",
        f"derived curve: beta and kappa depend on nu alone (kappa(2) = {kappa(2):.4f})",
        HOLDS,
        "in the l0 -> 0, eps = 0 limit with l_y = G = 1",
    )
    # HB fit of the three-part curve
    out = []
    worst_hb = 0.0
    for lo, hi in ((1e-2, 1e2), (1e-4, 1e4)):
        gg = np.geomspace(lo, hi, 41)
        s = analytic.flow_curve_l0_zero(gg, 2)
        hb = fit_herschel_bulkley(gg, s)
        dev = float(np.max(np.abs(hb(gg) / s - 1)))
        worst_hb = max(worst_hb, dev)
        out.append(f"gdot {lo:g}..{hi:g}: n = {hb.n:.3f}, max rel. dev. {pct(dev, 2)}")
    L.add(
        "EM-3curve-HB",
        where + ", Fig. EM (multipart)",
        "HB fit to the three-part curve: 'near-perfect agreement'",
        "near-perfect",
        "nu = 2: " + "; ".join(out),
        HOLDS if worst_hb < 0.03 else AMBIGUOUS,
        "the fitted range is not given; 'near-perfect' read as < 3 % everywhere",
    )


def claims_power_laws(L: Ledger):
    where = "Fig. 2a caption; EM three-component flow curve"
    fits = {}
    for nu in (0, 1, 2, 3):
        fits[nu] = high_rate_exponent(CARBOPOL.model(nu=nu))
    worst = max(abs(fits[nu] * (1 + nu) - 1) for nu in fits)
    L.add(
        "F2a-n",
        where,
        "high-rate power law n = 1/(1+nu) (nu = 0-3, l0 = 0.65, eps = 0); nu = 1/n - 1",
        "1, 1/2, 1/3, 1/4",
        "fitted asymptotic n (sigma = A gdot^n + B + C gdot^-n, gdot 1e3..1e5): "
        + ", ".join(f"nu = {nu}: {fits[nu]:.4f}" for nu in fits),
        HOLDS if worst < 0.01 else FAILS,
        "derived: sigma -> kappa beta ~ gdot^(1/(1+nu)) for any l0",
    )
    where = "SI: Exploration of model behavior; Fig. SI-sweep d"
    lows, highs, local = [], [], []
    for eps in (1e-3, 1e-2, 1e-1):
        m = CARBOPOL.model(eps=eps)
        lows.append(local_slope(m, 1e-3 * eps))
        highs.append(high_rate_exponent(m))
        local.append(local_slope(m, 1e2))
    L.add(
        "SI-low-slope",
        where,
        "low-rate power law 1 when eps > 0 (l0 = 0.65, nu = 2)",
        "1",
        "local slope at gdot = 1e-3 eps, eps = 1e-3, 1e-2, 1e-1: "
        + ", ".join(f"{x:.4f}" for x in lows),
        HOLDS if max(abs(x - 1) for x in lows) < 0.01 else FAILS,
        "Newtonian branch sigma = eta0 gdot below gdot ~ eps",
    )
    L.add(
        "SI-high-slope",
        where,
        "high-rate power law 1/3 (nu = 2, eps = 0, 1e-3..1e-1)",
        "1/3",
        "fitted asymptotic n: "
        + ", ".join(f"{x:.4f}" for x in highs)
        + "; local slope at gdot = 100: "
        + ", ".join(f"{x:.3f}" for x in local),
        HOLDS if max(abs(3 * x - 1) for x in highs) < 0.01 else FAILS,
        "the local slope approaches 1/3 slowly (corrections ~ 1/beta)",
    )
    etas = [
        rheology.zero_shear_viscosity(CARBOPOL.model(eps=e)) for e in (1e-3, 1e-2, 1e-1)
    ]
    L.add(
        "SI-intercept",
        where + "; main text",
        "eps > 0 makes the flow curve intercept sigma = 0 at gdot = 0",
        "sigma(0) = 0",
        "finite eta0 = " + ", ".join(g3(e) for e in etas) + " (eps = 1e-3, 1e-2, 1e-1)",
        HOLDS,
        "sigma = eta0 gdot + o(gdot) with the exact eta0 "
        "(rheology.zero_shear_viscosity)",
    )


def claims_eps_form(L: Ledger):
    where = "SI: Exploration of model behavior, eq. (flowcurve)"
    parts, worst = [], 1.0
    for eps in (1e-3, 1e-2, 1e-1):
        m = CARBOPOL.model(eps=eps)
        fit = rheology.fit_eps_flow_curve(m)
        free = rheology.fit_eps_flow_curve(m, free_eps=True)
        worst = min(worst, fit.max_rel_dev)
        parts.append(
            f"eps = {eps:g}: {pct(fit.max_rel_dev, 2)} (eps free: "
            f"{pct(free.max_rel_dev, 2)})"
        )
    fit_y = rheology.fit_eps_flow_curve(YOUNG_FOAM.model())
    L.add(
        "SI-eps-form",
        where,
        "sigma = (sigma_y + k gdot^n)/(1 + eps/2gdot), 'found by fitting EP-PLY "
        "model outputs with zero error'",
        "0 error",
        "max rel. dev. of the best fit (log least squares, gdot 1e-3 eps..100), "
        "l0 = 0.65: " + "; ".join(parts) + f"; young foam: {pct(fit_y.max_rel_dev, 2)}",
        FAILS if worst > 0.01 else HOLDS,
        "the form forces eta0 = 2 sigma_y/eps and a HB plateau; the model's exact eta0 "
        "and plateau are not related that way (see Derivations)",
    )
    # plateau onset
    where = "SI: Exploration of model behavior"
    onset, at30, over30 = [], [], []
    for eps in (1e-3, 1e-2, 1e-1):
        m = CARBOPOL.model(eps=eps)
        base = CARBOPOL.model()
        onset.append(rheology.plateau_onset(m, 0.9) / eps)
        g30 = 30 * eps
        at30.append(ep.steady_state(m, g30).stress / ep.steady_state(base, g30).stress)
        over30.append(ep.steady_state(m, 30 / eps).stress / CARBOPOL.sigma_y)
    L.add(
        "SI-plateau-30/eps",
        where,
        "eps > 0 'reduces the yield stress plateau ... to begin at approximately "
        "gdot >~ 30/eps' (l0 = 0.65, nu = 2)",
        "30/eps",
        "sigma(30/eps)/sigma_y = "
        + ", ".join(f"{x:.3g}" for x in over30)
        + " (eps = 1e-3, 1e-2, 1e-1): far past the plateau",
        FAILS,
        "at 30/eps (3e4, 3e3, 300) the curve is on its power-law branch",
    )
    L.add(
        "SI-plateau-30eps",
        where,
        "the same read as gdot >~ 30 eps",
        "30 eps",
        "onset of 90 % of the eps = 0 curve at gdot/eps = "
        + ", ".join(f"{x:.3g}" for x in onset)
        + "; at 30 eps the curve is at "
        + ", ".join(pct(x) for x in at30)
        + " of it",
        AMBIGUOUS,
        "the onset scales with eps, as the form's 4.5 eps (90 %) does; 30 eps is "
        "where it is within ~1.5 % (the form: 60/61): the criterion is not stated",
    )


# ------------------------------------------------------------- eta0 and units


def _candidates(target, tol=0.15):
    """Combinations 2 sigma_y[Pa] tau^a / eps of the paper's numbers near target."""
    sy = {
        "12 Pa (young foam)": 12.0,
        "10 Pa (old foam, Carbopol)": 10.0,
        "1 Pa (mixed Carbopol, 10 Pa/10)": 1.0,
    }
    eps = {"0.007": 0.007, "5e-4": 5e-4, "0.01": 0.01, "0.0034": 0.0034}
    taus = {"no tau0": 1.0, "x 22 s": 22.0, "x 44 s": 44.0}
    hits = []
    for sn, s in sy.items():
        for en, e in eps.items():
            for tn, t in taus.items():
                v = 2 * s * t / e
                if abs(v / target - 1) <= tol:
                    hits.append(
                        (
                            abs(v / target - 1),
                            f"2 x {sn.split()[0]} Pa / {en} {tn} = {kpa_s(v)}",
                        )
                    )
    return [h for _, h in sorted(hits)]


def claims_eta0(L: Ledger, fast: bool):
    where = "EM: Zero-shear viscosity"
    rows = []
    worst = 0.0
    for mat in (YOUNG_FOAM, OLD_FOAM, EM_CARBOPOL, MIXED_CARBOPOL):
        m = mat.model()
        exact = rheology.zero_shear_viscosity(m)
        form = rheology.eta0_eps_form(mat.sigma_y, mat.eps)
        worst = max(worst, abs(form / exact - 1))
        rows.append(
            f"{mat.name}: 2 sigma_y/eps = {g3(form)}, exact {g3(exact)} "
            f"({form / exact - 1:+.1%})"
        )
    L.add(
        "EM-eta0-form",
        where + "; SI eq. (flowcurve)",
        "eta0 = lim sigma/gdot = 2 sigma_y/eps",
        "2 sigma_y/eps",
        "model units: " + "; ".join(rows),
        FAILS,
        "exact eta0 = <(1 + y^2/l0^2)/2r> over the rest state; as eps -> 0, eps eta0 "
        "-> "
        "1 - P0(1)/w, not 2 sigma_y = 1 - <s^2>_well (see Derivations)",
    )
    # the definition by integration, on the model
    yf = YOUNG_FOAM.model()
    t = reading_times(YOUNG_FOAM.eps)
    rest = Reader(yf, 0.0, max_step=1.0)
    cond = Reader(yf, CONDITIONING, max_step=1.0)
    exact_yf = rheology.zero_shear_viscosity(yf)
    lin = rheology.eta0_from_relaxation(t, rest.stress(1e-4, t), 1e-4, tail="none").eta0
    probe = {
        st: rheology.eta0_from_relaxation(t, cond.stress(st, t), st, tail="none").eta0
        for st in (3.5e-5, 0.01, 0.1, 1.0)
    }
    L.add(
        "EM-eta0-integral",
        where,
        "eta0 = int sigma dt / gamma_step ('applied to data, Fig. 1c')",
        "definition",
        f"young foam: rest state, step 1e-4: {g3(lin)} (exact {g3(exact_yf)}); after "
        "conditioning + training: "
        + ", ".join(f"{pct(st, 2)}: {g3(v)}" for st, v in probe.items()),
        AMBIGUOUS,
        "exact from the rest state in the linear range; after conditioning the "
        "residual "
        "rise adds int sigma_res dt/gamma, which grows as 1/gamma: the number depends "
        "on the step, which the paper does not give",
    )
    # physical numbers
    sc = YOUNG_FOAM.scaling
    form_pa = rheology.eta0_eps_form(YOUNG_FOAM.sigma_y, YOUNG_FOAM.eps, scaling=sc)
    exact_pa = rheology.zero_shear_viscosity(yf, scaling=sc)
    no_tau = 2 * YOUNG_FOAM.sigma_y_pa / YOUNG_FOAM.eps
    L.add(
        "EM-eta0-3kPa",
        where,
        "foam: 'eta0 = 2 sigma_y/eps = 3 kPa.s'",
        "3 kPa s",
        f"young foam (12 Pa, tau0 = 22 s, eps = 0.007): 2 sigma_y tau0/eps = "
        f"{kpa_s(form_pa)}, exact {kpa_s(exact_pa)}; 2 x 12 Pa / 0.007 without tau0 = "
        f"{kpa_s(no_tau)}",
        FAILS,
        "3 kPa s is reproduced only if eps is read as 1/s (tau0 left out); in "
        "consistent units it is 75 kPa s",
    )
    # measured foam G(t) (another sample of the same kind)
    d = np.loadtxt(DATA / "shaving_foam_relaxation.tsv", skiprows=1)
    tg, G = d[:, 0], d[:, 1]
    exp_tail = rheology.eta0_from_relaxation(tg, G, 1.0, tail="exponential")
    pl_tail = rheology.eta0_from_relaxation(tg, G, 1.0, tail="power_law")
    pl = "inf" if not math.isfinite(pl_tail.eta0) else kpa_s(pl_tail.eta0)
    hits2 = _candidates(2e3)
    L.add(
        "EM-eta0-2kPa",
        where,
        "foam: integration of the measured relaxation (Fig. 1c) gives 'eta0 = 2 kPa.s'",
        "2 kPa s",
        f"model young foam (exact, 12 Pa, 22 s): {kpa_s(exact_pa)}; measured shaving "
        f"foam G(t) (examples/data, other sample): int G dt = {kpa_s(exp_tail.eta0)} "
        f"(exponential tail, tau = {exp_tail.tail_params['tau']:.0f} s, tail "
        f"{pct(exp_tail.tail_fraction, 2)}; power-law tail alpha = "
        f"{pl_tail.tail_params['alpha']:.2f}: {pl})",
        AMBIGUOUS,
        "the paper's data are not available; the model and another foam give 20-40x "
        "more; combinations of the paper's numbers giving 2 kPa s: "
        + ("; ".join(hits2) if hits2 else "none"),
    )
    ec = EM_CARBOPOL.model()
    ec_exact = rheology.zero_shear_viscosity(ec, scaling=EM_CARBOPOL.scaling)
    mc_exact = rheology.zero_shear_viscosity(
        MIXED_CARBOPOL.model(),
        scaling=Scaling(tau0=TAU0_CARBOPOL, stress_scale=10.0 / MIXED_CARBOPOL.sigma_y),
    )
    hits40 = _candidates(4e4)
    L.add(
        "EM-eta0-40kPa",
        where,
        "Carbopol, by integration: 'eta0 = 40 kPa.s'",
        "40 kPa s",
        f"model EM Carbopol (exact, 10 Pa, 44 s, eps = 0.01): {kpa_s(ec_exact)}; mixed "
        f"Carbopol (eps = 0.0034, at 10 Pa): {kpa_s(mc_exact)}",
        AMBIGUOUS,
        "experimental; combinations giving 40 kPa s: "
        + ("; ".join(hits40) if hits40 else "none"),
    )
    ec_form = rheology.eta0_eps_form(
        EM_CARBOPOL.sigma_y, EM_CARBOPOL.eps, scaling=EM_CARBOPOL.scaling
    )
    mc_form = 2 * 10.0 * TAU0_CARBOPOL / MIXED_CARBOPOL.eps
    hits600 = _candidates(6e5)
    L.add(
        "EM-eta0-600kPa",
        where,
        "Carbopol, by 2 sigma_y/eps: 'eta0 = 600 kPa.s'",
        "600 kPa s",
        f"2 sigma_y tau0/eps: EM Carbopol (10 Pa, 44 s, 0.01) {kpa_s(ec_form)}, mixed "
        f"Carbopol (10 Pa, 44 s, 0.0034) {kpa_s(mc_form)}; without tau0: "
        f"{kpa_s(2 * 10 / 0.01)}, {kpa_s(2 * 10 / 0.0034)}",
        FAILS,
        (
            "combinations giving it within 15 %: " + "; ".join(hits600)
            if hits600
            else "no combination of the paper's sigma_y, tau0 and eps gives it within "
            "15 %"
        )
        + "; 2 x 1 Pa / 0.0034 = 588 Pa s is near it, in Pa s",
    )
    hits3 = _candidates(3e3)
    every = hits3 + hits2 + hits40 + hits600
    n_all, n_no = len(every), sum("no tau0" in h for h in every)
    L.derive(
        "Which numbers reproduce the quoted viscosities",
        "Searched: 2 sigma_y[Pa] tau^a/eps with sigma_y in {12, 10, 1} Pa, eps in the "
        "SI table {0.007, 5e-4, 0.01, 0.0034}, and no tau0, 22 s or 44 s; within "
        "15 %:\n\n"
        + "\n".join(
            f"* {q}: " + ("; ".join(h) if h else "none")
            for q, h in (
                ("3 kPa s", hits3),
                ("2 kPa s", hits2),
                ("40 kPa s", hits40),
                ("600 kPa s", hits600),
            )
        )
        + f"\n\n{n_no}/{n_all} hits leave tau0 out, i.e. read the model's eps as a "
        "rate "
        "in 1/s; in consistent units eta0 = 2 sigma_y tau0/eps carries the factor "
        "tau0 = 22 s (foam) or 44 s (Carbopol). The 2 and 40 kPa s, quoted as "
        "integrals "
        "of measured relaxations, coincide with 2 sigma_y/eps of EM Carbopol and of "
        "the "
        "old foam without tau0.",
    )
    old_pa = rheology.zero_shear_viscosity(OLD_FOAM.model(), scaling=OLD_FOAM.scaling)
    L.add(
        "EM-eta0-order",
        where,
        "Carbopol's eta0 is larger than the foam's",
        "Carbopol > foam",
        f"exact, physical: EM Carbopol {kpa_s(ec_exact)} vs young foam "
        f"{kpa_s(exact_pa)}; old foam {kpa_s(old_pa)}",
        HOLDS if ec_exact > exact_pa else FAILS,
        "against the young foam of Fig. 1c; the old foam (eps = 5e-4) is larger still",
    )


# ------------------------------------------------------------------- start-up


def startup_overshoot(model, rate, initial, strain=6.0):
    """Overshoot sigma_max/sigma_steady - 1 and sigma_max/sigma_y - 1 of a start-up.

    `initial` is "rest", "post_hop" or "trained" (conditioning at +0.01 and training
    for 1, run as one protocol: starting a protocol from a Result fails in the core,
    see the report)."""
    shear = Shear(
        rate, strain / rate, record=Record(spacing="linear", points=int(100 * strain))
    )
    if initial == "trained":
        proto = Protocol(
            [Shear(CONDITIONING, until_steady=True), Hold(0.0, T_TRAIN), shear]
        )
    else:
        proto = Protocol([shear], initial=initial)
    res = proto.run(model)
    o = StartUp.overshoot(res)
    return o["overshoot"], o["stress_max"] / float(analytic.yield_stress(model.l0)) - 1


def claims_startup(L: Ledger, fast: bool):
    where = "EM: Simulated and experimental strain; Fig. SI-model-vs-experiments a"
    rates = (0.001, 0.01, 0.1)
    states = ("rest", "post_hop", "trained")
    table = {}
    for nu in (1, 2, 3):
        m = CARBOPOL.model(nu=nu)
        for st in states:
            for r in rates:
                # the peak is at a strain below 1.5: fast mode stops at 3
                table[nu, st, r] = startup_overshoot(m, r, st, 3.0 if fast else 6.0)
    label = {
        "rest": "from the rest state",
        "post_hop": "from P = P0",
        "trained": "after conditioning + training",
    }
    for st in states:
        vals = [table[2, st, r][0] for r in rates]
        near = [r for r, v in zip(rates, vals) if abs(v - 0.11) < 0.01]
        L.add(
            f"EM-overshoot-{st}",
            where,
            f"start-up overshoot 'up to 11 % for the simulation at nu = 2' "
            f"(l0 = 0.65, eps = 0), {label[st]}",
            "11 %",
            "sigma_max/sigma_steady - 1 at gdot = 0.001, 0.01, 0.1: "
            + ", ".join(pct(v) for v in vals)
            + "; sigma_max/sigma_y - 1: "
            + ", ".join(pct(table[2, st, r][1]) for r in rates),
            HOLDS if near else FAILS,
            (
                f"11 +- 1 % at gdot = {', '.join(f'{r:g}' for r in near)}"
                if near
                else "no tested rate within 11 +- 1 %"
            )
            + "; the paper gives neither rate nor initial state; 'above the yield "
            "stress' "
            "read literally (sigma_max/sigma_y) gives no 11 %",
        )
    bad = []
    for st in states:
        for r in rates:
            v = [table[nu, st, r][0] for nu in (1, 2, 3)]
            if not (v[0] < v[1] < v[2]):
                bad.append(f"{label[st]} at {r:g}: " + "/".join(pct(x) for x in v))
    L.add(
        "EM-overshoot-nu",
        where,
        "overshoot 'decreasing ... for decreasing nu' (nu = 3, 2, 1)",
        "decreasing",
        "ordering nu = 1 < 2 < 3 fails for: "
        + ("; ".join(bad) if bad else "none")
        + f" (of {len(states) * len(rates)} choices)",
        HOLDS if not bad else AMBIGUOUS,
        "holds from the rest state at every rate; depends on the choice otherwise",
    )


# ------------------------------------------------------------- the probe


def claims_probe(L: Ledger, fast: bool):
    # young foam: Fig. 1d, timing, no-conditioning test
    yf = YOUNG_FOAM.model()
    sy = YOUNG_FOAM.sigma_y
    t = reading_times(YOUNG_FOAM.eps)
    ts = t * YOUNG_FOAM.tau0
    cond = Reader(yf, CONDITIONING, max_step=1.0)
    rest = Reader(yf, 0.0, max_step=1.0)
    steps = (1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)
    onset, rises, ends = [], [], []
    for st in steps:
        s = cond.stress(st, t)
        # the first time the stress has moved by 5 % of its largest excursion
        dev = np.abs(s - s[0])
        onset.append(float(ts[np.argmax(dev >= 0.05 * dev.max())]))
        rises.append(rise(s))
        ends.append(abs(s[-1] / s[0]))
    gstar = threshold_step(cond, t)
    L.add(
        "F1d",
        "Fig. 1d caption",
        "reading: constant stress at short times, rising for low strains, decaying at "
        "longer times for all strains (young foam)",
        "qualitative",
        f"steps {', '.join(pct(s, 2) for s in steps)}: the stress has moved by 5 % of "
        "its excursion at "
        + ", ".join(f"{g3(x)} s" for x in onset)
        + "; rise "
        + ", ".join(pct(r, 2) for r in rises)
        + f" (none above {pct(gstar)}); sigma(40/eps)/sigma(0) "
        f"{below(max(ends), 1e-9)}",
        HOLDS
        if min(onset) >= 1.0 and rises[0] > 0 and rises[-1] == 0 and max(ends) < 1e-6
        else FAILS,
        "'short' read as t < 1 s; the steps of Fig. 1d are not given",
    )
    # timing and the test without conditioning (0.0035 %)
    st = 3.5e-5
    s_pp = cond.stress(st, t)
    s_0p = rest.stress(st, t)
    r_pp = (s_pp.max() - s_pp[0]) / sy
    r_0p = (s_0p.max() - s_0p[0]) / sy
    i = int(np.argmax(s_pp))
    half = ts[np.argmax(s_pp - s_pp[0] >= 0.1 * (s_pp[i] - s_pp[0]))]
    L.add(
        "EM-noprecond-timing",
        "EM: Test without conditioning",
        "the stress rise peaks at 'the same time point 1e1 s' (young foam, step "
        "0.0035 %)",
        "1e1 s",
        f"(+,+): peak at {g3(ts[i])} s, 10 % of the rise reached at {g3(half)} s",
        AMBIGUOUS,
        f"an experimental time; 'time point' could be the onset ({g3(half)} s, "
        "matches) "
        f"or the peak ({g3(ts[i])} s, two decades later)",
    )
    mono = bool(np.all(np.diff(s_0p) <= 1e-15 * abs(s_0p[0])))
    L.add(
        "EM-noprecond-ratio",
        "EM: Test without conditioning; main text",
        "without conditioning the rise is 'an order of magnitude less' (step 0.0035 %)",
        "~1/10",
        f"rise/sigma_y: (+,+) {g3(r_pp)}, (0,+) {g3(r_0p)}; (0,+) monotonic: {mono}",
        HOLDS if r_0p <= 0.1 * r_pp else FAILS,
        "the model gives no rise at all (ratio 0, at least 10x less); the measured "
        "1/10 is ascribed to shear during foaming, which no model state here includes",
    )
    # monotonic decay from the relaxed state
    worst_up = 0.0
    for mat in (YOUNG_FOAM, OLD_FOAM, EM_CARBOPOL, MIXED_CARBOPOL):
        rd = Reader(mat.model(), 0.0, max_step=1.0)
        tt = reading_times(mat.eps)
        for stp in (1e-3, 2.4e-2, 0.24, 1.0):
            s = rd.stress(stp, tt)
            worst_up = max(worst_up, float(np.max(np.diff(s)) / s[0]))
    L.add(
        "SI-rest-monotonic",
        "Main text; Fig. SI-directionality b",
        "a fully relaxed state before reading decays monotonically to zero stress, "
        "(0,+)",
        "monotonic",
        f"largest increase between samples / sigma(0), 4 materials x 4 steps: "
        f"{below(worst_up, 1e-12)}",
        HOLDS if worst_up <= 1e-12 else FAILS,
        "proof: a symmetric state decreasing in abs(l), shifted by gamma, is a sum of "
        "decaying exponentials with positive weights",
    )
    # terminal relaxation set by eps
    s = cond.stress(0.01, t)
    k = int(0.9 * len(t))
    rate_end = -math.log(abs(s[-1] / s[k])) / (t[-1] - t[k])
    L.add(
        "Main-late-eps",
        "Main text, Distribution of Local Strain",
        "the final relaxation happens 'at later times set by eps'",
        "rate eps",
        f"young foam, 1 %: terminal decay rate / eps = {rate_end / YOUNG_FOAM.eps:.4f}",
        HOLDS if abs(rate_end / YOUNG_FOAM.eps - 1) < 0.01 else FAILS,
        "at long times only elements inside the well remain; they yield at rate eps",
    )
    # conditioning rate and training time
    rr = {}
    for rate in (0.01, 0.1, 1.0, 10.0, 220.0, 2200.0):
        rd = Reader(yf, rate, max_step=1e-3)
        rr[rate] = (lambda z: (z.max() - z[0]) / sy)(rd.stress(st, t))
    L.add(
        "SI-cond-rate",
        "SI: Experiment parameters",
        "conditioning at 10-100 1/s; 'the material is generally insensitive to any "
        "high "
        "enough rates' (model analogue)",
        "insensitive",
        "young foam, 0.0035 %: rise/sigma_y after conditioning at gdot (model) "
        + ", ".join(f"{r:g}: {g3(v)}" for r, v in rr.items())
        + " (220 and 2200 = 10 and 100 1/s)",
        FAILS,
        "the model's reading depends on the conditioning rate, and the simulations' "
        "0.01 is 4.5e-4 1/s, not 10-100 1/s",
    )
    rt = {}
    for tt_ in (T_TRAIN, 100.0 / YOUNG_FOAM.tau0):
        rd = Reader(yf, CONDITIONING, t_train=tt_, max_step=1e-3)
        rt[tt_] = (lambda z: (z.max() - z[0]) / sy)(rd.stress(st, t))
    L.add(
        "SI-train-time",
        "SI: Experiment parameters; SI table",
        "training for 100 s (experiments) vs t_train = 1 (simulations)",
        "100 s",
        f"t_train = 1 is {YOUNG_FOAM.tau0:g} s (foam), {TAU0_CARBOPOL:g} s (Carbopol); "
        f"young foam rise/sigma_y at t_train = 1: {g3(rt[T_TRAIN])}, at 100 s "
        f"(= {100 / YOUNG_FOAM.tau0:.3g}): {g3(rt[100.0 / YOUNG_FOAM.tau0])}",
        FAILS,
        "the simulated training is 4.5x (foam) or 2.3x (Carbopol) shorter than the "
        "experimental one; the rise changes with it",
    )
    # relaxation of the residual within experimental windows
    times_to = []
    for mat in (YOUNG_FOAM, OLD_FOAM, EM_CARBOPOL):
        rd = Reader(mat.model(), CONDITIONING, max_step=1e-3)
        tt = reading_times(mat.eps)
        res = rd.stress(0.0, tt)
        peak = np.max(np.abs(res))
        after = np.nonzero(np.abs(res) >= 0.01 * peak)[0][-1]
        times_to.append((mat, tt[after] * mat.tau0))
    L.add(
        "Main-window",
        "Main text, Distribution of Local Strain",
        "the time to fully relax the residual stresses of training is beyond "
        "experimental windows (obstacles above 1e5 s)",
        "> 1e5 s",
        "residual (+,0) reading falls below 1 % of its peak at: "
        + ", ".join(f"{m.name} {g3(tv)} s" for m, tv in times_to),
        HOLDS if all(tv > 1e5 for _, tv in times_to) else FAILS,
        "only the old foam (eps = 5e-4) relaxes beyond 1e5 s; the young foam and the "
        "EM "
        "Carbopol relax within ~2e4 s",
    )
    tc = reading_times(EM_CARBOPOL.eps)
    rc = Reader(EM_CARBOPOL.model(), CONDITIONING, max_step=1.0)
    sc_ = rc.stress(0.01, tc)
    i_peak = int(np.argmax(sc_))
    i_10 = np.nonzero(sc_[i_peak:] <= 0.1 * sc_[i_peak])[0][0] + i_peak
    L.add(
        "Main-carbopol-terminal",
        "Main text (introduction of the results)",
        "Carbopol: 'terminal relaxation outside of accessible measurement windows' "
        "(3e4 s, Fig. 4a)",
        "> 3e4 s",
        f"model EM Carbopol (eps = 0.01, 44 s), step 1 %: below 10 % of its peak at "
        f"{g3(tc[i_10] * TAU0_CARBOPOL)} s",
        HOLDS if tc[i_10] * TAU0_CARBOPOL > 3e4 else FAILS,
        "with eps = 0.01 the model Carbopol relaxes inside the window",
    )
    claims_carbopol(L)
    claims_si_directionality(L)
    claims_directionality(L, fast)
    claims_kymograph(L, fast)


def claims_carbopol(L: Ledger):
    where = "EM: Carbopol; Fig. EM-Carbopol b"
    m = EM_CARBOPOL.model()
    t = reading_times(EM_CARBOPOL.eps)
    out = {}
    for rate in (CONDITIONING, 0.1):
        rd = Reader(m, rate, max_step=1.0)
        out[rate] = {
            "any": threshold_step(rd, t),
            "1%": threshold_step(rd, t, 0.01),
            "2%": threshold_step(rd, t, 0.02),
            "r10": rise(rd.stress(0.10, t)),
            "levels": [
                rd.stress(s_, t).max() / EM_CARBOPOL.sigma_y
                for s_ in (1e-3, 1e-2, 0.05)
            ],
            "level20": math.exp(
                brentq(
                    lambda lg, rd=rd: (
                        rd.stress(math.exp(lg), t).max() / EM_CARBOPOL.sigma_y - 0.2
                    ),
                    math.log(1e-3),
                    math.log(0.5),
                    xtol=1e-6,
                )
            ),
            "amp": [
                (lambda z: (z.max() - z[0]) / EM_CARBOPOL.sigma_y)(rd.stress(s_, t))
                for s_ in (1e-3, 1e-2, 0.05)
            ],
        }
    o = out[CONDITIONING]
    L.add(
        "EM-carbopol-10",
        where,
        "simulated reading decays for steps >= 10 % and rises below 10 % (nu = 2, "
        "eps = 0.01, l0 = 0.65)",
        "10 %",
        f"any rise below {pct(o['any'])} (at 10 % it rises by {pct(o['r10'], 2)}); "
        "rise "
        f"> 1 % below {pct(o['1%'])}, > 2 % below {pct(o['2%'])}; with conditioning at "
        f"0.1: {pct(out[0.1]['any'])}",
        AMBIGUOUS,
        f"strictly the threshold is {pct(o['any'], 2)}, not 10 %; if a rise under 2 % "
        "of "
        f"the initial stress reads as flat on a log plot, it is {pct(o['2%'], 2)}",
    )
    L.add(
        "EM-carbopol-2.4",
        where,
        "measured: monotonic for steps >= 2.4 %, rising below",
        "2.4 %",
        f"model threshold {pct(o['any'])} with strain one to one; a strain scale of "
        f"{0.024 / o['any']:.2f} would put it at 2.4 %",
        AMBIGUOUS,
        "experimental; the paper itself has 10 % simulated vs 2.4 % measured while it "
        "compares strains one to one elsewhere",
    )
    L.add(
        "EM-carbopol-20",
        where,
        "measured: the stress increases 'up to levels of 20 % of the yield stress'",
        "0.2 sigma_y",
        "model: level max sigma/sigma_y at 0.1, 1, 5 %: "
        + ", ".join(f"{x:.3f}" for x in o["levels"])
        + "; rise (max - initial)/sigma_y: "
        + ", ".join(f"{x:.3f}" for x in o["amp"]),
        AMBIGUOUS,
        "experimental; the model's level grows with the step (0.2 sigma_y at "
        f"{pct(o['level20'], 2)}), its rise stays below {max(o['amp']):.2g} sigma_y",
    )


def claims_si_directionality(L: Ledger):
    """Fig. SI-directionality b: the caption's pre-shear 0.1 against the SI text's
    0.01 (the table's mixed-Carbopol parameters)."""
    m = MIXED_CARBOPOL.model()
    sy = MIXED_CARBOPOL.sigma_y
    t = reading_times(MIXED_CARBOPOL.eps)
    parts = []
    for rate in (CONDITIONING, 0.1):
        pp = Reader(m, rate, max_step=0.3)
        mp = Reader(m, -rate, max_step=0.3)
        for st in (0.024, 0.24):
            sp, sm = pp.stress(st, t), mp.stress(st, t)
            parts.append(
                f"{rate:g}, {pct(st, 2)}: (+,+) rise {pct(rise(sp), 2)}, max gap "
                f"{np.max(sp - sm) / sy:.3f} sigma_y"
            )
    L.add(
        "SI-dir-rate",
        "Fig. SI-directionality b caption; SI: Simulation parameters",
        "the simulated Carbopol-like runs use pre-shear 0.1 (caption) or 0.01 (SI "
        "text: all simulations)",
        "0.1 or 0.01",
        "mixed Carbopol (l0 = 0.5, eps = 0.0034): " + "; ".join(parts),
        AMBIGUOUS,
        "the paper states both rates; the rise and the split depend on the choice",
    )


def claims_directionality(L: Ledger, fast: bool):
    where = "Main text, Directional Memory; Fig. 4c"
    of = OLD_FOAM.model()
    sy = OLD_FOAM.sigma_y
    t = reading_times(OLD_FOAM.eps)
    ts = t * OLD_FOAM.tau0
    steps = np.geomspace(1e-3, 1.0, 7)
    res = {}
    for rate in (CONDITIONING, 0.1):
        pp = Reader(of, rate, max_step=1.0)
        mp = Reader(of, -rate, max_step=1.0)
        a, b, c, init, late, d4 = [], [], [], [], [], []
        for st in steps:
            sp, sm = pp.stress(st, t), mp.stress(st, t)
            a.append(np.max(sp - sm) / sy)
            b.append((sp.max() - sm.min()) / sy)
            c.append((np.interp(1e3, ts, sp) - np.interp(1e3, ts, sm)) / sy)
            d4.append((np.interp(1e4, ts, sp) - np.interp(1e4, ts, sm)) / sy)
            init.append(np.interp(1.0, ts, sp) / sy)
            late.append(
                max(np.max(np.abs(sp[ts > 1e3])), np.max(np.abs(sm[ts > 1e3]))) / sy
            )
        res[rate] = {
            "a": a,
            "b": b,
            "c": c,
            "init": init,
            "late": late,
            "d4": d4,
            "pp": pp,
            "mp": mp,
        }
    r = res[CONDITIONING]
    a = r["a"]
    L.add(
        "F4c-diff-gap",
        where,
        "difference (+,+) vs (-,+), steps 0.1-100 % (old foam): 'slightly less than "
        "one "
        "tenth of sigma_y', 'increased only marginally'; read as max over t of "
        "sigma(+,+) - sigma(-,+)",
        "< 0.1 sigma_y",
        "/sigma_y at steps "
        + ", ".join(pct(s, 2) for s in steps)
        + ": "
        + ", ".join(f"{x:.3f}" for x in a)
        + "; with +-0.1 conditioning: "
        + ", ".join(f"{x:.3f}" for x in res[0.1]["a"]),
        AMBIGUOUS,
        f"{min(a):.2g}-{max(a):.2g} sigma_y with +-0.01 conditioning (about half of "
        "0.1 "
        f"for small steps), {min(res[0.1]['a']):.2g}-{max(res[0.1]['a']):.2g} with "
        "+-0.1; the paper does not define the difference exactly",
    )
    L.add(
        "F4c-diff-literal",
        where,
        "the same read literally: max sigma(+,+) - min sigma(-,+) over the reading",
        "< 0.1 sigma_y, ~constant",
        "/sigma_y: " + ", ".join(f"{x:.3f}" for x in r["b"]),
        FAILS,
        "for large steps the maximum of (+,+) is its initial elastic stress, which "
        "grows "
        "with the step",
    )
    L.add(
        "F4c-diff-1e3",
        where,
        "the same read at t = 1e3 s (the time of Fig. 4c's 'absolute stress')",
        "< 0.1 sigma_y, ~constant",
        "/sigma_y: " + ", ".join(f"{x:.3f}" for x in r["c"]),
        AMBIGUOUS,
        f"{r['c'][0]:.2g} sigma_y for small steps; it changes with the step beyond 10 "
        "% "
        "and changes sign at 100 %",
    )
    init = np.array(r["init"])
    slope, icpt = np.polyfit(np.log(steps), np.log(init), 1)
    dev = float(np.max(np.abs(np.exp(icpt) * steps**slope / init - 1)))
    L.add(
        "F4c-initial",
        where,
        "the initial stress (t < 1 s) 'increased approximately as a simple power law "
        "of the applied strain'",
        "power law",
        f"sigma(1 s)/sigma_y vs step: exponent {slope:.4f}, max dev. from the power "
        "law "
        f"{pct(dev, 2)}",
        HOLDS if dev < 0.05 else FAILS,
        "it is the elastic response G gamma on a zero-stress state (exponent 1)",
    )
    late = r["late"]
    L.add(
        "F4c-late",
        where,
        "at t > 1e3 s the maximum absolute stress increased with strain",
        "increasing",
        "/sigma_y: " + ", ".join(f"{x:.3f}" for x in late),
        HOLDS if all(np.diff(late) > 0) else FAILS,
        "old foam, +-0.01 conditioning",
    )
    L.add(
        "F4c-persist",
        where,
        "the difference persists at long times (> 1e4 s)",
        "present",
        "sigma(+,+) - sigma(-,+) at 1e4 s, /sigma_y: "
        + ", ".join(f"{x:.3f}" for x in r["d4"]),
        HOLDS if min(abs(x) for x in r["d4"]) > 0.01 else FAILS,
        "old foam: terminal time 1/eps = 4.4e4 s",
    )
    big = [x for x, i0 in zip(a, init) if i0 > 1.0]
    L.add(
        "F4c-above-yield",
        where,
        "the difference remains 'even when the initial stress exceeded the yield "
        "stress'",
        "~0.1 sigma_y",
        "steps with sigma(1 s) > sigma_y: max gap/sigma_y "
        f"{', '.join(f'{x:.3f}' for x in big)}",
        HOLDS if big and min(big) > 0.03 else FAILS,
        "read as the max-gap difference",
    )
    # (-,+) through negative values for small steps; large steps: small difference
    pp, mp = r["pp"], r["mp"]
    s03 = mp.stress(3e-3, t)
    s3 = mp.stress(3e-2, t)
    L.add(
        "F4-sign",
        "Main text, Directional Memory; Fig. 4b",
        "for small steps (-,+) passes from positive down through negative values and "
        "ends at zero",
        "sign change",
        f"(-,+) 0.3 %: starts {s03[0] / sy:.4f}, min {s03.min() / sy:.4f}, end "
        f"{below(s03[-1] / sy, 1e-9)} (/sigma_y); 3 %: min "
        f"{below(min(s3.min(), 0.0) / sy, 1e-9)}",
        HOLDS if s03[0] > 0 > s03.min() and abs(s03[-1]) < 1e-6 else FAILS,
        "at 3 % it stays positive",
    )
    sp24, sm24 = pp.stress(0.24, t), mp.stress(0.24, t)
    keep = (sp24 > 0) & (sm24 > 0) & (sp24 > 1e-3 * sp24[0])
    logdiff = float(np.max(np.abs(np.log(sp24[keep] / sm24[keep]))))
    gap = float(np.max(np.abs(sp24 - sm24)) / sp24[0])
    L.add(
        "F4-large",
        "Main text, Directional Memory; Fig. 4b",
        "for large steps (24 %) the difference is small compared to the response, "
        "'nearly invisible on a log scale'",
        "small",
        f"24 %: max gap / initial stress {pct(gap, 2)}; max abs(ln "
        "sigma(+,+)/sigma(-,+)) "
        f"= {logdiff:.2f} (while sigma > 1e-3 sigma(0))",
        AMBIGUOUS,
        "small against the initial stress, but a factor "
        f"{math.exp(logdiff):.1f} at late times on a log axis",
    )


def claims_kymograph(L: Ledger, fast: bool):
    """Fig. 3b, d from a time-stepped reading with stored P(l, t)."""
    from epply_pde.protocols import ResidualStressProbe

    yf = YOUNG_FOAM.model()
    probe = ResidualStressProbe(
        CONDITIONING,
        T_TRAIN,
        0.01,
        40 / YOUNG_FOAM.eps,
        reading=Record(points=10, first=1e-3),
    )
    res = probe.run(yf, kymograph="memory")
    tk, x, P = res.kymograph_data("relax", "P")
    _, _, D = res.kymograph_data("relax", "dlnt")
    ts = tk * YOUNG_FOAM.tau0
    dl = x[1] - x[0]
    early = peak_position(x, P[np.argmin(np.abs(ts - 1.0))])
    late = peak_position(x, P[np.argmin(np.abs(ts - 1e5))])
    L.add(
        "F3b-max",
        "Fig. 3b caption",
        "the maximum of P moves from slightly positive at early times to l = 0 at late "
        "times (young foam, 1 %)",
        "> 0, then 0",
        f"maximum of P at t = 1 s: l = {early:+.3f}; at 1e5 s: abs(l) "
        f"{below(late, 1e-3)} (grid {dl:.3f})",
        HOLDS if early > dl / 2 and abs(late) <= dl else FAILS,
        "time-stepped reading with stored P(l, t)",
    )
    # the rise phase (a decade before the peak) and the decay phase (a decade after)
    tr, sr = res.reading()
    tp = tr[int(np.argmax(sr))]
    ie = int(np.argmin(np.abs(tk - tp / 10)))
    il = int(np.argmin(np.abs(tk - tp * 10)))
    le = peak_position(x, D[ie], "min")
    ll = peak_position(x, D[il], "min")
    L.add(
        "F3d",
        "Fig. 3d caption",
        "dP/dln t: early a strong decrease at l < -l_y, late a decrease at 0 < l < l_y",
        "l < -1, then 0 < l < 1",
        f"most negative dP/dln t at t = {g3(tk[ie] * YOUNG_FOAM.tau0)} s: l = "
        f"{le:+.2f}; "
        f"at {g3(tk[il] * YOUNG_FOAM.tau0)} s: l = {ll:+.2f}",
        HOLDS if le < -1 and 0 < ll < 1 else FAILS,
        "early/late read as a decade before/after the stress peak",
    )


def claims_annealing(L: Ledger):
    """Conclusion: oscillations instead of high-shear conditioning (the paper's
    proposal, run on the model with examples/oscillatory_annealing.py)."""
    import oscillatory_annealing as oa
    from _common import MATERIALS as FIGURE_MATERIALS

    mat = FIGURE_MATERIALS["young_foam"]  # the same parameters as YOUNG_FOAM
    yf = mat.model
    t_model = np.geomspace(1e-3, 1e3, 61)

    def before_step(gamma0):
        s, x, P = oa.run(mat, gamma0, 20, t_model, fast=False)
        return (*oa.shape(x, P), rise(s))

    base = before_step(None)
    amps = (0.1, 0.3, 0.6, 0.9)
    runs = [before_step(g) for g in amps]
    grid = ep.make_grid((-6.0, 6.0), 1200)
    x = grid.cell_coords[:, 0]
    rest = ep.rest_state(yf, grid).data
    _, sd_rest = oa.shape(x, rest)
    mass = [m / base[0] for m, _, _ in runs]
    rises = [r for _, _, r in runs]
    L.add(
        "Conc-anneal-tails",
        "Conclusion (outlook)",
        "'oscillations of an appropriate magnitude would systematically erode long "
        "tails of P(l)' (an alternative to high-shear conditioning)",
        "tails erode",
        "young foam, after conditioning 0.01: 20 cycles at omega = 1/tau0 and gamma0 = "
        + ", ".join(f"{g:g}" for g in amps)
        + ", then training: mass beyond the well / training alone's: "
        + ", ".join(f"{m:.2f}" for m in mass)
        + f"; rise of the 1 % reading {pct(base[2])} -> "
        + ", ".join(pct(r) for r in rises),
        HOLDS if min(mass) < 0.5 and min(rises) < 1e-3 < rises[0] else FAILS,
        "'appropriate' matters: 0.1 barely acts, 0.3-0.6 erode the tail and remove the "
        "anomalous rise, 0.9 grows the tail again and the reading turns negative",
    )
    sds = [sd for _, sd, _ in runs]
    L.add(
        "Conc-anneal-sharpen",
        "Conclusion (outlook)",
        "oscillations may sharpen P(l) 'below the width set by the material's native "
        "l0'",
        "std(P) < width set by l0",
        f"std of P before the step: training alone {base[1]:.3f}; after gamma0 = "
        + ", ".join(f"{g:g}: {sd:.3f}" for g, sd in zip(amps, sds, strict=True))
        + f"; rest state (P0/r: nearly N(0, {yf.l0:g}^2) cut to the well) "
        + f"{sd_rest:.3f}",
        HOLDS if min(sds) < sd_rest else FAILS,
        "the rest state, P0 (nearly) truncated to the well, is the width l0 sets; "
        "elements "
        "that the oscillation carries past the edge yield, so survivors sit within "
        "about 1 - gamma0 of the centre",
    )


def claims_parameters(L: Ledger):
    L.add(
        "Main-l0-range",
        "Main text, Model Development; SI table",
        "l0/l_y from 0.35 (aged foam) to 0.80 (young foam); 0.65 standard and 0.50 "
        "mixed Carbopol",
        "0.35-0.80",
        "SI table: " + ", ".join(f"{m.name} {m.l0:g}" for m in MATERIALS),
        HOLDS,
        "consistent with the table; Fig. SI-directionality simulates 'standard "
        "Carbopol' with the mixed sample's 0.5",
    )
    m2 = ep.EPPLY.from_params("power_law", nu=2, l0=0.5)
    m1 = ep.EPPLY.from_params("power_law", nu=1, l0=0.5)
    m0 = ep.EPPLY.from_params("power_law", nu=0, l0=0.5)
    d2 = float(m2.rate_derivative(1 + 1e-9))
    d1 = float(m1.rate_derivative(1 + 1e-9))
    L.add(
        "Main-well",
        "Main text, eq. (well)",
        "r is continuous with a continuous derivative for nu > 1, and a top hat for "
        "nu = eps = 0",
        "C1 for nu > 1",
        f"r'(1+) = {d2:.0e} (nu = 2), {d1:.3f} (nu = 1); nu = 0: r = "
        f"{float(m0.rate(0.5)):g} inside, {float(m0.rate(1.5)):g} outside",
        HOLDS,
        "r'(1+) = nu (x-1)^(nu-1) -> 0 only for nu > 1",
    )
    from scipy.integrate import quad

    plus = quad(lambda y: math.exp(0.5 * (y / 0.8) ** 2), -20, 20)[0]
    L.add(
        "Main-P0",
        "Main text, post-hop distribution",
        "P0 = exp((1/2)(l/l0)^2)/(l0 sqrt(2pi)), normalised to unit area",
        "normalised",
        "as printed the area over abs(l) < 20 is "
        f"{plus / (0.8 * math.sqrt(2 * math.pi)):.1e} "
        "(diverges); with exp(-...) it is 1",
        FAILS,
        "a sign typo; the package uses exp(-l^2/2l0^2)",
    )


def claims_flow_data(L: Ledger):
    """Fig. 2b / conclusion: collapse against a measured Carbopol flow curve."""
    import csv

    rows = list(csv.DictReader(open(DATA / "carbopol_glycerin_flow_curves.csv")))
    g = np.array([float(r["shear_rate_1/s"]) for r in rows if r["sample_id"] == "T_20"])
    s = np.array([float(r["stress_Pa"]) for r in rows if r["sample_id"] == "T_20"])
    hd = fit_herschel_bulkley(g, s)
    m = CARBOPOL.model()
    lo, hi = g.min() / hd.rate_scale, g.max() / hd.rate_scale
    # the model's own HB scale, fitted on the same collapsed range (iterate once)
    gm = np.geomspace(1e-3, 1e3, 49)
    hm = fit_herschel_bulkley(gm, flow_curve(m, gm))
    gm = np.geomspace(lo, hi, 49) * hm.rate_scale
    hm = fit_herschel_bulkley(gm, flow_curve(m, gm))
    model_at = flow_curve(m, g / hd.rate_scale * hm.rate_scale) / hm.sigma_y
    dev = np.log(s / hd.sigma_y) - np.log(model_at)
    rms = float(np.sqrt(np.mean(dev**2)))
    # the paper's recipe nu = 1/n - 1 with the data's n
    nu_d = 1 / hd.n - 1
    m2 = CARBOPOL.model(nu=nu_d)
    gm2 = np.geomspace(lo, hi, 49) * hm.rate_scale
    hm2 = fit_herschel_bulkley(gm2, flow_curve(m2, gm2))
    gm2 = np.geomspace(lo, hi, 49) * hm2.rate_scale
    hm2 = fit_herschel_bulkley(gm2, flow_curve(m2, gm2))
    at2 = flow_curve(m2, g / hd.rate_scale * hm2.rate_scale) / hm2.sigma_y
    rms2 = float(np.sqrt(np.mean((np.log(s / hd.sigma_y) - np.log(at2)) ** 2)))
    L.add(
        "F2b-collapse",
        "Fig. 2b; conclusion",
        "collapsed by gdot* and sigma_y, model and measured flow curves agree "
        "quantitatively (nu controls n)",
        "agreement",
        f"Carbopol in glycerin, 20 C (examples/data, other sample): HB n = {hd.n:.3f}; "
        f"rms log deviation of the collapse: nu = 2 (n = {hm.n:.3f}) {rms:.3f}; nu = "
        f"1/n - 1 = {nu_d:.3f}: {rms2:.3f}",
        AMBIGUOUS if rms2 < 0.1 else FAILS,
        "not the paper's sample; with nu from the data's n the collapse agrees within "
        f"{math.expm1(rms2):.0%} rms, with the paper's nu = 2 it does not",
    )


# ---------------------------------------------------------------- derivations


def add_derivations(L: Ledger):
    a = 0.65
    w = erf(1 / (a * math.sqrt(2)))
    p1 = math.exp(-0.5 / a**2) / (a * math.sqrt(2 * math.pi))
    two_sy = 2 * float(analytic.yield_stress(a))
    L.derive(
        "The general-nu flow curve for l0 -> 0, eps = 0 (eq. 3curve)",
        rf"""
All elements are born at l = 0 and load elastically to the edge l = 1 in a time
1/gdot; beyond it, at x = l - 1, they survive with S(x) = exp(-x^(nu+1)/((nu+1) gdot)).
With A = expected lifetime and B = time-integrated strain (renewal-reward,
sigma = B/A):

    A = (1 + beta)/gdot,   B = (1/2 + beta + kappa beta^2)/gdot,
    beta = ((nu+1) gdot)^(1/(nu+1)) Gamma(1 + 1/(nu+1)),
    kappa = (nu+1) Gamma(2/(nu+1)) / Gamma(1/(nu+1))^2,

so sigma = (1/2 + beta + kappa beta^2)/(1 + beta) (analytic.flow_curve_l0_zero; it
matches the model's exact steady state at l0 = 0.02 to 1e-13). At nu = 1, beta =
sqrt(pi gdot/2) and kappa = 1: eq. (nu1) exactly. The paper's eq. (3curve) has
beta_p = (gdot/(nu+1)^nu)^(1/(nu+1)) and 1/(nu+1)^2 in place of kappa; at nu = 2:
kappa = {kappa(2):.4f} vs 1/9, beta = {float(analytic.beta(1.0, 2)):.4f} gdot^(1/3) vs
{9 ** (-1 / 3):.4f} gdot^(1/3).

High-rate limit: sigma -> kappa beta = kappa Gamma(1+1/m) m^(1/m) gdot^(1/m), m = nu+1:
0.7979 (nu = 1), 0.7290 (nu = 2), 0.6914 (nu = 3). Printed:
[(nu+1)^-(nu-2)]^(1/(1+nu)) = 1.414, 1.000, 0.7071: 77 %, 37 % and 2.3 % too high.
The exponent n = 1/(1+nu) holds.
""",
    )
    L.derive(
        "Zero-shear viscosity: exact, and why 2 sigma_y/eps is not",
        rf"""
At rest the state is P_r = C P0/r. A step gamma shifts it and, at zero rate, every
element relaxes at its own rate while the reborn ones are symmetric, so
G(t) = -int y P_r'(y) exp(-r(y) t) dy and (integrating by parts)

    eta0 = int_0^inf G dt = int P0 (1 + y^2/l0^2) / (2 r^2) dy  /  int P0 / r dy

(rheology.zero_shear_viscosity; equal to the limit of sigma/gdot of the exact flow curve
to 1e-6, and to the closed form of the top hat). As eps -> 0 the well dominates:
with w = erf(1/(l0 sqrt 2)) (the births inside the well) and P0(1) the post-hop
density at the edge,

    eps eta0 -> 1 - P0(1)/w,

while the SI form's limit is eps eta0 = 2 sigma_y = 1 - <s^2>_well
= 1 - l0^2 + 2 l0^2 P0(1)/w. At l0 = 0.65: 1 - P0(1)/w = {1 - p1 / w:.4f} against
2 sigma_y = {two_sy:.4f} ({(1 - p1 / w) / two_sy - 1:+.1%}).
The two agree only for l0 -> 0 (both -> 1: every element then lives 1/eps in the well).
The form sigma = (sigma_y + k gdot^n)/(1 + eps/2gdot) therefore cannot fit with zero
error: its Newtonian branch fixes 2 sigma_y/eps to the exact eta0 and its plateau
fixes sigma_y to the yield stress, which disagree.
""",
    )
    L.derive(
        "Readings: why the relaxed state decays monotonically, and why int sigma "
        "dt/gamma "
        "depends on the step after conditioning",
        r"""
At zero rate (symmetric well) the reading after a step gamma from a state P is
sigma(t) = int (x + gamma) P(x) exp(-r(x + gamma) t) dx: reborn elements are symmetric
and carry no stress. Pairing y = x + gamma with -y,

    sigma(t) = int_{y>0} y [P(y - gamma) - P(-y - gamma)] exp(-r(y) t) dy.

If P is symmetric and decreasing in abs(l) (the rest state P0/r, or P0 itself), the
bracket is positive for gamma > 0: sigma(t) is a sum of decaying exponentials with
positive weights, so (0,+) can only decay, whatever the step. A rise needs an
asymmetric P, which conditioning leaves behind. For the conditioned state,
sigma(t) = sigma_res(t) + gamma G_c(t) + O(gamma^2), with sigma_res the (+,0) reading,
which starts at 0 (training ends at zero stress), rises and decays: hence
int sigma dt/gamma = int sigma_res dt/gamma + int G_c dt grows like 1/gamma for small
steps, and the 'eta0 by integration' of a conditioned sample depends on the step.
""",
    )
    L.derive(
        "Plateau onset of the eps form",
        r"""
The form's ratio to the eps = 0 curve is 1/(1 + eps/2gdot): it reaches a fraction f at
gdot = eps f/(2(1 - f)): 4.5 eps for f = 0.9, 30 eps for f = 60/61 = 0.984. The onset
is proportional to eps, so "30/eps" (printed) cannot be right dimensionally either:
gdot and eps are both rates. rheology.plateau_onset computes the model's own onset.
""",
    )


# ---------------------------------------------------------------------- output

NOT_EVALUATED = (
    (
        "Introduction",
        "creep is irregular for stresses up to 10-20 % of sigma_y",
        "literature",
    ),
    (
        "EM: Simulated and experimental strain",
        "measured Carbopol overshoot up to 3 %",
        "experimental",
    ),
    (
        "SI: Experimental materials",
        "ultrasonication lowers the yield stress 10x; foam ages of 1e3 s and 1e5 s",
        "sample preparation",
    ),
    ("Fig. 4a caption", "practical time limit of experiments at 3e4 s", "experimental"),
    (
        "SI: Experiment parameters",
        "smoothing of data below 10 Pa / 0.5 Pa / 1 Pa and 7 s",
        "data handling",
    ),
    (
        "Main text, Model Development",
        "the l0 values lie 'within the relatively ductile regime for EP models'",
        "refers to another model's phase diagram [Barlow 2020]",
    ),
)

HEADER = ("key", "where", "claim", "paper", "this package", "verdict", "why")


def render(L: Ledger, runtime: float, fast: bool) -> str:
    lines = [
        "# Claims ledger: the paper's quantitative claims, recomputed",
        "",
        "Generated by `python examples/validate_claims.py --out docs/validation.md`"
        " (do not edit by hand; `tests/test_claims.py` regenerates it in fast mode and "
        "compares verdicts and numbers). Model units l_y = G = 1; materials, scales "
        "and "
        "choices as in the script's docstring. Verdicts: "
        f"{sum(r.verdict == HOLDS for r in L.rows)} hold, "
        f"{sum(r.verdict == FAILS for r in L.rows)} do not hold, "
        f"{sum(r.verdict == AMBIGUOUS for r in L.rows)} ambiguous.",
        "",
        "| " + " | ".join(HEADER) + " |",
        "|" + "---|" * len(HEADER),
    ]
    for r in L.rows:
        cells = (r.key, r.where, r.claim, r.paper, r.package, r.verdict, r.why)
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Derivations", ""]
    for title, text in L.derivations:
        lines += [f"### {title}", "", text, ""]
    lines += ["## Not about the model (not evaluated)", ""]
    for where, what, why in NOT_EVALUATED:
        lines.append(f"* {where}: {what} ({why}).")
    lines += [
        "",
        f"Computed in {'fast' if fast else 'full'} mode. Timings are not part of "
        "the comparison.",
        "",
    ]
    return "\n".join(lines)


def parse_table(text: str) -> dict[str, dict[str, str]]:
    """The ledger table of a generated file: {key: {column: cell}}."""
    out = {}
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("| key "):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if len(cells) != len(HEADER):
            raise ValueError(f"malformed ledger row: {line[:60]}...")
        out[cells[0]] = dict(zip(HEADER, cells))
    return out


NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def numbers(cell: str) -> list[str]:
    """The numbers printed in a cell, as written."""
    return NUMBER.findall(cell)


def last_digit_unit(text: str) -> float:
    """The value of one unit in the last printed digit of a number ('0.054' -> 0.001,
    '1760' -> 10, '2.0e-05' -> 1e-6); 0 for '0'."""
    mant, _, exp = text.lower().partition("e")
    scale = 10.0 ** int(exp) if exp else 1.0
    mant = mant.lstrip("+-")
    if "." in mant:
        return scale * 10.0 ** -len(mant.split(".")[1])
    digits = mant.rstrip("0")
    if not digits:
        return 0.0
    return scale * 10.0 ** (len(mant) - len(digits))


def compare_ledgers(committed: str, generated: str) -> list[str]:
    """Differences between two generated ledgers: rows, verdicts, and printed numbers
    that differ by more than one unit in their last printed digit (a rounding flip
    between machines is tolerated, any real change is not)."""
    old, new = parse_table(committed), parse_table(generated)
    out = []
    if list(old) != list(new):
        gone = [k for k in old if k not in new]
        added = [k for k in new if k not in old]
        out.append(f"rows differ: missing {gone}, new {added} (or reordered)")
    for key in [k for k in old if k in new]:
        a, b = old[key], new[key]
        if a["verdict"] != b["verdict"]:
            out.append(f"{key}: verdict {a['verdict']!r} -> {b['verdict']!r}")
        na, nb = numbers(a["this package"]), numbers(b["this package"])
        if len(na) != len(nb):
            out.append(f"{key}: {len(na)} numbers -> {len(nb)}: {b['this package']}")
            continue
        for x, y in zip(na, nb):
            tol = 1.01 * max(last_digit_unit(x), last_digit_unit(y))
            if abs(float(x) - float(y)) > tol:
                out.append(f"{key}: {x} -> {y} ({b['this package']})")
    return out


def main(out_md="docs/validation.md", fast: bool = False) -> list[Claim]:
    """Compute every claim, write the ledger to `out_md` and print it.

    Args:
        out_md: the Markdown file to write (atomically)
        fast: shorter runs for CI (the same numbers at the printed precision)

    Returns:
        the rows of the ledger
    """
    L = Ledger()
    t0 = time.perf_counter()
    groups = [
        ("yield stress", lambda: claims_yield_stress(L)),
        ("three-part", lambda: claims_three_part(L)),
        ("power laws", lambda: claims_power_laws(L)),
        ("eps form", lambda: claims_eps_form(L)),
        ("eta0", lambda: claims_eta0(L, fast)),
        ("start-up", lambda: claims_startup(L, fast)),
        ("probe", lambda: claims_probe(L, fast)),
        ("annealing", lambda: claims_annealing(L)),
        ("parameters", lambda: claims_parameters(L)),
        ("flow data", lambda: claims_flow_data(L)),
        ("derivations", lambda: add_derivations(L)),
    ]
    for name, fn in groups:
        t = time.perf_counter()
        fn()
        L.timings[name] = time.perf_counter() - t
    runtime = time.perf_counter() - t0
    text = render(L, runtime, fast)
    write_text(out_md, text)
    width = max(len(r.key) for r in L.rows)
    for r in L.rows:
        print(f"{r.key:<{width}}  {r.verdict:<13}  {r.package}")
    print("timings: " + ", ".join(f"{k} {v:.1f} s" for k, v in L.timings.items()))
    print(f"wrote {out_md} in {runtime:.1f} s")
    return L.rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/validation.md", help="the Markdown file")
    ap.add_argument("--fast", action="store_true", help="the quick CI variant")
    args = ap.parse_args()
    try:
        main(args.out, fast=args.fast)
    except OSError as err:
        sys.exit(f"validate_claims: {err}")
