"""The fits' one bridge to the simulation layers: the model's readings in physical
units, and the settings and names those layers take.

Everything the fits ask of :mod:`epply_pde.protocols` and :mod:`epply_pde.steady`
goes through the few functions here, so a rename on that side is a one-line change
on this one:

* :func:`model_flow_curve`: the steady flow curve at a tolerance;
* :func:`rest_reading`: the exact rest-state reading (``response.rest_response``);
* :func:`run_settings`: an accuracy (a level name or an :class:`~epply_pde.accuracy.
  Accuracy`) as the keywords the protocols take;
* :func:`probe_in_model_units`: a :class:`~epply_pde.protocols.ResidualStressProbe`
  in SI units (rate [1/s], t_train [s], step [strain], t_read [s]) converted to
  model units with the fit's :class:`~epply_pde.units.Scaling`
  (:meth:`~epply_pde.units.Scaling.model_units`); inside a fit its training
  records nothing, so the engine stops only at its end;
* :func:`relaxation_prediction`: the model's reading after the probe, in pascals;
* :func:`saos_reading`, :func:`startup_reading`, :func:`creep_reading`: the
  rest state's moduli (exact), a start-up's stress and a creep's strain
  (time-stepped), all in model units; :func:`creep_log_slope`: the creep's
  d ln(strain)/d ln(t) from the same run.

The unknown step: a probe with ``step=None`` stands for relaxation-modulus data
whose step was not reported; they are read as linear response, :math:`G(t) =
d\\sigma/d\\gamma` at zero step (``kind="modulus"`` only).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..accuracy import LEVELS
from ..accuracy import resolve as accuracy
from ..model import EPPLY
from ..units import Scaling
from ..wells import check_parameter

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

    from numpy.typing import ArrayLike

    from ..accuracy import Accuracy
    from ..cache import ResultCache
    from ..protocols import ResidualStressProbe
    from ..protocols.steps import Step

__all__ = [
    "check_probe",
    "creep_log_slope",
    "creep_reading",
    "describe_probe",
    "model_flow_curve",
    "prior_in_model_units",
    "probe_in_model_units",
    "relaxation_prediction",
    "rest_reading",
    "run_settings",
    "saos_reading",
    "startup_reading",
]

#: a creep's steady-flow test (``Hold.steady_tol``): the Hold default, or this
#: fraction of the accuracy's step tolerance if larger (1e-4 at "fast"; the
#: "default" and "accurate" levels keep 1e-6)
STEADY_TOL = 1e-6
STEADY_PER_RTOL = 0.1


def model_flow_curve(
    model: EPPLY, rates: ArrayLike, rtol: float | None = None
) -> np.ndarray:
    """The exact steady stress at the model `rates`, to relative accuracy `rtol`
    (None: the full accuracy of :func:`epply_pde.flow_curve`)."""
    from ..steady import flow_curve

    # the optimiser's rtol matches the data's noise; None: full accuracy
    return flow_curve(model, rates, rtol=1e-12 if rtol is None else rtol)


def rest_reading(
    model: EPPLY, times: ArrayLike, step: float | None = None
) -> np.ndarray:
    """The reading after a step from the rest state (model units), exact quadrature:
    sigma(t) for a step, G(t)/G for ``step=None`` (linear response)."""
    from ..response import rest_response

    return rest_response(model, times, step)


def saos_reading(
    model: EPPLY,
    omegas: ArrayLike,
    prior: Sequence[Step] = (),
    accuracy: Accuracy | str = "fast",
    times: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(G', G'') at the model angular frequencies, in units of the modulus.

    Without `prior`, of the rest state (exact quadrature, ``response.saos``).
    With `prior` (steps in model units, run from rest at `accuracy`), each
    frequency's moduli are those of the state at its measurement time, `times`
    after the prior's end at zero rate (None: all at the end): the transform of
    that state's exact step response (``response.state_moduli``), which is what
    an oscillation measures there (see :class:`~.curves.SAOSCurve`).
    """
    from ..protocols import Protocol, Record, Relax
    from ..response import saos, state_moduli

    w = np.asarray(omegas, float)
    if not prior:
        moduli = saos(model, w)
        return moduli.storage, moduli.loss
    t = np.zeros(w.shape) if times is None else np.asarray(times, float)
    at, which = np.unique(t, return_inverse=True)
    waits = np.diff(np.concatenate([[0.0], at]))
    rests = [Relax(float(d), record=Record(times=())) for d in waits if d > 0]
    res = Protocol([*prior, *rests]).run(model, **run_settings(accuracy))
    after = [s for s in res.snapshots if s.label.startswith("after")]
    states = after[len(prior) - 1 :]  # the prior's end, then after each wait
    if waits[0] > 0:
        states = states[1:]
    gstar = np.empty(w.shape, complex)
    for k, snap in enumerate(states):
        pick = which == k
        dl = float(snap.x[1] - snap.x[0])
        gstar[pick] = state_moduli(model, snap.x, snap.P * dl, w[pick])
    return gstar.real, gstar.imag


