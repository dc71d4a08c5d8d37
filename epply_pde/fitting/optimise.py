"""The search: multi-start polish by bounded least squares, the defect correction
to the check accuracy, and the executors they run on.

The best ``starts`` distinct screened candidates (:mod:`.start`) are polished by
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

import numpy as np

from .options import FitOptions, statistical_ftol
from .problem import Problem

__all__ = ["multistart", "polish", "refine", "refine_to_check"]

#: what a model evaluation may raise where it cannot be computed
UNCOMPUTABLE = (ArithmeticError, ValueError, RuntimeError)
#: the residual of every point at such a parameter point
FAILED_RESIDUAL = 1e3
#: evaluations of each start before the best is polished to convergence
SHORT_POLISH = 4
#: the differenced Jacobian columns are computed afresh at every this many points
BROYDEN_REFRESH = 3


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
    than at `x0` (else `x0` is returned). Two check evaluations in all, at full
    accuracy (``exact``); the check's residual blocks at the point returned are
    in ``"parts"``, for the caller's final check."""
    t0 = time.perf_counter()
    x0 = np.clip(np.asarray(x0, float), check.lower, check.upper)
    p0 = check.parts(x0, exact=True)
    r0 = check.stack(p0)
    defect = r0 - fast.residuals(x0)
    corrected = dataclasses.replace(fast, offset=defect)
    sol = polish(corrected, x0, max_nfev=max_nfev, ftol=ftol)
    x1 = np.asarray(sol["x"], float)
    p1 = check.parts(x1, exact=True)
    r1 = check.stack(p1)
    cost0, cost1 = float(0.5 * r0 @ r0), float(0.5 * r1 @ r1)
    better = cost1 < cost0
    return {
        "parts": p1 if better else p0,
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
        (x, polished with the refinement appended, its index, the note, the
        check's residual blocks at x)
    """
    from .readings import accuracy_name

    fast_name = accuracy_name(opts.accuracy)
    check_name = accuracy_name(opts.check_accuracy)
    ref = refine(check, fast, x, max_nfev=opts.refine_evaluations,
                 ftol=opts.ftol or 1e-3)  # fmt: skip
    ref["accuracy"] = check_name
    parts = ref.pop("parts")
    polished = [*polished, ref]
    rms = math.sqrt(2 * ref["cost"] / check.total_weight)
    opts.say(
        f"refined to accuracy {check_name!r} by a defect correction: rms log "
        f"residual {rms:.4g} at {check_name!r} in {seconds(ref['seconds'])}"
    )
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
    return np.asarray(ref["x"], float), polished, len(polished) - 1, note, parts


def _least_squares(problem: Problem, x0, max_nfev, ftol, refresh):
    """scipy's bounded trust-region least squares with the Jacobian of
    :func:`polish` (fresh differences every `refresh` accepted points)."""
    from scipy.optimize import least_squares

    last = {}  # least_squares asks for the Jacobian where it just evaluated
    fd = problem.differenced
    memory = {"calls": 0}

    def fun(x):
        last.clear()
        try:
            parts = problem.parts(x)
        except UNCOMPUTABLE as err:
            # a point where the model cannot be computed (an engine failure in
            # a corner of the box) costs more than any other: the step is refused
            # and the trust region shrinks
            problem.failures.append(f"{type(err).__name__}: {err}")
            return np.full(problem.n_residuals, FAILED_RESIDUAL)
        last[x.tobytes()] = parts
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


def multistart(problem: Problem, chosen, options: FitOptions, label: str = ""):
    """Polish the `chosen` starts; return (x, polished, best).

    With several starts the polish is staged: every start takes a few steps
    (:data:`SHORT_POLISH` evaluations), and only the best of them is polished to
    convergence (reported as a further start); the starts that lead elsewhere
    are seen after a few steps without paying for their convergence.
    """
    from .readings import accuracy_name

    ftol = options.ftol or statistical_ftol(problem.n_residuals, len(problem.names))
    total = len(chosen)
    nfev = 60 if len(chosen) == 1 else SHORT_POLISH
    stage = "polished" if nfev == 60 else f"{SHORT_POLISH} evaluations"
    where = accuracy_name(problem.accuracy)

    def line(i, res):
        rms = math.sqrt(2 * res["cost"] / problem.total_weight)
        shown = ", ".join(
            f"{n}={v:.4g}"
            for n, v in problem.natural(res["x"]).items()
            if n in problem.names
        )
        return (
            f"{label}start {i + 1}/{total} ({stage}): rms log residual {rms:.4g} "
            f"at {where!r} ({shown}) in {seconds(res['seconds'])}"
        )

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
        stage = "polished to convergence"
        options.say(f"{label}the best {line(best, final)[len(label) :]}")
        polished[best] = final
    return np.asarray(polished[best]["x"]), polished, best


def seconds(t: float) -> str:
    """A duration at a resolution that shows it (0.042 s, 1.3 s, 75 s)."""
    if t < 1:
        return f"{t:.2g} s" if t >= 0.001 else f"{1e3 * t:.2g} ms"
    return f"{t:.2g} s" if t < 10 else f"{t:.0f} s"
