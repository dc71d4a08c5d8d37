"""The fit problem: parameters, their transforms and bounds, the residuals and the
Jacobian.

Residuals are :math:`r_i = \\ln m_i - \\ln d_i`; the search runs in transformed
coordinates (logarithms of the positive parameters, :math:`\\nu` and
:math:`\\eta_s` linear). One :class:`Problem` holds everything a start needs and
is picklable, so process executors can take it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from ..model import EPPLY
from ..units import Scaling
from ..wells import check_parameter, well_parameters
from .readings import model_flow_curve, relaxation_prediction

# name: (transform, lower, upper, unit, description); bounds in natural units
PARAMETERS: dict[str, tuple[str, float, float, str, str]] = {
    "nu": ("lin", 0.1, 6.0, "", "power-law incline of the well [Owens 2025, eq. 2]"),
    "eps": ("log", 1e-7, 3.0, "1/model time", "background fluidity"),
    "tau": ("log", 1e-3, 1e3, "model time", "yield time outside the well"),
    "width": ("log", 1e-3, 1.0, "l_y", "edge width of the smoothed well"),
    "l0": ("log", 0.03, 3.0, "l_y", "post-hop width"),
    "tau0": ("log", 1e-9, 1e12, "s", "seconds per model time unit"),
    "stress_scale": ("log", 1e-12, 1e15, "Pa", "pascals per model stress unit"),
    "strain_scale": ("log", 1e-4, 1e2, "", "strain per model strain unit"),
    "eta_s": ("lin", 0.0, math.inf, "Pa s", "solvent viscosity, eta_s*rate added"),
}
MODEL_ORDER = ("nu", "eps", "tau", "width", "l0")
SCALE_ORDER = ("tau0", "stress_scale", "strain_scale", "eta_s")
SCALES = ("tau0", "stress_scale", "strain_scale", "eta_s")


def check_curve(x, y, xname, yname, minimum):
    """Two positive finite 1-D arrays of equal length, at least `minimum` long."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.ndim != 1 or x.shape != y.shape:
        msg = (
            f"{xname} and {yname} must be 1-D arrays of equal length, got shapes "
            f"{x.shape} and {y.shape}"
        )
        raise ValueError(msg)
    if len(x) < minimum:
        msg = (
            f"need at least {minimum} points to fit, got {len(x)}; measure more "
            "points or fix parameters"
        )
        raise ValueError(msg)
    for name, a in ((xname, x), (yname, y)):
        bad = np.nonzero(~np.isfinite(a))[0]
        if bad.size:
            msg = f"{name}[{bad[0]}] = {a[bad[0]]} is not finite; drop the point"
            raise ValueError(msg)
        bad = np.nonzero(a <= 0)[0]
        if bad.size:
            msg = (
                f"{name}[{bad[0]}] = {a[bad[0]]:g} is not positive; a fit in log space "
                "needs positive values: drop the point"
            )
            raise ValueError(msg)
    return x, y


def check_fixed(well, fixed) -> dict[str, float]:
    """The user's fixed parameters, validated (names and values)."""
    shape = well_parameters(well)
    out = {}
    for k, v in (fixed or {}).items():
        if k not in PARAMETERS or (k in MODEL_ORDER and k not in shape and k != "l0"):
            known = ", ".join([*shape, "l0", *SCALE_ORDER])
            msg = f"cannot fix {k!r}: the parameters of this fit are {known}"
            raise ValueError(msg)
        lo = -math.inf if k == "eta_s" else 0.0
        v = check_parameter(k, v, minimum=lo)
        if PARAMETERS[k][0] == "log" and v == 0 and k != "eps":
            msg = f"{k}=0 is out of range; it must be > 0"
            raise ValueError(msg)
        out[k] = float(v)
    return out


