"""The reference models (epply_pde.fitting.reference) against independent physics.

Each model's curve is checked against an independent route to it: numerical Fourier
transforms of the relaxation moduli (SAOS), Boltzmann superposition (the gel's
creep), complex arithmetic (the fractional Maxwell model), scipy's LSODA solver on
the Saramito ODE (start-up, creep), and derived limits (Bingham = HB at n = 1,
Casson's high-rate slope, the elastic slope and the plateau of a start-up). Each fit
recovers its own parameters from noisy synthetic data made by those independent
routes, with errors that match the scatter, and the real curves of
tests/data/real/ fit (provenance in its README).
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.special import gamma

from epply_pde.fitting.flow import information_criteria
from epply_pde.fitting.reference import (
    KINDS,
    ReferenceFit,
    fit_reference,
    fit_references,
    models,
)
from epply_pde.units import fit_herschel_bulkley

REAL = Path(__file__).parent / "data" / "real"


def model(kind, name, conditions=None, **params):
    """A ReferenceFit holding given parameters, to evaluate a model's curve."""
    ps = {k: (v, None, "") for k, v in params.items()}
    return ReferenceFit(name, "", ps, len(ps) + 1, 0, math.nan, math.nan, math.nan,
                        kind, conditions or {})  # fmt: skip


def noisy(y, sigma=0.01, seed=1):
    """y with independent log-normal noise of width sigma."""
    rng = np.random.default_rng(seed)
    return y * np.exp(sigma * rng.standard_normal(np.shape(y)))


def assert_recovers(fit, truth, rel, tight=None):
    """Those in `tight` (default all) within `rel`, and every true parameter within
    4 reported sigma (unless one is at a bound: the errors are conditional then)."""
    bound = any("bound" in note for note in fit.notes)
    for k, v in truth.items():
        got, err, _ = fit.parameters[k]
        if tight is None or k in tight:
            assert got == pytest.approx(v, rel=rel), (k, got, v)
        if err is not None and not bound:
            assert abs(got - v) < 4 * err, (k, got, err, v)


def test_every_kind_has_the_field_models():
    need = {
        "flow_curve": {"herschel_bulkley", "bingham", "casson"},
        "relaxation": {"maxwell", "stretched_exponential", "power_law_gel"},
        "saos": {"maxwell", "power_law_gel", "fractional_maxwell"},
        "startup": {"saramito"},
        "creep": {"saramito_solvent"},
    }
    assert set(KINDS) == set(need)
    for kind, names in need.items():
        assert names <= set(models(kind))


# -- flow curves -------------------------------------------------------------------

RATES = np.geomspace(1e-3, 1e3, 31)


def test_herschel_bulkley_recovers_its_parameters_and_bic():
    truth = {"sigma_y": 5.0, "K": 2.0, "n": 0.5}
    s = noisy(5.0 + 2.0 * RATES**0.5)
    fit = fit_reference("flow_curve", "herschel_bulkley", {"rates": RATES, "stress": s})
    assert_recovers(fit, truth, 0.05)
    r = np.log(fit.predict(RATES) / s)
    assert fit.rms_log_residual == pytest.approx(np.sqrt(np.mean(r**2)))
    assert (fit.bic, fit.aic) == pytest.approx(information_criteria(r, 4))
    assert fit.k == 4 and fit.n == RATES.size


def test_herschel_bulkley_errors_match_the_scatter_of_repeated_fits():
    ns, errs = [], []
    for seed in range(40):
        s = noisy(5.0 + 2.0 * RATES**0.5, 0.02, seed)
        fit = fit_reference("flow_curve", "herschel_bulkley",
                            {"rates": RATES, "stress": s})  # fmt: skip
        ns.append(fit.parameters["n"][0])
        errs.append(fit.parameters["n"][1])
    assert np.std(ns, ddof=1) == pytest.approx(np.median(errs), rel=0.3)


