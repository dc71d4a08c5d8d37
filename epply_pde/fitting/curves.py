r"""The measured curves a fit can take, alone or jointly, and what each determines.

Each curve is a frozen dataclass in SI units with its model prediction in
physical units, through the fit's :class:`~epply_pde.units.Scaling` (``S =
stress_scale`` [Pa], ``s = strain_scale``, ``tau0`` [s]; the model modulus is 1,
so the physical modulus is :math:`G = S/s`) and, where it adds in closed form, the
solvent term :math:`\eta_s\dot\gamma`. The residuals are :math:`\ln m_i - \ln
d_i` (of :math:`|m|, |d|` for a curve of one negative sign).

What each curve predicts, and what it determines:

* :class:`FlowCurve`: :math:`S\sigma_{ss}(\dot\gamma\tau_0/s) + \eta_s\dot\gamma`;
  S, tau0/s, nu, l0 (via sigma_y = S sigma_y(l0)), eps if the low-rate bend is in
  the data; not s alone.
* :class:`SAOSCurve`: :math:`(S/s)\,G^*_{rest}(\omega\tau_0) + i\eta_s\omega`;
  G = S/s, the in-well lifetime tau0/eps, l0 (the spread of rates over
  :math:`P_{rest}\propto P_0/r`), weakly nu; not S and s apart, so not sigma_y.
* :class:`StartUpCurve`: :math:`S\sigma(t/\tau_0)` at the model rate
  :math:`\dot\gamma\tau_0/s`, :math:`+\eta_s\dot\gamma`; G = S/s (the elastic
  slope) and l0 (the overshoot); at one rate S, s and tau0 slide along one valley
  (rho ~ -1), which a flow curve removes; nu and eps weakly.
* :class:`CreepCurve`: :math:`s\gamma(t/\tau_0)` at the model stress
  :math:`\sigma/S`; G = S/s (the elastic jump) and, above the yield stress, S, s,
  tau0, l0 and eps (the delayed yielding and the flow); no solvent term.
* :class:`RelaxationCurve` (see :mod:`.relaxation`): G = S/s, tau0/eps and l0; with
  a known step (a stress reading, or after a conditioning) S and s apart.

SAOS of the rest state is its linear response: the rest density
:math:`P_{rest}\propto P_0/r` and the survivor transform
:math:`G^*(\omega) = G\int P_{rest}\,[i\omega/(r+i\omega) - x r'\,i\omega/
(r+i\omega)^2]\,dx` (``response.saos``); a strain is only ever
:math:`\gamma/s` times the modulus there, so :math:`S` and :math:`s` enter only as
:math:`S/s`, and ``strain_scale`` is held at 1 unless another curve sees it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .problem import check_curve
from .readings import (
    creep_log_slope,
    creep_reading,
    model_flow_curve,
    prior_in_model_units,
    relaxation_prediction,
    saos_reading,
    startup_reading,
)

__all__ = [
    "CreepCurve",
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


#: a reading through zero is fitted on asinh(value / floor), with the floor this
#: fraction of its largest |value| (see :class:`RelaxationCurve`)
SIGNED_FLOOR = 0.01


class Curve:
    """What every curve offers the fit (see the module table)."""

    label = "curve"
    time_stepped = False
    #: the scales it depends on apart from stress_scale and tau0
    sees = ("stress_scale", "tau0")
    #: the parameters whose Jacobian columns :meth:`exact_columns` gives
    exact: tuple[str, ...] = ()
    sign = 1.0
    floor = None

    @property
    def data(self) -> np.ndarray:  # pragma: no cover - every curve overrides
        raise NotImplementedError

    @property
    def fd_step(self) -> float:
        return STEPPED_FD if self.time_stepped else EXACT_FD

    def predict(self, model, scaling, eta_s: float, accuracy) -> np.ndarray:
        raise NotImplementedError  # pragma: no cover

    def exact_columns(self, model, scaling, eta_s, accuracy) -> dict:
        """{name: d residuals/d x_name} for the names in :attr:`exact`, in the
        fit's transformed coordinates, without a further run."""
        return {}

    def residuals(self, model, scaling, eta_s, accuracy) -> np.ndarray:
        if self.sign == 0:  # through zero: asinh, the log residual far from 0
            c = self.floor
            pred = self.predict(model, scaling, eta_s, accuracy)
            return np.arcsinh(pred / c) - np.arcsinh(self.data / c)
        pred = self.sign * self.predict(model, scaling, eta_s, accuracy)
        d = self.sign * self.data
        floor = 1e-12 * float(np.max(d))
        return np.log(np.maximum(pred, floor)) - np.log(d)

    def describe(self) -> dict:
        return {"curve": self.label, "points": int(self.data.size),
                "weight": self.weight}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class FlowCurve(Curve):
    """A steady flow curve: rates [1/s], stress [Pa] (fitted through the Problem's
    flow block, with its analytic scale Jacobian; :meth:`predict` is the exact
    curve, as ``FitResult.flow_stress``)."""

    rates: np.ndarray
    stress: np.ndarray
    weight: float = 1.0
    label = "flow_curve"
    sees = ("stress_scale", "tau0", "strain_scale", "eta_s")

    def __post_init__(self):
        g, s = check_curve(self.rates, self.stress, "rates", "stress", 4)
        object.__setattr__(self, "rates", g)
        object.__setattr__(self, "stress", s)
        object.__setattr__(self, "weight", _weight(self.weight))

    @property
    def data(self):
        return self.stress

    def predict(self, model, scaling, eta_s, accuracy):
        sigma = model_flow_curve(model, scaling.rate_model(self.rates))
        return scaling.stress_pa(sigma) + eta_s * self.rates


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

    After a prior the state is not stationary: at zero rate it relaxes toward
    rest (its fast elements within a few tau0, the in-well ones at eps/tau0).
    An oscillation measures, to within the transient of its first periods, the
    moduli of the state *at the time of measurement*: the transform of that
    state's exact step response (reborn elements carry no stress and do not see
    a strain made before their birth). Time-stepped oscillations confirm it:
    1e-5 strain after conditioning and 10 tau0 of training, read over cycles
    2-6, agree with the moduli at mid-window to 1e-4 in G' and 1 % in G'',
    where the moduli at the oscillation's start are 30 % off in G''
    (``tests/test_saos_prior.py``). So give `times` when the sample ages
    within the sweep.
    """

    omega: np.ndarray
    storage: np.ndarray
    loss: np.ndarray
    weight: float = 1.0
    prior: tuple = ()
    times: np.ndarray | None = None
    label = "saos"
    sees = ("stress_scale", "tau0", "strain_scale", "eta_s")

    def __post_init__(self):
        w, gp = check_curve(self.omega, self.storage, "omega", "storage", 3)
        _, gpp = check_curve(w, self.loss, "omega", "loss", 3)
        object.__setattr__(self, "omega", w)
        object.__setattr__(self, "storage", gp)
        object.__setattr__(self, "loss", gpp)
        object.__setattr__(self, "weight", _weight(self.weight))
        object.__setattr__(self, "prior", prior_steps(self.prior))
        if self.times is not None:
            t = np.asarray(self.times, float)
            if t.shape != w.shape:
                msg = (
                    f"times has shape {t.shape} for {w.size} frequencies: give one "
                    "measurement time [s after the prior] per point"
                )
                raise ValueError(msg)
            bad = np.nonzero(~(np.isfinite(t) & (t >= 0)))[0]
            if bad.size:
                msg = (
                    f"times[{bad[0]}] = {t[bad[0]]:g} s: a measurement time is a "
                    "finite number of seconds >= 0 after the prior's end"
                )
                raise ValueError(msg)
            if not self.prior:
                msg = (
                    "times without a prior: the rest state does not age; give the "
                    "prior protocol, or no times"
                )
                raise ValueError(msg)
            object.__setattr__(self, "times", t)

    @property
    def time_stepped(self):
        return bool(self.prior)

    @property
    def data(self):
        return np.concatenate([self.storage, self.loss])

    def predict(self, model, scaling, eta_s, accuracy):
        prior = prior_in_model_units(self.prior, scaling)
        t = None if self.times is None else scaling.time_model(self.times)
        gp, gpp = saos_reading(model, self.omega * scaling.tau0, prior, accuracy, t)
        modulus = scaling.stress_scale / scaling.strain_scale
        return np.concatenate([modulus * gp, modulus * gpp + eta_s * self.omega])

    def describe(self):
        out = super().describe()
        if self.prior:
            out["prior"] = describe_prior(self.prior)
            if self.times is not None:
                out["measured_s_after_prior"] = [float(self.times.min()),
                                                 float(self.times.max())]  # fmt: skip
        return out


def prior_steps(prior) -> tuple:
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


def describe_prior(steps) -> list[str]:
    """The prior's steps in words, SI units."""
    from ..protocols.grammar import describe
    from ..units import Scaling

    return [describe(s, Scaling()) for s in steps]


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
    fields = {"times": t, values: v, control: c, "sign": sign,
              "weight": _weight(curve.weight)}  # fmt: skip
    for name, value in fields.items():
        object.__setattr__(curve, name, value)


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

    def __post_init__(self):
        _held_at(
            self, "stress", "rate",
            "rate={raw!r}: give the start-up's non-zero shear rate [1/s]",
            "rate={c:g} 1/s and the stress have opposite signs; a start-up from rest "
            "has the sign of its rate: check the sign of --rate",
        )  # fmt: skip

    @property
    def data(self):
        return self.stress

    def predict(self, model, scaling, eta_s, accuracy):
        sigma = startup_reading(
            model, scaling.rate_model(self.rate), scaling.time_model(self.times),
            accuracy,
        )  # fmt: skip
        return scaling.stress_pa(sigma) + eta_s * self.rate

    def describe(self):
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

    def __post_init__(self):
        _held_at(
            self, "strain", "stress",
            "stress={raw!r}: give the creep's non-zero stress [Pa]",
            "stress={c:g} Pa and the strain have opposite signs; check the sign of "
            "--stress",
        )  # fmt: skip

    @property
    def data(self):
        return self.strain

    def predict(self, model, scaling, eta_s, accuracy):
        gamma = creep_reading(
            model, scaling.stress_model(self.stress), scaling.time_model(self.times),
            accuracy,
        )  # fmt: skip
        return scaling.strain(gamma)

    #: s gamma(t/tau0): s is a factor, tau0 only scales the time
    exact = ("tau0", "strain_scale")

    def exact_columns(self, model, scaling, eta_s, accuracy):
        slope = creep_log_slope(
            model, scaling.stress_model(self.stress), scaling.time_model(self.times),
            accuracy,
        )  # fmt: skip
        return {"tau0": -slope, "strain_scale": np.ones_like(slope)}

    def describe(self):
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
        floor: [Pa] for a reading through zero (default :data:`SIGNED_FLOOR`
            of its largest |value|); the stress below which errors count
            absolutely (about the rheometer's stress resolution / relative
            noise)
    """

    times: np.ndarray
    values: np.ndarray
    probe: object
    kind: str = "stress"
    weight: float = 1.0
    floor: float | None = None
    label = "relaxation"
    sees = ("stress_scale", "tau0", "strain_scale")

    def __post_init__(self):
        from .readings import check_probe

        if self.kind not in ("stress", "modulus"):
            raise ValueError(f"kind={self.kind!r}: use 'stress' or 'modulus'")
        t, v, sign = _times(self.times, self.values, "times", "values", signed=True)
        floor = self.floor
        if sign == 0:
            floor = SIGNED_FLOOR * float(np.max(np.abs(v))) if floor is None else floor
            floor = float(floor)
            if not (math.isfinite(floor) and floor > 0):
                msg = f"floor={self.floor!r} must be a positive stress [Pa]"
                raise ValueError(msg)
        elif floor is not None:
            msg = (
                f"floor={floor!r}: a reading of one sign is fitted in log space and "
                "takes no floor; drop it"
            )
            raise ValueError(msg)
        probe = check_probe(self.probe)
        if probe.step is None and self.kind == "stress":
            msg = "stress readings need the step strain: give the probe's step"
            raise ValueError(msg)
        probe = dataclasses.replace(probe, t_read=max(probe.t_read, float(t[-1])))
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "probe", probe)
        object.__setattr__(self, "sign", sign)
        object.__setattr__(self, "floor", floor)
        object.__setattr__(self, "weight", _weight(self.weight))

    @property
    def time_stepped(self):
        return self.probe.rate != 0

    @property
    def data(self):
        return self.values

    def predict(self, model, scaling, eta_s, accuracy):
        return relaxation_prediction(
            model, self.probe, self.times, kind=self.kind, scaling=scaling,
            accuracy=accuracy,
        )  # fmt: skip

    def describe(self):
        from .readings import describe_probe

        out = {**super().describe(), "kind": self.kind,
               "probe": describe_probe(self.probe)}  # fmt: skip
        if self.sign == 0:
            out["through_zero"] = {"residual": "asinh(value/floor)",
                                   "floor_pa": self.floor}  # fmt: skip
        return out


def curve_from(record, *, weight: float = 1.0, **stated):
    """The fit curve of a :mod:`epply_pde.datafiles` record (FlowCurveData,
    SAOSData, StartUpData, CreepData, RelaxationData with ``probe=``)."""
    from .. import datafiles as df

    if isinstance(record, Curve):
        return record
    if isinstance(record, df.FlowCurveData):
        return FlowCurve(record.rates, record.stress, weight)
    if isinstance(record, df.SAOSData):
        return SAOSCurve(record.omega, record.storage, record.loss, weight,
                         stated.get("prior", ()), stated.get("times"))  # fmt: skip
    if isinstance(record, df.StartUpData):
        keep = record.times > 0  # the start itself carries no information
        return StartUpCurve(record.times[keep], record.stress[keep], record.rate,
                            weight)  # fmt: skip
    if isinstance(record, df.CreepData):
        keep = record.times > 0
        return CreepCurve(record.times[keep], record.strain[keep], record.stress,
                          weight)  # fmt: skip
    if isinstance(record, df.RelaxationData):
        probe = stated.get("probe")
        if probe is None:
            from ..protocols import ResidualStressProbe

            probe = ResidualStressProbe(0.0, 0.0, stated.get("step"),
                                        float(record.times[-1]))  # fmt: skip
        return RelaxationCurve(record.times, record.values, probe, record.kind,
                               weight)  # fmt: skip
    msg = (
        f"cannot fit a {type(record).__name__}: give a FlowCurve, SAOSCurve, "
        "StartUpCurve, CreepCurve, RelaxationCurve or a datafiles record"
    )
    raise TypeError(msg)
