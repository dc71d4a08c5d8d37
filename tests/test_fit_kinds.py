"""Every data kind, alone or jointly (issue 11, item 5): SAOS, start-up, creep,
residual-stress-probe readings and joint fits with a flow curve.

Synthetic data come from the simulation layers directly (``response.saos``,
``StartUp.run``, ``Creep.run``, ``ResidualStressProbe.reading_stress``,
``flow_curve``), not through the fits' readings, with 1 % seeded log-normal noise.
Each fit must reach the noise level (rms log residual about 0.01) and recover what
its data determine within 3 of its own 1-sigma errors.
"""

import json
import math

import numpy as np
import pytest

import epply_pde as ep
from epply_pde import datafiles as df
from epply_pde.cli import main
from epply_pde.fitting import (
    FitOptions,
    FlowCurve,
    RelaxationCurve,
    SAOSCurve,
    StartUpCurve,
    fit_creep,
    fit_joint,
    fit_probe,
    fit_saos,
    fit_startup,
)
from epply_pde.protocols import Creep, Record, ResidualStressProbe, StartUp
from epply_pde.response import saos

QUICK = FitOptions(starts=1, screen=4)
NOISE = 0.01
MODEL = dict(nu=2.0, eps=0.01, l0=0.6)
TAU0, S, STRAIN = 20.0, 50.0, 0.1  # s, Pa, strain per model strain


@pytest.fixture(scope="module")
def material():
    return ep.EPPLY.from_params("power_law", **MODEL)


def noisy(values, seed):
    rng = np.random.default_rng(seed)
    return values * np.exp(NOISE * rng.standard_normal(np.shape(values)))


def within(fit, truth, sigmas=3.0):
    """{name: (fitted - true)/error} over fitted and derived values; all finite
    and below `sigmas`."""
    out = {}
    for name, true in truth.items():
        p = fit.parameters.get(name) or fit.derived[name]
        assert p.error is not None and p.error > 0, (name, p)
        out[name] = (p.value - true) / p.error
    assert all(abs(z) < sigmas for z in out.values()), out
    return out


def at_noise(rms, n, p):
    """The rms log residual of a fit to n points with p parameters and 1 %
    noise is about 0.01 sqrt((n - p)/n)."""
    expected = NOISE * math.sqrt((n - p) / n)
    assert 0.5 * expected < rms < 1.5 * NOISE, (rms, expected)


def synthetic_saos(material, seed=0, modulus=S / STRAIN):
    w = np.geomspace(1e-3, 10.0, 16)  # rad/s
    m = saos(material, w * TAU0)
    return w, noisy(modulus * m.storage, seed), noisy(modulus * m.loss, seed + 100)


def synthetic_flow(material, seed=1):
    g = np.geomspace(1e-3, 30.0, 14)  # 1/s
    return g, noisy(S * ep.flow_curve(material, g * TAU0 / STRAIN), seed)


# ------------------------------------------------------------------- SAOS


def test_saos_fits_the_noise_and_recovers_modulus_lifetime_and_l0(material):
    """SAOS of the rest state sees G = S/s, the in-well lifetime tau0/eps and l0;
    it cannot see S and s apart: s is held at 1 and sigma_y is not reported."""
    w, gp, gpp = synthetic_saos(material)
    fit = fit_saos(w, gp, gpp, options=QUICK)
    assert fit.kind == "saos" and set(fit.rms_by_curve) == {"saos"}
    at_noise(fit.rms_log_residual, 2 * w.size, 4)
    within(fit, {"l0": 0.6, "modulus": S / STRAIN,
                 "relaxation_time": TAU0 / 0.01})  # fmt: skip
    assert fit.parameters["strain_scale"].fixed
    # the yield stress is printed and written as undetermined, with the reason
    sy = fit.derived["sigma_y"]
    assert not sy.determined and "S/s" in sy.why
    assert fit.to_dict()["derived"]["sigma_y"]["value"] is None