def test_bingham_is_herschel_bulkley_at_n_1():
    s = 3.0 + 0.7 * RATES
    hb = fit_reference("flow_curve", "herschel_bulkley", {"rates": RATES, "stress": s})
    bingham = fit_reference("flow_curve", "bingham", {"rates": RATES, "stress": s})
    assert hb.parameters["n"][0] == pytest.approx(1.0, abs=1e-6)
    assert hb.parameters["sigma_y"][0] == pytest.approx(3.0, rel=1e-6)
    assert bingham.parameters["eta_p"][0] == pytest.approx(0.7, rel=1e-6)
    g = np.geomspace(1e-5, 1e5, 7)
    assert bingham.predict(g) == pytest.approx(hb.predict(g), rel=1e-5)


def test_casson_high_rate_slope_is_its_viscosity_and_it_recovers():
    casson = model("flow_curve", "casson", sigma_y=4.0, eta_c=0.3)
    g = 1e10  # slope -> eta_c (1 + sqrt(sigma_y/(eta_c g))), derived
    slope = (casson.predict([2 * g]) - casson.predict([g]))[0] / g
    assert slope == pytest.approx(0.3, rel=1e-4)
    s = noisy((2.0 + np.sqrt(0.3 * RATES)) ** 2)
    fit = fit_reference("flow_curve", "casson", {"rates": RATES, "stress": s})
    assert_recovers(fit, {"sigma_y": 4.0, "eta_c": 0.3}, 0.05)


def test_herschel_bulkley_with_solvent_recovers_it():
    s = noisy(5.0 + 2.0 * RATES**0.4 + 0.05 * RATES, 0.005)
    fit = fit_reference("flow_curve", "herschel_bulkley_solvent",
                        {"rates": RATES, "stress": s})  # fmt: skip
    assert_recovers(fit, {"sigma_y": 5.0, "K": 2.0, "n": 0.4, "eta_s": 0.05}, 0.1)


def test_units_wrapper_is_the_reference_fit_and_keeps_its_n_bounds():
    s = noisy(1.0 + 2.0 * RATES**0.8)
    hb = fit_herschel_bulkley(RATES, s, n_bounds=(0.05, 0.5))
    assert hb.n == pytest.approx(0.5)  # the true 0.8 is outside: held at the bound
    ref = fit_reference("flow_curve", "herschel_bulkley", {"rates": RATES, "stress": s})
    free = fit_herschel_bulkley(RATES, s)
    assert (free.sigma_y, free.k, free.n) == pytest.approx(
        [v for v, _, _ in ref.parameters.values()]
    )


# -- relaxation --------------------------------------------------------------------

TIMES = np.geomspace(1e-2, 1e3, 40)


@pytest.mark.parametrize(
    ("name", "truth", "values"),
    [
        ("maxwell", {"G": 100.0, "tau": 20.0}, 100 * np.exp(-TIMES / 20)),
        ("stretched_exponential", {"G": 100.0, "tau": 20.0, "beta": 0.4},
         100 * np.exp(-((TIMES / 20) ** 0.4))),
        ("stretched_exponential_plateau",
         {"G_e": 30.0, "G": 100.0, "tau": 5.0, "beta": 0.6},
         30 + 100 * np.exp(-((TIMES / 5) ** 0.6))),
        ("power_law_gel", {"S": 50.0, "alpha": 0.2}, 50 * TIMES**-0.2),
    ],
)  # fmt: skip
def test_relaxation_models_recover_their_parameters(name, truth, values):
    data = {"times": TIMES, "values": noisy(values)}
    assert_recovers(fit_reference("relaxation", name, data), truth, 0.1)


def test_plateau_that_is_not_there_goes_to_its_bound():
    data = {"times": TIMES, "values": noisy(100 * np.exp(-((TIMES / 20) ** 0.4)))}
    fit = fit_reference("relaxation", "stretched_exponential_plateau", data)
    assert fit.parameters["G_e"][1] is None
    assert any(n.startswith("G_e") and "lower bound" in n for n in fit.notes)


# -- SAOS --------------------------------------------------------------------------

OMEGA = np.geomspace(1e-2, 1e2, 21)


def fourier(relax, w):
    """G', G'' = w int_0^inf G(t) (sin, cos)(w t) dt, by QUADPACK's QAWF."""
    gp = w * quad(relax, 0, np.inf, weight="sin", wvar=w, limlst=200)[0]
    gpp = w * quad(relax, 0, np.inf, weight="cos", wvar=w, limlst=200)[0]
    return gp, gpp