def aged_reading(
    model: EPPLY, t_wait: float, times: ArrayLike, step: float | None = None
) -> np.ndarray:
    """The reading after a step `step` (None: G(t)/G, the linear response) from a
    sample rejuvenated and at rest for `t_wait` (model units), at the model
    `times` after it, by exact quadrature (:func:`epply_pde.aging.aged_response`)."""
    from ..aging import aged_response

    return aged_response(model, t_wait, times, step)


def aged_saos(
    model: EPPLY, omegas: ArrayLike, t_wait: float, times: ArrayLike | None = None
):
    """(G', G'') in units of the modulus of the aged state at the model angular
    frequencies, each point at its own age `t_wait` + `times` (None: all at
    `t_wait`): the sample goes on aging while it is swept
    (:func:`epply_pde.aging.aged_moduli`)."""
    from ..aging import aged_moduli

    w = np.asarray(omegas, float)
    age = t_wait + (np.zeros(w.shape) if times is None else np.asarray(times, float))
    at, which = np.unique(age, return_inverse=True)
    gstar = np.empty(w.shape, complex)
    for k, a in enumerate(at):
        pick = which == k
        gstar[pick] = aged_moduli(model, float(a), w[pick])
    return gstar.real, gstar.imag


def prior_in_model_units(steps: Iterable[Step], scaling: Scaling) -> tuple:
    """Steps in SI (1/s, s, Pa, strain) in model units for `scaling`, recording
    nothing (a fit needs only the state they leave, and the engine then stops
    only at each step's end)."""
    from ..protocols import Record

    out = []
    for step in steps:
        step = scaling.model_units(step)
        if any(f.name == "record" for f in dataclasses.fields(step)):
            step = dataclasses.replace(step, record=Record(times=()))
        out.append(step)
    return tuple(out)


def startup_reading(
    model: EPPLY, rate: float, times: ArrayLike, accuracy: Accuracy | str = "fast"
) -> np.ndarray:
    """The stress of a start-up from rest at the model `rate`, at the model
    `times` since the start (time-stepped, ``StartUp`` with its record at
    `times`)."""
    from ..protocols import Protocol, Record, Shear

    t = np.asarray(times, float)
    acc = fit_accuracy(accuracy)
    # a long start-up is steady flow after its transient: continued exactly once
    # steady to the accuracy's own noise floor (as a creep's hold, see STEADY_TOL)
    tol = max(STEADY_TOL, STEADY_PER_RTOL * acc.rtol)
    step = Shear(rate, float(t[-1]), record=Record(times=tuple(t)), steady_tol=tol)
    res = Protocol([step]).run(model, accuracy=acc)
    tab = res.step_table("shear")
    return np.interp(t, tab["step_time"], tab["stress"])


