r"""The measured curves a fit can take, alone or jointly, and what each determines.

Each curve is a frozen dataclass in SI units with its model prediction in physical
units, through the fit's :class:`~epply_pde.units.Scaling` (``S = stress_scale``
[Pa], ``s = strain_scale``, ``tau0`` [s]; the model modulus is 1, so the physical
modulus is :math:`G = S/s`) and, where it adds in closed form, the solvent term
:math:`\eta_s\dot\gamma`. The residuals are :math:`\ln m_i - \ln d_i` (of
:math:`|m|, |d|` for a curve of one negative sign; asinh for a reading through
zero). Every kind of data is one of these, and the one fit pipeline
(:func:`~epply_pde.fitting.fit`) takes any list of them.

What each curve predicts, and what it determines:

* :class:`FlowCurve`: :math:`S\sigma_{ss}(\dot\gamma\tau_0/s) + \eta_s\dot\gamma`;
  S, tau0/s, nu, l0 (via sigma_y = S sigma_y(l0)), eps if the low-rate bend is in
  the data; not s alone.
* :class:`SAOSCurve`: :math:`(S/s)\,G^*(\omega\tau_0) + i\eta_s\omega` of the rest
  state or of the state after a stated prior; from rest G = S/s, the in-well
  lifetime tau0/eps, l0 (the spread of rates over :math:`P_{rest}\propto P_0/r`),
  weakly nu; not S and s apart, so not sigma_y.
* :class:`StartUpCurve`: :math:`S\sigma(t/\tau_0)` at the model rate
  :math:`\dot\gamma\tau_0/s`, :math:`+\eta_s\dot\gamma`; G = S/s (the elastic
  slope) and l0 (the overshoot); at one rate S, s and tau0 slide along one valley
  (rho ~ -1), which a flow curve removes; nu and eps weakly.
* :class:`CreepCurve`: :math:`s\gamma(t/\tau_0)` at the model stress
  :math:`\sigma/S`; G = S/s (the elastic jump) and, above the yield stress, S, s,
  tau0, l0 and eps (the delayed yielding and the flow); no solvent term.
* :class:`RelaxationCurve`: a reading after a stated
  :class:`~epply_pde.protocols.ResidualStressProbe`: G = S/s, tau0/eps and l0;
  with a known step (a stress reading, or after a conditioning) S and s apart.

SAOS of the rest state is its linear response: the rest density
:math:`P_{rest}\propto P_0/r` and the survivor transform
:math:`G^*(\omega) = G\int P_{rest}\,[i\omega/(r+i\omega) - x r'\,i\omega/
(r+i\omega)^2]\,dx` (``response.saos``); a strain is only ever :math:`\gamma/s`
times the modulus there, so :math:`S` and :math:`s` enter only as :math:`S/s`, and
``strain_scale`` is held at 1 unless another curve sees it.

Binning (:meth:`Curve.binned`): a curve denser than ``points_per_decade`` in its
independent variable is fitted on log-spaced bins, each the geometric mean of its
rows (the arithmetic mean of a reading through zero) and weighted by the number of
rows it holds, so that the weighted sum of squares is the rows' own to within
their scatter inside a bin; the reported rms uses every row (``Curve.raw``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .readings import (
    aged_saos,
    creep_log_slope,
    creep_reading,
    model_flow_curve,
    prior_in_model_units,
    relaxation_prediction,
    saos_reading,
    startup_reading,
)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable
    from typing import Any

    from numpy.typing import ArrayLike

    from ..accuracy import Accuracy
    from ..cache import ResultCache
    from ..datafiles.read import DataRecord
    from ..model import EPPLY
    from ..protocols import Protocol, ResidualStressProbe
    from ..protocols.steps import Step
    from ..units import Scaling
    from .problem import Evaluation

__all__ = [
    "CreepCurve",
    "Curve",
    "FlowCurve",
    "RelaxationCurve",
    "SAOSCurve",
    "StartUpCurve",
    "curve_from",
]

#: the difference step of a time-stepped curve (its grid moves with the
#: parameters: a wide step keeps the difference quotient above that jitter)
STEPPED_FD = 2e-2
#: the difference step of an exact (quadrature) curve
EXACT_FD = 1e-4
#: rows a curve's reported prediction is computed at directly (beyond: binned
#: densely and interpolated, :meth:`Curve.predict_rows`)
DIRECT_ROWS = 1000
DENSE_PER_DECADE = 200
#: a reading through zero is fitted on asinh(value / floor), with the floor this
#: fraction of its largest |value| (see :class:`RelaxationCurve`)
SIGNED_FLOOR = 0.01


# ------------------------------------------------------------------ validation


def check_curve(x: ArrayLike, y: ArrayLike, xname: str, yname: str, minimum: int):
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


def _weight(w) -> float:
    w = float(w)
    if not (math.isfinite(w) and w > 0):
        msg = f"weight={w!r} must be a positive number (1: the curve counts as is)"
        raise ValueError(msg)
    return w


def _times(t, y, tname, yname, minimum=4, signed=False):
    """Times > 0, strictly increasing, and values of one sign (returned as sign:
    +1 or -1); with `signed`, values through zero too (sign 0)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    through_zero = y.size and not (np.all(y > 0) or np.all(y < 0))
    if signed and through_zero and np.all(np.isfinite(y)):
        if y.shape != t.shape:
            msg = (
                f"{tname} and {yname} must be 1-D arrays of equal length, got shapes "
                f"{t.shape} and {y.shape}"
            )
            raise ValueError(msg)
        t, _ = check_curve(t, np.ones_like(t), tname, yname, minimum)
        if not np.any(y):
            raise ValueError(f"{yname} are all 0: there is nothing to fit")
        sign, ay = 0.0, y
    else:
        sign = -1.0 if y.size and np.all(y < 0) else 1.0
        t, ay = check_curve(t, sign * y, tname, yname, minimum)
        ay = sign * ay
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        msg = (
            f"{tname}[{i}] = {t[i]:g} is not after {tname}[{i - 1}] = {t[i - 1]:g}; "
            "times must increase strictly"
        )
        raise ValueError(msg)
    return t, ay, sign


