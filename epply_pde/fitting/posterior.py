"""Posterior sampling of a fit with emcee (optional extra ``posterior``).

Likelihood. The log residuals :math:`r_i = \\ln m_i(\\theta) - \\ln d_i` are
independent Gaussian with one standard deviation :math:`\\sigma` (log-normal
errors in the data):
:math:`\\ln L = -\\sum_i r_i^2/2\\sigma^2 - N\\ln\\sigma`. :math:`\\sigma` is
fitted (prior uniform in :math:`\\ln\\sigma` on [1e-4, 1], Jeffreys) unless given.

Priors. Uniform in the fit's transformed coordinates inside its bounds: log-uniform
for the positive parameters (eps, l0, tau0, stress_scale, ...), uniform for nu and
eta_s (eta_s >= 0, no upper bound: improper but the likelihood bounds it).

Sampler. emcee's affine-invariant ensemble (stretch move), which handles the long
linear valleys of these fits (l0-tau0-stress_scale at |rho| ~ 0.999) without
tuning. The walkers start in small balls (from the covariance) around the
least-squares optimum and around points along the profile of each weakly
determined parameter (:func:`ridge_points`): on a flow curve l0 and eps run into
plateaus that hold much of the posterior, which walkers started at the optimum
alone did not reach in a few hundred steps (nu's intervals too narrow). The model
curve is the optimiser's (Chebyshev nodes at the optimiser's rtol; well below the
noise: ln L changes by < 5e-6 against rtol 3e-10). Diagnostics: the integrated
autocorrelation time per parameter (emcee's estimator), the effective sample size
``walkers * kept steps / tau``, and the mean acceptance fraction; emcee advises a
chain longer than 50 tau, and the result says whether it is.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from .parameters import PARAMETERS
from .problem import Problem
from .uncertainty import derived_values, max_rate

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence
    from typing import Any

    from .options import FitOptions
    from .result import FitResult

__all__ = ["Posterior", "PosteriorOptions", "attach_posterior"]

NOISE_PRIOR = (1e-4, 1.0)
RIDGE_POINTS = 8
RIDGE_REACH = 4.0  # ln likelihood below the optimum


@dataclasses.dataclass(frozen=True)
class PosteriorOptions:
    """How to sample the posterior.

    Args:
        walkers: emcee walkers (None: max(24, 4 * dimensions), even; at least
            2 * dimensions + 2, which emcee's ensemble moves need)
        steps: steps per walker
        burn: steps discarded at the start (None: a quarter of `steps`)
        noise: the log-normal sigma of the data if known; None: fitted
        seed: the seed of the walkers' start and moves
        pool: an object with ``map`` (``multiprocessing.Pool``, a process
            executor) to evaluate the walkers in parallel; default serial
        draws: posterior draws for the predictive band of the plot
    """

    walkers: int | None = None
    steps: int = 400
    burn: int | None = None
    noise: float | None = None
    seed: int = 0
    pool: Any = None  # anything with a map, as emcee takes
    draws: int = 60

    def __post_init__(self):
        if self.steps < 20:
            raise ValueError(f"steps={self.steps} must be at least 20")
        if self.noise is not None and not (0 < self.noise < 10):
            raise ValueError(f"noise={self.noise!r} must be a log-normal sigma > 0")


class LogPosterior:
    """ln p(theta | data) up to a constant (picklable, for a process pool)."""

    def __init__(self, problem: Problem, noise: float | None):
        self.problem = problem
        self.noise = noise
        self.lower = np.array(problem.lower)
        self.upper = np.array(problem.upper)

    def __call__(self, theta) -> float:
        p = len(self.lower)
        x = np.asarray(theta[:p], float)
        if np.any(x <= self.lower) or np.any(x >= self.upper):
            return -math.inf
        if self.noise is None:
            ln_s = float(theta[p])
            if not math.log(NOISE_PRIOR[0]) < ln_s < math.log(NOISE_PRIOR[1]):
                return -math.inf
        else:
            ln_s = math.log(self.noise)
        try:
            r = self.problem.residuals(x)
        except (ValueError, ArithmeticError):
            return -math.inf
        if not np.all(np.isfinite(r)):
            return -math.inf
        return float(-0.5 * (r @ r) * math.exp(-2 * ln_s) - len(r) * ln_s)


@dataclasses.dataclass(frozen=True)
class Posterior:
    """Posterior samples of a fit and their diagnostics.

    Attributes:
        names: the free parameters (natural units in :meth:`samples_of`)
        samples: (n, p) kept samples in transformed coordinates (walkers flattened)
        noise: (n,) the log-normal sigma of each sample (constant if given)
        log_prob: (n,) ln posterior of each sample
        derived: {name: (n,) samples} of the derived quantities
        best: the least-squares values (natural units)
        diagnostics: autocorrelation times, effective sample size, acceptance
        options: the PosteriorOptions used
        noise_given: whether sigma was given (else fitted)
        problem: the fit problem (for the predictive band)
        kind: the fit's kind
        files: {"samples": CSV path, "corner": PNG path} once written (the CLI)
    """

    names: tuple[str, ...]
    samples: np.ndarray
    noise: np.ndarray
    log_prob: np.ndarray
    derived: dict[str, np.ndarray]
    best: dict[str, float]
    diagnostics: dict
    options: PosteriorOptions
    noise_given: bool
    problem: Problem | None = None
    kind: str = "flow_curve"
    files: dict | None = None

    def samples_of(self, name: str) -> np.ndarray:
        """The samples of one free parameter, a derived quantity or "noise"."""
        if name == "noise":
            return self.noise
        if name in self.derived:
            return self.derived[name]
        j = self.names.index(name)
        col = self.samples[:, j]
        return np.exp(col) if PARAMETERS[name][0] == "log" else col

    def interval(self, name: str) -> tuple[float, float, float]:
        """(median, 2.5 %, 97.5 %) of a quantity."""
        lo, med, hi = np.percentile(self.samples_of(name), [2.5, 50, 97.5])
        return float(med), float(lo), float(hi)

    def summary(self) -> str:
        """One line: the walkers, steps, acceptance, autocorrelation and ESS."""
        d = self.diagnostics
        return (
            f"posterior: {len(self.samples)} samples ({d['walkers']} walkers x "
            f"{d['kept_steps']} steps), acceptance {d['acceptance']:.2f}, "
            f"autocorrelation time up to {d['tau_max']:.0f} steps, ESS >= "
            f"{d['ess_min']:.0f}; noise sigma "
            + (
                f"{self.noise[0]:.3g} (given)"
                if self.noise_given
                else "{:.3g} [{:.3g}, {:.3g}]".format(*self.interval("noise"))
            )
            + ("" if d["converged"] else "; chain shorter than 50 tau: run longer")
        )

    def to_dict(self) -> dict:
        """The posterior for the JSON: the sampler, likelihood, priors, noise sigma and
        diagnostics."""
        if self.noise_given:
            noise: dict[str, object] = {"value": float(self.noise[0]), "given": True}
        else:
            med, lo, hi = self.interval("noise")
            noise = {"median": med, "credible_95": [lo, hi], "given": False}
        return {
            "sampler": "emcee EnsembleSampler (affine-invariant stretch move)",
            "likelihood": (
                "independent Gaussian log residuals ln(model) - ln(data) of one "
                "standard deviation sigma (log-normal errors)"
            ),
            "priors": (
                "uniform in the transformed coordinates within the bounds (log-"
                "uniform for log parameters, uniform for nu and eta_s); sigma "
                f"log-uniform on [{NOISE_PRIOR[0]:g}, {NOISE_PRIOR[1]:g}]"
            ),
            "noise_sigma": noise,
            "diagnostics": self.diagnostics,
            "samples_file": (self.files or {}).get("samples"),
            "corner_plot": (self.files or {}).get("corner"),
        }

    def table(self) -> tuple[list[str], np.ndarray]:
        """(header, rows) of the samples in natural units, for a CSV."""
        cols = [*self.names, *self.derived, "noise_sigma", "log_posterior"]
        data = [self.samples_of(n) for n in self.names]
        data += [self.derived[k] for k in self.derived]
        data += [self.noise, self.log_prob]
        return cols, np.column_stack(data)

    def band(self, key: str, x: np.ndarray, level: float = 95.0):
        """(lo, median, hi, predictive lo, predictive hi) of the model curve at `x`
        (rates [1/s] for "flow_curve", times [s] for "relaxation") over
        `options.draws` posterior draws; the predictive band adds the noise."""
        rng = np.random.default_rng(self.options.seed + 1)
        n = min(self.options.draws, len(self.samples))
        pick = rng.choice(len(self.samples), size=n, replace=False)
        prob = self.problem
        if prob is None:
            raise ValueError("this posterior keeps no problem to draw curves from")
        curve = next(c for c in prob.curves if c.label == key)
        ctx = prob.evaluation()
        drawn = []
        for i in pick:
            vals = prob.natural(self.samples[i])
            if key == "flow_curve":
                from .curves import flow_log_model

                lf, _ = flow_log_model(ctx.model(vals), vals, np.asarray(x), ctx)
                drawn.append(vals["stress_scale"] * np.exp(lf) + vals["eta_s"] * x)
            else:
                from .readings import relaxation_prediction

                model, scaling, _ = ctx.material(vals)
                drawn.append(relaxation_prediction(
                    model, curve.probe, x, kind=curve.kind, scaling=scaling,
                    accuracy=prob.accuracy, cache=prob.cache,
                ))  # fmt: skip
        curves = np.array(drawn)
        noisy = curves * np.exp(self.noise[pick][:, None]
                                * rng.standard_normal(curves.shape))  # fmt: skip
        q = [(100 - level) / 2, 50, (100 + level) / 2]
        lo, mid, hi = np.percentile(curves, q, axis=0)
        plo, _, phi = np.percentile(noisy, q, axis=0)
        return lo, mid, hi, plo, phi


def resolve_posterior_options(spec: bool | PosteriorOptions) -> PosteriorOptions:
    """The PosteriorOptions of ``posterior=`` (True: the defaults)."""
    if spec is True:
        return PosteriorOptions()
    if isinstance(spec, PosteriorOptions):
        return spec
    raise TypeError(f"posterior={spec!r}: give True or a PosteriorOptions(...)")


def ridge_parameters(sd: np.ndarray, span: np.ndarray) -> list[int]:
    """The weakly determined parameters: a linearised standard deviation (in
    transformed coordinates) wider than a twentieth of the prior span, or none."""
    return [j for j in range(len(sd)) if not (0 < sd[j] <= 0.05 * span[j])]


def ridge_points(
    problem: Problem,
    x_best: np.ndarray,
    weak: Sequence[int],
    s_hat: float,
    points: int = RIDGE_POINTS,
    reach: float = RIDGE_REACH,
) -> list[np.ndarray]:
    """Points along the profile of each weakly determined parameter: the parameter
    stepped across its bounds (`points` values, outward from the optimum, each
    start warm from the last), the others re-fitted by least squares; those within
    `reach` of the optimum's ln likelihood (at the noise `s_hat`) are kept.

    Why: on a flow curve l0 and eps run into plateaus (the curve hardly changes
    below l0 ~ 0.3 or eps below the lowest rate) whose prior volume holds much of
    the posterior, with nu shifted along them; walkers started in a small ball at
    the optimum do not reach them in a few hundred steps, and the intervals of nu
    came out too narrow (fit_coverage.py --flow: 16/20). The walkers start spread
    over these points and the optimum instead.
    """
    lo, hi = np.array(problem.lower), np.array(problem.upper)
    r0 = problem.residuals(x_best)
    base = float(r0 @ r0)
    s2 = max(s_hat, NOISE_PRIOR[0]) ** 2
    out = []
    for j in weak:
        if len(x_best) < 2 or not (np.isfinite(lo[j]) and np.isfinite(hi[j])):
            continue
        pad = 1e-3 * (hi[j] - lo[j])
        grid = np.linspace(lo[j] + pad, hi[j] - pad, points)
        for side in (grid[grid > x_best[j]], grid[grid < x_best[j]][::-1]):
            x = np.array(x_best, float)
            for v in side:
                x = _refit(problem, x, j, v)
                if x is None:
                    break
                r = problem.residuals(x)
                if (float(r @ r) - base) / (2 * s2) > reach:
                    break  # beyond the plateau: stop going this way
                out.append(x)
    return out


def _refit(problem: Problem, x, j: int, v: float):
    """`x` with parameter j at `v` and the others re-fitted by least squares from
    `x` (a few dozen evaluations; None if the model fails)."""
    from scipy.optimize import least_squares

    lo, hi = np.array(problem.lower), np.array(problem.upper)
    others = [i for i in range(len(x)) if i != j]
    z = np.array(x, float)
    z[j] = v

    def res(y: np.ndarray):
        """The stacked residuals with parameter j held at `v` and the others at `y`."""
        z[others] = y
        return problem.residuals(z)

    try:
        y0 = np.clip(z[others], lo[others] + 1e-9, hi[others] - 1e-9)
        sol = least_squares(res, y0, bounds=(lo[others], hi[others]),
                            diff_step=1e-3, max_nfev=60)  # fmt: skip
    except (ValueError, ArithmeticError):
        return None
    z[others] = sol.x
    return z if np.isfinite(sol.cost) else None


def _walker_starts(
    problem: Problem,
    x_best: np.ndarray,
    cov: np.ndarray,
    s_hat: float,
    walkers: int,
    fit_noise: bool,
    seed: int,
) -> np.ndarray:
    """(walkers, p [+ 1 for the noise]) starting points: balls of 0.1 sd (from
    `cov`, capped at 5 % of each bound's span) around `x_best` and the ridge
    points of its weak parameters, inside the bounds; the log noise starts near
    the fit's residual scale `s_hat`."""
    p = len(problem.names)
    rng = np.random.default_rng(seed)
    lo, hi = np.array(problem.lower), np.array(problem.upper)
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    sd = np.sqrt(np.clip(np.nan_to_num(np.diag(cov), nan=0.0, posinf=0.0), 0, None))
    weak = ridge_parameters(sd, span)
    sd = np.where(sd > 0, np.minimum(sd, 0.05 * span), 1e-3 * span)
    seeds = [x_best, *ridge_points(problem, x_best, weak, s_hat)]
    base = np.array([seeds[i % len(seeds)] for i in range(walkers)])
    start = base + 0.1 * sd * rng.standard_normal((walkers, p))
    start = np.clip(start, lo + 1e-6 * span, hi - 1e-6 * span)
    if fit_noise:
        ln_s = math.log(max(s_hat, 2 * NOISE_PRIOR[0]))
        start = np.column_stack([start, ln_s + 0.05 * rng.standard_normal(walkers)])
    return start


def _diagnostics(
    sampler: Any,
    labels: list[str],
    walkers: int,
    steps: int,
    burn: int,
    t0: float,
) -> dict:
    """The chain's diagnostics: acceptance, autocorrelation times and effective
    sample sizes by parameter (`labels`), convergence (kept steps > 50 tau_max)
    and the wall time since `t0` (s)."""
    tau = np.asarray(sampler.get_autocorr_time(discard=burn, tol=0), float)
    kept = steps - burn
    ess = walkers * kept / np.maximum(tau, 1.0)
    return {
        "walkers": walkers,
        "steps": steps,
        "burn": burn,
        "kept_steps": kept,
        "acceptance": float(np.mean(sampler.acceptance_fraction)),
        "autocorrelation_time": {k: float(v) for k, v in zip(labels, tau)},
        "tau_max": float(np.max(tau)),
        "effective_sample_size": {k: float(v) for k, v in zip(labels, ess)},
        "ess_min": float(np.min(ess)),
        "converged": bool(kept > 50 * np.max(tau)),
        "seconds": round(time.perf_counter() - t0, 2),
        "evaluations": int(walkers * steps),
    }


def sample(
    problem: Problem,
    x_best: np.ndarray,
    cov: np.ndarray,
    options: PosteriorOptions,
    progress: Callable[[str], None] | None = None,
    kind: str = "flow_curve",
) -> Posterior:
    """Run emcee from balls drawn from `cov` around `x_best` and the ridge points of
    its weak parameters (see the module)."""
    try:
        import emcee
    except ImportError:  # pragma: no cover - the extra is installed in the tests
        msg = (
            "posterior sampling needs emcee: pip install 'epply-pde[posterior]' "
            "(or pip install emcee)"
        )
        raise ImportError(msg) from None
    t0 = time.perf_counter()
    p = len(problem.names)
    x_best = np.asarray(x_best, float)
    r = problem.residuals(x_best)
    s_hat = float(np.sqrt(r @ r / max(1, len(r) - p)))
    fit_noise = options.noise is None
    ndim = p + fit_noise
    walkers = options.walkers or max(24, 4 * ndim)
    walkers += walkers % 2
    if walkers < 2 * ndim + 2:  # emcee's moves need more than twice the dimensions
        if progress:
            progress(
                f"posterior: {walkers} walkers raised to {2 * ndim + 2}: the "
                f"ensemble moves need more than twice the {ndim} dimensions"
            )
        walkers = 2 * ndim + 2
    start = _walker_starts(problem, x_best, cov, s_hat, walkers, fit_noise,
                           options.seed)  # fmt: skip
    log_prob = LogPosterior(problem, options.noise)
    sampler = emcee.EnsembleSampler(walkers, ndim, log_prob, pool=options.pool)
    # emcee draws its moves from a legacy RandomState: seed it (reproducible)
    sampler._random = np.random.RandomState(options.seed)
    sampler.run_mcmc(start, options.steps, progress=False)
    burn = options.burn if options.burn is not None else options.steps // 4
    chain = sampler.get_chain(discard=burn, flat=True)
    lp = sampler.get_log_prob(discard=burn, flat=True)
    samples = chain[:, :p]
    noise = np.exp(chain[:, p]) if fit_noise else np.full(len(chain), options.noise)
    names = problem.names
    top = max_rate(problem)
    dvals = [derived_values(problem.natural(x), top) for x in samples]
    keys = [k for k in dvals[0] if all(k in d for d in dvals)]
    derived = {k: np.array([d[k] for d in dvals]) for k in keys}
    labels = [*names, "noise_sigma"] if fit_noise else list(names)
    diag = _diagnostics(sampler, labels, walkers, options.steps, burn, t0)
    if progress:
        progress(
            f"posterior: {walkers} walkers x {options.steps} steps in "
            f"{diag['seconds']:.0f} s, acceptance {diag['acceptance']:.2f}, tau_max "
            f"{diag['tau_max']:.0f}, ESS_min {diag['ess_min']:.0f}"
        )
    return Posterior(
        names=names,
        samples=samples,
        noise=noise,
        log_prob=lp,
        derived=derived,
        best={n: v for n, v in problem.natural(x_best).items() if n in names},
        diagnostics=diag,
        options=options,
        noise_given=not fit_noise,
        problem=problem,
        kind=kind,
    )


def attach_posterior(
    result: FitResult,
    spec: bool | PosteriorOptions,
    fit_options: FitOptions,
    problem: Problem,
):
    """`result` with a posterior sampled around its optimum, and each free and
    derived parameter's median and 95 % credible interval."""
    options = resolve_posterior_options(spec)
    x_best = problem.transformed(result.values)
    if result.covariance is None:
        raise ValueError("a posterior is sampled around a fit with its covariance")
    cov = result.covariance[1]
    post = sample(problem, x_best, cov, options, fit_options.progress, result.kind)
    params = dict(result.parameters)
    for n in post.names:
        med, lo, hi = post.interval(n)
        params[n] = dataclasses.replace(params[n], median=med, credible_95=(lo, hi))
    derived = dict(result.derived)
    for n in post.derived:
        if n in derived:
            med, lo, hi = post.interval(n)
            derived[n] = dataclasses.replace(derived[n], median=med,
                                             credible_95=(lo, hi))  # fmt: skip
    notes = (*result.notes, post.summary())
    return dataclasses.replace(result, parameters=params, derived=derived,
                               posterior=post, notes=notes)  # fmt: skip