def test_maxwell_moduli_are_the_transform_of_its_relaxation():
    m = model("saos", "maxwell", G=100.0, tau=2.0)
    for w in (0.05, 0.5, 5.0):
        want = fourier(lambda t: 100.0 * math.exp(-t / 2.0), w)
        assert m.predict([w])[:, 0] == pytest.approx(want, rel=1e-7)


@pytest.mark.parametrize("alpha", [0.3, 0.6])
def test_gel_moduli_are_the_transform_of_its_power_law(alpha):
    m = model("saos", "power_law_gel", S=50.0, alpha=alpha)
    for w in (0.1, 3.0):
        # [0, 1] with the algebraic weight t^-alpha, then QAWF on [1, inf)
        head = [quad(lambda t, f=f, w=w: f(w * t), 0, 1, weight="alg",
                     wvar=(-alpha, 0))[0] for f in (np.sin, np.cos)]  # fmt: skip
        tail = [quad(lambda t: t**-alpha, 1, np.inf, weight=k, wvar=w, limlst=500)[0]
                for k in ("sin", "cos")]  # fmt: skip
        want = [50.0 * w * (h + t) for h, t in zip(head, tail)]
        assert m.predict([w])[:, 0] == pytest.approx(want, rel=1e-6)


def test_fractional_maxwell_is_its_complex_modulus_and_maxwell_at_alpha_1():
    for a in (0.35, 0.8):
        z = (1j * OMEGA * 3.0) ** a
        gstar = 40.0 * z / (1.0 + z)
        fm = model("saos", "fractional_maxwell", G=40.0, tau=3.0, alpha=a)
        assert fm.predict(OMEGA) == pytest.approx(np.stack([gstar.real, gstar.imag]))
    fm = model("saos", "fractional_maxwell", G=40.0, tau=3.0, alpha=1.0)
    mx = model("saos", "maxwell", G=40.0, tau=3.0)
    assert fm.predict(OMEGA) == pytest.approx(mx.predict(OMEGA), rel=1e-12)


@pytest.mark.parametrize(
    ("name", "truth"),
    [
        ("maxwell", {"G": 100.0, "tau": 2.0}),
        ("maxwell_plateau", {"G_e": 20.0, "G": 100.0, "tau": 2.0}),
        ("power_law_gel", {"S": 50.0, "alpha": 0.3}),
        ("fractional_maxwell", {"G": 40.0, "tau": 3.0, "alpha": 0.35}),
    ],
)
def test_saos_models_recover_their_parameters(name, truth):
    z = (1j * OMEGA * truth.get("tau", 1.0)) ** truth.get("alpha", 1.0)
    if name == "power_law_gel":  # G* = S Gamma(1 - alpha) (i w)^alpha
        gstar = 50.0 * gamma(0.7) * (1j * OMEGA) ** 0.3
    else:
        gstar = truth["G"] * z / (1.0 + z) + truth.get("G_e", 0.0)
    data = {"omega": OMEGA, "storage": noisy(gstar.real, seed=2),
            "loss": noisy(gstar.imag, seed=3)}  # fmt: skip
    fit = fit_reference("saos", name, data)
    assert fit.n == 2 * OMEGA.size
    assert_recovers(fit, truth, 0.1)


# -- Saramito start-up and creep ----------------------------------------------------


def radau_startup(t, G, sy, K, n, rate, eta_s=0.0):
    """sigma(t) of the 1-D Saramito start-up, by LSODA on the ODE itself."""

    def rhs(_, y):
        return [G * (rate - (max(y[0] - sy, 0.0) / K) ** (1.0 / n))]

    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0], t_eval=t, method="LSODA", rtol=1e-11,
                    atol=1e-12 * sy, first_step=1e-3 * t[0])  # fmt: skip
    return sol.y[0] + eta_s * rate


