"""Speed against accuracy, measured: ``python benchmarks/run.py`` regenerates
``docs/performance.md`` and its plots.

Every row gives the error against a converged reference beside the wall time (best of
several repeats), and every scene times a baseline in the same run, so that ratios
survive a noisy machine. The scenes are those of the performance issue:

* S1 flow curve: 41 rates 1e-5..1e3, power_law nu = 2, l0 = 0.65, eps = 0;
* S2 young-foam probe: nu = 2, eps = 0.007, l0 = 0.8, rate 0.01, t_train = 1, steps
  0.001, 0.01, 0.1, 0.3, reading to 1e4;
* S3 old-foam directionality: nu = 2, eps = 5e-4, l0 = 0.35, (+,+) and (-,+), steps
  0.003, 0.03, 0.24, reading to 1e5 (and 1e4, to measure the log-time cost);
* S4 start-up: nu = 2, l0 = 0.65, eps = 0, rates 0.01, 0.1, 1, to strain 10; and
  the slow top-hat start-up StartUp(1e-3, 10) beside the nu = 2 well in the same
  run (issue 12 item 5, ``benchmarks/tophat_slow.py``);
* S5 extremes: timings of the corners of the stability matrix (which itself is the
  parametrised test ``tests/test_extremes.py``);
* S6 grids from each step's reach: StartUp(100, 5) on the top hat (l0 = 0.65,
  accuracy fast) on the grid sized for its strain (what the protocol picks) beside
  the grid sized for steady flow at 100 (what it picked before, issue 10 item 2);

plus the time to the first result in a fresh process and the memory of a 1e4-frame
kymograph streamed to HDF5. ``--quick`` runs tiny versions (a smoke test, no claims).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "tests"))

import baseline  # noqa: E402

import epply_pde as ep  # noqa: E402
from epply_pde.protocols import ResidualStressProbe, StartUp  # noqa: E402


def best_time(fn, repeat=3):
    """(result, best wall time of `repeat` calls) after one warm-up call."""
    out = fn()
    best = np.inf
    for _ in range(repeat):
        gc.collect()
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def once(fn):
    gc.collect()
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


class Scene:
    """Rows of (method, setting, error, seconds) and notes, rendered as Markdown."""

    def __init__(self, key, title, error_label, columns=(), plot=True):
        self.key, self.title, self.error_label = key, title, error_label
        self.rows: list[dict] = []
        self.notes: list[str] = []
        #: extra table columns: (header, row key, format spec)
        self.columns = tuple(columns)
        self.plottable = plot

    def add(self, method, setting, error, seconds, *, baseline=False, **extra):
        row = dict(
            method=method, setting=setting, error=float(error), seconds=float(seconds)
        )
        row.update(baseline=baseline, **extra)
        self.rows.append(row)
        mark = " (baseline)" if baseline else ""
        print(
            f"  {self.key} {method:34s} {setting:28s} err {error:9.2e}  {seconds:8.3f} s{mark}"
        )

    def markdown(self, plot=None) -> str:
        lines = [f"## {self.key}: {self.title}", ""]
        lines += [f"{n}" for n in self.notes]
        heads = "".join(f" {h} |" for h, _, _ in self.columns)
        lines += [
            "",
            f"| method | setting |{heads} {self.error_label} | wall time [s] |",
            "| --- | --- |" + " ---: |" * len(self.columns) + " ---: | ---: |",
        ]
        for r in self.rows:
            b = " **(baseline)**" if r["baseline"] else ""
            cols = "".join(f" {r[k]:{f}} |" for _, k, f in self.columns)
            lines.append(
                f"| {r['method']}{b} | {r['setting']} |{cols} {r['error']:.2e} | {r['seconds']:.4g} |"
            )
        if plot:
            lines += ["", f"![{self.key}](performance/{plot})"]
        return "\n".join(lines) + "\n"

    def plot(self, path, *, pareto=False):
        from epply_pde.plotting import _pyplot

        plt = _pyplot()
        fig, ax = plt.subplots(figsize=(6, 4.2), layout="constrained")
        methods = sorted(
            {r["method"] for r in self.rows},
            key=lambda m: [r["method"] for r in self.rows].index(m),
        )
        markers = "osD^v<>ph*"
        for i, m in enumerate(methods):
            rows = [r for r in self.rows if r["method"] == m]
            t = [r["seconds"] for r in rows]
            e = [max(r["error"], 1e-17) for r in rows]
            ax.loglog(
                t,
                e,
                markers[i % len(markers)] + ("--" if rows[0]["baseline"] else "-"),
                label=m,
                ms=5,
            )
        if pareto:
            pts = sorted((r["seconds"], max(r["error"], 1e-17)) for r in self.rows)
            front, best = [], np.inf
            for t, e in pts:
                if e < best:
                    front.append((t, e))
                    best = e
            ft, fe = zip(*front)
            ax.step(
                ft, fe, where="post", color="k", alpha=0.3, lw=3, label="Pareto front"
            )
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(self.error_label)
        ax.set_title(f"{self.key}: {self.title}", fontsize=9)
        ax.legend(fontsize=7)
        from epply_pde.io import save_figure

        save_figure(fig, path)
        plt.close(fig)


# ------------------------------------------------------------------------ scenes

S1_MODEL = ep.EPPLY.from_params("power_law", nu=2, eps=0.0, l0=0.65)
S2_MODEL = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
S3_MODEL = ep.EPPLY.from_params("power_law", nu=2, eps=5e-4, l0=0.35)


def scene_s1(quick):
    import reference

    sc = Scene("S1", "flow curve, 41 rates from 1e-5 to 1e3", "max relative error")
    rates = np.logspace(-5, 3, 9 if quick else 41)
    ref, t_ref = once(
        lambda: np.array([reference.power_law_stress(2.0, 0.65, g)[0] for g in rates])
    )
    sc.notes.append(
        "Reference and baseline: the renewal-reward stress by nested adaptive quadrature "
        "(scipy `quad`, `tests/reference.py`), an independent method exact to ~1e-13."
    )
    sc.add("scipy quad renewal-reward", "epsrel 1e-13", 0.0, t_ref, baseline=True)
    for rtol in (1e-7, 1e-10, 1e-14):
        out, t = best_time(lambda rtol=rtol: ep.flow_curve(S1_MODEL, rates, rtol=rtol))
        sc.add(
            "exact steady state (panels)",
            f"rtol {rtol:g}",
            np.max(np.abs(out / ref - 1)),
            t,
        )
    return sc


def _s2_reference(times, steps):
    def read(c):
        probe = ResidualStressProbe(0.01, 1.0, steps[0], 1e4)
        acc = ep.Accuracy(rtol=1e-10, cells_per_l0=c, cells_per_ly=5 * c)
        return probe.reading_stress(S2_MODEL, times, steps=steps, accuracy=acc)

    ref = read(96)
    return ref, np.max(np.abs(read(48) - ref))


def scene_s2(quick):
    sc = Scene(
        "S2",
        "young-foam probe, 4 steps, reading to 1e4",
        "max |sigma - sigma_ref| / sigma_y",
    )
    sy = float(ep.analytic.yield_stress(0.8))
    steps = [0.001, 0.01, 0.1, 0.3]
    times = np.logspace(-2, 4, 13 if quick else 25)
    (ref, conv), t_ref = once(lambda: _s2_reference(times, steps))
    sc.notes.append(
        "Reference: the epply engine at 96 cells per l0 and 480 per l_y, rtol 1e-10; it "
        f"differs from the run at half that resolution by {conv / sy:.1e} sigma_y "
        f"({t_ref:.1f} s for both). Errors are over the whole reading window, all four steps."
    )
    probe = ResidualStressProbe(0.01, 1.0, 0.01, 1e4)
    for name in ("fast", "default", "accurate"):
        out, t = best_time(
            lambda name=name: probe.reading_stress(
                S2_MODEL, times, steps=steps, accuracy=name
            )
        )
        sc.add(
            "epply, accuracy levels",
            name,
            np.max(np.abs(out - ref)) / sy,
            t / len(steps),
            accuracy=name,
        )
    settings = (
        [(6, 1e-3), (8, 1e-3), (16, 1e-5), (32, 1e-6)] if not quick else [(8, 1e-3)]
    )
    for c, tol in settings:
        out, t = best_time(
            lambda c=c, tol=tol: probe.reading_stress(
                S2_MODEL,
                times,
                steps=steps,
                accuracy=ep.Accuracy(rtol=tol, cells_per_l0=c, cells_per_ly=5 * c),
            )
        )
        sc.add(
            "epply, grid/tolerance",
            f"{c}/l0 {5 * c}/l_y rtol {tol:g}",
            np.max(np.abs(out - ref)) / sy,
            t / len(steps),
        )
    # the full Result path (time-stepped reading, all columns) for comparison
    out, t = best_time(
        lambda: np.array(
            [
                np.interp(
                    times,
                    *ResidualStressProbe(0.01, 1.0, s, 1e4).run(S2_MODEL).reading(),
                )
                for s in steps
            ]
        ),
        repeat=1,
    )
    sc.add(
        "epply, full Result (default)",
        "time-stepped reading",
        np.max(np.abs(out - ref)) / sy,
        t / len(steps),
    )
    # py-pde's own solvers on the package's PDE (Koren finite volumes)
    for solver, cells in [("euler", 300), ("scipy", 300)] if not quick else []:
        out, t = once(
            lambda solver=solver, cells=cells: baseline.probe_fv(
                S2_MODEL, 0.01, 1.0, steps, 1e4, times, cells=cells, solver=solver
            )
        )
        sc.add(
            f"EPPLYPDE + py-pde '{solver}'",
            f"{cells} cells, Koren FV"
            + (", training on 'euler'" if solver == "scipy" else ""),
            np.max(np.abs(out - ref)) / sy,
            t / len(steps),
        )
    for cells in (300, 600, 1200) if not quick else (150,):
        out, t = once(
            lambda cells=cells: baseline.probe(
                S2_MODEL, 0.01, 1.0, steps, 1e4, times, cells=cells
            )
        )
        sc.add(
            "naive py-pde (upwind, Euler)",
            f"{cells} cells, tol 1e-4",
            np.max(np.abs(out - ref)) / sy,
            t / len(steps),
            baseline=True,
        )
    sc.notes.append(
        "Times are per curve (the four curves share conditioning and training where the method allows). "
        "The 'scipy' row trains on 'euler' and reads on 'scipy', as when EPPLYPDE "
        "refused stress holds under scipy (issue 10 item 3; it runs them now, "
        "benchmarks/pde_solvers.py)."
    )
    return sc


def scene_s3(quick):
    sc = Scene(
        "S3",
        "old-foam directionality, (+,+) and (-,+), 3 steps, reading to 1e5",
        "max |sigma - sigma_ref| / sigma_y",
    )
    sy = float(ep.analytic.yield_stress(0.35))
    steps = [0.003, 0.03, 0.24]
    results = {}
    for t_end in (1e4, 1e5):
        times = np.logspace(
            -2, np.log10(t_end), 13 if quick else int(20 * (np.log10(t_end) + 2)) + 1
        )

        def ours(accuracy, rate, times=times, t_end=t_end):
            p = ResidualStressProbe(rate, 1.0, steps[0], t_end)
            return p.reading_stress(S3_MODEL, times, steps=steps, accuracy=accuracy)

        fine = ep.LEVELS["accurate"].replace(
            cells_per_l0=96, cells_per_ly=480, rtol=1e-10
        )
        ref = np.concatenate([ours(fine, r) for r in (0.01, -0.01)])
        for name in ("default", "accurate"):
            out, t = best_time(
                lambda name=name: np.concatenate([ours(name, r) for r in (0.01, -0.01)])
            )
            sc.add(
                "epply",
                f"{name}, reading to {t_end:g}",
                np.max(np.abs(out - ref)) / sy,
                t / 6,
                accuracy=name,
                t_end=t_end,
            )
            results[(name, t_end)] = t
        # a stepped Result, which time-steps the reading (cost ~ log t)
        out, t = best_time(
            lambda t_end=t_end, times=times: np.array(
                [
                    np.interp(
                        times,
                        *ResidualStressProbe(r, 1.0, s, t_end).run(S3_MODEL).reading(),
                    )
                    for r in (0.01, -0.01)
                    for s in steps
                ]
            ),
            repeat=1,
        )
        sc.add(
            "epply, full Result (default)",
            f"reading to {t_end:g}",
            np.max(np.abs(out - ref)) / sy,
            t / 6,
            t_end=t_end,
        )
        results[("full", t_end)] = t
        if t_end == 1e5 or quick:
            cells = 150 if quick else 600
            out, t = once(
                lambda times=times, t_end=t_end, cells=cells: np.concatenate(
                    [
                        baseline.probe(
                            S3_MODEL, r, 1.0, steps, t_end, times, cells=cells
                        )
                        for r in (0.01, -0.01)
                    ]
                )
            )
            sc.add(
                "naive py-pde (upwind, Euler)",
                f"{cells} cells, reading to {t_end:g}",
                np.max(np.abs(out - ref)) / sy,
                t / 6,
                baseline=True,
                t_end=t_end,
            )
            results[("baseline", t_end)] = t
    for k in ("default", "full"):
        if (k, 1e4) in results:
            sc.notes.append(
                f"Reading 1e4 -> 1e5 with `{k}`: wall time x{results[(k, 1e5)] / results[(k, 1e4)]:.2f}."
            )
    sc.results = results
    return sc


def scene_s4(quick):
    sc = Scene(
        "S4",
        "start-up from rest to strain 10 at rates 0.01, 0.1, 1",
        "max |sigma - sigma_ref| / sigma_y",
    )
    model = S1_MODEL
    sy = float(ep.analytic.yield_stress(0.65))
    rates = (0.01, 0.1, 1.0)
    pts = 100

    def ours(**kw):
        rows = []
        for g in rates:
            res = StartUp(g, 10.0, points=pts).run(model, **kw)
            rows.append(res.step_table("shear")["stress"])
        return np.array(rows)

    acc = ep.LEVELS["accurate"]
    ref = ours(accuracy=acc.replace(cells_per_l0=48, cells_per_ly=240, rtol=1e-10))
    ref2 = ours(accuracy=acc.replace(cells_per_l0=24, cells_per_ly=120, rtol=1e-9))
    sc.notes.append(
        "Reference: the epply engine at 48 cells per l0 / 240 per l_y and rtol 1e-10; the "
        f"run at half the resolution differs by {np.max(np.abs(ref2 - ref)) / sy:.1e} sigma_y."
    )
    for name in ("fast", "default", "accurate"):
        out, t = best_time(lambda name=name: ours(accuracy=name), repeat=1)
        sc.add("epply", name, np.max(np.abs(out - ref)) / sy, t / 3)
    for cells in (300, 600) if not quick else (150,):
        out, t = once(
            lambda cells=cells: np.array(
                [baseline.startup(model, g, 10.0, pts, cells=cells) for g in rates]
            )
        )
        sc.add(
            "naive py-pde (upwind, Euler)",
            f"{cells} cells on [-6, 14]",
            np.max(np.abs(out - ref)) / sy,
            t / 3,
            baseline=True,
        )
    _slow_top_hat(sc, quick)
    return sc


def _slow_top_hat(sc, quick):
    """S4's slow top-hat rows (issue 12 item 5): StartUp(1e-3, 10) on the top hat
    beside the nu = 2 well in the same run (benchmarks/tophat_slow.py)."""
    import tophat_slow

    rate, strain = (1e-2, 1.0) if quick else (1e-3, 10.0)
    rows = tophat_slow.measure_case(
        rate, strain, old_way=not quick, repeat=1 if quick else 3
    )
    for r in rows:
        well = "top hat" if r["well"] == "top_hat" else "nu = 2"
        sc.add(
            f"slow start-up, {well}, {r['method']}",
            f"StartUp({rate:g}, {strain:g}), {r['steps']} steps",
            r["error"],
            r["seconds"],
            baseline=r["method"] != "after",
        )
    top = next(r for r in rows if r["method"] == "after" and r["well"] == "top_hat")
    nu2 = next(r for r in rows if r["method"] == "after" and r["well"] == "nu2")
    sc.notes.append(
        f"Slow start-up rows: StartUp({rate:g}, {strain:g}) with accuracy default on "
        "the top hat (l0 = 0.65; "
        f"{top['cells']} cells, the grid refined for its boundary layer) and on the "
        f"nu = 2 well ({nu2['cells']} cells), each against its own reference on the "
        "same grid at rtol 1e-10; the old way is the yield rate interpolated itself "
        "(`Controls(fit_yield=False)`, one run). `benchmarks/tophat_slow.py` adds "
        "the code before the change and the lattice sawtooth."
    )
    sc.results = {
        "slow": (rate, strain),
        "ratio": top["seconds"] / nu2["seconds"],
        "errors": (top["error"], nu2["error"]),
    }


def scene_s5(quick):
    """Timings of the extreme corners (their correctness is tests/test_extremes.py)."""
    sc = Scene(
        "S5",
        "the extremes (timings; correctness in tests/test_extremes.py)",
        "|mass - 1|",
    )
    cases = [
        ("power_law", {"nu": 5.0}, 0.03, 0.0, 1e-5),
        ("power_law", {"nu": 0.5}, 2.0, 0.1, 1e3),
        ("power_law", {"nu": 1.0}, 0.03, 0.1, 1e3),
        ("smoothed", {"width": 1e-3}, 0.03, 0.1, 1e-5),
        ("top_hat", {}, 2.0, 0.0, 1e3),
    ]
    cap = 100_000
    for well, params, l0, eps, rate in cases[: 2 if quick else None]:
        m = ep.EPPLY.from_params(well, l0=l0, eps=eps, **params)
        label = f"{well} {params} l0={l0} eps={eps} rate={rate:g}"
        probe = ResidualStressProbe(rate, 1.0, 0.1, 1e5)
        try:
            acc = ep.LEVELS["fast"].replace(max_cells=cap)
            res, t = once(lambda m=m, p=probe, acc=acc: p.run(m, accuracy=acc))
        except ValueError as err:
            sc.notes.append(f"Refused in the same way as the test: {label}: {err}")
            continue
        sc.add(
            "epply probe (fast)",
            label,
            np.max(np.abs(res["mass"] - 1)),
            t,
            cells=res.info["cells"],
        )
    sc.notes.append(
        f"All with accuracy fast, steps of 0.1, reading to 1e5, max_cells={cap}."
    )
    return sc


def scene_s6(quick):
    """StartUp(100, 5) on the top hat: the grid for the step's strain range against
    the grid for steady flow at its rate (issue 10 item 2), same run, same physics."""
    from epply_pde.grid import Reach, scene_grid

    top_hat = ep.EPPLY.from_params("top_hat", l0=0.65)
    sy = float(ep.analytic.yield_stress(0.65))
    acc = ep.LEVELS["fast"]
    rate, strain = (10.0, 5.0) if quick else (100.0, 5.0)
    su = StartUp(rate, strain, points=20)
    sc = Scene(
        "S6",
        f"StartUp({rate:g}, {strain:g}) on the top hat (l0 = 0.65), accuracy fast: "
        "the grid for its strain against the grid for steady flow",
        "abs(end stress - baseline's) / sigma_y",
        columns=(("cells", "cells", ","), ("end stress", "end_stress", ".12f")),
        plot=False,
    )
    start = Reach.start(top_hat)
    steady_grid = scene_grid(top_hat, reach=start.sheared(rate, None), accuracy=acc)
    su.run(top_hat, accuracy=acc)  # compile the top hat's kernels before timing
    res, t_big = once(lambda: su.run(top_hat, accuracy=acc, grid=steady_grid))
    s_big = float(res["stress"][-1])
    sc.add(
        "epply StartUp, grid for steady flow",
        f"steady flow at {rate:g} (the old choice)",
        0.0,
        t_big,
        baseline=True,
        cells=steady_grid.num_cells,
        end_stress=s_big,
    )
    res, t_small = best_time(lambda: su.run(top_hat, accuracy=acc))
    picked = int(res.info["cells"])
    s_small = float(res["stress"][-1])
    sc.add(
        "epply StartUp, grid for its strain",
        "the step's strain range (picked by the protocol)",
        abs(s_small - s_big) / sy,
        t_small,
        cells=picked,
        end_stress=s_small,
    )
    sc.notes.append(
        f"The start-up strains the material by {strain:g} l_y at rate {rate:g}: the "
        "protocol now sizes the grid for that strain (`Step.reach`, "
        "`epply_pde/grid.py`), where it sized it for steady flow at the rate before "
        f"(the baseline's grid, on [{steady_grid.axes_bounds[0][0]:.4g}, "
        f"{steady_grid.axes_bounds[0][1]:.5g}], is the one the code before issue 10 "
        "picked). The baseline is one run (after a warm-up has compiled the top "
        "hat's kernels); the grid for the strain is the best of three."
    )
    sc.results = {
        "ratio": t_big / t_small,
        "stress_diff": abs(s_small - s_big) / sy,
        "cells": (picked, steady_grid.num_cells),
    }
    return sc


# --------------------------------------------------------------- fresh process


FIRST = """
import time, sys
t0 = time.perf_counter()
import epply_pde as ep
from epply_pde.cli import main
import epply_pde.protocols  # what the command imports (py-pde, numba): lazy
t1 = time.perf_counter()
code = main(sys.argv[1:])
t2 = time.perf_counter()
print("BREAKDOWN", t1 - t0, t2 - t1)
"""


def first_result(quick):
    """Time to the first result of `epply rsp` in a fresh process, cold numba cache."""
    with tempfile.TemporaryDirectory() as tmp:
        args = [
            "rsp", "--well", "power_law", "--nu", "2", "--eps", "0.007", "--l0", "0.8",
            "--rate", "0.01", "--t-train", "1", "--step", "0.01", "--t-read", "1e4",
            "--csv", str(Path(tmp) / "rsp.csv"), "--force",
        ]  # fmt: skip
        out = {}
        # three cold starts (fresh caches: this machine is noisy) and one warm
        runs = [
            (f"cold cache, run {k}", str(Path(tmp) / f"cache{k}")) for k in (1, 2, 3)
        ]
        runs.append(("warm cache", str(Path(tmp) / "cache3")))
        for label, cache in runs:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            t0 = time.perf_counter()
            proc = subprocess.run(
                [sys.executable, "-c", FIRST, *args],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            total = time.perf_counter() - t0
            imp, run = (float(v) for v in proc.stdout.split("BREAKDOWN")[1].split())
            out[label] = {
                "total": total,
                "import": imp,
                "run": run,
                "interpreter": total - imp - run,
            }
        cold = sorted(
            (d for k, d in out.items() if k.startswith("cold")),
            key=lambda d: d["total"],
        )
        out["cold cache, median"] = cold[1]
        return out


def memory_kymograph(quick):
    """Peak RSS growth of a 1e4-frame kymograph in memory against streamed to HDF5."""
    frames = 1000 if quick else 10_000
    script = f"""
