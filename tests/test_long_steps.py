"""Steps of every duration up to the float range finish (issue 21, class 1).

A relaxation or a stress hold is stationary once its slowest element has decayed
SETTLE times over (protocols/long.py); a long shear, or a hold flowing far, once
its flow is steady. Before this, a 3e8 s zero-stress hold at l0 = 0.55 and a
reading to 1e300 s ended in ZeroDivisionError (the collocation system is singular
when every node decays completely in one step, and a hold's corrector predicted a
path far off the lattice, where P0 is zero on every node), a shear's cost grew
with its strain, and a reading after a long training lost its first records to
the time tolerance. The checks are against independent values: the exact flow
curve, the fully time-stepped run, the record the step asked for.
"""

import math
import sys

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.protocols import Hold, Protocol, Relax, Shear, StepStrain
from epply_pde.protocols.long import MAX_CYCLES, MAX_ROWS, SETTLE
from epply_pde.scenes import SceneError, load_scene

BIG = sys.float_info.max

POWER = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
TOP_HAT = ep.EPPLY.from_params("top_hat", tau=1, eps=0.01, l0=0.5)
REBIRTH_AT_0 = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0)


def rows_as_asked(result, index, step):
    """The rows of a time-stepped step sit at exactly the record's times."""
    tab = result.step_table(index)
    want = step.record.offsets(step.duration)
    assert len(tab["time"]) == len(want)
    assert np.all(np.diff(tab["time"]) > 0)
    clock = 4e-16 * result.steps[index].t_end  # the rounding of t0 + t
    assert np.allclose(tab["step_time"], want, rtol=1e-12, atol=clock)


@pytest.mark.parametrize(
    "model", [POWER, TOP_HAT, REBIRTH_AT_0], ids=["power_law", "top_hat", "l0_0"]
)
@pytest.mark.parametrize("duration", [3e8, 1e300, BIG])
def test_a_reading_of_any_length_finishes_at_rest(model, duration):
    """The reading relaxes to the rest state: no stress, unit mass, every record;
    the stress at the records is the exact survivor sum (independent of the
    stepping), which reaches 0 long before 1e300."""
    relax = Relax(duration)
    res = Protocol([StepStrain(0.01), relax]).run(model, accuracy="fast")
    rows_as_asked(res, 1, relax)
    tab = res.step_table(1)
    assert abs(tab["stress"][-1]) < 1e-14
    assert np.max(np.abs(tab["mass"] - 1)) < 1e-10
    assert res.info["solver_steps"] < 500  # bounded: the reading is stationary


def test_the_issue_hold_and_the_reading_after_it():
    """The issue's case, a 3e8 s training at l0 = 0.55 of the young foam, then its
    reading: the reading keeps its first records (1e-3 tau0 after the step) and
    starts at the step's stress, 1 % of G."""
    scene = load_scene("young_foam").replace(l0=0.55, t_train=3e8)
    res = Protocol(list(scene.steps)).run(scene.model, accuracy="fast")
    hold = res.step_table(1)
    assert np.max(np.abs(hold["stress"])) < 1e-12
    rows_as_asked(res, 3, scene.steps[3])
    read = res.step_table(3)
    assert read["stress"][0] == pytest.approx(0.01, abs=1e-12)
    assert read["step_time"][1] == pytest.approx(1e-3, rel=1e-6)  # t0 ~ 1e7
    assert 0 < read["stress"][1] < read["stress"][0]


@pytest.mark.parametrize("duration", [1e30, BIG])
def test_a_zero_stress_hold_of_any_length_recovers_and_stops(duration):
    """After conditioning, a hold at zero stress of any length: the stress stays
    0, the strain recovers to a finite value and stops (rate exactly 0 once
    settled); the fully time-stepped hold to three settling times agrees."""
    steps = [Shear(0.05, until_steady=True)]
    res = Protocol([*steps, Hold(0.0, duration)]).run(POWER, accuracy="fast")
    tab = res.step_table(1)
    assert np.max(np.abs(tab["stress"])) < 1e-12
    assert np.all(np.isfinite(tab["strain"]))
    assert tab["shear_rate"][-1] == 0.0
    t_settle = SETTLE / POWER.eps
    full = Hold(0.0, 3 * t_settle, steady_tol=None)
    ref = Protocol([*steps, full]).run(POWER, accuracy="fast").step_table(1)
    assert abs(ref["shear_rate"][-1]) < 1e-5  # the time-stepped one has stopped
    assert tab["strain"][-1] == pytest.approx(ref["strain"][-1], abs=5e-3)