def setup(well, free, defaults, bounds, user_fixed):
    """Merge the user's choices; return (names, fixed dict, lower, upper)."""
    fixed = {k: v for k, v in defaults.items() if k not in free}
    fixed.update(check_fixed(well, user_fixed))
    names = tuple(n for n in free if n not in fixed)
    lower, upper = [], []
    for n in names:
        tr, lo, hi = PARAMETERS[n][:3]
        if bounds and n in bounds:
            lo, hi = (float(b) for b in bounds[n])
            if not (lo < hi) or (tr == "log" and lo <= 0):
                msg = (
                    f"bounds[{n!r}] = {bounds[n]!r} must be increasing (and positive "
                    f"for {n})"
                )
                raise ValueError(msg)
        if tr == "log":
            lo, hi = math.log(lo), math.log(hi)
        lower.append(lo)
        upper.append(hi)
    if bounds:
        unknown = [k for k in bounds if k not in names]
        if unknown:
            msg = (
                f"bounds given for {unknown}, which are not free parameters of this "
                f"fit ({', '.join(names)})"
            )
            raise ValueError(msg)
    return names, fixed, tuple(lower), tuple(upper)


def chebyshev_nodes(a: float, b: float, k: int) -> np.ndarray:
    """k Chebyshev-Lobatto points on [a, b], increasing (both ends included)."""
    return 0.5 * (a + b) - 0.5 * (b - a) * np.cos(np.pi * np.arange(k) / (k - 1))