# --------------------------------------------------------------- start-up


def synthetic_startup(material, rate=0.05, duration=20.0, seed=2):
    """A start-up at `rate` [1/s] (model rate rate tau0/s = 10) to `duration` [s],
    at the recorded times (no interpolation)."""
    run = StartUp(rate * TAU0 / STRAIN, rate * duration / STRAIN, points=400).run(
        material, accuracy="default"
    )
    tab = run.step_table("shear")
    keep = slice(4, None, 14)
    t, stress = TAU0 * tab["step_time"][keep], S * tab["stress"][keep]
    return t, noisy(stress, seed)


def test_startup_alone_sees_the_modulus_and_one_valley_of_the_scales(material):
    """A start-up at one rate sees the elastic slope G = S/s and the overshoot's
    shape (l0); S, s and tau0 slide together along one valley (a larger S with a
    larger s and a slower tau0 keeps the curve), which the fit reports."""
    rate = 0.05
    t, stress = synthetic_startup(material, rate)
    fit = fit_startup(t, stress, rate=rate,
                      options=QUICK.replace(check_accuracy="fast"))  # fmt: skip
    at_noise(fit.rms_log_residual, t.size, 5)
    within(fit, {"l0": 0.6, "modulus": S / STRAIN, "stress_scale": S,
                 "strain_scale": STRAIN})  # fmt: skip
    for name in ("tau0", "stress_scale", "strain_scale"):
        assert "correlated" in fit.poorly_determined.get(name, ""), name


def test_startup_with_a_flow_curve_recovers_every_parameter(material):
    """The flow curve fixes S and tau0/s, the start-up then s: every parameter."""
    rate = 0.05
    t, stress = synthetic_startup(material, rate)
    g, fc = synthetic_flow(material)
    curves = [FlowCurve(g, fc), StartUpCurve(t, stress, rate)]
    fit = fit_joint(curves, options=QUICK.replace(check_accuracy="fast"))
    for rms in fit.rms_by_curve.values():
        at_noise(rms, 14, 3)
    within(fit, {"nu": 2.0, "l0": 0.6, "tau0": TAU0, "stress_scale": S,
                 "strain_scale": STRAIN})  # fmt: skip


# ------------------------------------------------------------------ creep


@pytest.fixture(scope="module")
def creep_data(material):
    """22 strains from 0.1 s to 2000 s under 25 Pa, 1 % noise (fit_kinds.py's)."""
    stress = 25.0
    t = np.geomspace(0.1, 2000.0, 22)
    run = Creep(stress / S, t[-1] / TAU0, record=Record(times=tuple(t / TAU0))).run(
        material, accuracy="default"
    )
    tab = run.step_table("hold")
    strain = STRAIN * np.interp(t / TAU0, tab["step_time"], tab["strain"])
    return t, noisy(strain, 3), stress


def test_creep_above_yield_recovers_every_parameter(creep_data):
    """Creep from rest above the yield stress (S sigma_y(l0) = 19 Pa): the
    elastic jump gives G = S/s, the delayed yielding and the flow give S, tau0,
    l0 and eps."""
    t, strain, stress = creep_data
    fit = fit_creep(t, strain, stress=stress,
                    options=QUICK.replace(check_accuracy="fast"))  # fmt: skip
    at_noise(fit.rms_log_residual, t.size, 5)
    within(fit, {"eps": 0.01, "l0": 0.6, "tau0": TAU0, "stress_scale": S,
                 "strain_scale": STRAIN, "modulus": S / STRAIN})  # fmt: skip


