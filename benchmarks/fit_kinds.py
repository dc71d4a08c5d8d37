"""Every data kind on synthetic data: fit wall time, rms log residual, and each
fitted parameter against the truth in units of its own error.

The material: nu = 2, eps = 0.01, l0 = 0.6 (model units), tau0 = 20 s,
stress_scale = 50 Pa, strain_scale = 0.1 (G = 500 Pa); 1 % log-normal noise,
seeded. The data come from the simulation layers directly (``response.saos``,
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
CASES = ("saos", "startup", "creep", "probe", "flow+saos", "flow+startup")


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
    for name in cases:
        t0 = time.perf_counter()
        fit = run_case(name, d)
        wall = time.perf_counter() - t0
        rms = ", ".join(f"{k} {v:.4f}" for k, v in fit.rms_by_curve.items())
        print(f"{name}: {wall:.1f} s, rms log residual {rms}")
        for k, true in truth.items():
            p = fit.parameters.get(k) or fit.derived.get(k)
            if p is None or p.fixed:
                continue
            if k == "stress_scale" and fit.parameters["strain_scale"].fixed:
                continue  # s held at 1: stress_scale is the modulus
            z = "n/a" if not p.error else f"{(p.value - true) / p.error:+.1f} sigma"
            err = "n/a" if p.error is None else f"{p.error:.3g}"
            print(f"  {k:16s} truth {true:<8g} fit {p.value:.4g} +/- {err} ({z})")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", help="comma-separated cases: " + ", ".join(CASES))
    a = ap.parse_args()
    main(tuple(a.only.split(",")) if a.only else CASES)