def creep_reading(
    model: EPPLY,
    stress: float,
    times: ArrayLike,
    accuracy: Accuracy | str = "fast",
    cache: ResultCache | None = None,
) -> np.ndarray:
    """The strain of a creep from rest under the model `stress`, at the model
    `times` since the load: the elastic jump stress/G included (time-stepped,
    ``Creep``).

    The run is the protocol's own (``Protocol([Hold(...)]).run``) on the grid
    ``Protocol.grid_for`` would choose, with the steady rate that sizes it found
    by the compiled march (:func:`~epply_pde.grid.steady_rate`, ``method=
    "march"``: the same rate to ~1e-9, at a tenth of the panels' cost, which was
    most of a fast-accuracy creep). A hold that flows far is continued as steady
    flow once steady to :data:`STEADY_PER_RTOL` times the accuracy's step
    tolerance (1e-4 at "fast", 1e-6 otherwise, the Hold default): a change of
    ~1e-4 in ln strain at "fast", well inside its own error. With a `cache`
    (:class:`~epply_pde.cache.ResultCache`, a fit's own) the run is kept: a fit
    asks again for the same run (its :func:`creep_log_slope`, the final check's
    residuals, Jacobian and rms), and it costs nothing then.
    """
    return _creep_run(model, stress, times, accuracy, cache)[0].copy()


def creep_log_slope(
    model: EPPLY,
    stress: float,
    times: ArrayLike,
    accuracy: Accuracy | str = "fast",
    cache: ResultCache | None = None,
) -> np.ndarray:
    """d ln(strain)/d ln(t) of :func:`creep_reading` at the same `times`: t times
    the shear rate the run records (the exact control law's, the trajectory's own
    derivative to the step tolerance) over the strain. The model time enters a
    creep's prediction only as t/tau0, so this is -d ln(prediction)/d ln(tau0),
    without a further run (the reading's run is kept)."""
    strain, rate = _creep_run(model, stress, times, accuracy, cache)
    return np.asarray(times, float) * rate / strain


def _creep_run(model, stress, times, accuracy, cache=None):
    """(strain, shear rate) of the creep at `times` (see :func:`creep_reading`)."""
    from ..cache import cached
    from ..grid import Reach, scene_grid, steady_rate
    from ..protocols import Hold, Protocol, Record

    t = np.asarray(times, float)
    acc = fit_accuracy(accuracy)

    def make():
        """The run of the creep from rest to the last time (the cache's maker)."""
        duration = float(t[-1])
        # the steady-flow test of a long hold at the accuracy's own noise floor: a
        # fast run's rate jitters by ~1e-4, so the default 1e-6 is seldom met and
        # the hold is time-stepped in restarted chunks (slower than in one run)
        tol = max(STEADY_TOL, STEADY_PER_RTOL * acc.rtol)
        step = Hold(stress, duration, record=Record(times=tuple(t)), steady_tol=tol)
        rate = steady_rate(model, stress, method="march")
        reach = Reach.start(model).creep(stress, duration, rate=rate)
        grid = scene_grid(model, reach=reach, accuracy=acc)
        res = Protocol([step]).run(model, accuracy=acc, grid=grid)
        tab = res.step_table("hold")
        # the rest state carries no strain: the recorded strain is the creep strain
        out = (
            np.interp(t, tab["step_time"], tab["strain"]),
            np.interp(t, tab["step_time"], tab["shear_rate"]),
        )
        for a in out:
            a.setflags(write=False)
        return out

    key = ("creep", model, float(stress), t.tobytes(), repr(acc))
    return cached(cache, key, make)


def run_settings(spec: Accuracy | str) -> dict:
    """The keywords for ``Protocol.run`` and ``reading_stress`` of an accuracy.

    Args:
        spec: "fast", "default", "accurate" or an :class:`~epply_pde.accuracy.Accuracy`
    """
    return {"accuracy": fit_accuracy(spec)}


def fit_accuracy(spec: Accuracy | str):
    """An accuracy for the many runs of a fit: the engine's compiled loop from the
    first step (a one-off run takes its first steps in the numpy loop to spare
    the compilation; a fit compiles once and runs hundreds of times)."""
    return accuracy(spec).replace(interpreted_steps=0)


def accuracy_name(spec: Accuracy | str) -> str:
    """A short name of an accuracy for notes and the JSON."""
    acc = accuracy(spec)
    return acc.name if LEVELS.get(acc.name) == acc else repr(acc)


# -------------------------------------------------------------------- the probe


