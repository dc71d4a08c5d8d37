"""Reference-model fits on every real curve shipped in tests/data/real: wall time,
rms, k and BIC of each model, and its distance from a converged optimum.

    python benchmarks/reference_speed.py [--repeat 3]

For each curve and model it prints the best wall time of `--repeat` fits of
:func:`epply_pde.fitting.reference.fit_reference` (target: <= 1 s each), the rms
ln residual, k, BIC, and ``d_rms``: the rms minus that of a converged reference
(the same model polished from 12 seeded starts at ftol = xtol = gtol = 1e-14), so
a positive d_rms is an optimum the default fit missed. The baseline, timed in the
same run, is the Herschel-Bulkley fit as units.fit_herschel_bulkley wrote it before
the reference module (three linear-n starts; copied below unchanged).

The TA TRIOS export is read by hand here (its [step] blocks: a name, a column row,
a unit row, data): the frequency sweep as SAOS with G', G'' in MPa converted to Pa
(the 628 rad/s point has G'' < 0, an inertia artefact, and is dropped), and the
flow ramp (a stress ramp, rates > 0) as a flow curve, which it is not quite: at the
low stresses the rate is still transient.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from epply_pde.fitting import reference as ref

REAL = Path(__file__).resolve().parents[1] / "tests" / "data" / "real"
UNITS = {"MPa": 1e6, "kPa": 1e3, "Pa": 1.0, "1/s": 1.0, "rad/s": 1.0}


def baseline_hb(rates, stress, n_bounds=(0.05, 1.5)):
    """units.fit_herschel_bulkley before this branch (commit 34b74f6), the fit only."""
    g, s = np.asarray(rates, float), np.asarray(stress, float)
    ls = np.log(s)

    def resid(p):
        sy, k, n = np.exp(p[0]), np.exp(p[1]), p[2]
        return np.log(sy + k * g**n) - ls

    best = None
    for n0 in (0.3, 0.5, 0.8):
        sy0 = max(0.5 * s.min(), 1e-300)
        k0 = max((s.max() - sy0) / g.max() ** n0, 1e-300)
        sol = least_squares(resid, [math.log(sy0), math.log(k0), n0],
                            bounds=([-np.inf, -np.inf, n_bounds[0]],
                                    [np.inf, np.inf, n_bounds[1]]), x_scale="jac")  # fmt: skip
        if best is None or sol.cost < best.cost:
            best = sol
    return float(np.sqrt(np.mean(best.fun**2)))


def trios_step(path, name):
    """{column: values in SI} of the first [step] block whose name starts with name."""
    lines = path.read_text(encoding="utf-8").splitlines()
    i = next(j for j, line in enumerate(lines) if line.startswith(name)) + 1
    cols, units = lines[i].split("\t"), lines[i + 1].split("\t")
    rows = []
    for line in lines[i + 2 :]:
        if not line or line.startswith("["):
            break
        rows.append(line.split("\t"))
    out = {}
    for k, (c, u) in enumerate(zip(cols, units)):
        if u in UNITS:
            out[c] = np.array([float(r[k]) for r in rows]) * UNITS[u]
    return out


def curves():
    """(label, kind, data) of every real curve shipped."""
    out = []
    for f in sorted(REAL.glob("emulsion_flow_*.csv")):
        g, s = np.loadtxt(f, delimiter=",", skiprows=1).T
        out.append((f.name, "flow_curve", {"rates": g, "stress": s}))
    for f in sorted(REAL.glob("laponite_relaxation_*.csv")):
        t, v = np.loadtxt(f, delimiter="\t", skiprows=1).T
        out.append((f.name, "relaxation", {"times": t, "values": v}))
    for f, rate in (("waxy_startup_2p5.csv", 2.5), ("waxy_startup_5p0.csv", 5.0)):
        t, s = np.loadtxt(REAL / f, delimiter=",", skiprows=1).T
        out.append((f, "startup", {"times": t, "stress": s, "rate": rate}))
    trios = REAL / "trios_multi_technique.txt"
    fs = trios_step(trios, "Frequency sweep")
    w, g1, g2 = fs["Angular frequency"], fs["Storage modulus"], fs["Loss modulus"]
    keep = (g1 > 0) & (g2 > 0)
    o = np.argsort(w[keep])
    out.append(("trios: Frequency sweep - 2", "saos",
                {"omega": w[keep][o], "storage": g1[keep][o], "loss": g2[keep][o]}))  # fmt: skip
    fr = trios_step(trios, "Flow ramp")
    keep = (fr["Shear rate"] > 0) & (fr["Stress"] > 0)
    out.append(("trios: Flow ramp - 3 (stress ramp)", "flow_curve",
                {"rates": fr["Shear rate"][keep], "stress": fr["Stress"][keep]}))  # fmt: skip
    return out


def converged_rms(kind, name, data):
    """The rms at the best of 12 seeded starts polished at 1e-14 tolerances."""
    model, d = ref._model(kind, name), ref._prepare(kind, data, None)
    lo, hi = (np.log(b) for b in model.box(d))
    resid = ref._residual_function(model, d)
    best = math.inf
    for seed in range(3):
        for x0 in ref._starts(model, d, resid, lo, hi, seed)[:4]:
            sol = least_squares(resid, x0, bounds=(lo, hi), ftol=1e-14, xtol=1e-14,
                                gtol=1e-14, max_nfev=5000)  # fmt: skip
            best = min(best, float(np.sqrt(np.mean(sol.fun**2))))
    return best


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args(argv)
    print("| curve | model | k | n | rms ln | BIC | d_rms | time [s] |")
    print("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for label, kind, data in curves():
        fits = ref.fit_references(kind, data)  # the table, nested starts included
        for fit in fits:
            t = min(_timed(kind, fit.name, data) for _ in range(args.repeat))
            worst = max(worst, t)
            d_rms = fit.rms_log_residual - converged_rms(kind, fit.name, data)
            print(f"| {label} | {fit.name} | {fit.k} | {fit.n} | "
                  f"{fit.rms_log_residual:.4g} | {fit.bic:.1f} | {d_rms:+.1e} | "
                  f"{t:.3f} |")  # fmt: skip
    base = []
    for label, kind, data in curves():
        if kind == "flow_curve":
            t0 = time.perf_counter()
            rms = baseline_hb(data["rates"], data["stress"])
            t1 = time.perf_counter()
            new = ref.fit_reference(kind, "herschel_bulkley", data)
            t2 = time.perf_counter()
            base.append((label, rms, t1 - t0, new.rms_log_residual, t2 - t1))
    print("\nbaseline (the HB fit before this branch) against reference HB:")
    for label, rms, tb, rms_new, tn in base:
        print(f"  {label}: rms {rms:.6g} in {tb:.3f} s; reference {rms_new:.6g} "
              f"in {tn:.3f} s")  # fmt: skip
    print(f"\nslowest single fit: {worst:.3f} s (target <= 1 s)")


def _timed(kind, name, data):
    t0 = time.perf_counter()
    ref.fit_reference(kind, name, data)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
