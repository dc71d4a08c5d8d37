"""A creep under every py-pde solver against the epply solver, in the same run.

The creep: the young foam of the paper (power law nu = 2, eps = 0.007, l0 = 0.8)
from rest, HoldStress(0.5) for 20 time units (the elastic jump to 0.5, then flow
to a strain of ~1), ``EPPLYPDE.solve`` under ``"epply"`` (the default) and
py-pde's ``"scipy"``, ``"explicit"`` (adaptive Euler), ``"runge-kutta"``,
``"implicit"`` and ``"crank-nicolson"`` (the last two at ``stable_dt``), on the
same grid (dl = 0.05 by default).

The reference is the epply solver at rtol = 1e-10 on a grid 4x finer. Printed per
solver and backend: the wall time of the first solve in the process (py-pde's
numba backend compiles its loop around the right-hand side there) and of a
second one, the steps, the strain error at t = 20 against the reference and the
largest deviation of the stress from 0.5 at the recorded times. The epply rows
are the baseline of the same run (the machine is shared: read the ratios).

Then the default solver of issue 22 item 4: ``EPPLYPDE(foam, 1.0).solve(state,
t_range=20)`` without `solver` (now "epply") beside py-pde's Euler, the old
default, at the numba backend.

Run ``python benchmarks/pde_solvers.py [--cells-per-unit 20] [--numba]``
(``--numba`` adds py-pde's numba backend, which compiles for 10-40 s a solver).
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import epply_pde as ep
from epply_pde import trackers as T

BOUNDS = (-6.5, 7.5)
TIMES = [0.0, 1.0, 5.0, 10.0, 20.0]
SOLVERS = ("scipy", "explicit", "runge-kutta", "implicit", "crank-nicolson")


def creep(model, cells: int, solver: str, **kw):
    """(wall, steps, strain at t = 20, max |stress - 0.5|) of one creep."""
    state = ep.rest_state(model, ep.make_grid(BOUNDS, cells))
    eq = ep.EPPLYPDE(model, ep.HoldStress(0.5))
    st = T.StressTracker(eq, TIMES)
    t0 = time.perf_counter()
    eq.solve(state, t_range=20.0, solver=solver, tracker=[st], **kw)
    wall = time.perf_counter() - t0
    tab = st.table()
    steps = eq.diagnostics["solver"].get("steps")
    return (
        wall,
        steps,
        float(tab["strain"][-1]),
        float(np.abs(tab["stress"] - 0.5).max()),
    )


def row(label, model, cells, ref, solver, **kw):
    first = creep(model, cells, solver, **kw)
    second = creep(model, cells, solver, **kw)
    err = abs(second[2] - ref) / ref
    print(
        f"| {label} | {first[0]:.3g} | {second[0]:.3g} | {second[1]} | "
        f"{err:.2e} | {second[3]:.1e} |",
        flush=True,
    )


def default_solver(model) -> None:
    state = ep.rest_state(model, ep.make_grid((-8, 8), 300))
    eq = ep.EPPLYPDE(model, 1.0)
    print("\n| issue 22 item 4: rate 1 for 20 | wall first (s) | second (s) | steps |")
    print("| --- | --- | --- | --- |")
    for label, kw in [
        ("solve(state, 20): the default, now 'epply'", {}),
        ("solver='euler' (py-pde's Euler, the old default)", {"solver": "euler"}),
    ]:
        walls = []
        for _ in range(2):
            t0 = time.perf_counter()
            eq.solve(state, t_range=20.0, tracker=None, **kw)
            walls.append(time.perf_counter() - t0)
        steps = eq.diagnostics["solver"]["steps"]
        print(f"| {label} | {walls[0]:.3g} | {walls[1]:.3g} | {steps} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells-per-unit", type=int, default=20)
    ap.add_argument("--numba", action="store_true", help="py-pde's numba backend too")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # py-pde's deprecation of "explicit"
    foam = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    cells = int(round((BOUNDS[1] - BOUNDS[0]) * args.cells_per_unit))
    fine = creep(foam, 4 * cells, "epply", rtol=1e-10)
    ref = fine[2]
    print(f"reference: epply, rtol 1e-10, {4 * cells} cells: strain(20) = {ref:.8f}")
    print(f"\ncreep at 0.5 for 20, {cells} cells (dl = {1 / args.cells_per_unit:g})\n")
    print(
        "| solver | wall first (s) | second (s) | steps | strain error | stress dev |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    row("epply (default, rtol 1e-5)", foam, cells, ref, "epply")
    backends = ("numpy", "numba") if args.numba else ("numpy",)
    for backend in backends:
        for solver in SOLVERS:
            row(f"{solver}, {backend}", foam, cells, ref, solver, backend=backend)
        row("epply (baseline again)", foam, cells, ref, "epply")
    default_solver(foam)


if __name__ == "__main__":
    main()