@pytest.mark.parametrize("duration", [100.0, 1e4])  # 1e4: flows far, continued
def test_creep_reading_is_the_protocols_own_run(material, duration):
    """creep_reading sizes the grid with the march's steady rate: the same rate
    to ~1e-6 and the grid Protocol.grid_for chooses; at "default" the strain is
    the plain protocol run's, at "fast" within 3e-4 in ln (its steady-flow test
    at 1e-4 instead of 1e-6)."""
    from epply_pde.fitting import readings
    from epply_pde.grid import Reach, scene_grid, steady_rate
    from epply_pde.protocols import Hold, Protocol

    stress = 0.5
    panels = steady_rate(material, stress)
    march = steady_rate(material, stress, method="march")
    assert march == pytest.approx(panels, rel=1e-5)
    t = np.geomspace(duration / 1e4, duration, 12)
    for acc in ("fast", "default"):
        proto = Protocol([Hold(stress, duration, record=Record(times=tuple(t)))])
        grid = scene_grid(material, accuracy=acc,
                          reach=Reach.start(material).creep(stress, duration,
                                                            rate=march))  # fmt: skip
        assert grid.axes_bounds == proto.grid_for(material, acc).axes_bounds
        assert grid.shape == proto.grid_for(material, acc).shape
        tab = proto.run(material, accuracy=acc).step_table("hold")
        plain = np.interp(t, tab["step_time"], tab["strain"])
        got = readings.creep_reading(material, stress, t, acc)
        dev = np.max(np.abs(np.log(got / plain)))
        assert dev < (3e-4 if acc == "fast" else 1e-12), (acc, dev)


def test_creep_log_slope_is_the_strain_s_time_derivative(material):
    """The creep's exact tau0 column: d ln(strain)/d ln(t) from the recorded
    shear rate equals the centred difference of the strain recorded at t e^-h
    and t e^h in the same run."""
    from epply_pde.fitting.readings import creep_log_slope, creep_reading

    t = np.geomspace(0.01, 150.0, 9)
    h = 1e-3
    both = np.sort(np.concatenate([t * math.exp(-h), t * math.exp(h)]))
    g = creep_reading(material, 0.5, both, "default")
    fd = (np.log(g[1::2]) - np.log(g[::2])) / (2 * h)
    slope = creep_log_slope(material, 0.5, both, "default")
    mid = creep_log_slope(material, 0.5, t, "default")
    assert np.all(slope > 0) and np.max(fd) > 0.1  # the creep accelerates
    np.testing.assert_allclose(0.5 * (slope[::2] + slope[1::2]), fd, atol=1e-4)
    np.testing.assert_allclose(mid, fd, atol=1e-4)


def test_creep_fit_fast_path_agrees_with_the_check_accuracy_path(creep_data):
    """The optimiser at "fast" (the default) and at the check accuracy
    "default" reach the same parameters within a tenth of their errors, and the
    reported rms is the model recomputed at the check accuracy from scratch."""
    from epply_pde.fitting import CreepCurve

    t, strain, stress = creep_data
    fast = fit_creep(t, strain, stress=stress, options=QUICK)
    slow = fit_creep(t, strain, stress=stress,
                     options=QUICK.replace(accuracy="default"))  # fmt: skip
    names = ("eps", "l0", "tau0", "stress_scale", "strain_scale")
    for k in names:
        p, q = fast.parameters[k], slow.parameters[k]
        assert abs(p.value - q.value) < 0.1 * p.error, (k, p, q)
        assert q.error == pytest.approx(p.error, rel=0.2), k
    v = {k: fast.parameters[k].value for k in names}
    model = ep.EPPLY.from_params("power_law", nu=2.0, eps=v["eps"], l0=v["l0"])
    scaling = ep.units.Scaling(tau0=v["tau0"], stress_scale=v["stress_scale"],
                               strain_scale=v["strain_scale"])  # fmt: skip
    r = CreepCurve(t, strain, stress).residuals(model, scaling, 0.0, "default")
    rms = float(np.sqrt(np.mean(r**2)))
    assert fast.rms_by_curve["creep"] == pytest.approx(rms, rel=1e-9)
    assert fast.rms_log_residual == pytest.approx(rms, rel=1e-9)
    at_noise(rms, t.size, 5)