import sys, numpy as np, epply_pde as ep


def rss(key):
    # current (VmRSS) or peak (VmHWM) resident set in MB; ru_maxrss cannot be reset
    for line in open('/proc/self/status'):
        if line.startswith(key + ':'):
            return int(line.split()[1]) / 1024
    raise RuntimeError('no ' + key + ' in /proc/self/status')


from epply_pde import trackers as T
m = ep.EPPLY.from_params('power_law', nu=2, eps=0.007, l0=0.8)
grid = ep.make_grid((-8, 8), 2000)
state = ep.steady_state(m, 0.01, grid).field
eq = ep.EPPLYPDE(m, 0.0)
eq.solve(state, t_range=1.0, solver='epply', tracker=None)
open('/proc/self/clear_refs', 'w').write('5')  # reset the peak
before = rss('VmRSS')
times = T.log_interrupts(1e-3, 1e4, per_decade={frames // 7})
kt = T.kymograph_tracker(times, None if sys.argv[1] == 'memory' else sys.argv[1])
eq.solve(state, t_range=1e4, solver='epply', tracker=[kt])
print('RSS', rss('VmHWM') - before, rss('VmRSS') - before, len(kt.storage))
"""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for where in ("memory", str(Path(tmp) / "k.h5")):
            proc = subprocess.run(
                [sys.executable, "-c", script, where],
                capture_output=True,
                text=True,
                check=True,
            )
            peak, held, n = proc.stdout.split("RSS")[1].split()
            out["memory" if where == "memory" else "HDF5 file"] = {
                "rss_growth_mb": float(peak),
                "held_mb": float(held),
                "frames": int(n),
            }
    return out


# -------------------------------------------------------------------- report


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "performance.md"))
    parser.add_argument(
        "--quick", action="store_true", help="tiny versions (smoke test)"
    )
    parser.add_argument("--only", nargs="*", help="scenes to run, e.g. S2 S3")
    args = parser.parse_args(argv)
    out = Path(args.out)
    figdir = out.parent / "performance"
    figdir.mkdir(parents=True, exist_ok=True)
    wanted = set(args.only or ["S1", "S2", "S3", "S4", "S5", "S6", "first", "memory"])
    t_start = time.perf_counter()
    parts, summary = [], {}
    scenes = {
        "S1": scene_s1,
        "S2": scene_s2,
        "S3": scene_s3,
        "S4": scene_s4,
        "S5": scene_s5,
        "S6": scene_s6,
    }
    for key, fn in scenes.items():
        if key not in wanted:
            continue
        print(f"{key} ...", flush=True)
        sc = fn(args.quick)
        plot = f"{key}.png" if sc.plottable else None
        if plot:
            sc.plot(figdir / plot, pareto=key == "S2")
        parts.append(sc.markdown(plot))
        summary[key] = sc
    extra = {}
    if "first" in wanted:
        print("first result ...", flush=True)
        extra["first"] = first_result(args.quick)
    if "memory" in wanted:
        print("memory ...", flush=True)
        extra["memory"] = memory_kymograph(args.quick)
    text = render(summary, extra, parts, args.quick, time.perf_counter() - t_start)
    from epply_pde.io import write_text

    write_text(out, text + _kept_sections(Path(out)))
    (figdir / "results.json").write_text(
        json.dumps(
            {k: v.rows for k, v in summary.items()} | extra, indent=1, default=float
        )
    )
    print(f"wrote {out} in {time.perf_counter() - t_start:.0f} s")


def _row(sc, **match):
    for r in sc.rows:
        if all(r.get(k) == v for k, v in match.items()):
            return r
    return None


ACCURACY_NOTE = """## Choosing an accuracy level

`--accuracy fast|default|accurate` (CLI) or `accuracy=` (API: a level name or an
`epply_pde.Accuracy`) sets the grid resolution (cells per l0 and per l_y) and the step
tolerance; `--rtol` or `ep.LEVELS["default"].replace(rtol=...)` overrides the tolerance
alone, `.replace(cells_per_l0=..., cells_per_ly=...)` the resolution. The errors the
tables below report are **absolute, in units of the yield stress**: a level keeps
|sigma - sigma_exact| below about 5e-5 (fast), 5e-6 (default) or 1e-6 (accurate)
sigma_y on these scenes. A quantity formed by dividing by a small number, such as a
"modulus" sigma/gamma after a tiny step on a trained state (where the residual stress
dominates), inherits that absolute error divided by gamma: ask for `accurate` or a
finer grid there. The time error is far below the grid error at every level (the
time-stepping order is measured in `tests/test_pde.py::test_engine_order`), so the
grid is what sets the accuracy; rtol mostly sets the cost. The grid's extent comes
from each step's own strain range (`epply_pde/grid.py`): a short start-up or a small
oscillation gets a grid for the strain it reaches, not one sized for steady flow (S6).
"""


def render(summary, extra, parts, quick, seconds):
    import platform

    lines = [
        "# Performance: speed against accuracy",
        "",
        "Generated by `python benchmarks/run.py`"
        + (" --quick (smoke test: numbers mean nothing)" if quick else "")
        + f" on {platform.machine()} with {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"in {seconds:.0f} s. Every time is the best of several runs; every scene times a "
        "baseline in the same run, so read the ratios rather than the absolute times.",
        "",
        "## Targets",
        "",
        "| target | measured | verdict |",
        "| --- | --- | --- |",
    ]
    lines += targets(summary, extra)
    lines.append("")
    lines += ACCURACY_NOTE.splitlines()
    lines.append("")
    lines += parts
    if "first" in extra:
        lines += [
            "## Time to the first result",
            "",
            "`epply rsp` for the young foam in a fresh process (reading to 1e4):",
            "",
            "| numba cache | total [s] | interpreter start [s] | imports [s] | run incl. compilation [s] |",
            "| --- | ---: | ---: | ---: | ---: |",
        ]
        for label, d in extra["first"].items():
            lines.append(
                f"| {label} | {d['total']:.2f} | {d['interpreter']:.2f} | {d['import']:.2f} | {d['run']:.2f} |"
            )
        lines += [
            "",
            "A cold run compiles nothing: every step runs its first 1000 steps (at",
            "most 1e6 node-steps) in the numpy loop, on the numpy twins of the",
            "compiled kernels (`epply_pde/engine/vectorised.py`; the wells' own numpy",
            "methods, the steady state's panels in numpy), and only then the",
            "compiled loop, which numba caches on disk; once that loop has run in",
            "the process, later steps start compiled. Both loops agree to round-off",
            "(`tests/test_pde.py`, `tests/test_vectorised.py`); the command line",
            "and `import epply_pde` import py-pde and numba only when a command",
            "computes (`benchmarks/startup_time.py` pairs them with `import pde`).",
            "",
        ]
    if "memory" in extra:
        lines += [
            "## Memory of a long kymograph",
            "",
            "Peak resident memory growth while recording P(l, t) on 2000 cells:",
            "",
            "| storage | frames | peak RSS growth [MB] | held after the run [MB] |",
            "| --- | ---: | ---: | ---: |",
        ]
        for k, d in extra["memory"].items():
            lines.append(
                f"| {k} | {d['frames']} | {d['rss_growth_mb']:.1f} | {d['held_mb']:.1f} |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def targets(summary, extra):
    out = []
    if "S1" in summary:
        r = _row(summary["S1"], setting="rtol 1e-07")  # flow_curve's default
        out.append(
            f"| S1: relative error <= 1e-6 at every rate, whole curve <= 0.1 s | {r['error']:.1e}, {r['seconds']:.3f} s | {'met' if r['error'] <= 1e-6 and r['seconds'] <= 0.1 else 'NOT met'} |"
        )
    if "S2" in summary:
        sc = summary["S2"]
        d = _row(sc, accuracy="default")
        a = _row(sc, accuracy="accurate")
        base = [r for r in sc.rows if r["baseline"]]
        best = min(base, key=lambda r: r["error"])
        ratio = best["seconds"] / d["seconds"]
        out.append(
            f"| S2 default: <= 1e-4 sigma_y and >= 20x faster than the baseline at its best accuracy | {d['error']:.1e} sigma_y; baseline best {best['error']:.1e} in {best['seconds']:.2f} s/curve: x{ratio:.0f} | {'met' if d['error'] <= 1e-4 and ratio >= 20 else 'NOT met'} |"
        )
        out.append(
            f"| S2 accurate: <= 1e-6 sigma_y | {a['error']:.1e} sigma_y in {a['seconds'] * 1e3:.0f} ms/curve | {'met' if a['error'] <= 1e-6 else 'NOT met'} |"
        )
    if "S3" in summary:
        res = summary["S3"].results
        if ("baseline", 1e5) in res:
            ratio = res[("baseline", 1e5)] / res[("default", 1e5)]
            grow = res[("default", 1e5)] / res[("default", 1e4)]
            out.append(
                f"| S3: >= 100x faster than the baseline; reading 1e4 -> 1e5 adds <= 30 % | x{ratio:.0f}; x{grow:.2f} (full Result x{res[('full', 1e5)] / res[('full', 1e4)]:.2f}) | {'met' if ratio >= 100 and grow <= 1.3 else 'NOT met'} |"
            )
    if "S4" in summary and getattr(summary["S4"], "results", None):
        res = summary["S4"].results
        rate, strain = res["slow"]
        e_top, e_nu2 = res["errors"]
        ok = res["ratio"] <= 5 and e_top <= max(e_nu2, 1e-8)
        out.append(
            f"| S4: slow top-hat StartUp({rate:g}, {strain:g}) within 5x of the nu = 2 well in the same run, as accurate (against rtol 1e-10 on its grid) | x{res['ratio']:.1f}; errors {e_top:.1e} (top hat) and {e_nu2:.1e} (nu = 2) sigma_y | {'met' if ok else 'NOT met'} |"
        )
    if "S6" in summary:
        res = summary["S6"].results
        small, big = res["cells"]
        ok = res["ratio"] >= 50 and res["stress_diff"] <= 1e-6
        out.append(
            f"| S6: StartUp(100, 5) on the top hat (fast) on the grid for its strain: >= 50x faster than on the grid for steady flow, the same end stress (<= 1e-6 sigma_y) | {small:,} vs {big:,} cells: x{res['ratio']:.0f}, end stresses differ by {res['stress_diff']:.1e} sigma_y | {'met' if ok else 'NOT met'} |"
        )
    if "first" in extra:
        d = extra["first"]["cold cache, median"]
        out.append(
            f"| first result in a fresh process, compilation included: <= 3 s | {d['total']:.2f} s (median of three cold numba caches), {extra['first']['warm cache']['total']:.2f} s (warm) | {'met' if d['total'] <= 3 else 'NOT met'} |"
        )
    if "memory" in extra:
        m, f = extra["memory"]["memory"], extra["memory"]["HDF5 file"]
        out.append(
            f"| a 1e4-frame kymograph streams to HDF5 without holding the frames | {f['rss_growth_mb']:.0f} MB (file) vs {m['rss_growth_mb']:.0f} MB (memory), {f['frames']} frames | {'met' if f['rss_growth_mb'] < 0.25 * m['rss_growth_mb'] else 'NOT met'} |"
        )
    return out


def _kept_sections(page: Path) -> str:
    """Sections other scripts write into the page (between ``<!-- NAME:begin -->``
    and ``<!-- NAME:end -->``, e.g. the explorer's latency from
    tests/test_explore.py), carried over when this script rewrites it."""
    import re

    if not page.exists():
        return ""
    pattern = r"\n<!-- (\w+):begin -->.*?<!-- \1:end -->\n"
    return "".join(m.group(0) for m in re.finditer(pattern, page.read_text(), re.S))


if __name__ == "__main__":
    main()