@dataclasses.dataclass(frozen=True)
class Problem:
    """Everything a start needs (picklable, for process executors).

    Args:
        well: the well name
        names: the free parameters, in order
        fixed: (name, value) of the held parameters
        lower, upper: transformed bounds of the free parameters
        flow: (rates [1/s], stress [Pa]) or None
        relax: (times [s], values [Pa]) or None
        kind: "stress" or "modulus" (the relaxation values)
        probe: the relaxation test (ResidualStressProbe in SI units)
        accuracy: of the time-stepped probe (conditioned protocols)
        rtol: of the steady flow curve inside the optimiser
        nodes_per_decade: inside the optimiser the model flow curve is evaluated on
            this many Chebyshev nodes per decade of the data's rates and
            interpolated (0: at every data rate)
        curves: further measured curves (:mod:`.curves`: SAOS, start-up, creep,
            probe readings), each a residual block weighted by its ``weight``
        flow_weight: the weight of the flow block (residuals x sqrt(weight))
        offset: None, or a constant added to the stacked residuals (a defect
            correction: another accuracy's residuals minus these at one point,
            :func:`~epply_pde.fitting.optimise.refine`); the Jacobian is unchanged
    """

    well: str
    names: tuple[str, ...]
    fixed: tuple[tuple[str, float], ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    flow: tuple[np.ndarray, np.ndarray] | None = None
    relax: tuple[np.ndarray, np.ndarray] | None = None
    kind: str = "modulus"
    probe: object | None = None
    accuracy: object = "fast"
    rtol: float = 1e-7
    nodes_per_decade: float = 3.0
    curves: tuple = ()
    flow_weight: float = 1.0
    offset: object = None

    # -- parameters -------------------------------------------------------------
    def natural(self, x) -> dict[str, float]:
        vals = dict(self.fixed)
        for n, v in zip(self.names, x):
            vals[n] = math.exp(v) if PARAMETERS[n][0] == "log" else float(v)
        return vals

    def transformed(self, vals: Mapping[str, float]) -> np.ndarray:
        out = []
        for n in self.names:
            v = float(vals[n])
            out.append(math.log(v) if PARAMETERS[n][0] == "log" else v)
        return np.clip(np.array(out), self.lower, self.upper)

    def model(self, vals) -> EPPLY:
        shape = {k: vals[k] for k in well_parameters(self.well)}
        return EPPLY.from_params(self.well, l0=vals["l0"], **shape)

    @staticmethod
    def scaling(vals) -> Scaling:
        return Scaling(
            tau0=vals["tau0"],
            stress_scale=vals["stress_scale"],
            strain_scale=vals["strain_scale"],
        )

    @property
    def n_residuals(self) -> int:
        n = 0 if self.flow is None else len(self.flow[0])
        n += sum(c.data.size for c in self.curves)
        return n + (0 if self.relax is None else len(self.relax[0]))

    # -- model curves --------------------------------------------------------------
    def flow_log_model(self, vals, exact=False, rates=None):
        """(ln f, d ln f/d ln x) of the model flow curve at `rates` (default: the
        data); exact: at every rate at full accuracy."""
        rates = self.flow[0] if rates is None else np.asarray(rates, float)
        lx = np.log(rates * vals["tau0"] / vals["strain_scale"])
        uniq = np.unique(lx)
        span = (uniq[-1] - uniq[0]) / math.log(10.0)
        k = max(6, int(math.ceil(self.nodes_per_decade * span)) + 1)
        model = self.model(vals)
        if exact or self.nodes_per_decade <= 0 or k >= len(uniq):
            rtol = None if exact else self.rtol  # None: the full accuracy
            lf = np.log(np.maximum(model_flow_curve(model, np.exp(uniq), rtol), 1e-300))
            lf_all = np.interp(lx, uniq, lf)
            if len(uniq) >= 4:
                from scipy.interpolate import CubicSpline

                slope = CubicSpline(uniq, lf)(lx, 1)
            else:
                slope = np.interp(lx, uniq, np.gradient(lf, uniq))
            return lf_all, slope
        nodes = chebyshev_nodes(uniq[0], uniq[-1], k)
        lf = np.log(
            np.maximum(model_flow_curve(model, np.exp(nodes), self.rtol), 1e-300)
        )
        cheb = np.polynomial.Chebyshev.fit(nodes, lf, k - 1, domain=[uniq[0], uniq[-1]])
        return cheb(lx), cheb.deriv()(lx)

    def relax_model(self, vals, times=None, accuracy=None):
        """The model relaxation values [Pa] at `times` [s] (default: the data)."""
        t = self.relax[0] if times is None else np.asarray(times, float)
        return relaxation_prediction(
            self.model(vals),
            self.probe,
            t,
            kind=self.kind,
            scaling=self.scaling(vals),
            accuracy=self.accuracy if accuracy is None else accuracy,
        )

    # -- residuals and Jacobian -------------------------------------------------------
    def flow_parts(self, vals, exact=False):
        lf, slope = self.flow_log_model(vals, exact)
        rates, stress = self.flow
        sf = vals["stress_scale"] * np.exp(lf)
        m = sf + vals["eta_s"] * rates
        return np.log(m) - np.log(stress), sf, m, slope

    def curve_residuals(self, curve, vals, accuracy=None):
        """ln(model) - ln(data) of one of :attr:`curves` (unweighted)."""
        acc = self.accuracy if accuracy is None else accuracy
        return curve.residuals(self.model(vals), self.scaling(vals),
                               vals["eta_s"], acc)  # fmt: skip

    def curve_columns(self, curve, vals, accuracy=None) -> dict:
        """The Jacobian columns one of :attr:`curves` gives exactly (unweighted;
        ``Curve.exact_columns``)."""
        acc = self.accuracy if accuracy is None else accuracy
        return curve.exact_columns(self.model(vals), self.scaling(vals),
                                   vals["eta_s"], acc)  # fmt: skip

    def relax_residuals(self, vals):
        pred = self.relax_model(vals)
        floor = 1e-12 * np.max(np.abs(self.relax[1]))
        return np.log(np.maximum(pred, floor)) - np.log(self.relax[1])

    def parts(self, x, exact=False) -> dict:
        """The residual blocks at `x` (reused by :meth:`jacobian`)."""
        vals = self.natural(x)
        out = {}
        if self.flow is not None:
            out["flow"] = self.flow_parts(vals, exact)
        if self.relax is not None:
            out["relax"] = self.relax_residuals(vals)
        if self.curves:
            out["curves"] = tuple(self.curve_residuals(c, vals) for c in self.curves)
        return out

    def stack(self, parts) -> np.ndarray:
        blocks = []
        if "flow" in parts:
            blocks.append(math.sqrt(self.flow_weight) * parts["flow"][0])
        if "relax" in parts:
            blocks.append(parts["relax"])
        for c, r in zip(self.curves, parts.get("curves", ())):
            blocks.append(math.sqrt(c.weight) * r)
        out = np.concatenate(blocks)
        return out if self.offset is None else out + self.offset

    def residuals(self, x, exact=False) -> np.ndarray:
        return self.stack(self.parts(x, exact))

    @property
    def fd_step(self) -> float:
        """The difference step in transformed coordinates."""
        # the conditioned probe runs on a grid that changes with the parameters:
        # a wide step keeps the difference quotient above that jitter
        conditioned = self.probe is not None and self.probe.rate != 0
        if self.relax is not None and conditioned:
            return 2e-2
        # a flow curve accurate to rtol: the step that balances its error and the
        # truncation error of a forward difference, 2 sqrt(rtol)
        return float(np.clip(2.0 * math.sqrt(self.rtol), 1e-4, 1e-2))

    @property
    def differenced(self) -> np.ndarray:
        """Which Jacobian columns are finite differences (in any block): the shape
        parameters; for a relaxation also the scales, except a lone stress_scale
        (a pure offset) and eta_s (no stress at zero rate)."""
        out = np.zeros(len(self.names), bool)
        for j, n in enumerate(self.names):
            if self.flow is not None and n not in SCALES:
                out[j] = True
            if self.relax is not None and n != "eta_s":
                alone = n == "stress_scale" and "strain_scale" not in self.names
                out[j] |= not alone
            out[j] |= any(
                (n in c.sees or n not in SCALES) and n not in c.exact
                for c in self.curves
            )
        return out

    def jacobian(self, x, exact=False, central=False, parts=None, skip=None):
        """d r / d x: analytic for the flow-curve scales and a curve's
        ``exact`` columns, differences otherwise (`parts`: the blocks at `x` if
        already computed; `skip`: columns not to difference, left zero)."""
        x = np.asarray(x, float)
        if parts is None:
            parts = self.parts(x, exact)
        blocks = []
        h = self.fd_step

        def shifted(j, d):
            xs = x.copy()
            xs[j] += d
            return xs

        if self.flow is not None:
            r, sf, m, slope = parts["flow"]
            rates = self.flow[0]
            J = np.zeros((len(r), len(x)))
            for j, n in enumerate(self.names):
                if n == "stress_scale":
                    J[:, j] = sf / m
                elif n == "tau0":
                    J[:, j] = sf * slope / m
                elif n == "strain_scale":
                    J[:, j] = -sf * slope / m
                elif n == "eta_s":
                    J[:, j] = rates / m
                elif skip is not None and skip[j]:
                    continue
                else:
                    up = self.flow_parts(self.natural(shifted(j, h)), exact)[0]
                    if central:
                        down = self.flow_parts(self.natural(shifted(j, -h)), exact)[0]
                        J[:, j] = (up - down) / (2 * h)
                    else:
                        J[:, j] = (up - r) / h
            blocks.append(math.sqrt(self.flow_weight) * J)
        if self.relax is not None:
            r = parts["relax"]
            J = np.zeros((len(r), len(x)))
            for j, n in enumerate(self.names):
                if n == "eta_s":
                    continue
                if n == "stress_scale" and "strain_scale" not in self.names:
                    J[:, j] = 1.0  # ln(S m) - ln d
                    continue
                if skip is not None and skip[j]:
                    continue
                up = self.relax_residuals(self.natural(shifted(j, h)))
                if central:
                    down = self.relax_residuals(self.natural(shifted(j, -h)))
                    J[:, j] = (up - down) / (2 * h)
                else:
                    J[:, j] = (up - r) / h
            blocks.append(J)
        for k, c in enumerate(self.curves):
            r = parts["curves"][k]
            J = np.zeros((len(r), len(x)))
            hc = c.fd_step
            exact = self.curve_columns(c, self.natural(x)) if c.exact else {}
            for j, n in enumerate(self.names):
                if n in exact:
                    J[:, j] = exact[n]
                    continue
                if (n in SCALES and n not in c.sees) or (skip is not None and skip[j]):
                    continue
                up = self.curve_residuals(c, self.natural(shifted(j, hc)))
                if central:
                    down = self.curve_residuals(c, self.natural(shifted(j, -hc)))
                    J[:, j] = (up - down) / (2 * hc)
                else:
                    J[:, j] = (up - r) / hc
            blocks.append(math.sqrt(c.weight) * J)
        return np.vstack(blocks)