def radau_creep(t, G, sy, K, n, eta_s, stress):
    """The strain of the 1-D Saramito creep, by LSODA on (tau, strain)."""

    def rhs(_, y):
        rate = (stress - y[0]) / eta_s
        return [G * (rate - (max(y[0] - sy, 0.0) / K) ** (1.0 / n)), rate]

    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, method="LSODA",
                    rtol=1e-11, atol=[1e-12 * stress, 1e-14],
                    first_step=1e-3 * t[0])  # fmt: skip
    return sol.y[1]


STARTUP = {"G": 100.0, "sigma_y": 5.0, "K": 10.0, "n": 0.5}
T_START = np.geomspace(1e-3, 10.0, 60)


@pytest.mark.parametrize("n", [0.3, 0.5, 1.0, 1.4])
def test_saramito_startup_is_its_ode(n):
    p = {**STARTUP, "n": n}
    for eta_s in (0.0, 0.3):
        want = radau_startup(T_START, *p.values(), rate=2.0, eta_s=eta_s)
        name = "saramito_solvent" if eta_s else "saramito"
        extra = {"eta_s": eta_s} if eta_s else {}
        m = model("startup", name, {"rate": 2.0}, **p, **extra)
        assert m.predict(T_START) == pytest.approx(want, rel=1e-7)


def test_saramito_startup_elastic_slope_and_steady_plateau():
    m = model("startup", "saramito_solvent", {"rate": 2.0}, **STARTUP, eta_s=0.3)
    t = np.array([1e-6, 1e-3])  # before t_y = sigma_y / (G rate) = 0.025 s
    assert np.diff(m.predict(t))[0] / np.diff(t)[0] == pytest.approx(100.0 * 2.0)
    plateau = 5.0 + 10.0 * 2.0**0.5 + 0.3 * 2.0  # the steady HB + solvent stress
    assert m.predict([1e3])[0] == pytest.approx(plateau, rel=1e-12)
    hbs = model("flow_curve", "herschel_bulkley_solvent", sigma_y=5.0, K=10.0, n=0.5,
                eta_s=0.3)  # fmt: skip
    assert hbs.predict([2.0])[0] == pytest.approx(plateau, rel=1e-12)


def startup_data():
    """A noisy Saramito start-up at 1/s, from LSODA."""
    stress = noisy(radau_startup(T_START, *STARTUP.values(), rate=1.0))
    return {"times": T_START, "stress": stress, "rate": 1.0}


def test_saramito_startup_recovers_its_parameters():
    fit = fit_reference("startup", "saramito", startup_data())
    # one rate fixes the elastic slope and the plateau sigma_y + K rate^n; sigma_y,
    # K and n apart only through the shape of the rise, so within their errors
    assert_recovers(fit, STARTUP, 0.01, tight=("G",))
    v = {k: p[0] for k, p in fit.parameters.items()}
    assert v["sigma_y"] + v["K"] == pytest.approx(15.0, rel=0.005)


CREEP = {"G": 500.0, "sigma_y": 10.0, "K": 4.0, "n": 0.5, "eta_s": 0.5}
T_CREEP = np.geomspace(1e-5, 10.0, 60)


@pytest.mark.parametrize("stress", [6.0, 15.0, 60.0])  # below and above yield
def test_saramito_creep_is_its_ode(stress):
    for n in (0.5, 1.3):
        p = {**CREEP, "n": n}
        want = radau_creep(T_CREEP, *p.values(), stress=stress)
        m = model("creep", "saramito_solvent", {"stress": stress}, **p)
        assert m.predict(T_CREEP) == pytest.approx(want, rel=1e-7)


def test_saramito_creep_recovers_its_parameters():
    strain = noisy(radau_creep(T_CREEP, *CREEP.values(), stress=15.0))
    data = {"times": T_CREEP, "strain": strain, "stress": 15.0}
    fit = fit_reference("creep", "saramito_solvent", data)
    assert_recovers(fit, CREEP, 0.05, tight=("G", "eta_s"))
    # the steady plastic rate ((tau - sigma_y)/K)^(1/n), tau = 15 - eta_s rate
    v = {k: fit.parameters[k][0] for k in CREEP}
    rate = (strain[-1] - strain[-2]) / (T_CREEP[-1] - T_CREEP[-2])
    tau = 15.0 - v["eta_s"] * rate
    assert ((tau - v["sigma_y"]) / v["K"]) ** (1 / v["n"]) == pytest.approx(rate, 0.05)


