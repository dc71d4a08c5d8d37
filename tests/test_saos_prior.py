"""SAOS after a stated prior protocol (issue 11, item 5): the prediction is the
moduli of the state at each point's measurement time, checked against
time-stepped small-amplitude oscillations; the rest-state limits; a fit; the CLI.

Why the state at the measurement time: at zero rate the linear response to a
strain history is sigma(t) = int G(t, s) dgamma(s), where G(t, s) is the exact
step response of the state at s (the survivor sum: reborn elements carry no
stress and do not see a strain made before their birth). An oscillation read
over a few periods before t weighs s within those periods, so it measures the
moduli of the state near t, not of the state when the oscillation began.
"""

import json
import math

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.cli import main
from epply_pde.fitting import FitOptions, SAOSCurve, fit_saos
from epply_pde.fitting.readings import prior_in_model_units, saos_reading
from epply_pde.protocols import Hold, Oscillate, Protocol, Record, Relax, Shear
from epply_pde.response import moduli_from_waveform, saos
from epply_pde.units import Scaling

MODEL = dict(nu=2.0, eps=0.01, l0=0.5)
PRIOR = [Shear(0.05, until_steady=True), Hold(0.0, 10.0)]  # model units


@pytest.fixture(scope="module")
def material():
    return ep.EPPLY.from_params("power_law", **MODEL)


def oscillation_moduli(model, prior, omega, cycles=6, skip=2, amp=1e-5):
    """G', G'' read off a time-stepped oscillation after `prior`, over cycles
    skip..cycles, with the unperturbed relaxation (the residual stress of the
    trained state) subtracted: what a rheometer reads in the linear regime."""
    grid = Protocol(prior).grid_for(model, "accurate")
    n = 64 * cycles
    duration = 2 * math.pi * cycles / omega
    rec = Record(spacing="linear", points=n)
    osc = Protocol([*prior, Oscillate(amp, omega, cycles, record=rec)]).run(
        model, accuracy="accurate", grid=grid
    )
    rel = Protocol([*prior, Relax(duration, record=rec)]).run(
        model, accuracy="accurate", grid=grid
    )
    to, tr = osc.step_table("oscillate"), rel.step_table("relax")
    t = to["step_time"]
    ds = to["stress"] - np.interp(t, tr["step_time"], tr["stress"])
    keep = t >= skip * 2 * math.pi / omega
    strain = to["strain"][keep] - to["strain"][keep].mean()
    gp, gpp = moduli_from_waveform(t[keep], strain, ds[keep], omega)
    return gp, gpp, 0.5 * (t[keep][0] + t[-1])


@pytest.mark.parametrize("omega", [0.3, 3.0])
def test_an_oscillation_measures_the_moduli_of_the_state_at_its_time(material, omega):
    gp, gpp, t_mid = oscillation_moduli(material, PRIOR, omega)
    at_mid = saos_reading(material, [omega], PRIOR, "accurate", [t_mid])
    at_start = saos_reading(material, [omega], PRIOR, "accurate", None)
    assert at_mid[0][0] == pytest.approx(gp, rel=3e-3)
    assert at_mid[1][0] == pytest.approx(gpp, rel=0.03)
    # the state ages: the moduli when the oscillation began are far off in G''
    assert abs(at_start[1][0] / gpp - 1) > 0.15


def test_rest_limits(material):
    w = np.logspace(-3, 1, 9)
    rest = saos(material, w)
    # a prior that leaves the rest state, and a long rest after conditioning
    for prior, t in (([Relax(5.0)], None), (PRIOR, 4000.0)):
        times = None if t is None else np.full(w.size, t)
        gp, gpp = saos_reading(material, w, prior, "accurate", times)
        np.testing.assert_allclose(gp, rest.storage, rtol=3e-3)
        np.testing.assert_allclose(gpp, rest.loss, rtol=3e-3)