# --------------------------------------------------- probe readings, joint


def test_probe_readings_share_every_parameter(material):
    """A (0,+) reading (from rest) and a (+,+) reading after conditioning and
    training, both at a known step: with the step in the model, S and s apart."""
    rate, t_train, step = 0.5, 20.0, 0.05  # 1/s, s, strain
    t = np.geomspace(0.5, 2e3, 12)
    out = []
    for sign in (0, 1):
        probe = ResidualStressProbe(sign * rate * TAU0 / STRAIN, t_train / TAU0,
                                    step / STRAIN, t[-1] / TAU0)  # fmt: skip
        s = S * probe.reading_stress(material, t / TAU0, accuracy="accurate")
        out.append((t, noisy(s, 4 + sign), step, sign))
    fit = fit_probe(out, rate=rate, t_train=t_train,
                    options=QUICK.replace(refine_evaluations=4))  # fmt: skip
    assert set(fit.rms_by_curve) == {"relaxation_1", "relaxation_2"}
    at_noise(fit.rms_log_residual, 2 * t.size, 5)
    within(fit, {"eps": 0.01, "l0": 0.6, "tau0": TAU0, "stress_scale": S,
                 "strain_scale": STRAIN})  # fmt: skip


def test_joint_flow_curve_and_saos_recover_every_shared_parameter(material):
    """A flow curve sees S and tau0/s, SAOS G = S/s and tau0: together every
    parameter, nu and the strain scale included; one rms per curve."""
    g, fc = synthetic_flow(material)
    w, gp, gpp = synthetic_saos(material)
    fit = fit_joint([FlowCurve(g, fc), SAOSCurve(w, gp, gpp)], options=QUICK)
    assert fit.kind == "joint" and set(fit.rms_by_curve) == {"flow_curve", "saos"}
    for rms in fit.rms_by_curve.values():
        at_noise(rms, 14, 3)
    within(fit, {"nu": 2.0, "eps": 0.01, "l0": 0.6, "tau0": TAU0,
                 "stress_scale": S, "strain_scale": STRAIN})  # fmt: skip
    d = fit.to_dict()
    assert set(d["rms_log_residual_by_curve"]) == {"flow_curve", "saos"}
    assert [c["curve"] for c in d["curves"]] == ["flow_curve", "saos"]


def test_weights_decide_between_inconsistent_curves(material):
    """SAOS of a material 30 % stiffer than the flow curve's: the heavier curve
    is fitted to its noise, the lighter one carries the misfit."""
    g, fc = synthetic_flow(material)
    w, gp, gpp = synthetic_saos(material, modulus=1.3 * S / STRAIN)
    curves = [FlowCurve(g, fc), SAOSCurve(w, gp, gpp)]
    fits = {
        k: fit_joint(curves, weights=ws, nu=2.0, options=QUICK)
        for k, ws in (("saos", {"saos": 100.0}), ("flow", [100.0, 1.0]))
    }
    heavy_saos, heavy_flow = fits["saos"].rms_by_curve, fits["flow"].rms_by_curve
    assert heavy_saos["saos"] < heavy_flow["saos"]
    assert heavy_flow["flow_curve"] < heavy_saos["flow_curve"]
    assert heavy_saos["saos"] < 2 * NOISE
    with pytest.raises(ValueError, match="2 weights for 1 curves"):
        fit_joint([curves[1]], weights=[1, 2])
    with pytest.raises(ValueError, match=r"weight=-1\.0 must be a positive number"):
        SAOSCurve(w, gp, gpp, weight=-1)