def test_gel_creep_obeys_boltzmann_superposition_with_its_relaxation():
    for a in (0.2, 0.7):
        creep = model("creep", "power_law_gel", {"stress": 1.0}, S=50.0, alpha=a)
        # int_0^t G(t - s) dJ(s) = 1 with G = S t^-a and J(t) = creep strain
        for t in (0.3, 30.0):
            j1 = creep.predict([1.0])[0]  # J = j1 t^a, so dJ = a j1 s^(a-1) ds
            val = quad(lambda s, c=50.0 * a * j1: c, 0, t, weight="alg",
                       wvar=(a - 1, -a))[0]  # fmt: skip
            assert val == pytest.approx(1.0, rel=1e-8)
            assert creep.predict([t])[0] == pytest.approx(j1 * t**a)


def test_structural_kinetics_recovers_a_decaying_startup():
    t = np.geomspace(1e-5, 300, 70)
    truth = {"G": 2000.0, "sigma_inf": 3.0, "delta_sigma": 5.0, "t_b": 0.5, "beta": 0.4}
    s = np.minimum(2000 * 2.5 * t, 3.0 + 5.0 * np.exp(-((t / 0.5) ** 0.4)))
    data = {"times": t, "stress": noisy(s), "rate": 2.5}
    assert_recovers(fit_reference("startup", "structural_kinetics", data), truth, 0.1)


# -- real data ---------------------------------------------------------------------


def read(name, delimiter=","):
    return np.loadtxt(REAL / name, delimiter=delimiter, skiprows=1).T


def test_emulsion_flow_curves_fit_and_hb_gives_the_quoted_rms():
    for phi in ("0.69", "0.72", "0.76"):
        g, s = read(f"emulsion_flow_phi{phi}.csv")
        data = {"rates": g, "stress": s}
        fits = {f.name: f for f in fit_references("flow_curve", data)}
        assert set(fits) == set(models("flow_curve"))
        # HB + solvent nests HB, which nests Bingham: never a worse optimum
        rms = {k: f.rms_log_residual for k, f in fits.items()}
        assert rms["herschel_bulkley_solvent"] <= rms["herschel_bulkley"] + 1e-9
        assert rms["herschel_bulkley"] <= rms["bingham"] + 1e-9
    # issue 19: "an emulsion's flow curve: ... HB's 0.029" (phi = 0.69)
    g, s = read("emulsion_flow_phi0.69.csv")
    hb = fit_reference("flow_curve", "herschel_bulkley", {"rates": g, "stress": s})
    assert hb.rms_log_residual == pytest.approx(0.029, rel=0.1)


def test_laponite_relaxations_fit():
    for tw in ("1200", "3600"):
        t, v = read(f"laponite_relaxation_tw{tw}.csv", "\t")
        data = {"times": t, "values": v}
        fits = {f.name: f for f in fit_references("relaxation", data)}
        rms = {k: f.rms_log_residual for k, f in fits.items()}
        assert all(math.isfinite(f.bic) for f in fits.values())
        # KWW nests Maxwell (beta = 1), KWW + plateau nests KWW (G_e -> 0)
        assert rms["stretched_exponential"] <= rms["maxwell"] + 1e-9
        kww = rms["stretched_exponential"]
        assert rms["stretched_exponential_plateau"] <= kww + 1e-9


