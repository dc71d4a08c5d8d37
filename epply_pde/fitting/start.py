"""Starting points: one set of seeded candidates for any curves, and the screen
that ranks them with the cheap scales profiled out.

The base candidate reads the scales off the data: with a flow curve its
Herschel-Bulkley fit (nu = 1/n - 1, tau0 = 1/rate_scale, S = sigma_y/0.4 [Owens
2025, end matter], eps = 1e-5: a yield-stress plateau below the data); otherwise
the first curve's modulus (S = G s) and eps = 0.01 with tau0 where the terminal
time tau0/eps is a tenth of the longest time measured. The random candidates
around it draw the shape over what the data can show: with a flow curve l0 in
[0.15, 1.5], eps in [1e-6, 0.1] (a plateau below the data to a bend inside it)
and nu within x/÷ 1.5 of HB's; otherwise l0 in [0.2, 1.5] and eps in [1e-4, 0.3]
(a terminal time inside or near the window, relative to tau0) with nu within
x/÷ 4.5 of 2 (only the spread of yield rates shows it); the other well shapes
over their useful range; and scales consistent with the first curve
(:meth:`~.curves.Curve.random_scales`; with a flow curve tau0 follows s, which
it sees as tau0/s).

The screen profiles what is cheap before it ranks: with a flow curve tau0, S and
eta_s on the candidate's tabulated flow curve (one table per well shape, shared
by the variants); where S is a pure factor of every curve, ln S as the weighted
mean residual.
"""

from __future__ import annotations

import math

import numpy as np

from .options import NU_DEFAULT
from .parameters import PARAMETERS
from .problem import Problem
from .readings import model_flow_curve

#: the model-rate grid of the flow-curve screen (a spline of ln sigma on it)
SCREEN_GRID = np.linspace(math.log(1e-7), math.log(1e5), 25)
SHAPES = ("nu", "eps", "tau", "width", "l0")


def base_guess(curves, hb=None) -> dict[str, float]:
    """The candidate read off the data (see the module)."""
    guess = {"nu": NU_DEFAULT, "l0": 0.65, "eps": 0.01, "tau": 1.0, "width": 0.05,
             "eta_s": 0.0, "strain_scale": 1.0}  # fmt: skip
    others = [c for c in curves if c.label != "flow_curve"]
    # an aged sample's waiting time: ten times the longest time measured
    guess["t_wait"] = 10 * max(c.span()[1] for c in curves)
    if hb is not None:
        guess["nu"] = float(np.clip(1.0 / hb.n - 1.0, 0.15, 5.0))
        flow = next(c for c in curves if c.label == "flow_curve")
        # without a yield stress (a Newtonian or power-law curve) HB is k rate^n:
        # the scales are then the data's own, at their geometric middle
        plateau = hb.sigma_y > 1e-3 * float(np.min(flow.stress))
        rate = hb.rate_scale if plateau else 0.0
        if not (math.isfinite(rate) and rate > 0):
            rate = float(np.exp(np.mean(np.log(flow.rates))))
        guess["tau0"] = 1.0 / rate
        sigma = hb.sigma_y if plateau else float(np.min(flow.stress))
        guess["stress_scale"] = sigma / 0.4
        guess["eps"] = 1e-5 if not others else guess["eps"]
    if others:
        first = others[0]
        if hb is None:
            guess["stress_scale"] = first.modulus_guess()
            guess["tau0"] = 0.1 * first.span()[1] * guess["eps"]
    return guess


def candidates(curves, guess, fixed, count, rng, strain_free) -> list[dict]:
    """The base `guess` and `count - 1` seeded random candidates around it
    (natural values; the `fixed` ones held; a waiting time drawn only where a
    curve fits one, so that the other draws stay the same)."""
    aged = any("t_wait" in c.takes for c in curves)
    others = [c for c in curves if c.label != "flow_curve"]
    flow = any(c.label == "flow_curve" for c in curves)
    out = [{**guess, **fixed}]
    l0, eps, nu = (
        ((0.15, 1.5), (1e-6, 0.1), 0.4) if flow else ((0.2, 1.5), (1e-4, 0.3), 1.5)
    )
    for _ in range(count - 1):
        c = dict(guess)
        c["nu"] = guess["nu"] * math.exp(rng.uniform(-nu, nu))
        c["l0"] = _log_uniform(rng, *l0)
        c["eps"] = _log_uniform(rng, *eps)
        c["tau"] = _log_uniform(rng, 0.1, 10)
        c["width"] = _log_uniform(rng, 0.01, 0.3)
        if "t_wait" not in fixed and aged:  # drawn only where it is fitted
            c["t_wait"] = guess["t_wait"] * _log_uniform(rng, 0.01, 100)
        if strain_free:
            c["strain_scale"] = _log_uniform(rng, 0.01, 1.0)
        if flow:  # the flow curve sees tau0/s and S
            c["tau0"] = guess["tau0"] * c["strain_scale"]
        elif others:
            others[0].random_scales(c, guess["stress_scale"], rng)
        c.update(fixed)
        out.append(c)
    return out