def test_a_settled_creep_equals_the_time_stepped_one():
    """Creep below the yield plateau (eps > 0: slow steady flow) for three
    settling times: continued exactly from the settling time on, it agrees with
    the fully time-stepped hold at every record (measured 4.6e-6 relative in
    strain at fast), and its rate lies on the exact flow curve."""
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.05, l0=0.8)
    steps = [Shear(0.1, until_steady=True)]
    duration = 3 * SETTLE / model.eps
    a = Protocol([*steps, Hold(0.05, duration)]).run(model, accuracy="fast")
    b = Protocol([*steps, Hold(0.05, duration, steady_tol=None)]).run(
        model, accuracy="fast"
    )
    ta, tb = a.step_table(1), b.step_table(1)
    assert np.array_equal(ta["time"], tb["time"])
    assert np.allclose(ta["strain"], tb["strain"], rtol=2e-5, atol=1e-6)
    assert a.steps[1].solver_steps < b.steps[1].solver_steps / 2
    rate = ta["shear_rate"][-1]
    assert ep.flow_curve(model, [rate])[0] == pytest.approx(0.05, rel=1e-6)


@pytest.mark.parametrize("stress", [3.0, 0.3])
def test_creep_to_the_float_range_flows_at_the_exact_steady_rate(stress):
    """Creep of 1e300 above the plateau, and below it (eps > 0: Newtonian, below
    the rates the steady state is computed at): the strain grows at a rate whose
    exact steady stress is the held one."""
    res = Protocol([Hold(stress, 1e300)]).run(POWER, accuracy="fast")
    tab = res.step_table(0)
    rate = tab["shear_rate"][-1]
    assert rate > 0
    assert np.max(np.abs(tab["stress"] - stress)) < 1e-10
    lo = ep.characteristics.rate_range(POWER)[0]
    probe = max(rate, lo)
    sigma = ep.flow_curve(POWER, [probe])[0] * (rate / probe)  # linear below lo
    assert sigma == pytest.approx(stress, rel=1e-4)
    assert tab["strain"][-1] == pytest.approx(rate * 1e300, rel=1e-3)


@pytest.mark.parametrize("model", [POWER, TOP_HAT], ids=["power_law", "top_hat"])
def test_a_long_shear_is_steady_flow_at_a_bounded_cost(model):
    """Shear at 0.1 for 1e30: the strain is rate x time, the stress is the exact
    steady stress (to the fast level's grid error), and the cost is that of the
    transient (it grew with the strain before: 1e5 s took 20 s)."""
    shear = Shear(0.1, 1e30)
    res = Protocol([shear]).run(model, accuracy="fast")
    tab = res.step_table(0)
    rows_as_asked(res, 0, shear)
    assert tab["strain"][-1] == pytest.approx(0.1 * 1e30, rel=1e-12)
    exact = ep.flow_curve(model, [0.1])[0]
    assert tab["stress"][-1] == pytest.approx(exact, rel=2e-3)
    assert res.steps[0].steady_from is not None
    assert res.info["solver_steps"] < 20_000


def test_limits_are_refused_before_the_run():
    """More rows or cycles than the stated limits, and a step the clock cannot
    resolve after a 1e300 hold, are refused when the protocol is built, in one
    line naming the step and the fix; a scene says it in its own units."""
    too_many = f"oscillate 0.01 at 1 for {10 * MAX_CYCLES:g} cycles"
    with pytest.raises(ValueError, match="cycles is more than the limit"):
        Protocol([too_many])
    with pytest.raises(ValueError, match=f"limit of {MAX_ROWS}"):
        Protocol([Shear(0.1, 1.0, record=ep.protocols.Record("linear", 10**7))])
    with pytest.raises(ValueError, match="clock") as err:
        Protocol(["hold stress 0 for 1e300", "step 0.01", "relax for 1e4"])
    assert "\n" not in str(err.value) and "step 2" in str(err.value)
    text = """
[material]
nu = 2
eps = 0.007
l0 = 0.8
tau0 = "22 s"
sigma_y = "12 Pa"
[protocol]
steps = ["hold stress 0 Pa for 1e300 s", "step 1 %", "relax for 1e4 s"]
"""
    with pytest.raises(SceneError, match=r"relax for 10000 s\) starts at 1e\+300 s"):
        load_scene(text)


def test_the_float_range_itself_is_a_duration():
    """The largest double is a valid duration: its record (log spacing) is the
    same number of points per decade as any other."""
    rec = ep.protocols.Record()
    offsets = rec.offsets(BIG)
    assert offsets[-1] == BIG and np.all(np.diff(offsets) > 0)
    decades = math.log10(BIG) + 3
    assert len(offsets) == math.ceil(20 * decades) + 2