def test_curves_refuse_bad_input():
    t = np.geomspace(1, 100, 6)
    probe = ResidualStressProbe(0, 0, None, 100)
    with pytest.raises(ValueError, match=r"times\[4\] = 10 is not after"):
        RelaxationCurve([1, 2, 3, 10, 10, 20], t, probe, "modulus")
    with pytest.raises(ValueError, match="stress readings need the step strain"):
        RelaxationCurve(t, t, probe, "stress")
    with pytest.raises(ValueError, match="opposite signs; a start-up from rest"):
        fit_startup(t, t, rate=-1.0)
    for kw in ({"solvent": True}, {"fixed": {"eta_s": 1.0}}):
        with pytest.raises(ValueError, match="not supported"):
            fit_joint([ep.fitting.CreepCurve(t, t, 1.0)], **kw)
    with pytest.raises(ValueError, match="without its step strain"):
        fit_probe([(t, t, None, 1)], rate=1, t_train=0)


# --------------------------------------------------------------- files, CLI


def write_saos(path, w, gp, gpp, hz=False):
    head = "Frequency [Hz]" if hz else "Angular frequency [rad/s]"
    x = w / (2 * np.pi) if hz else w
    rows = [f"{a:.8g},{b:.8g},{c:.8g}" for a, b, c in zip(x, gp, gpp)]
    path.write_text(f"{head},Storage modulus [Pa],Loss modulus [Pa]\n"
                    + "\n".join(rows) + "\n")  # fmt: skip
    return path