def isotonic_rms(y):
    """rms about the best non-decreasing fit of y (pool adjacent violators)."""
    blocks = []  # [mean, weight]
    for v in y:
        blocks.append([v, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            (m2, w2), (m1, w1) = blocks.pop(), blocks.pop()
            blocks.append([(m1 * w1 + m2 * w2) / (w1 + w2), w1 + w2])
    fit = np.concatenate([[m] * w for m, w in blocks])
    return float(np.sqrt(np.mean((y - fit) ** 2)))


def test_waxy_crude_startups_fit_and_saramito_cannot_decay():
    for name, rate in (("waxy_startup_2p5.csv", 2.5), ("waxy_startup_5p0.csv", 5.0)):
        t, s = read(name)
        data = {"times": t, "stress": s, "rate": rate}
        fits = {f.name: f for f in fit_references("startup", data)}
        # without thixotropy the Saramito start-up never decreases: no non-decreasing
        # curve beats the isotonic regression of ln(stress)
        floor = isotonic_rms(np.log(s))
        for k in ("saramito", "saramito_solvent"):
            assert np.all(np.diff(fits[k].predict(t)) >= -1e-12)
            assert fits[k].rms_log_residual >= floor - 1e-9
        assert fits["structural_kinetics"].rms_log_residual < 0.05


# -- the interface -----------------------------------------------------------------


def test_result_prints_in_one_line_and_serialises():
    g, s = read("emulsion_flow_phi0.72.csv")
    for f in fit_references("flow_curve", {"rates": g, "stress": s}):
        assert "\n" not in str(f) and f.name in str(f)
        d = json.loads(json.dumps(f.to_dict()))
        assert d["k"] == f.k and set(d["parameters"]) == set(f.parameters)
    fit = fit_reference("saos", "maxwell", {"omega": OMEGA, "storage": OMEGA**2 /
                        (1 + OMEGA**2), "loss": OMEGA / (1 + OMEGA**2)})  # fmt: skip
    assert fit.predict(OMEGA[:5]).shape == (2, 5)


def test_noise_floor_far_below_the_data_is_the_log_fit_and_admits_zero():
    s = noisy(5.0 + 2.0 * RATES**0.5)
    data = {"rates": RATES, "stress": s}
    log = fit_reference("flow_curve", "herschel_bulkley", data)
    floor = fit_reference("flow_curve", "herschel_bulkley", data, noise_floor=1e-6)
    assert floor.rms_log_residual == pytest.approx(log.rms_log_residual, rel=1e-4)
    values = 100 * np.exp(-TIMES / 20) - 0.5  # a relaxation that crosses zero
    fit = fit_reference("relaxation", "maxwell", {"times": TIMES, "values": values},
                        noise_floor=1.0)  # fmt: skip
    assert fit.parameters["G"][0] == pytest.approx(100, rel=0.05)


def test_fits_are_reproducible():
    data = startup_data()
    a, b = (fit_reference("startup", "saramito", data) for _ in range(2))
    assert a.parameters == b.parameters


@pytest.mark.parametrize(
    ("kind", "data", "noise_floor", "match"),
    [
        ("flow", {}, None, "kind='flow'"),
        ("flow_curve", {"rate": [1, 2, 3, 4], "stress": [1, 2, 3, 4]}, None,
         "give exactly"),
        ("flow_curve", {"rates": [1, 2, 3, 4], "stress": [1, 2, 0, 4]}, None,
         r"stress\[2\] = 0 is not positive"),
        ("flow_curve", {"rates": [1, 2, 3], "stress": [1, 2, 3]}, None, ">= 4"),
        ("flow_curve", {"rates": [1, 2, 3, 4], "stress": [1, 2, 3]}, None,
         "differ in length"),
        ("flow_curve", {"rates": [1, 2, 3, np.nan], "stress": [1, 2, 3, 4]}, None,
         "non-finite"),
        ("startup", {"times": [1, 2, 3, 4], "stress": [1, 2, 3, 4], "rate": -1},
         None, "rate=-1"),
        ("relaxation", {"times": [1, 3, 2, 4], "values": [4, 3, 2, 1]}, None,
         "increase strictly"),
        ("relaxation", {"times": [1, 2, 3, 4], "values": [4, 3, 2, 1]}, -1.0,
         "noise_floor=-1.0"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_naming_it(kind, data, noise_floor, match):
    with pytest.raises(ValueError, match=match) as err:
        fit_references(kind, data, noise_floor=noise_floor)
    assert "\n" not in str(err.value)


def test_unknown_model_or_bound_names_the_choices():
    data = {"rates": RATES, "stress": 1 + RATES}
    with pytest.raises(ValueError, match="use one of bingham, casson"):
        fit_reference("flow_curve", "hb", data)
    with pytest.raises(ValueError, match=r"bounds\['m'\]"):
        fit_reference("flow_curve", "herschel_bulkley", data, bounds={"m": (1, 2)})