def _log_uniform(rng, a, b) -> float:
    return math.exp(rng.uniform(math.log(a), math.log(b)))


def screen_size(curves, options) -> int:
    """12 with a flow curve, 8 for a conditioned probe, 16 for other time-stepped
    curves, 24 for exact ones (unless the options say)."""
    if any(c.label == "flow_curve" for c in curves):
        default = 12
    elif any(c.label == "relaxation" and c.time_stepped for c in curves):
        default = 8
    elif any(c.time_stepped for c in curves):
        default = 16
    else:
        default = 24
    return options.screen_size(default)


# ----------------------------------------------------------------- the screen


def shape_key(vals) -> tuple:
    """The well shape of natural values (what a flow table depends on)."""
    return tuple((k, float(vals[k])) for k in SHAPES if k in vals)


def flow_table(problem: Problem, vals) -> np.ndarray:
    """ln sigma of the candidate's shape on :data:`SCREEN_GRID` (model units)."""
    f = model_flow_curve(problem.model(vals), np.exp(SCREEN_GRID), 1e-5)
    return np.log(np.maximum(f, 1e-300))


def screen(problem: Problem, x, table=None) -> tuple[float, list]:
    """(cost, x) of a candidate after profiling its cheap scales (see the
    module); `table`: its tabulated flow curve, if there is a flow curve."""
    x = np.array(x, float)
    try:
        if table is not None:
            cost, x = _profile_flow(problem, x, table)
            if len(problem.curves) == 1 or not math.isfinite(cost):
                return cost, x.tolist()
        elif _stress_is_a_factor(problem):
            x = _profile_offset(problem, x)
        r = problem.residuals(x)
    except (ValueError, ArithmeticError, RuntimeError) as err:
        return math.inf, [repr(err)]
    cost = float(0.5 * r @ r)
    return (cost if math.isfinite(cost) else math.inf), x.tolist()


def _stress_is_a_factor(problem: Problem) -> bool:
    """Whether ln S only offsets every residual (S free, eta_s held at 0)."""
    if "stress_scale" not in problem.names or "eta_s" in problem.names:
        return False
    if dict(problem.space.fixed).get("eta_s", 0.0) != 0.0:
        return False
    return all(c.stress_factor for c in problem.curves)


def _profile_offset(problem: Problem, x) -> np.ndarray:
    j = problem.names.index("stress_scale")
    r = problem.residuals(x)
    w = np.concatenate([c.point_weights for c in problem.curves])
    shift = float(np.sum(w * r) / np.sum(w * w))
    x[j] = np.clip(x[j] - shift, problem.lower[j], problem.upper[j])
    return x


def _profile_flow(problem: Problem, x, table) -> tuple[float, np.ndarray]:
    """Set tau0, stress_scale and eta_s of `x` to their best values on the
    tabulated flow curve; return (the flow curve's cost, x)."""
    from scipy.interpolate import CubicSpline
    from scipy.optimize import least_squares

    if not np.all(np.isfinite(table)):
        return math.inf, x
    flow = next(c for c in problem.curves if c.label == "flow_curve")
    names, vals = problem.names, problem.natural(x)
    cs = CubicSpline(SCREEN_GRID, table)
    lr, ls = np.log(flow.rates), np.log(flow.stress)
    w = flow.point_weights
    sub = [n for n in ("tau0", "stress_scale", "eta_s") if n in names]
    idx = [names.index(n) for n in sub]
    lo = [problem.lower[i] for i in idx]
    hi = [problem.upper[i] for i in idx]
    ss = vals["strain_scale"]
    if "tau0" in sub:  # keep the data inside the tabulated range
        k = sub.index("tau0")
        lo[k] = max(lo[k], SCREEN_GRID[0] - lr.min() + math.log(ss))
        hi[k] = min(hi[k], SCREEN_GRID[-1] - lr.max() + math.log(ss))
        if not lo[k] < hi[k]:
            return math.inf, x

    def res(p):
        v = dict(vals)
        for n, q in zip(sub, p):
            v[n] = math.exp(q) if PARAMETERS[n][0] == "log" else q
        lx = lr + math.log(v["tau0"] / ss)
        m = v["stress_scale"] * np.exp(cs(lx)) + v["eta_s"] * flow.rates
        return w * (np.log(np.maximum(m, 1e-300)) - ls)

    if not idx:
        r = res([])
        return float(0.5 * r @ r), x
    p0 = np.clip(x[idx], lo, hi)
    sol = least_squares(res, p0, bounds=(lo, hi), x_scale="jac", max_nfev=200)
    x[idx] = sol.x
    cost = float(sol.cost)
    return (cost if math.isfinite(cost) else math.inf), x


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
