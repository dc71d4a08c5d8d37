"""Fit wall time and final rms on the shipped data: the fitting package beside
today's code path (``benchmarks/fit_before.py``, a frozen copy of the module it
replaced), in the same run, best of N.

Cases (examples/data/README.md):

* Carbopol in glycerin, 51 points per curve: the new default fit (no_solvent and
  solvent compared by BIC) against the old default (no solvent term), the old
  ``--eta-s`` fit, and the two old fits together (what the new default compares);
* shaving-foam G(t), 1692 points: linear response of the rest state, and after an
  assumed conditioning at 10 1/s and 100 s training (unknown step).

Besides the wall time it reports the process's CPU time (the fits run in one
thread, and BLAS is held to one thread here, so on a free core the two agree; on
shared cores the CPU time is the one to read) and counts the steady-state rates
evaluated (calls into ``epply_pde.steady.flow_curve``; a conditioned probe calls
it once per trained state it computes), which does not depend on the machine.
The conditioned case also runs today's code path (99454be) in the same run.
Timings are warm (each case runs once before it is timed).

``--posterior`` also times a posterior of 31 points of the T_20 curve (every
other point or so) with the default PosteriorOptions on two processes.

Run ``python benchmarks/fit_speed.py [--repeat 3] [--samples T_20 T_30 T_40]
[--posterior]``.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from pathlib import Path

# the fits are serial: BLAS in one thread too, so that the CPU time is the fit's
# (a second BLAS thread on the survivor sums only adds contention on 2 cores)
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
DATA = HERE.parent / "examples" / "data"
sys.path.insert(0, str(HERE))

import fit_before as old  # noqa: E402

import epply_pde.protocols.composed as composed  # noqa: E402
import epply_pde.steady as steady  # noqa: E402
from epply_pde.datafiles import read_flow_curve, read_relaxation  # noqa: E402
from epply_pde.fitting import fit_flow_curve, fit_relaxation  # noqa: E402
from epply_pde.protocols import ResidualStressProbe  # noqa: E402

RATES = {"n": 0}
_flow_curve = steady.flow_curve


def _counting(model, rates, **kw):
    RATES["n"] += int(np.size(rates))
    return _flow_curve(model, rates, **kw)


steady.flow_curve = _counting


CPU = {"last": 0.0}


def timed(fn, repeat):
    """(best wall time [s], result, steady rates of one run), after a warm-up;
    the best CPU time in CPU["last"]. The probe's cache of trained states is
    emptied before every timed run: each fit pays for its own states."""
    fn()
    best, cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        composed._STATES.clear()
        RATES["n"] = 0
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    CPU["last"] = cpu
    return best, out, RATES["n"]


def row(label, t, fit, n):
    rms, cpu = fit.rms_log_residual, CPU["last"]
    print(f"  {label:<44} {t:7.2f} s wall {cpu:7.2f} s CPU  rms {rms:.4g}  "
          f"rates {n:6d}", flush=True)  # fmt: skip
    return {"case": label, "seconds": t, "cpu": cpu, "rms": rms, "rates": n}


def flow_cases(sid, repeat):
    d = read_flow_curve(DATA / "carbopol_glycerin_flow_curves.csv", sample=sid)
    g, s = d.rates, d.stress
    print(f"Carbopol {sid}, {len(g)} points:")
    out = []
    t, fit, n = timed(lambda: fit_flow_curve(g, s), repeat)
    chosen = fit.model_choice.chosen
    out.append(row(f"new default (BIC chose {chosen})", t, fit, n))
    c = CPU["last"]
    t1, f1, n1 = timed(lambda: old.fit_flow_curve(g, s), repeat)
    out.append(row("old default (no solvent)", t1, f1, n1))
    c1 = CPU["last"]
    t2, f2, n2 = timed(lambda: old.fit_flow_curve(g, s, fit_eta_s=True), repeat)
    out.append(row("old --eta-s", t2, f2, n2))
    c2 = CPU["last"]
    print(f"  {'old, both (what the new default compares)':<44} {t1 + t2:7.2f} s wall "
          f"{c1 + c2:7.2f} s CPU{'':>12}rates {n1 + n2:6d}")  # fmt: skip
    print(f"  against old both: x{(c1 + c2) / c:.1f} in CPU time, "
          f"x{(n1 + n2) / max(n, 1):.1f} in rates")  # fmt: skip
    return out


def relaxation_cases(repeat):
    d = read_relaxation(DATA / "shaving_foam_relaxation.tsv")
    t, v = d.times, d.values
    print(f"shaving foam G(t), {len(t)} points:")
    out = []
    tn, fn_, nn = timed(lambda: fit_relaxation(t, v, kind=d.kind), repeat)
    out.append(row("new, rest state", tn, fn_, nn))
    to, fo, no = timed(lambda: old.fit_relaxation(t, v, kind=d.kind), repeat)
    out.append(row("old, rest state", to, fo, no))
    probe = ResidualStressProbe(10.0, 100.0, None, float(t[-1]))
    tn, fn_, nn = timed(lambda: fit_relaxation(t, v, kind=d.kind, probe=probe), 1)
    out.append(row("new, after 10 1/s and 100 s training", tn, fn_, nn))
    with todays_probe_path():
        tt, ft, nt = timed(lambda: fit_relaxation(t, v, kind=d.kind, probe=probe), 1)
    out.append(row("today's (99454be), the same training", tt, ft, nt))
    proto = old.RelaxationProtocol(rate=10.0, t_train=100.0)
    to, fo, no = timed(lambda: old.fit_relaxation(t, v, kind=d.kind, protocol=proto), 1)
    out.append(row("old, after 10 1/s and 100 s training", to, fo, no))
    print("  the trained fits' parameters, each +/- its own error (|new - x| in units "
          "of the smaller error):")  # fmt: skip
    for name in ("eps", "l0", "tau0", "stress_scale", "relaxation_time"):
        line = f"    {name:<16}"
        p = fn_.parameters.get(name) or fn_.derived.get(name)
        for label, f in (("new", fn_), ("today", ft), ("old", fo)):
            q = f.parameters.get(name) or f.derived.get(name)
            if q is None:
                continue
            line += f" {label} {q.value:.5g} +/- {q.error:.3g}"
            if f is not fn_:
                z = abs(p.value - q.value) / min(p.error or np.inf, q.error or np.inf)
                line += f" ({z:.2f})"
            line += ";"
        print(line)
    return out


@contextlib.contextmanager
def todays_probe_path():
    """The conditioned relaxation fit as it was at 99454be: no trained state
    reused, every training time-stepped, and the fast optimum refined by
    polishing at the check accuracy (scipy least squares with differenced
    Jacobians there)."""
    import epply_pde.fitting.optimise as optimise

    def refine_by_polish(check, fast, x0, max_nfev=None, ftol=1e-3):
        # refine_evaluations was 12 then (now 6, of the cheaper evaluations)
        x0 = np.asarray(x0, float)
        diff = np.max(np.abs(check.residuals(x0) - fast.residuals(x0)))
        out = optimise.polish(check, x0, max_nfev=12, ftol=ftol)
        return {**out, "check_evaluations": out["nfev"], "difference": float(diff)}

    # refine_to_check (used by fit_relaxation) calls optimise.refine
    saved = (composed.STATES_KEPT, composed.RELAXED, optimise.refine)
    composed.STATES_KEPT, composed.RELAXED = 0, math.inf
    optimise.refine = refine_by_polish
    try:
        yield
    finally:
        composed.STATES_KEPT, composed.RELAXED, optimise.refine = saved
        composed._STATES.clear()


def posterior_case(jobs=2):
    import multiprocessing

    from epply_pde.fitting import PosteriorOptions

    d = read_flow_curve(DATA / "carbopol_glycerin_flow_curves.csv", sample="T_20")
    i = np.unique(np.round(np.linspace(0, len(d.rates) - 1, 31)).astype(int))
    print(f"posterior, Carbopol T_20, {len(i)} points, {jobs} processes:")
    with multiprocessing.get_context("spawn").Pool(jobs) as pool:
        t0 = time.perf_counter()
        fit = fit_flow_curve(
            d.rates[i], d.stress[i], posterior=PosteriorOptions(pool=pool)
        )
        wall = time.perf_counter() - t0
    diag = fit.posterior.diagnostics
    print(f"  fit + posterior {wall:.0f} s (sampling {diag['seconds']:.0f} s, "
          f"{diag['evaluations']} evaluations); {fit.posterior.summary()}")  # fmt: skip
    for name in ("nu", "eta_s", "l0"):
        p = fit.parameters[name]
        print(f"  {name}: least squares {p.value:.4g} +/- {p.error:.2g}; posterior "
              f"{p.median:.4g} [{p.credible_95[0]:.4g}, {p.credible_95[1]:.4g}]")  # fmt: skip
    p = fit.derived["sigma_y"]
    print(f"  sigma_y: {p.value:.4g} +/- {p.error:.2g} Pa; posterior {p.median:.4g} "
          f"[{p.credible_95[0]:.4g}, {p.credible_95[1]:.4g}]")  # fmt: skip
    return [{"case": "posterior 31 points", "seconds": wall}]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="best of N")
    ap.add_argument("--samples", nargs="*", default=["T_20"])
    ap.add_argument("--no-relaxation", action="store_true")
    ap.add_argument("--no-flow", action="store_true")
    ap.add_argument("--posterior", action="store_true")
    a = ap.parse_args(argv)
    rows = []
    for sid in [] if a.no_flow else a.samples:
        rows += flow_cases(sid, a.repeat)
    if not a.no_relaxation:
        rows += relaxation_cases(a.repeat)
    if a.posterior:
        rows += posterior_case()
    return rows


if __name__ == "__main__":
    main()
