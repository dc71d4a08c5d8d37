"""Accuracy of the core against independent references, printed (no timing targets).

    python benchmarks/accuracy.py

* the exact steady state against the renewal-reward references of tests/reference.py
  (closed-form top-hat lifetimes; path quadrature for the power law), over the
  parameters the tests use;
* the closed forms: Hebraud-Lequeux (delta rebirth) and Gaussian rebirth inside the well;
* flow_curve at each rtol against the top-hat closed form;
* the smoothed well against the top hat as its width goes to 0 (order);
* numba against numpy right-hand side of the py-pde PDE;
* time-stepping from rest to the exact steady state against the cell size, for the
  engine and for py-pde's scipy solver on the finite-volume form.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.integrate import IntegrationWarning

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import reference  # noqa: E402

import epply_pde as ep  # noqa: E402
from epply_pde import analytic  # noqa: E402
from epply_pde import engine as E  # noqa: E402
from epply_pde import observables as obs  # noqa: E402


def rel(a, b):
    return abs(a / b - 1)


def steady_references():
    worst = 0.0
    for l0 in (0.3, 0.65, 1.5):
        for eps in (0.0, 0.01, 0.1):
            for g in (1e-6, 1e-3, 1.0, 1e3):
                m = ep.EPPLY.from_params("top_hat", l0=l0, eps=eps)
                worst = max(worst, rel(ep.steady_state(m, g).stress,
                                       reference.top_hat_stress(l0, g, eps=eps)[0]))  # fmt: skip
    print(f"steady state vs renewal reward, top hat (36 cases):   max rel {worst:.1e}")
    worst = 0.0
    for nu in (1.0, 2.0, 3.0):
        for l0 in (0.35, 0.8):
            for g in (1e-5, 1e-2, 1e3):
                m = ep.EPPLY.from_params("power_law", nu=nu, l0=l0)
                worst = max(worst, rel(ep.steady_state(m, g).stress,
                                       reference.power_law_stress(nu, l0, g)[0]))  # fmt: skip
    print(f"steady state vs renewal reward, power law (18 cases): max rel {worst:.1e}")


def closed_forms():
    rates = np.logspace(-3, 3, 25)
    m = ep.EPPLY.from_params("top_hat", l0=1e-4)
    hl = (0.5 + rates + rates**2) / (1 + rates)
    got = np.array([ep.steady_state(m, g).stress for g in rates])
    print(f"Hebraud-Lequeux (top hat, l0 = 1e-4), 1e-3..1e3:      max rel {np.max(np.abs(got / hl - 1)):.1e}")  # fmt: skip
    for s in (0.05, 0.1):
        m = ep.EPPLY.from_params("top_hat", l0=s)
        exact = analytic.top_hat_flow_curve(rates, s=s)
        got = np.array([ep.steady_state(m, g).stress for g in rates])
        print(f"Gaussian rebirth inside the well, s = {s}:             max rel {np.max(np.abs(got / exact - 1)):.1e}")  # fmt: skip
        for rtol in (1e-7, 1e-10):
            got = ep.flow_curve(m, rates, rtol=rtol)
            print(f"  flow_curve(rtol={rtol:.0e}):                          max rel {np.max(np.abs(got / exact - 1)):.1e}")  # fmt: skip


def smoothed_order():
    for g in (0.3, 3.0):
        th = ep.steady_state(ep.EPPLY.from_params("top_hat", l0=0.5), g).stress
        widths = np.array([0.02, 0.01, 0.005, 0.0025])
        errs = np.array([abs(ep.steady_state(ep.EPPLY.from_params("smoothed", width=w, l0=0.5), g).stress - th) for w in widths])  # fmt: skip
        orders = np.log2(errs[:-1] / errs[1:])
        print(f"smoothed -> top hat at gdot = {g}: errors {', '.join(f'{e:.1e}' for e in errs)} (widths {widths[0]}..{widths[-1]}), orders {', '.join(f'{o:.2f}' for o in orders)}")  # fmt: skip


def numba_vs_numpy():
    m = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    grid = ep.make_grid((-6, 8), 700)
    state = ep.steady_state(m, 0.3, grid).field
    # round-off relative to the largest term (the advective flux / dl, or r P)
    dl = grid.discretization[0]
    scale = state.data.max() * (m.rate(grid.cell_coords[:, 0]).max() + 1 / dl)
    worst = 0.0
    for drive in (0.3, -0.3, ep.HoldStress(0.2), ep.Oscillation(0.5, 2.0)):
        eq = ep.EPPLYPDE(m, drive)
        a = eq.evolution_rate(state, 0.7).data
        rhs = eq.make_pde_rhs(state, backend="numba")
        b = rhs(state.data, 0.7)
        worst = max(worst, np.max(np.abs(a - b)) / scale)
    print(f"numba vs numpy RHS (4 drives), / largest term:       max {worst:.1e}")


def time_stepping():
    m = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    exact = ep.steady_state(m, 0.1).stress
    print(
        "time-stepping from rest at gdot = 0.1 to strain 20 vs the exact steady state:"
    )
    for n in (200, 400, 800, 1600):
        grid = ep.make_grid((-8, 8), n)
        lat = ep.solvers.lattice_from_field(ep.rest_state(m, grid))
        eng = E.Engine(m, ep.ShearRate(0.1), E.Controls(rtol=1e-7))
        t = time.perf_counter()
        eng.advance(lat, 200.0)
        t = time.perf_counter() - t
        err = abs(E.stress(m, lat) - exact)
        print(f"  epply engine rtol 1e-7,            dl = {16 / n:.4f}: {err:.2e} ({t:.2f} s)")  # fmt: skip
    for n in (240, 480, 960):
        grid = ep.make_grid((-8, 8), n)
        eq = ep.EPPLYPDE(m, 0.1)
        t = time.perf_counter()
        out = eq.solve(ep.rest_state(m, grid), t_range=200.0, solver="scipy",
                       backend="numba", tracker=None, rtol=1e-9, atol=1e-12)  # fmt: skip
        t = time.perf_counter() - t
        err = abs(obs.stress(out, m) - exact)
        print(f"  Koren FV + py-pde scipy rtol 1e-9, dl = {16 / n:.4f}: {err:.2e} ({t:.2f} s)")  # fmt: skip


if __name__ == "__main__":
    # the references' far tails make scipy's quad warn; their accuracy is checked
    # against each other in tests/test_steady.py
    warnings.simplefilter("ignore", IntegrationWarning)
    steady_references()
    closed_forms()
    smoothed_order()
    numba_vs_numpy()
    time_stepping()