def test_the_prior_is_converted_to_model_units_once():
    sc = Scaling(tau0=20.0, stress_scale=50.0, strain_scale=0.1)
    prior = prior_in_model_units((Shear(0.05, until_steady=True), Hold(1.0, 200.0)), sc)
    assert prior[0].rate == pytest.approx(0.05 * 20.0 / 0.1)
    assert prior[1].stress == pytest.approx(1.0 / 50.0)
    assert prior[1].duration == pytest.approx(10.0)
    assert prior[1].record.times == ()


TAU0, S, STRAIN = 20.0, 50.0, 0.1
SI_PRIOR = (Shear(0.05, until_steady=True), Hold(0.0, 200.0))  # 1/s, s


@pytest.fixture(scope="module")
def sweep():
    """A sweep from high to low frequency over 600 s after the prior, 1 % noise."""
    model = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.01, l0=0.6)
    sc = Scaling(TAU0, S, STRAIN)
    w = np.logspace(0, -4, 13)
    times = np.linspace(0.0, 600.0, 13)
    prior = prior_in_model_units(SI_PRIOR, sc)
    gp, gpp = saos_reading(model, w * TAU0, prior, "accurate", times / TAU0)
    rng = np.random.default_rng(3)
    noise = np.exp(0.01 * rng.standard_normal((2, w.size)))
    return w, S / STRAIN * gp * noise[0], S / STRAIN * gpp * noise[1], times


def test_fit_after_a_prior_recovers_modulus_and_relaxation_time(sweep):
    w, gp, gpp, times = sweep
    options = FitOptions(starts=2, screen=8, accuracy="default")
    fit = fit_saos(w, gp, gpp, prior=SI_PRIOR, times=times, options=options)
    assert fit.rms_log_residual < 0.015
    for name, true in (("modulus", S / STRAIN), ("relaxation_time", TAU0 / 0.01)):
        p = fit.derived[name]
        assert abs(p.value - true) < 3 * p.error + 0.03 * true, (name, p)
    assert any("after shear at 0.05 1/s until steady" in n for n in fit.notes)