def _set(curve, **fields) -> None:
    for name, value in fields.items():
        object.__setattr__(curve, name, value)


# ------------------------------------------------------------------ the base


class Curve:
    """What every curve offers the fit (see the module table); every kind is a
    frozen dataclass (so :func:`dataclasses.replace` takes it).

    Attributes:
        label: the kind ("flow_curve", "saos", "startup", "creep", "relaxation")
        time_stepped: whether its prediction time-steps the engine
        sees: the scales it depends on (stress_scale, tau0, strain_scale, eta_s)
        exact: the parameters whose Jacobian columns :meth:`exact_columns` gives
        takes_solvent: whether a solvent term eta_s*rate enters what it measures
        counts: the rows each point stands for (None: one each; see :meth:`binned`)
        raw: the unbinned curve (itself unless binned)
    """

    label = "curve"
    time_stepped = False
    sees: tuple[str, ...] = ("stress_scale", "tau0")
    exact: tuple[str, ...] = ()
    takes_solvent = True
    sign = 1.0
    floor: float | None = None
    counts: np.ndarray | None = None
    weight: float  # every kind's dataclass field
    #: (line, reason) of the rows of its data file the fit cannot use
    dropped: tuple = ()
    #: the arrays binned together: (independent variable, measured arrays...)
    binned_fields: tuple[str, ...] = ()

    @property
    def raw(self) -> Curve:
        """The unbinned curve (itself unless binned)."""
        return self.__dict__.get("_raw", self)

    @property
    def x(self) -> np.ndarray:
        """The independent variable (rates, frequencies or times)."""
        return getattr(self, self.binned_fields[0])

    @property
    def data(self) -> np.ndarray:  # pragma: no cover - every curve overrides
        """The measured values the residuals compare with, flat (SI units)."""
        raise NotImplementedError

    @property
    def rows(self) -> int:
        """The measured rows this curve stands for."""
        return int(self.raw.x.size)

    @property
    def fd_step(self) -> float:
        """The step of the difference quotients in the fit's transformed coordinates."""
        return STEPPED_FD if self.time_stepped else EXACT_FD

    def predict(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The model's prediction of :attr:`data` (SI units) for `model` through
        `scaling`, with the solvent viscosity `eta_s` [Pa s] where it adds."""
        raise NotImplementedError  # pragma: no cover

    def exact_columns(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ) -> dict:
        """{name: d residuals/d x_name} for the names in :attr:`exact`, in the
        fit's transformed coordinates, without a further run."""
        return {}

    def residuals(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ) -> np.ndarray:
        """ln(model) - ln(data) at every point (asinh for a reading through 0)."""
        pred = self.predict(model, scaling, eta_s, accuracy, cache)
        return self.residuals_of(pred)

    def residuals_of(self, pred: np.ndarray) -> np.ndarray:
        """The residuals of a prediction `pred` of :attr:`data`."""
        if self.sign == 0:  # through zero: asinh, the log residual far from 0
            c = self.floor
            return np.arcsinh(pred / c) - np.arcsinh(self.data / c)
        d = self.sign * self.data
        floor = 1e-12 * float(np.max(d))
        return np.log(np.maximum(self.sign * pred, floor)) - np.log(d)

    def predict_rows(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The prediction at every row of :attr:`raw`: directly up to
        :data:`DIRECT_ROWS` rows; beyond, on the rows binned at
        :data:`DENSE_PER_DECADE` per decade and interpolated by a cubic spline in
        ln x (of ln|m|; of m itself through zero), an interpolation error far
        below any measurement's for the smooth model curves."""
        raw = self.raw
        if raw.x.size <= DIRECT_ROWS:
            return raw.predict(model, scaling, eta_s, accuracy, cache)
        from scipy.interpolate import CubicSpline

        dense = raw.binned(DENSE_PER_DECADE)
        m = dense.predict(model, scaling, eta_s, accuracy, cache)
        n, lx = dense.x.size, np.log(dense.x)
        out = []
        for k in range(m.size // n):
            part = m[k * n : (k + 1) * n]
            if self.sign == 0:
                out.append(CubicSpline(lx, part)(np.log(raw.x)))
            else:
                s = np.sign(part[0]) or 1.0
                spline = CubicSpline(lx, np.log(np.maximum(s * part, 1e-300)))
                out.append(s * np.exp(spline(np.log(raw.x))))
        return np.concatenate(out)

    def prediction_of(self, r: ArrayLike) -> np.ndarray:
        """The prediction whose residuals are `r` (the inverse of
        :meth:`residuals_of`)."""
        if self.sign == 0:
            c = self.floor
            return c * np.sinh(np.asarray(r) + np.arcsinh(self.data / c))
        return self.data * np.exp(r)

    def evaluate(self, vals: dict, ctx: Evaluation) -> tuple[np.ndarray, dict]:
        """(residuals, exact Jacobian columns) at natural values `vals`, under
        the evaluation settings `ctx` (:class:`~.problem.Evaluation`)."""
        c = self.bound_to(vals)
        model, scaling, eta = ctx.material(vals)
        r = c.residuals(model, scaling, eta, ctx.accuracy, ctx.cache)
        if not c.exact:
            return r, {}
        return r, c.exact_columns(model, scaling, eta, ctx.accuracy, ctx.cache)

    #: the fit parameters the curve itself takes (beyond the model and scales)
    takes: tuple[str, ...] = ()

    def bound_to(self, vals: dict) -> Curve:
        """The curve with the fit parameters it takes (:attr:`takes`, such as a
        fitted waiting time) set to their values in `vals`; itself if none."""
        return self

    def with_fields(self, **changes) -> Curve:
        """A copy with fields changed, its bins, rows and dropped rows kept (the
        unbinned curve changed alike)."""
        out = dataclasses.replace(self, **changes)  # type: ignore[type-var]
        raw = self.raw
        if raw is not self:
            _set(out, counts=self.counts, _raw=dataclasses.replace(raw, **changes))  # type: ignore[type-var]
        _set(out, dropped=self.dropped)
        return out

    @property
    def point_weights(self) -> np.ndarray:
        """sqrt(weight x rows) of each residual (SAOS: G' and G'' alike)."""
        n = np.ones(self.x.size) if self.counts is None else self.counts
        reps = self.data.size // self.x.size
        return np.sqrt(self.weight * np.tile(n, reps))

    def binned(self, points_per_decade: float | None) -> Curve:
        """This curve on log-spaced bins of about `points_per_decade` per decade of
        :attr:`x`, if it is denser than that (else itself): each bin's point is
        the geometric mean of its rows (arithmetic for values through zero), and
        :attr:`counts` holds how many rows it stands for."""
        groups = log_bins(self.x, points_per_decade)
        if groups is None:
            return self
        arrays = {}
        for name in self.binned_fields:
            a = getattr(self, name)
            if a is None:
                continue
            signed = name != self.binned_fields[0] and self.sign == 0
            arrays[name] = np.array([_mean(a[g], signed) for g in groups])
        out = dataclasses.replace(self, **arrays)  # type: ignore[type-var]
        _set(out, counts=np.array([len(g) for g in groups], float), _raw=self)
        return out

    def binning(self) -> dict | None:
        """How the curve was binned, for the JSON (None: not binned)."""
        if self.counts is None:
            return None
        return {
            "rows": self.rows,
            "bins": int(self.x.size),
            "method": "log-spaced bins of the independent variable; each point the "
            "geometric mean of its rows (arithmetic for values through zero), "
            "weighted by the rows it holds",
            "largest_bin": int(self.counts.max()),
        }

    # -- what the starting guesses read off the curve -------------------------
    def span(self) -> tuple[float, float]:
        """(shortest, longest) time [s] the curve covers."""
        return float(self.x[0]), float(self.x[-1])

    def modulus_guess(self) -> float | None:
        """A modulus S/s [Pa] read off the data, if it shows one."""
        return None

    @property
    def separates_strain(self) -> bool:
        """Whether the curve sees S and s apart (not only S/s)."""
        return False

    @property
    def stress_factor(self) -> bool:
        """Whether S is a pure factor of the prediction (with eta_s = 0)."""
        return "stress_scale" in self.exact

    def random_scales(self, c: dict, modulus: float, rng: np.random.Generator) -> None:
        """Set random scales of a candidate `c` consistent with the curve: the
        modulus it shows, tau0 log-uniform over its span (scaled by a decade)."""
        c["stress_scale"] = modulus * c["strain_scale"]
        t_lo, t_hi = self.span()
        c["tau0"] = math.exp(rng.uniform(math.log(t_lo / 30), math.log(t_hi * 3)))

    # -- reporting --------------------------------------------------------------
    def reference_data(self) -> tuple[str, dict]:
        """(kind, arrays) for the field's closed-form models (:mod:`.reference`)."""
        raise NotImplementedError  # pragma: no cover

    def what(self) -> str:
        """One note: what the curve determines."""
        return "determines G = S/s"

    def describe(self) -> dict:
        """The curve for the fit's JSON: its kind, points, weight (and bins)."""
        out = {"curve": self.label, "points": int(self.data.size),
               "weight": self.weight}  # fmt: skip
        if self.counts is not None:
            out["binned"] = self.binning()
        return out


def log_bins(x: ArrayLike, points_per_decade: float | None) -> list[np.ndarray] | None:
    """Index groups of log-spaced bins of `x` (> 0) at `points_per_decade`, the
    empty ones left out; None if `x` is no denser than that."""
    if points_per_decade is None:
        return None
    lx = np.log10(np.asarray(x, float))
    lo, hi = float(lx.min()), float(lx.max())
    n = max(1, int(math.ceil((hi - lo) * points_per_decade)))
    if lx.size <= n + 1:
        return None
    which = np.minimum(((lx - lo) / max(hi - lo, 1e-300) * n).astype(int), n - 1)
    order = np.argsort(which, kind="stable")
    cuts = np.nonzero(np.diff(which[order]))[0] + 1
    return [np.sort(g) for g in np.split(order, cuts)]


def _mean(a, signed: bool) -> float:
    if signed:
        return float(np.mean(a))
    s = -1.0 if a[0] < 0 else 1.0
    return s * float(np.exp(np.mean(np.log(s * a))))


# ----------------------------------------------------------------- the kinds


@dataclasses.dataclass(frozen=True)
class FlowCurve(Curve):
    """A steady flow curve: rates [1/s], stress [Pa].

    Inside the optimiser the model curve is evaluated on Chebyshev nodes
    (``nodes_per_decade``) and interpolated, at the optimiser's rtol; its scale
    columns are analytic (d ln m / d ln S = S sigma/m, d ln m / d ln tau0 = S
    sigma' x/m, ...)."""

    rates: np.ndarray
    stress: np.ndarray
    weight: float = 1.0
    label = "flow_curve"
    sees = ("stress_scale", "tau0", "strain_scale", "eta_s")
    exact = ("stress_scale", "tau0", "strain_scale", "eta_s")
    binned_fields = ("rates", "stress")

    def __post_init__(self):
        g, s = check_curve(self.rates, self.stress, "rates", "stress", 4)
        _set(self, rates=g, stress=s, weight=_weight(self.weight))

    @property
    def data(self):
        """The measured stress [Pa] at :attr:`rates`."""
        return self.stress

    def predict(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The stress [Pa] at :attr:`rates`: S sigma_ss(rate tau0/s) + eta_s rate."""
        sigma = model_flow_curve(model, scaling.rate_model(self.rates))
        return scaling.stress_pa(sigma) + eta_s * self.rates

    def evaluate(self, vals: dict[str, float], ctx: Evaluation):
        """(residuals, exact columns) of the scales and eta_s at `vals` (the
        model flow curve on Chebyshev nodes unless ``ctx.exact``)."""
        lf, slope = flow_log_model(ctx.model(vals), vals, self.rates, ctx)
        sf = vals["stress_scale"] * np.exp(lf)
        m = sf + vals["eta_s"] * self.rates
        cols = {"stress_scale": sf / m, "tau0": sf * slope / m,
                "strain_scale": -sf * slope / m, "eta_s": self.rates / m}  # fmt: skip
        return np.log(m) - np.log(self.stress), cols

    def span(self):
        """(1/largest rate, 1/smallest rate) [s]."""
        return 1.0 / float(self.rates.max()), 1.0 / float(self.rates.min())

    def reference_data(self):
        """("flow_curve", rates [1/s] and stress [Pa])."""
        return "flow_curve", {"rates": self.rates, "stress": self.stress}

    def what(self):
        """What a flow curve determines."""
        return "determines S, tau0/s and the well's shape"


def flow_log_model(
    model: EPPLY, vals: dict[str, float], rates: np.ndarray, ctx: Evaluation
):
    """(ln sigma, d ln sigma/d ln x) of the model flow curve at `rates` [1/s]
    (x the model rate): at every rate at full accuracy with ``ctx.exact``, else
    on Chebyshev nodes at ``ctx.rtol`` (``ctx.nodes_per_decade`` per decade)."""
    lx = np.log(rates * vals["tau0"] / vals["strain_scale"])
    uniq = np.unique(lx)
    span = (uniq[-1] - uniq[0]) / math.log(10.0)
    k = max(6, int(math.ceil(ctx.nodes_per_decade * span)) + 1)
    if ctx.exact or ctx.nodes_per_decade <= 0 or k >= len(uniq):
        rtol = None if ctx.exact else ctx.rtol  # None: the full accuracy
        lf = np.log(np.maximum(model_flow_curve(model, np.exp(uniq), rtol), 1e-300))
        lf_all = np.interp(lx, uniq, lf)
        if len(uniq) >= 4:
            from scipy.interpolate import CubicSpline

            return lf_all, CubicSpline(uniq, lf)(lx, 1)
        return lf_all, np.interp(lx, uniq, np.gradient(lf, uniq))
    nodes = chebyshev_nodes(uniq[0], uniq[-1], k)
    lf = np.log(np.maximum(model_flow_curve(model, np.exp(nodes), ctx.rtol), 1e-300))
    cheb = np.polynomial.Chebyshev.fit(nodes, lf, k - 1, domain=[uniq[0], uniq[-1]])
    return cheb(lx), cheb.deriv()(lx)


def chebyshev_nodes(a: float, b: float, k: int) -> np.ndarray:
    """k Chebyshev-Lobatto points on [a, b], increasing (both ends included)."""
    return 0.5 * (a + b) - 0.5 * (b - a) * np.cos(np.pi * np.arange(k) / (k - 1))


@dataclasses.dataclass(frozen=True)
class SAOSCurve(Curve):
    """G'(omega), G''(omega) [Pa] at omega [rad/s] of the rest state, or after a
    stated `prior` protocol; the solvent adds eta_s*omega to G''.

    Args:
        omega, storage, loss: the sweep (rad/s, Pa, Pa)
        weight: the curve's weight in a joint fit
        prior: the steps before the sweep in SI units (1/s, s, Pa, strain), run
            from rest: a :class:`~epply_pde.protocols.Protocol`, a sequence of
            steps, a :class:`~epply_pde.protocols.ResidualStressProbe` (its
            conditioning and training), or () for the rest state
        times: when each point was measured, in seconds after the prior's end
            (the sample rests at zero rate meanwhile); None: all at its end
        aged: instead of the rest state or a prior, a sample rejuvenated (every
            element just reborn, P = P0) and then at rest for `aged` seconds
            before the sweep (``readings.aged_state``); "fit": that waiting time
            is a fitted parameter, ``t_wait``. Aging at rest builds the long-lived
            elements a gel's plateau shows, and tends to the rest state for
            t_wait >> tau0/eps

    After a prior the state is not stationary: at zero rate it relaxes toward
    rest (its fast elements within a few tau0, the in-well ones at eps/tau0).
    An oscillation measures, to within the transient of its first periods, the
    moduli of the state *at the time of measurement*: the transform of that
    state's exact step response (reborn elements carry no stress and do not see
    a strain made before their birth). Time-stepped oscillations confirm it
    (``tests/test_saos_prior.py``). So give `times` when the sample ages within
    the sweep.
    """

    omega: np.ndarray
    storage: np.ndarray
    loss: np.ndarray
    weight: float = 1.0
    prior: tuple = ()
    times: np.ndarray | None = None
    aged: float | str | None = None
    label = "saos"
    sees = ("stress_scale", "tau0", "strain_scale", "eta_s")
    binned_fields = ("omega", "storage", "loss", "times")

    def __post_init__(self):
        w, gp = check_curve(self.omega, self.storage, "omega", "storage", 3)
        _, gpp = check_curve(w, self.loss, "omega", "loss", 3)
        _set(self, omega=w, storage=gp, loss=gpp, weight=_weight(self.weight),
             prior=prior_steps(self.prior))  # fmt: skip
        _set(self, aged=check_aged(self.aged, bool(self.prior)))
        if self.times is not None:
            _set(self, times=_measurement_times(self.times, w, self.prior or (
                self.aged is not None)))  # fmt: skip

    @property
    def time_stepped(self):
        """Whether the state is prepared by a time-stepped prior."""
        return bool(self.prior)

    @property
    def takes(self):
        """("t_wait",) for a fitted age, else ()."""
        return ("t_wait",) if self.aged == "fit" else ()

    def bound_to(self, vals: dict[str, float]):
        """The curve at the fitted age ``vals['t_wait']`` [s] (itself unless
        aged="fit")."""
        return self.with_fields(aged=vals["t_wait"]) if self.aged == "fit" else self

    @property
    def data(self):
        """G' then G'' [Pa] at :attr:`omega` (2n values)."""
        return np.concatenate([self.storage, self.loss])

    def predict(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """G' and G'' + eta_s omega [Pa] at :attr:`omega`, of the rest state, the
        aged state or the state after the prior."""
        t = None if self.times is None else scaling.time_model(self.times)
        w = self.omega * scaling.tau0
        if self.aged is not None:
            gp, gpp = aged_saos(model, w, scaling.time_model(_bound(self.aged)), t)
        else:
            prior = prior_in_model_units(self.prior, scaling)
            gp, gpp = saos_reading(model, w, prior, accuracy, t)
        modulus = scaling.stress_scale / scaling.strain_scale
        return np.concatenate([modulus * gp, modulus * gpp + eta_s * self.omega])

    @property
    def exact(self):
        # from rest the moduli are (S/s) g(omega tau0): S and s are factors
        """The scales whose columns are exact: S, s and eta_s from rest; none after a
        prior."""
        return () if self.prior else ("stress_scale", "strain_scale", "eta_s")

    def evaluate(self, vals: dict[str, float], ctx: Evaluation):
        """(residuals, exact columns) at `vals`: the rest moduli in closed form."""
        if self.prior or self.aged is not None:
            return super().evaluate(vals, ctx)
        model, scaling, eta = ctx.material(vals)
        gp, gpp = saos_reading(model, self.omega * scaling.tau0)
        modulus = scaling.stress_scale / scaling.strain_scale
        m = np.concatenate([modulus * gp, modulus * gpp + eta * self.omega])
        elastic = np.concatenate([modulus * gp, modulus * gpp]) / m
        cols = {"stress_scale": elastic, "strain_scale": -elastic,
                "eta_s": np.concatenate([0 * gp, self.omega]) / m}  # fmt: skip
        return self.residuals_of(m), cols

    def _span(self):
        ends = [getattr(s, "duration", None) for s in self.prior]
        lasting = [float(d) for d in ends if d is not None and math.isfinite(d)]
        if self.times is not None:
            lasting.append(float(self.times.max()))
        w = self.omega
        return 1.0 / float(w.max()), max([1.0 / float(w.min()), *lasting])

    def modulus_guess(self):
        """The largest G' [Pa]."""
        return float(np.max(self.storage))

    @property
    def stress_factor(self):
        """Whether S is a factor: from rest only."""
        return not self.prior  # a held stress in the prior is S-dependent

    def span(self):
        """(1/largest omega, longest time) [s] the curve covers, its prior and age
        included."""
        lo, hi = self._span()
        if isinstance(self.aged, float):
            hi = max(hi, self.aged)
        return lo, hi

    @property
    def separates_strain(self):
        # a prior at a rate or a stress sees tau0/s and S apart from S/s
        """Whether a prior strains the sample (then S and s apart)."""
        return any(_strains(s) for s in self.prior)

    def reference_data(self):
        """("saos", omega [rad/s], storage and loss [Pa])."""
        return "saos", {"omega": self.omega, "storage": self.storage,
                        "loss": self.loss}  # fmt: skip

    def what(self):
        """What the moduli determine (after the prior, if any)."""
        if self.prior:
            return f"after {'; '.join(describe_prior(self.prior))}; determines " \
                "G = S/s, tau0/eps, l0"  # fmt: skip
        return "determines G = S/s, tau0/eps and l0; not S and s apart"

    def describe(self):
        """The curve for the JSON, with its age and prior."""
        out = super().describe()
        if self.aged is not None:
            out["aged_s"] = self.aged
        if self.prior:
            out["prior"] = describe_prior(self.prior)
            if self.times is not None:
                out["measured_s_after_prior"] = [float(self.times.min()),
                                                 float(self.times.max())]  # fmt: skip
        return out


def _measurement_times(times, omega, prior) -> np.ndarray:
    t = np.asarray(times, float)
    if t.shape != omega.shape:
        msg = (
            f"times has shape {t.shape} for {omega.size} frequencies: give one "
            "measurement time [s after the prior] per point"
        )
        raise ValueError(msg)
    bad = np.nonzero(~(np.isfinite(t) & (t >= 0)))[0]
    if bad.size:
        msg = (
            f"times[{bad[0]}] = {t[bad[0]]:g} s: a measurement time is a finite "
            "number of seconds >= 0 after the prior's end"
        )
        raise ValueError(msg)
    if not prior:
        msg = (
            "times without a prior: the rest state does not age; give the prior "
            "protocol, or no times"
        )
        raise ValueError(msg)
    return t


def check_aged(aged: float | str | None, prior: bool):
    """None, "fit" or a waiting time [s] > 0, not together with a prior."""
    if aged is None:
        return None
    if prior:
        msg = (
            "aged= and prior=: give the state before the test once (a prior from "
            "rest, or an age after a rejuvenation)"
        )
        raise ValueError(msg)
    if isinstance(aged, str):
        if aged != "fit":
            raise ValueError(f"aged={aged!r}: give a waiting time [s] or 'fit'")
        return aged
    v = float(aged)
    if not (math.isfinite(v) and v > 0):
        msg = f"aged={aged!r}: a waiting time is a finite number of seconds > 0"
        raise ValueError(msg)
    return v


def _bound(aged) -> float:
    if aged == "fit":
        msg = "the waiting time is fitted (aged='fit'): bind it first (bound_to)"
        raise ValueError(msg)
    return float(aged)


def _aged_words(aged) -> str:
    return "for a fitted time t_wait" if aged == "fit" else f"for {aged:g} s"


def prior_steps(
    prior: ResidualStressProbe | Protocol | Step | Iterable[Step] | None,
) -> tuple:
    """The steps of a stated prior protocol (SI units) as a tuple, checked.

    Raises:
        TypeError: for anything but a Protocol, a ResidualStressProbe, steps or ()
    """
    from ..protocols import Protocol, ResidualStressProbe
    from ..protocols.steps import Step

    if prior is None:
        return ()
    if isinstance(prior, ResidualStressProbe):
        return tuple(prior.before_step)
    if isinstance(prior, Protocol):
        if prior.initial != "rest":
            msg = (
                f"prior protocol starts from {prior.initial!r}: a prior starts from "
                "rest; state the steps that prepare the sample"
            )
            raise ValueError(msg)
        prior = prior.steps
    if isinstance(prior, Step):
        prior = (prior,)
    steps = tuple(prior)
    bad = [s for s in steps if not isinstance(s, Step)]
    if bad:
        msg = (
            f"prior step {bad[0]!r} is not a protocol step: give Shear, Hold, "
            "StepStrain, Relax or Oscillate steps in SI units (or parse a string "
            "with protocols.grammar.parse_step(text, scaling=Scaling()))"
        )
        raise TypeError(msg)
    return steps


def describe_prior(steps: Iterable[Step]) -> list[str]:
    """The prior's steps in words, SI units."""
    from ..protocols.grammar import describe
    from ..units import Scaling

    return [describe(s, Scaling()) for s in steps]


def _strains(step) -> bool:
    """Whether a prior step strains the sample (a rate, a stress, a strain)."""
    return any(
        getattr(step, name, 0) not in (0, None)
        for name in ("rate", "stress", "strain", "amplitude")
    )


def _held_at(curve, values: str, control: str, missing: str, opposite: str):
    """Check and set the fields of a curve run from rest at one held control (a
    start-up's rate, a creep's stress): times, `values` of one sign, the control
    finite, non-zero and of the values' sign (`missing`, `opposite`: the
    messages, formatted with the given `raw` and the number `c`)."""
    t, v, sign = _times(curve.times, getattr(curve, values), "times", values)
    raw = getattr(curve, control)
    c = float(raw)
    if not (math.isfinite(c) and c != 0):
        raise ValueError(missing.format(raw=raw))
    if sign * c < 0:
        raise ValueError(opposite.format(c=c))
    _set(curve, times=t, **{values: v, control: c}, sign=sign,
         weight=_weight(curve.weight))  # fmt: skip


@dataclasses.dataclass(frozen=True)
class StartUpCurve(Curve):
    """Start-up from rest at `rate` [1/s]: stress [Pa] at times [s] since the
    start; the solvent adds eta_s*rate."""

    times: np.ndarray
    stress: np.ndarray
    rate: float
    weight: float = 1.0
    label = "startup"
    time_stepped = True
    sees = ("stress_scale", "tau0", "strain_scale", "eta_s")
    binned_fields = ("times", "stress")

    def __post_init__(self):
        _held_at(
            self, "stress", "rate",
            "rate={raw!r}: give the start-up's non-zero shear rate [1/s]",
            "rate={c:g} 1/s and the stress have opposite signs; a start-up from rest "
            "has the sign of its rate: check the sign of --rate",
        )  # fmt: skip

    @property
    def data(self):
        """The measured stress [Pa] at :attr:`times`."""
        return self.stress

    def predict(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The stress [Pa] at :attr:`times` after the start at :attr:`rate`: S
        sigma(t/tau0)
        + eta_s rate."""
        sigma = startup_reading(
            model, scaling.rate_model(self.rate), scaling.time_model(self.times),
            accuracy,
        )  # fmt: skip
        return scaling.stress_pa(sigma) + eta_s * self.rate

    exact = ("stress_scale", "eta_s")

    def evaluate(self, vals: dict[str, float], ctx: Evaluation):
        """(residuals, exact columns of S and eta_s) at `vals`."""
        model, scaling, eta = ctx.material(vals)
        sigma = startup_reading(
            model, scaling.rate_model(self.rate), scaling.time_model(self.times),
            ctx.accuracy,
        )  # fmt: skip
        elastic = scaling.stress_pa(sigma)
        m = elastic + eta * self.rate
        cols = {"stress_scale": elastic / m, "eta_s": self.rate / m}
        return self.residuals_of(m), cols

    def modulus_guess(self):
        """The elastic slope stress/(rate t) [Pa] at the first time."""
        return abs(self.stress[0] / (self.rate * self.times[0]))

    @property
    def separates_strain(self):
        """True: the elastic slope and the peak see S and s apart."""
        return True

    def random_scales(
        self, c: dict[str, float], modulus: float, rng: np.random.Generator
    ):
        """The strain at the peak is about l_y; a model rate within 1e-2..1e2,
        where a start-up has its features."""
        peak = int(np.argmax(np.abs(self.stress)))
        u = rng.uniform(-0.7, 0.7)
        c["strain_scale"] = abs(self.rate * self.times[peak]) * math.exp(u)
        c["stress_scale"] = modulus * c["strain_scale"]
        lr = rng.uniform(math.log(1e-2), math.log(1e2))
        c["tau0"] = math.exp(lr) * c["strain_scale"] / abs(self.rate)

    def reference_data(self):
        """("startup", times [s], stress [Pa], rate [1/s])."""
        return "startup", {"times": self.times, "stress": self.stress,
                           "rate": self.rate}  # fmt: skip

    def what(self):
        """What a start-up determines."""
        return f"at {self.rate:g} 1/s; determines G = S/s and l0; S, s and tau0 " \
            "along one valley"  # fmt: skip

    def describe(self):
        """The curve for the JSON, with its rate [1/s]."""
        return {**super().describe(), "rate_per_s": self.rate}


@dataclasses.dataclass(frozen=True)
class CreepCurve(Curve):
    """Creep from rest under `stress` [Pa]: strain at times [s] since the load
    (the elastic jump included). No solvent term: it would couple to the rate."""

    times: np.ndarray
    strain: np.ndarray
    stress: float
    weight: float = 1.0
    label = "creep"
    time_stepped = True
    sees = ("stress_scale", "tau0", "strain_scale")
    takes_solvent = False
    binned_fields = ("times", "strain")
    #: s gamma(t/tau0): s is a factor, tau0 only scales the time
    exact = ("tau0", "strain_scale")

    def __post_init__(self):
        _held_at(
            self, "strain", "stress",
            "stress={raw!r}: give the creep's non-zero stress [Pa]",
            "stress={c:g} Pa and the strain have opposite signs; check the sign of "
            "--stress",
        )  # fmt: skip

    @property
    def data(self):
        """The measured strain at :attr:`times`."""
        return self.strain

    def predict(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The strain s gamma(t/tau0) at :attr:`times` under :attr:`stress` (no
        solvent)."""
        gamma = creep_reading(
            model, scaling.stress_model(self.stress), scaling.time_model(self.times),
            accuracy, cache,
        )  # fmt: skip
        return scaling.strain(gamma)

    def exact_columns(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The exact columns of tau0 (the log slope) and s (1)."""
        slope = creep_log_slope(
            model, scaling.stress_model(self.stress), scaling.time_model(self.times),
            accuracy, cache,
        )  # fmt: skip
        return {"tau0": -slope, "strain_scale": np.ones_like(slope)}

    def modulus_guess(self):
        """The elastic jump stress/strain [Pa] at the first time."""
        return abs(self.stress / self.strain[0])

    @property
    def separates_strain(self):
        """True: the jump and the flow see S and s apart."""
        return True

    def random_scales(
        self, c: dict[str, float], modulus: float, rng: np.random.Generator
    ):
        """The creep stress is about 0.4 S, near the model's yield stress."""
        c["stress_scale"] = abs(self.stress) / 0.4 * math.exp(rng.uniform(-0.7, 0.7))
        c["strain_scale"] = c["stress_scale"] / modulus
        t_lo, t_hi = self.span()
        c["tau0"] = math.exp(rng.uniform(math.log(t_lo / 30), math.log(t_hi * 3)))

    def reference_data(self):
        """("creep", times [s], strain, stress [Pa])."""
        return "creep", {"times": self.times, "strain": self.strain,
                         "stress": self.stress}  # fmt: skip

    def what(self):
        """What a creep curve determines."""
        return f"at {self.stress:g} Pa; determines G = S/s and, above yield, S, s, " \
            "tau0, l0, eps"  # fmt: skip

    def describe(self):
        """The curve for the JSON, with its stress [Pa]."""
        return {**super().describe(), "stress_pa": self.stress}


@dataclasses.dataclass(frozen=True)
class RelaxationCurve(Curve):
    """A reading after a ResidualStressProbe in SI units (rate [1/s], t_train [s],
    step [strain] or None, t_read [s]): stress [Pa] or G(t) [Pa] at times [s].

    A reading of one sign is fitted on ln|value|. A reading through zero (a
    (-,+) probe after a small step passes from positive down through negative
    values [Owens 2025, Fig. 3]) is fitted on asinh(value/floor): that is
    ln|value| + ln(2/floor) where |value| >> floor, so its residuals are the
    log residuals there, and (value)/floor near zero, where a relative error
    has no meaning; the noise model is relative, with an absolute floor.

    Args:
        times, values: the reading (s; Pa)
        probe: the test (default: a step of unknown size from the rest state,
            read as linear response: G(t) data)
        kind: "stress" or "modulus" (G(t) = stress/step)
        floor: [Pa] for a reading through zero (default :data:`SIGNED_FLOOR`
            of its largest |value|); the stress below which errors count
            absolutely (about the rheometer's stress resolution / relative
            noise)
    """

    times: np.ndarray
    values: np.ndarray
    probe: Any = None  # a ResidualStressProbe once checked (__post_init__)
    kind: str = "stress"
    weight: float = 1.0
    floor: float | None = None
    aged: float | str | None = None
    label = "relaxation"
    sees = ("stress_scale", "tau0", "strain_scale")
    takes_solvent = False
    binned_fields = ("times", "values")

    def __post_init__(self):
        from .readings import check_probe

        if self.kind not in ("stress", "modulus"):
            raise ValueError(f"kind={self.kind!r}: use 'stress' or 'modulus'")
        t, v, sign = _times(self.times, self.values, "times", "values", signed=True)
        probe = self.probe
        if probe is None:
            from ..protocols import ResidualStressProbe

            probe = ResidualStressProbe(0.0, 0.0, None, float(t[-1]))
        probe = check_probe(probe)
        if probe.step is None and self.kind == "stress":
            msg = "stress readings need the step strain: give the probe's step"
            raise ValueError(msg)
        probe = dataclasses.replace(probe, t_read=max(probe.t_read, float(t[-1])))
        _set(
            self,
            times=t,
            values=v,
            probe=probe,
            sign=sign,
            floor=_floor(self.floor, sign, v),
            weight=_weight(self.weight),
        )

    @property
    def time_stepped(self):
        """Whether the probe trains at a nonzero rate (then time-stepped)."""
        return self.probe.rate != 0

    @property
    def takes(self):
        """("t_wait",) for a fitted age, else ()."""
        return ("t_wait",) if self.aged == "fit" else ()

    def bound_to(self, vals: dict[str, float]):
        """The curve at the fitted age ``vals['t_wait']`` [s] (itself unless
        aged="fit")."""
        return self.with_fields(aged=vals["t_wait"]) if self.aged == "fit" else self

    @property
    def exact(self):
        # S is a factor of the reading (not of its asinh through zero)
        """("stress_scale",) for a reading of one sign (S a factor), else ()."""
        return ("stress_scale",) if self.sign != 0 else ()

    def exact_columns(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The exact column of S: ones."""
        return {"stress_scale": np.ones(self.times.size)}

    @property
    def data(self):
        """The reading [Pa] (stress or G(t)) at :attr:`times`."""
        return self.values

    def predict(
        self,
        model: EPPLY,
        scaling: Scaling,
        eta_s: float,
        accuracy: Accuracy | str,
        cache: ResultCache | None = None,
    ):
        """The reading [Pa] at :attr:`times` after the probe (or the age)."""
        aged = None if self.aged is None else _bound(self.aged)
        return relaxation_prediction(
            model, self.probe, self.times, kind=self.kind, scaling=scaling,
            accuracy=accuracy, cache=cache, aged=aged,
        )  # fmt: skip

    def modulus_guess(self):
        """The first reading, per unit step if a stress [Pa]."""
        first = abs(self.values[0])
        if self.kind == "modulus" or self.probe.step is None:
            return first
        return first / abs(self.probe.step)

    @property
    def separates_strain(self):
        """Whether a known step (a stress reading, or a training) sees S and s apart."""
        step = self.probe.step is not None
        return step and (self.kind == "stress" or self.probe.rate != 0)

    def reference_data(self):
        """("relaxation", times [s], values [Pa])."""
        return "relaxation", {"times": self.times, "values": self.values}

    def what(self):
        """What the reading determines after its probe (or age)."""
        from .readings import describe_probe

        if self.aged is not None:
            return (
                f"after a rejuvenation and a rest {_aged_words(self.aged)}, "
                f"{describe_probe(self.probe)}; determines G = S/s, tau0/eps, l0 "
                "and the age"
            )
        return f"after {describe_probe(self.probe)}; determines G = S/s, tau0/eps, l0"

    def describe(self):
        """The curve for the JSON, with its kind, probe, age and floor."""
        from .readings import describe_probe

        out = {**super().describe(), "kind": self.kind,
               "probe": describe_probe(self.probe)}  # fmt: skip
        if self.aged is not None:
            out["aged_s"] = self.aged
        if self.sign == 0:
            out["through_zero"] = {"residual": "asinh(value/floor)",
                                   "floor_pa": self.floor}  # fmt: skip
        return out


def _floor(floor, sign, values) -> float | None:
    """The floor of a reading through zero (checked); None for one sign."""
    if sign != 0:
        if floor is not None:
            msg = (
                f"floor={floor!r}: a reading of one sign is fitted in log space and "
                "takes no floor; drop it"
            )
            raise ValueError(msg)
        return None
    floor = SIGNED_FLOOR * float(np.max(np.abs(values))) if floor is None else floor
    floor = float(floor)
    if not (math.isfinite(floor) and floor > 0):
        raise ValueError(f"floor={floor!r} must be a positive stress [Pa]")
    return floor


# ------------------------------------------------------- from the data files


def curve_from(record: DataRecord | Curve, *, weight: float = 1.0, **stated):
    """The fit curve of a :mod:`epply_pde.datafiles` record (FlowCurveData,
    SAOSData, StartUpData, CreepData, RelaxationData with ``probe=``), and the
    rows the fit cannot use, dropped with their reason (``curve.dropped``: tuples
    of (line, reason)); a curve is returned as is."""
    from .. import datafiles as df

    if isinstance(record, Curve):
        return record
    kinds = {
        df.FlowCurveData: _flow_from,
        df.SAOSData: _saos_from,
        df.StartUpData: _startup_from,
        df.CreepData: _creep_from,
        df.RelaxationData: _relaxation_from,
    }
    make = kinds.get(type(record))
    if make is None:
        msg = (
            f"cannot fit a {type(record).__name__}: give a FlowCurve, SAOSCurve, "
            "StartUpCurve, CreepCurve, RelaxationCurve or a datafiles record"
        )
        raise TypeError(msg)
    return make(record, weight, stated)


def _usable(record, checks) -> tuple[np.ndarray, tuple]:
    """(mask of the rows a fit can use, ((line, reason), ...) of the others):
    `checks` are (array, name, what) and a row fails at the first non-positive or
    non-finite entry."""
    n = len(checks[0][0])
    keep = np.ones(n, bool)
    reasons = [""] * n
    for a, name, why in checks:
        a = np.asarray(a, float)
        bad = keep & ~(np.isfinite(a) & (a > 0))
        for i in np.nonzero(bad)[0]:
            reasons[i] = f"{name} = {a[i]:g}: {why}"
        keep &= ~bad
    lines = tuple(record.lines) if len(record.lines) == n else tuple(range(1, n + 1))
    dropped = tuple((lines[i], reasons[i]) for i in np.nonzero(~keep)[0])
    return keep, dropped


def _with_dropped(curve, dropped, record=None):
    """The curve with every row it does not use listed: the reader's drops
    (``record.dropped_rows``) and the fit's, by line."""
    if record is not None:
        mine = {n for n, _ in dropped}
        read = [(n, r) for n, r in zip(record.dropped_lines, record.drop_reasons)
                if n not in mine]  # fmt: skip
        dropped = tuple(sorted([*read, *dropped]))
    _set(curve, dropped=dropped)
    return curve


LOG_AXIS = "not positive: a log axis needs values > 0"


def _flow_from(record, weight, stated):
    keep, dropped = _usable(record, [(record.rates, "rate", LOG_AXIS),
                                     (record.stress, "stress", LOG_AXIS)])  # fmt: skip
    curve = FlowCurve(record.rates[keep], record.stress[keep], weight)
    return _with_dropped(curve, dropped, record)


def _saos_from(record, weight, stated):
    keep, dropped = _usable(record, [
        (record.omega, "omega", LOG_AXIS), (record.storage, "G'", LOG_AXIS),
        (record.loss, "G''", "not positive (instrument noise where G'' is tiny); "
         "a log residual needs values > 0"),
    ])  # fmt: skip
    times = stated.get("times")
    curve = SAOSCurve(record.omega[keep], record.storage[keep], record.loss[keep],
                      weight, stated.get("prior", ()),
                      None if times is None else np.asarray(times)[keep])  # fmt: skip
    return _with_dropped(curve, dropped, record)


def _startup_from(record, weight, stated):
    s = np.sign(record.rate) * record.stress
    keep, dropped = _usable(record, [
        (record.times, "time", "the start itself (t <= 0) carries no information"),
        (s, "stress", "not of the rate's sign: a log residual needs it"),
    ])  # fmt: skip
    curve = StartUpCurve(record.times[keep], record.stress[keep], record.rate, weight)
    return _with_dropped(curve, dropped, record)


def _creep_from(record, weight, stated):
    g = np.sign(record.stress) * record.strain
    keep, dropped = _usable(record, [
        (record.times, "time", "the load itself (t <= 0) is the elastic jump, "
         "which the first times after it show"),
        (g, "strain", "not of the stress's sign: a log residual needs it"),
    ])  # fmt: skip
    curve = CreepCurve(record.times[keep], record.strain[keep], record.stress, weight)
    return _with_dropped(curve, dropped, record)


def _relaxation_from(record, weight, stated):
    probe = stated.get("probe")
    if probe is None:
        from ..protocols import ResidualStressProbe

        probe = ResidualStressProbe(0.0, 0.0, stated.get("step"),
                                    float(record.times[-1]))  # fmt: skip
    checks = [(record.times, "time", "the step itself (t <= 0) carries none")]
    v = record.values
    if np.all(np.isfinite(v)) and (np.mean(v > 0) >= 0.9 or np.mean(v < 0) >= 0.9):
        sign = 1.0 if np.mean(v > 0) >= 0.9 else -1.0
        checks.append(
            (
                sign * v,
                "value",
                "of the other sign among mostly "
                f"{'positive' if sign > 0 else 'negative'} values (noise)",
            )
        )
    keep, dropped = _usable(record, checks)
    curve = RelaxationCurve(record.times[keep], v[keep], probe, record.kind, weight)
    return _with_dropped(curve, dropped, record)