def test_cli_fit_saos_from_hz_and_joint_with_a_flow_curve(tmp_path, material, capsys):
    w, gp, gpp = synthetic_saos(material)
    f = write_saos(tmp_path / "saos.csv", w, gp, gpp, hz=True)
    assert np.allclose(df.read_saos(f).omega, w, rtol=1e-7)  # Hz x 2 pi
    out = tmp_path / "saos.json"
    png = str(tmp_path / "saos.png")
    # two starts: one from a random screen of four can settle in the degenerate
    # Maxwell basin (l0 -> 0: every element in the well at one rate)
    code = main(["fit", "saos", str(f), "--json", str(out), "--plot", png,
                 "--starts", "2", "--screen", "4"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    d = json.loads(out.read_text())
    assert d["fit"] == "saos" and d["rms_log_residual_by_curve"]["saos"] < 0.015
    assert d["parameters"]["strain_scale"]["fixed"]
    assert (tmp_path / "saos.png").stat().st_size > 0
    g, fc = synthetic_flow(material)
    flow = tmp_path / "flow.csv"
    rows = "\n".join(f"{a:.8g},{b:.8g}" for a, b in zip(g, fc))
    flow.write_text(f"rate [1/s],stress [Pa]\n{rows}\n")
    out = tmp_path / "joint.json"
    code = main(["fit", "joint", "--flow-curve", str(flow), "--saos", str(f),
                 "--json", str(out), "--starts", "1", "--screen", "4",
                 "--weight", "saos=2"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    d = json.loads(out.read_text())
    assert set(d["rms_log_residual_by_curve"]) == {"flow_curve", "saos"}
    assert [c["weight"] for c in d["curves"]] == [1.0, 2.0]
    s = d["parameters"]["strain_scale"]
    assert abs(s["value"] - STRAIN) < 3 * s["uncertainty"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["startup", "{f}"], "states no start-up shear rate"),
        (["creep", "{f}"], "states no creep stress"),
        (["probe", "{f}"], "--rate R (the conditioning rate"),
        (["joint"], "give the curves"),
        (["joint", "--startup", "{f}"], "--startup needs --rate"),
        (["joint", "--saos", "{f}", "--weight", "flow_curve=2"], "the curves are saos"),
    ],
)
def test_cli_kinds_refuse_in_one_line(tmp_path, capsys, material, args, message):
    w, gp, gpp = synthetic_saos(material)
    f = write_saos(tmp_path / "d.csv", w, gp, gpp)
    if args[0] == "startup":
        f.write_text("time [s],strain,stress [Pa]\n1,0.1,2\n2,0.2,3\n")
    if args[0] == "creep":
        f.write_text("time [s],strain\n1,0.1\n2,0.2\n")
    args = [a.format(f=f) for a in args]
    out = tmp_path / "o.json"
    assert main(["fit", *args, "--json", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("reader", "text", "kw"),
    [
        (df.read_saos, "omega [rad/s],G' [Pa],G'' [Pa]\n1,2,3\n2,x7,4\n", {}),
        (df.read_startup, "time [s],stress [Pa]\n1,2\n2,x7\n", {"rate": 1}),
        (df.read_creep, "time [s],strain\n1,0.1\n2,x7\n", {"stress": 1}),
        (df.read_probe, "time [s],stress [Pa]\n1,2\n2,x7\n", {}),
    ],
)
def test_readers_refuse_a_bad_file_naming_the_line(tmp_path, reader, text, kw):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(df.DataFileError, match="line 3") as err:
        reader(p, **kw)
    assert "\n" not in str(err.value)


def test_cli_fit_probe_reads_step_and_direction_from_the_file(tmp_path, material):
    """A probe file with a (0,+) reading at a 5 % step (a step from rest, read by
    its section title): `epply fit probe` fits it, the step from the file."""
    t = np.geomspace(0.5, 2e3, 12)
    probe = ResidualStressProbe(0.0, 0.0, 0.05 / STRAIN, t[-1] / TAU0)
    s = noisy(S * probe.reading_stress(material, t / TAU0), 6)
    rows = "\n".join(f"{a:.8g}\t{b:.8g}" for a, b in zip(t, s))
    f = tmp_path / "rsp.txt"
    head = "[step]\nStep name\t(0,+) step 5 %\nStep time\tStress\ns\tPa"
    f.write_text(f"{head}\n{rows}\n")
    assert df.read_probe(f).readings[0].step == pytest.approx(0.05)
    out = tmp_path / "rsp.json"
    code = main(["fit", "probe", str(f), "--rate", "1", "--t-train", "0", "--json",
                 str(out), "--starts", "1", "--screen", "4"])  # fmt: skip
    assert code == 0
    d = json.loads(out.read_text())
    assert d["curves"][0]["probe"].startswith("step from rest, step 0.05")
    assert d["rms_log_residual_by_curve"]["relaxation"] < 1.5 * NOISE
    m = d["derived"]["modulus"]
    assert abs(m["value"] - S / STRAIN) < 3 * m["uncertainty"]


def test_cli_fit_probe_takes_the_protocol_from_a_scene(tmp_path, material):
    """`epply fit probe FILE --scene S`: the scene's conditioning rate, training
    and step (in its units) state the probe, as --rate/--t-train/--step do."""
    from epply_pde.cli.fit_kinds import scene_probe

    rate, t_train, step = 0.5, 20.0, 0.05  # 1/s, s, strain
    t = np.geomspace(0.5, 2e3, 12)
    probe = ResidualStressProbe(rate * TAU0 / STRAIN, t_train / TAU0, step / STRAIN,
                                t[-1] / TAU0)  # fmt: skip
    s = noisy(S * probe.reading_stress(material, t / TAU0, accuracy="accurate"), 8)
    rows = "\n".join(f"{a:.8g}\t{b:.8g}" for a, b in zip(t, s))
    f = tmp_path / "rsp.txt"
    f.write_text(f"[reading]\nStep name\t(+,+)\nStep time\tStress\ns\tPa\n{rows}\n")
    scene = tmp_path / "probe.toml"
    scene.write_text(
        '[material]\nwell = "power_law"\nnu = 2\neps = 0.01\nl0 = 0.6\ntau0 = 20\n'
        "stress_scale = 50\nstrain_scale = 0.1\n[protocol]\nsteps = [\n"
        '  "shear at -30 1/min until steady",\n  "hold stress 0 Pa for 20000 ms",\n'
        '  "step 5 %",\n  "relax for 2000 s",\n]\n'
    )
    stated = scene_probe(scene)  # units converted by the scene, once
    want = {"rate": rate, "t_train": t_train, "step": step, "t_read": 2000.0}
    assert stated == pytest.approx(want)
    out = tmp_path / "rsp.json"
    code = main(["fit", "probe", str(f), "--scene", str(scene), "--json", str(out),
                 "--starts", "1", "--screen", "4"])  # fmt: skip
    assert code == 0
    d = json.loads(out.read_text())
    assert d["curves"][0]["probe"].startswith(
        "conditioning at 0.5 1/s, training 20 s, step 0.05"
    )
    assert d["rms_log_residual_by_curve"]["relaxation"] < 1.5 * NOISE
    not_probe = tmp_path / "startup.toml"
    material_only = scene.read_text().split("[protocol]")[0]
    not_probe.write_text(material_only + '[protocol]\nsteps = ["step 5 %"]\n')
    assert main(["fit", "probe", str(f), "--scene", str(not_probe), "--json",
                 str(out)]) == 2  # fmt: skip
    assert main(["fit", "probe", str(f), "--scene", str(scene), "--rate", "1",
                 "--json", str(out)]) == 2  # fmt: skip


def test_a_reading_through_zero_is_fitted():
    """A (-,+) probe after a small step passes from positive down through
    negative values [Owens 2025, Fig. 3b] (old foam: eps = 5e-4, l0 = 0.35).
    Fitted with its (+,+) twin on asinh(value/floor), which is the log residual
    far from zero: at the truth the residuals are the noise; with tau0 and s
    known (a small step alone slides S, s and tau0 along a valley), the fit
    reaches the noise and recovers eps, l0 and S."""
    model = ep.EPPLY.from_params("power_law", nu=2.0, eps=5e-4, l0=0.35)
    tau0, s_pa, strain = 22.0, 25.0, 1.0
    rate, t_train, step = 0.01 * strain / tau0, tau0, 0.003 * strain  # 1/s, s
    t = np.geomspace(0.01, 1363.0, 24) * tau0
    readings = []
    for sign in (-1, 1):
        probe = ResidualStressProbe(sign * rate * tau0 / strain, t_train / tau0,
                                    step / strain, t[-1] / tau0)  # fmt: skip
        s = s_pa * probe.reading_stress(model, t / tau0, accuracy="accurate")
        readings.append((t, noisy(s, 11 + sign), step, sign))
    minus = readings[0][1]
    assert minus[0] > 0 > minus[-6]  # through zero
    probe = ResidualStressProbe(-rate, t_train, step, t[-1])
    curve = RelaxationCurve(t, minus, probe)
    assert curve.sign == 0 and curve.floor == pytest.approx(0.01 * np.abs(minus).max())
    truth = ep.units.Scaling(tau0, s_pa, strain)
    r = curve.residuals(model, truth, 0.0, "default")
    assert np.sqrt(np.mean(r**2)) < 1.5 * NOISE
    fit = fit_probe(readings, rate=rate, t_train=t_train,
                    fixed={"tau0": tau0, "strain_scale": strain},
                    options=QUICK.replace(screen=8, accuracy="default"))  # fmt: skip
    for rms in fit.rms_by_curve.values():
        assert rms < 1.5 * NOISE
    within(fit, {"eps": 5e-4, "l0": 0.35, "stress_scale": s_pa})
    d = fit.to_dict()
    assert d["curves"][0]["through_zero"]["residual"] == "asinh(value/floor)"
    from epply_pde.fitting.plot import plot_fit

    fig = plot_fit(fit)  # two curves of one kind; the one through zero on symlog
    assert [ax.get_yscale() for ax in fig.axes[:2]] == ["symlog", "log"]
    with pytest.raises(ValueError, match="positive stress"):
        RelaxationCurve(t, minus, probe, floor=-1.0)
    with pytest.raises(ValueError, match="takes no floor"):
        RelaxationCurve(t, readings[1][1], probe, floor=0.1)