def test_bad_priors_and_times_are_refused():
    w, g = np.logspace(-2, 0, 4), np.ones(4)
    with pytest.raises(TypeError, match="not a protocol step"):
        SAOSCurve(w, g, g, prior=("shear at 1 1/s until steady",))
    with pytest.raises(ValueError, match="one measurement time"):
        SAOSCurve(w, g, g, prior=SI_PRIOR, times=[0.0, 1.0])
    with pytest.raises(ValueError, match=r"times\[1\] = -1"):
        SAOSCurve(w, g, g, prior=SI_PRIOR, times=[0.0, -1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="rest state does not age"):
        SAOSCurve(w, g, g, times=[0.0, 1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="starts from rest"):
        SAOSCurve(w, g, g, prior=Protocol([Relax(1.0)], initial="post_hop"))


def _write_sweep(path, sweep):
    w, gp, gpp, times = sweep
    lines = [
        "Time [s],Angular frequency [rad/s],Storage modulus [Pa],Loss modulus [Pa]"
    ]
    lines += [
        f"{t:.6g},{a:.8g},{b:.8g},{c:.8g}" for t, a, b, c in zip(times, w, gp, gpp)
    ]
    path.write_text("\n".join(lines) + "\n")


def test_cli_states_the_prior_by_flags_steps_or_scene(tmp_path, sweep, capsys):
    from epply_pde.cli import build_parser
    from epply_pde.cli.fit_kinds import _prior_flags, saos_prior

    data = tmp_path / "sweep.csv"
    _write_sweep(data, sweep)
    parser = build_parser()
    scene = tmp_path / "prior.toml"
    scene.write_text(
        '[material]\nwell = "power_law"\nnu = 2\neps = 0.01\nl0 = 0.6\n'
        "tau0 = 20\nstress_scale = 50\nstrain_scale = 0.1\n[protocol]\nsteps = [\n"
        '  "shear at 0.05 1/s until steady",\n  "hold stress 0 Pa for 200 s",\n]\n'
    )
    forms = [
        ["--rate", "0.05", "--t-train", "200"],
        ["--prior", "shear at 0.05 1/s until steady; hold stress 0 Pa for 200 s"],
        ["--scene", str(scene)],
    ]
    got = []
    for extra in forms:
        args = parser.parse_args(["fit", "saos", str(data), *extra, "--json", "x"])
        got.append(saos_prior(args))
    for steps in got:
        assert [s.kind for s in steps] == ["shear", "hold"]
        assert steps[0].rate == pytest.approx(0.05)
        assert steps[1].duration == pytest.approx(200.0)
    # in `epply fit joint` --rate is the start-up's: the prior is --saos-prior
    args = parser.parse_args(["fit", "joint", "--saos", str(data), "--rate", "0.05",
                              "--saos-prior", forms[1][1], "--json", "x"])  # fmt: skip
    steps = saos_prior(_prior_flags(args))
    assert [s.kind for s in steps] == ["shear", "hold"]
    args = parser.parse_args(["fit", "joint", "--saos", str(data), "--rate", "0.05",
                              "--json", "x"])  # fmt: skip
    assert saos_prior(_prior_flags(args)) == ()
    for bad, msg in (
        (["--rate", "0.05", "--prior", "step 1 %"], "state the prior protocol once"),
        (["--t-train", "200"], "needs --rate"),
        (["--prior", "shear at 0.05 until steady"], "prior step 1"),
        (["--wait", "10"], "needs the prior protocol"),
    ):
        args = parser.parse_args(["fit", "saos", str(data), *bad, "--json", "x"])
        with pytest.raises(Exception, match=msg):
            saos_prior(args)
    out = tmp_path / "fit.json"
    code = main(["fit", "saos", str(data), *forms[0], "--accuracy", "default",
                 "--starts", "1", "--screen", "4", "--json", str(out)])  # fmt: skip
    assert code == 0
    report = json.loads(out.read_text())
    assert "measured 0 s to 600 s after" in capsys.readouterr().out
    assert report["rms_log_residual"] < 0.03


def test_a_too_coarse_optimiser_accuracy_is_corrected_and_said(sweep):
    """At 'fast' the trained state's moduli are off by more than the noise: the
    fast optimum is moved to the check accuracy's by a defect correction, and a
    difference too large to trust is a WARNING in the notes and the summary."""
    w, gp, gpp, times = sweep
    options = FitOptions(starts=1, screen=4, accuracy="fast")
    fit = fit_saos(w, gp, gpp, prior=SI_PRIOR, times=times, options=options)
    note = next(n for n in fit.notes if "defect correction" in n)
    dev = float(note.split("|d ln| = ")[1].split(";")[0])
    assert ("WARNING" in note) == (dev > 0.05)
    assert ("WARNING" in fit.summary()) == (dev > 0.05)
    assert any(p.get("accuracy") == "default" for p in fit.starts)


@pytest.mark.parametrize("well", ["power_law", "top_hat", "smoothed"])
def test_moduli_are_even_in_the_direction_of_the_prior(well):
    """G' and G'' are even under l -> -l: after conditioning at -rate they equal
    those after +rate (the lattice is mirrored, so to round-off)."""
    kw = {"nu": 2.0} if well == "power_law" else {}
    m = ep.EPPLY.from_params(well, eps=0.01, l0=0.5, **kw)
    w, at = np.logspace(-3, 1, 7), np.full(7, 3.0)
    sign = [[Shear(r, until_steady=True), Hold(0.0, 10.0)] for r in (0.05, -0.05)]
    up = saos_reading(m, w, sign[0], "default", at)
    down = saos_reading(m, w, sign[1], "default", at)
    np.testing.assert_allclose(up, down, rtol=1e-8)