def check_probe(probe: object):
    """Validate a probe in SI units (the fits' boundary); return it.

    Raises:
        TypeError: for anything but a ResidualStressProbe
        ValueError: for a non-finite rate, a negative training time, a zero step,
            or training without conditioning
    """
    from ..protocols import ResidualStressProbe

    if not isinstance(probe, ResidualStressProbe):
        msg = (
            f"probe={probe!r}: give a ResidualStressProbe(rate [1/s], t_train [s], "
            "step [strain or None], t_read [s])"
        )
        raise TypeError(msg)
    rate = check_parameter("rate", probe.rate, minimum=-math.inf)
    t_train = check_parameter("t_train", probe.t_train)
    t_read = check_parameter("t_read", probe.t_read, strict=True)
    step = probe.step
    if step is not None:
        step = check_parameter("step", step, minimum=-math.inf)
        if step == 0:
            msg = "step=0 gives no reading; give the step strain, or None if unknown"
            raise ValueError(msg)
    if rate == 0 and t_train > 0:
        msg = (
            f"t_train={t_train:g} s without conditioning (rate=0): a step from rest "
            "has no training; give the conditioning rate or t_train=0"
        )
        raise ValueError(msg)
    return dataclasses.replace(
        probe, rate=rate, t_train=t_train, step=step, t_read=t_read
    )


def describe_probe(probe: ResidualStressProbe) -> str:
    """One line: the test in SI units."""
    step = (
        "unknown step (linear response)"
        if probe.step is None
        else f"step {probe.step:g}"
    )
    if probe.rate == 0:
        return f"step from rest, {step}"
    return f"conditioning at {probe.rate:g} 1/s, training {probe.t_train:g} s, {step}"


def probe_in_model_units(probe: ResidualStressProbe, scaling: Scaling):
    """The probe (SI: 1/s, s, strain, s) in model units for `scaling` (rate *
    tau0/strain_scale, t_train/tau0, step/strain_scale, t_read/tau0), with a
    training that records nothing (the fit needs only the state at the step, and
    the engine then stops only at the training's end: several times cheaper)."""
    from ..protocols import Record

    return dataclasses.replace(scaling.model_units(probe), training=Record(times=()))


def relaxation_prediction(
    model: EPPLY,
    probe: ResidualStressProbe,
    times_s: ArrayLike,
    *,
    kind: str,
    scaling: Scaling,
    accuracy: Accuracy | str = "default",
    cache: ResultCache | None = None,
    aged: float | None = None,
) -> np.ndarray:
    """The model's reading after `probe` in physical units.

    Args:
        model: the material (model units)
        probe: the test, a ResidualStressProbe in SI units (``step=None``: unknown
            step, read as linear response)
        times_s: times since the step [s]
        kind: "stress" (Pa) or "modulus" (G(t) in Pa: stress/step, or the linear
            modulus for an unknown step)
        scaling: the physical scales (tau0 [s], stress_scale [Pa], strain_scale)
        accuracy: of the time-stepped conditioning and training (a level name or an
            Accuracy); the rest-state reading is exact
        cache: a :class:`~epply_pde.cache.ResultCache` keeping the trained state
            for later calls (a fit's own; None: computed afresh)
        aged: instead of the probe's rest state, a sample rejuvenated and then at
            rest for this many seconds (:func:`aged_reading`; a step from rest)
    """
    t = scaling.time_model(times_s)
    p = probe_in_model_units(probe, scaling)
    if aged is not None:
        vals = aged_reading(model, scaling.time_model(aged), t, p.step)
    elif p.rate == 0:
        vals = rest_reading(model, t, p.step)
    elif p.step is None:
        vals = p.reading_modulus(model, t, cache=cache, **run_settings(accuracy))
    else:
        p = dataclasses.replace(p, t_read=max(p.t_read, float(t[-1])))
        vals = p.reading_stress(model, t, cache=cache, **run_settings(accuracy))
    if p.step is None:  # G(t) [Pa]: the modulus stress_scale/strain_scale
        return scaling.stress_scale / scaling.strain_scale * vals
    if kind == "modulus":
        return scaling.stress_scale * vals / probe.step
    return scaling.stress_scale * vals
