"""Every data kind on synthetic data: fit wall time, rms log residual, and each
fitted parameter against the truth in units of its own error.

The material: nu = 2, eps = 0.01, l0 = 0.6 (model units), tau0 = 20 s,
stress_scale = 50 Pa, strain_scale = 0.1 (G = 500 Pa); for the reading through
zero an old foam (eps = 5e-4, l0 = 0.35, tau0 = 22 s, S = 25 Pa, s = 1). 1 %
log-normal noise, seeded. The data come from the simulation layers directly (``response.saos``,
``StartUp.run``, ``Creep.run``, ``ResidualStressProbe.reading_stress``,
``flow_curve``); the fits use default ``FitOptions`` (3 starts). The same cases,
with fewer starts, are tests/test_fit_kinds.py.

Run ``python benchmarks/fit_kinds.py [--only saos,startup,...]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

TRUTH = {"nu": 2.0, "eps": 0.01, "l0": 0.6, "tau0": 20.0, "stress_scale": 50.0,
         "strain_scale": 0.1}  # fmt: skip
CASES = ("saos", "saos-prior", "startup", "creep", "probe", "probe-through-zero",
         "flow+saos", "flow+startup")  # fmt: skip
#: SAOS after conditioning at 0.05 1/s and 200 s of training, each point at its
#: time in a 600 s sweep from 1 to 1e-4 rad/s (tests/test_saos_prior.py)
PRIOR_TIMES = np.linspace(0.0, 600.0, 13)


def data(material, seed=0):
    """The synthetic curves, in SI units."""
    import epply_pde as ep
    from epply_pde.protocols import Creep, Record, ResidualStressProbe, StartUp
    from epply_pde.response import saos

    tau0, S, s = TRUTH["tau0"], TRUTH["stress_scale"], TRUTH["strain_scale"]
    rng = np.random.default_rng(seed)

    def noisy(v):
        return v * np.exp(0.01 * rng.standard_normal(np.shape(v)))

    out = {}
    w = np.geomspace(1e-3, 10.0, 16)
    m = saos(material, w * tau0)
    out["saos"] = (w, noisy(S / s * m.storage), noisy(S / s * m.loss))
    g = np.geomspace(1e-3, 30.0, 14)
    out["flow"] = (g, noisy(S * ep.flow_curve(material, g * tau0 / s)))
    rate = 0.05
    run = StartUp(rate * tau0 / s, rate * 20.0 / s, points=400).run(
        material, accuracy="default"
    )
    tab = run.step_table("shear")
    keep = slice(4, None, 14)
    out["startup"] = (tau0 * tab["step_time"][keep], noisy(S * tab["stress"][keep]),
                      rate)  # fmt: skip
    t = np.geomspace(0.1, 2000.0, 22)
    run = Creep(25.0 / S, t[-1] / tau0, record=Record(times=tuple(t / tau0))).run(
        material, accuracy="default"
    )
    tab = run.step_table("hold")
    out["creep"] = (t, noisy(s * np.interp(t / tau0, tab["step_time"],
                                           tab["strain"])), 25.0)  # fmt: skip
    t = np.geomspace(0.5, 2e3, 12)
    readings = []
    for sign in (0, 1):
        p = ResidualStressProbe(sign * 0.5 * tau0 / s, 20.0 / tau0, 0.05 / s,
                                t[-1] / tau0)  # fmt: skip
        stress = S * p.reading_stress(material, t / tau0, accuracy="accurate")
        readings.append((t, noisy(stress), 0.05, sign))
    out["probe"] = readings
    from epply_pde.fitting.readings import prior_in_model_units, saos_reading
    from epply_pde.protocols import Hold, Shear
    from epply_pde.units import Scaling

    prior = (Shear(0.05, until_steady=True), Hold(0.0, 200.0))
    w = np.logspace(0, -4, 13)
    gp, gpp = saos_reading(material, w * tau0,
                           prior_in_model_units(prior, Scaling(tau0, S, s)),
                           "accurate", PRIOR_TIMES / tau0)  # fmt: skip
    out["saos-prior"] = (w, noisy(S / s * gp), noisy(S / s * gpp), prior)
    # a (-,+) reading through zero and its (+,+) twin (old foam, own material)
    old = ep.EPPLY.from_params("power_law", nu=2.0, eps=5e-4, l0=0.35)
    t = np.geomspace(0.01, 1363.0, 24) * 22.0
    readings = []
    for sign in (-1, 1):
        p = ResidualStressProbe(sign * 0.01, 1.0, 0.003, t[-1] / 22.0)
        stress = 25.0 * p.reading_stress(old, t / 22.0, accuracy="accurate")
        readings.append((t, noisy(stress), 0.003, sign))
    out["probe-through-zero"] = readings
    return out


def run_case(name, d):
    from epply_pde.fitting import (
        FlowCurve,
        SAOSCurve,
        StartUpCurve,
        fit_creep,
        fit_joint,
        fit_probe,
        fit_saos,
        fit_startup,
    )

    if name == "saos":
        return fit_saos(*d["saos"])
    if name == "startup":
        t, stress, rate = d["startup"]
        return fit_startup(t, stress, rate=rate)
    if name == "creep":
        t, strain, stress = d["creep"]
        return fit_creep(t, strain, stress=stress)
    if name == "probe":
        return fit_probe(d["probe"], rate=0.5, t_train=20.0)
    if name == "saos-prior":
        w, gp, gpp, prior = d["saos-prior"]
        return fit_saos(w, gp, gpp, prior=prior, times=PRIOR_TIMES)
    if name == "probe-through-zero":  # tau0 and s known (a small step's valley)
        return fit_probe(d["probe-through-zero"], rate=0.01 / 22.0, t_train=22.0,
                         fixed={"tau0": 22.0, "strain_scale": 1.0})  # fmt: skip
    if name == "flow+saos":
        return fit_joint([FlowCurve(*d["flow"]), SAOSCurve(*d["saos"])])
    if name == "flow+startup":
        return fit_joint([FlowCurve(*d["flow"]), StartUpCurve(*d["startup"])])
    raise ValueError(f"unknown case {name!r}: choose from {', '.join(CASES)}")


def main(cases=CASES):
    import epply_pde as ep

    material = ep.EPPLY.from_params(
        "power_law", nu=TRUTH["nu"], eps=TRUTH["eps"], l0=TRUTH["l0"]
    )
    d = data(material)
    truth = {**TRUTH, "modulus": TRUTH["stress_scale"] / TRUTH["strain_scale"],
             "relaxation_time": TRUTH["tau0"] / TRUTH["eps"]}  # fmt: skip
    old = {"eps": 5e-4, "l0": 0.35, "stress_scale": 25.0, "modulus": 25.0}
    for name in cases:
        t0 = time.perf_counter()
        fit = run_case(name, d)
        wall = time.perf_counter() - t0
        rms = ", ".join(f"{k} {v:.4f}" for k, v in fit.rms_by_curve.items())
        print(f"{name}: {wall:.1f} s, rms log residual {rms}")
        for note in fit.notes:
            if "defect correction" in note:
                print(f"  {note}")
        for k, true in (old if name == "probe-through-zero" else truth).items():
            p = fit.parameters.get(k) or fit.derived.get(k)
            if p is None or p.fixed:
                continue
            if (k == "stress_scale" and fit.parameters["strain_scale"].fixed
                    and name != "probe-through-zero"):  # fmt: skip
                continue  # s held at 1: stress_scale is the modulus
            z = "n/a" if not p.error else f"{(p.value - true) / p.error:+.1f} sigma"
            err = "n/a" if p.error is None else f"{p.error:.3g}"
            print(f"  {k:16s} truth {true:<8g} fit {p.value:.4g} +/- {err} ({z})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated cases: " + ", ".join(CASES))
    a = ap.parse_args()
    main(tuple(a.only.split(",")) if a.only else CASES)
