"""The search: options, a seeded screen of candidates, multi-start polish by
bounded least squares, and the executors they run on.

Starting points come from a seeded screen of random candidates with the cheap
scales profiled out; the best ``starts`` distinct candidates are polished by
scipy's bounded trust-region solver, serially or through a
:class:`concurrent.futures.Executor` (the result is the same either way).

The polish stops when the cost changes by less than a hundredth of a unit of
:math:`\\chi^2` (the statistically matched ``ftol = 0.01/(N - p)``, relative to
the cost :math:`\\tfrac12\\sum r^2`): a smaller change moves no parameter by a
noticeable fraction of its error.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np

from ..accuracy import resolve as resolve_accuracy
from .problem import PARAMETERS, Problem
from .readings import model_flow_curve

__all__ = ["FitOptions"]

#: evaluations of each start before the best is polished to convergence
SHORT_POLISH = 4
#: the differenced Jacobian columns are computed afresh at every this many points
BROYDEN_REFRESH = 3
#: the model-rate grid of the flow-curve screen (a spline of ln sigma on it)
SCREEN_GRID = np.linspace(math.log(1e-7), math.log(1e5), 25)


@dataclasses.dataclass(frozen=True)
class FitOptions:
    """How a fit searches (not what it fits); Diffrax-style, one object.

    Args:
        starts: starting points polished (multi-start)
        screen: candidates screened for the starts (None: 12 for a flow curve, 24
            for a relaxation, 8 for a conditioned probe)
        seed: the seed of the candidates (a fit is reproducible)
        executor: a :class:`concurrent.futures.Executor` for the screen and the
            starts (default: serial); the result is identical
        progress: called with one line per stage and per start
        accuracy: of the time-stepped probe inside the optimiser ("fast",
            "default", "accurate" or an :class:`~epply_pde.accuracy.Accuracy`)
        check_accuracy: of the final check, the errors and the rms; a conditioned
            probe's best start is refined to it by a defect correction
            (:func:`refine`: two evaluations at it, at most `refine_evaluations`
            at `accuracy`)
        refine_evaluations: see `check_accuracy`
        points_per_decade: relaxation data are thinned to about this many
            log-spaced points for the fit (None: all); the rms uses all points
        rtol: the steady flow curve's tolerance inside the optimiser (None: 1e-3
            of the noise level, read from the Herschel-Bulkley residuals, within
            1e-8 to 1e-5); the reported numbers use full accuracy
        nodes_per_decade: inside the optimiser the model flow curve is evaluated
            on this many Chebyshev nodes per decade of the data and interpolated
            (0: at every data rate)
        ftol: the relative cost change that ends a polish (None: 0.01/(N - p),
            a hundredth of a unit of chi^2)
    """

    starts: int = 3
    screen: int | None = None
    seed: int = 0
    executor: object = None
    progress: Callable[[str], None] | None = None
    accuracy: object = "fast"
    check_accuracy: object = "default"
    refine_evaluations: int = 6
    points_per_decade: float | None = 30
    rtol: float | None = None
    nodes_per_decade: float = 3.0
    ftol: float | None = None

    def __post_init__(self):
        try:
            starts = int(self.starts)
            screen = None if self.screen is None else int(self.screen)
        except (TypeError, ValueError):
            msg = (
                f"starts={self.starts!r} and screen={self.screen!r} must be whole "
                "numbers"
            )
            raise ValueError(msg) from None
        if starts < 1:
            raise ValueError(f"starts={starts} must be at least 1")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "screen", screen)
        for name in ("accuracy", "check_accuracy"):
            resolve_accuracy(getattr(self, name))  # unknown levels list the known
        for name in ("rtol", "ftol"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and 0 < v < 1):
                raise ValueError(f"{name}={v!r} must be a number in (0, 1)")

    def replace(self, **changes) -> FitOptions:
        return dataclasses.replace(self, **changes)

    def screen_size(self, default: int) -> int:
        return max(self.screen if self.screen is not None else default, self.starts)

    def say(self, line: str) -> None:
        if self.progress:
            self.progress(line)


def resolve_options(options, **changes) -> FitOptions:
    """`options` (a FitOptions or None), with keyword `changes` applied."""
    if options is None:
        options = FitOptions()
    elif not isinstance(options, FitOptions):
        raise TypeError(f"options={options!r}: give a FitOptions(...)")
    return options.replace(**changes) if changes else options


def statistical_ftol(n: int, p: int) -> float:
    """The relative cost change worth 0.01 units of chi^2 (see the module)."""
    return float(np.clip(0.01 / max(1, n - p), 1e-8, 1e-3))


def polish(problem: Problem, x0, max_nfev: int = 60, ftol: float = 1e-7) -> dict:
    """One start: bounded least squares from `x0`.

    The differenced Jacobian columns are carried between accepted points by
    Broyden's rank-one secant update and recomputed every :data:`BROYDEN_REFRESH`
    points (the analytic columns, the flow curve's scales, are exact at every
    point). A stale secant can stop the search early in a flat valley, so a
    search that ended on one is resumed with fresh differences until it ends on
    them.
    """
    t0 = time.perf_counter()
    x0 = np.clip(np.asarray(x0, float), problem.lower, problem.upper)
    fd = problem.differenced
    sol = _least_squares(
        problem, x0, max_nfev, ftol, BROYDEN_REFRESH if fd.any() else 1
    )
    nfev, njev = sol.nfev, sol.njev or 0
    if fd.any() and BROYDEN_REFRESH > 1 and sol.status != 0 and nfev < max_nfev:
        sol = _least_squares(problem, sol.x, max_nfev - nfev, ftol, 1)
        nfev, njev = nfev + sol.nfev, njev + (sol.njev or 0)
    return {
        "x": sol.x.tolist(),
        "x0": x0.tolist(),
        "cost": float(sol.cost),
        "nfev": int(nfev),
        "njev": int(njev),
        "status": int(sol.status if nfev < max_nfev else 0),
        "seconds": time.perf_counter() - t0,
    }


def refine(
    check: Problem, fast: Problem, x0, max_nfev: int = 12, ftol: float = 1e-3
) -> dict:
    """Move `x0`, the optimum of `fast`, to that of `check` (the same problem at
    the check accuracy) by a defect correction: `fast` with the difference
    check - fast at `x0` added to its residuals is polished at the fast cost
    (at most `max_nfev` evaluations), and the point it reaches is evaluated at
    the check accuracy, once. The difference of two accuracies is smooth in the
    parameters, so the corrected problem's optimum is the check optimum to the
    change of that difference; the result is kept only if its check cost is lower
    than at `x0` (else `x0` is returned). Two check evaluations in all (the one at
    `x0` is the caller's too)."""
    t0 = time.perf_counter()
    x0 = np.clip(np.asarray(x0, float), check.lower, check.upper)
    r0 = check.residuals(x0)
    defect = r0 - fast.residuals(x0)
    corrected = dataclasses.replace(fast, offset=defect)
    sol = polish(corrected, x0, max_nfev=max_nfev, ftol=ftol)
    x1 = np.asarray(sol["x"], float)
    r1 = check.residuals(x1)
    cost0, cost1 = float(0.5 * r0 @ r0), float(0.5 * r1 @ r1)
    better = cost1 < cost0
    return {
        "x": (x1 if better else x0).tolist(),
        "x0": x0.tolist(),
        "cost": cost1 if better else cost0,
        "nfev": int(sol["nfev"]),
        "njev": int(sol["njev"]),
        "check_evaluations": 2,
        "difference": float(np.max(np.abs(defect))) if defect.size else 0.0,
        "status": int(sol["status"]),
        "seconds": time.perf_counter() - t0,
    }


def refine_to_check(check: Problem, fast: Problem, x, polished, opts, warn_above=None):
    """The fast optimum `x` moved to the check accuracy's by :func:`refine`, with
    the note that says so; with `warn_above`, a difference of ln model between
    the two accuracies larger than it adds a WARNING to fit at the check
    accuracy (the correction is trusted only for small differences).

    Returns:
        (x, polished with the refinement appended, its index, the note)
    """
    from .readings import accuracy_name

    fast_name = accuracy_name(opts.accuracy)
    check_name = accuracy_name(opts.check_accuracy)
    ref = refine(check, fast, x, max_nfev=opts.refine_evaluations,
                 ftol=opts.ftol or 1e-3)  # fmt: skip
    ref["accuracy"] = check_name
    polished = [*polished, ref]
    rms = math.sqrt(2 * ref["cost"] / max(check.n_residuals, 1))
    opts.say(f"refined at accuracy {check_name!r}: rms log residual {rms:.4g} in "
             f"{ref['seconds']:.1f} s")  # fmt: skip
    dev = ref["difference"]
    note = (
        f"accuracy {fast_name!r} vs {check_name!r} at the {fast_name!r} optimum: "
        f"max |d ln| = {dev:.2g}; refined at {check_name!r} by a defect "
        f"correction ({ref['nfev']} {fast_name!r} evaluations of the corrected "
        f"problem, {ref['check_evaluations']} at {check_name!r})"
    )
    if warn_above is not None and dev > warn_above:
        note += (
            f"; WARNING: {fast_name!r} is too coarse for these curves (the "
            f"correction is reliable only for small differences): fit with "
            f"accuracy={check_name!r}"
        )
    return np.asarray(ref["x"], float), polished, len(polished) - 1, note


def _least_squares(problem: Problem, x0, max_nfev, ftol, refresh):
    """scipy's bounded trust-region least squares with the Jacobian of
    :func:`polish` (fresh differences every `refresh` accepted points)."""
    from scipy.optimize import least_squares

    last = {}  # least_squares asks for the Jacobian where it just evaluated
    fd = problem.differenced
    memory = {"calls": 0}

    def fun(x):
        last.clear()
        last[x.tobytes()] = parts = problem.parts(x)
        return problem.stack(parts)

    def jac(x):
        parts = last.get(x.tobytes())
        if parts is None:
            parts = problem.parts(x)
        r = problem.stack(parts)
        if memory["calls"] % refresh == 0:
            J = problem.jacobian(x, parts=parts)
        else:
            dx, dr = x - memory["x"], r - memory["r"]
            J = problem.jacobian(x, parts=parts, skip=fd)
            old = memory["J"]
            secant = old + np.outer(dr - old @ dx, dx) / max(float(dx @ dx), 1e-300)
            J[:, fd] = secant[:, fd]
        memory.update(calls=memory["calls"] + 1, x=x.copy(), J=J, r=r)
        return J

    return least_squares(
        fun,
        x0,
        jac=jac,
        bounds=(problem.lower, problem.upper),
        x_scale="jac",
        max_nfev=max(1, max_nfev),
        ftol=ftol,
        xtol=1e-6,
        gtol=1e-8,
    )


# ------------------------------------------------------------------- the screen


def screen_one(problem: Problem, x) -> tuple[float, list]:
    """Cost of a candidate after profiling out the stress scale (relaxation)."""
    x = np.array(x, float)
    try:
        if "stress_scale" in problem.names and problem.flow is None:
            # relaxation alone: ln S is a pure offset of the log residual
            j = problem.names.index("stress_scale")
            r = problem.residuals(x)
            x[j] = np.clip(x[j] - np.mean(r), problem.lower[j], problem.upper[j])
        r = problem.residuals(x)
    except (ValueError, ArithmeticError) as err:  # pragma: no cover - guarded
        return math.inf, [repr(err)]
    cost = float(0.5 * r @ r)
    return (cost if math.isfinite(cost) else math.inf), x.tolist()


def flow_table(problem: Problem, x) -> np.ndarray:
    """ln sigma of the candidate's shape on :data:`SCREEN_GRID` (model units)."""
    model = problem.model(problem.natural(x))
    f = model_flow_curve(model, np.exp(SCREEN_GRID), 1e-5)
    return np.log(np.maximum(f, 1e-300))


def profile_flow(problem: Problem, x, table) -> tuple[float, list]:
    """Set the scales of `x` (tau0, stress_scale, eta_s) to their best values on
    the candidate's tabulated flow curve; return (cost, x)."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import least_squares

    names = problem.names
    vals = problem.natural(x)
    x = np.array(x, float)
    if not np.all(np.isfinite(table)):
        return math.inf, x.tolist()
    cs = CubicSpline(SCREEN_GRID, table)
    rates, stress = problem.flow
    lr, ls = np.log(rates), np.log(stress)
    sub = [n for n in ("tau0", "stress_scale", "eta_s") if n in names]
    idx = [names.index(n) for n in sub]
    ss = vals["strain_scale"]
    lo = [problem.lower[i] for i in idx]
    hi = [problem.upper[i] for i in idx]
    if "tau0" in sub:  # keep the data inside the tabulated range
        k = sub.index("tau0")
        lo[k] = max(lo[k], SCREEN_GRID[0] - lr.min() + math.log(ss))
        hi[k] = min(hi[k], SCREEN_GRID[-1] - lr.max() + math.log(ss))
        if not lo[k] < hi[k]:
            return math.inf, x.tolist()

    def res(p):
        v = dict(vals)
        for n, q in zip(sub, p):
            v[n] = math.exp(q) if PARAMETERS[n][0] == "log" else q
        lx = lr + math.log(v["tau0"] / ss)
        m = v["stress_scale"] * np.exp(cs(lx)) + v["eta_s"] * rates
        return np.log(np.maximum(m, 1e-300)) - ls

    if idx:
        p0 = np.clip(x[idx], lo, hi)
        sol = least_squares(res, p0, bounds=(lo, hi), x_scale="jac", max_nfev=200)
        x[idx] = sol.x
        cost = float(sol.cost)
    else:
        r = res([])
        cost = float(0.5 * r @ r)
    return (cost if math.isfinite(cost) else math.inf), x.tolist()


def run_many(fn, args, executor=None, progress=None, label=None):
    """Map `fn(*a)` over `args`, in order, through `executor` if given."""
    results = [None] * len(args)
    if executor is None:
        for i, a in enumerate(args):
            results[i] = fn(*a)
            if progress and label:
                progress(label(i, results[i]))
        return results
    futures = {executor.submit(fn, *a): i for i, a in enumerate(args)}
    from concurrent.futures import as_completed

    for fut in as_completed(futures):
        i = futures[fut]
        results[i] = fut.result()
        if progress and label:
            progress(label(i, results[i]))
    return results


def distinct_starts(screened, starts: int) -> list[list[float]]:
    """The best `starts` screened candidates that differ by more than 0.05."""
    order = sorted(range(len(screened)), key=lambda i: (screened[i][0], i))
    chosen = []
    for i in order:
        if not np.isfinite(screened[i][0]):
            continue
        xi = np.asarray(screened[i][1])
        if all(np.max(np.abs(xi - np.asarray(c))) > 0.05 for c in chosen):
            chosen.append(xi.tolist())
        if len(chosen) == starts:
            break
    if not chosen:
        raise RuntimeError(
            "no starting point gave a finite model curve; check the data and bounds"
        )
    return chosen


def multistart(problem: Problem, chosen, options: FitOptions, label: str = ""):
    """Polish the `chosen` starts; return (x, polished, best).

    With several starts the polish is staged: every start takes a few steps
    (:data:`SHORT_POLISH` evaluations), and only the best of them is polished to
    convergence (reported as a further start); the starts that lead elsewhere
    are seen after a few steps without paying for their convergence.
    """
    n_res = problem.n_residuals
    ftol = options.ftol or statistical_ftol(n_res, len(problem.names))

    total = len(chosen)

    def line(i, res):
        rms = math.sqrt(2 * res["cost"] / n_res)
        shown = ", ".join(
            f"{n}={v:.4g}"
            for n, v in problem.natural(res["x"]).items()
            if n in problem.names
        )
        return (
            f"{label}start {i + 1}/{total}: rms log residual {rms:.4g} "
            f"({shown}) in {res['seconds']:.1f} s"
        )

    nfev = 60 if len(chosen) == 1 else SHORT_POLISH
    polished = run_many(
        polish,
        [(problem, c, nfev, ftol) for c in chosen],
        options.executor,
        options.progress,
        line,
    )
    best = min(range(len(polished)), key=lambda i: (polished[i]["cost"], i))
    if len(chosen) > 1 and polished[best]["status"] == 0:  # stopped by the budget
        final = polish(problem, polished[best]["x"], 60, ftol)
        final["x0"] = polished[best]["x0"]
        final["seconds"] += polished[best]["seconds"]
        final["nfev"] += polished[best]["nfev"]
        final["njev"] += polished[best]["njev"]
        options.say(f"{label}polished the best start to convergence: "
                    f"{line(best, final)[len(label):]}")  # fmt: skip
        polished[best] = final
    return np.asarray(polished[best]["x"]), polished, best
