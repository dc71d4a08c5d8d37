"""The simulated nu = 2 flow curve collapsed by gdot* and sigma_y, beside measured
Carbopol flow curves [Owens 2025, Fig. 2b].

Each flow curve is divided by its own Herschel-Bulkley (HB) fit
(:func:`epply_pde.units.fit_herschel_bulkley`): sigma/sigma_y against
gdot/gdot*, gdot* = (sigma_y/k)^(1/n) [Owens 2025, text of Fig. 2]. The simulated
curve is the exact steady state for nu = 2, l0/l_y = 0.65, eps = 0 [SI table].

The measured curves are NOT the paper's samples: they are Carbopol in glycerin at
20, 30 and 40 C (M. Caggioni, dataset ``caggioni_carbopol_glycerin_temp`` of
rheopy-rheodata 0.1.1, MIT licence; ``examples/data/README.md``). The paper's
Carbopol, its sonicated version and its Gillette foam are not public. These
samples have n = 0.52, closer to the nu = 1 well (n = 1/2) than to nu = 2
(n = 1/3), so the nu = 1 model curve is drawn dashed for comparison.

Choice: the simulated curve is fitted over gdot = 1e-4 to 1e3 (model units), seven
decades like a wide rheometer window; panel (b) shows how gdot* and sigma_y of the
fit move with the fitted window (the collapse itself changes little).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from _common import (
    Table,
    cli,
    output_folder,
    panel_label,
    pyplot,
    save_png,
    yield_stress,
)

from epply_pde import EPPLY, flow_curve
from epply_pde.units import fit_herschel_bulkley

NAME = "fig2b_collapse"
FIGURE = "Fig. 2b"
DATA = Path(__file__).parent / "data" / "carbopol_glycerin_flow_curves.csv"
L0 = 0.65
WINDOW = (1e-4, 1e3)


def load_carbopol(path=DATA):
    """{sample_id: (rates [1/s], stress [Pa])} from the shipped CSV."""
    out: dict[str, tuple[list[float], list[float]]] = {}
    with open(path) as fh:
        for row in csv.DictReader(fh):
            g, s = out.setdefault(row["sample_id"], ([], []))
            g.append(float(row["shear_rate_1/s"]))
            s.append(float(row["stress_Pa"]))
    return {k: (np.array(g), np.array(s)) for k, (g, s) in out.items()}


def main(out, fast=False):
    """Write ``fig2b_collapse.png`` and ``.csv``; return paths and caption."""
    out = output_folder(out)
    rates = np.geomspace(*WINDOW, 22 if fast else 57)
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(
        1, 2, figsize=(8.5, 3.6), layout="constrained", width_ratios=(1.5, 1)
    )
    tab = Table()
    tab.panel("a", "gdot/gdot* (own HB fit)", "sigma/sigma_y (own HB fit)")
    tab.panel("b", "lower end of the fitted window (model rate)", "HB parameter")
    fits = {}
    for nu, ls, lw in ((2.0, "-", 2.0), (1.0, "--", 1.2)):
        model = EPPLY.from_params("power_law", nu=nu, eps=0.0, l0=L0)
        s = flow_curve(model, rates)
        f = fit_herschel_bulkley(rates, s)
        fits[nu] = f
        x, y = rates / f.rate_scale, s / f.sigma_y
        ax.loglog(
            x, y, ls, color="k", lw=lw, label=rf"EP-PLY $\nu$ = {nu:g} (n = {f.n:.2f})"
        )
        tab.add("a", f"EP-PLY nu={nu:g}", x, y)
    data = load_carbopol()
    marks = dict(zip(sorted(data), ("o", "s", "^"), strict=False))
    for (sid, (g, s)), c in zip(sorted(data.items()), ("C0", "C1", "C3"), strict=False):
        f = fit_herschel_bulkley(g, s)
        x, y = g / f.rate_scale, s / f.sigma_y
        ax.loglog(
            x,
            y,
            marks[sid],
            ms=3,
            mfc="none",
            color=c,
            label=(
                f"Carbopol/glycerin {sid.replace('T_', '')} C "
                f"($\\hat\\sigma_y$={f.sigma_y:.1f} Pa, n={f.n:.2f})"
            ),
        )
        tab.add("a", f"Carbopol glycerin {sid}", x, y)
    ax.set_xlabel(r"$\dot\gamma/\dot\gamma^*$")
    ax.set_ylabel(r"$\sigma/\sigma_y$")
    ax.set_title("each curve collapsed by its own Herschel-Bulkley fit")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.92), fontsize=6)
    panel_label(ax, "a")

    # how the simulated fit moves with the window
    lows = np.geomspace(1e-5, 1e-1, 5 if fast else 9)
    model = EPPLY.from_params("power_law", nu=2.0, eps=0.0, l0=L0)
    ys, ks, rs = [], [], []
    for lo in lows:
        g = np.geomspace(lo, WINDOW[1], 30)
        f = fit_herschel_bulkley(g, flow_curve(model, g))
        ys.append(f.sigma_y)
        ks.append(f.n)
        rs.append(f.rate_scale)
    bx.semilogx(lows, ys, "o-", ms=3, label=r"$\sigma_y^{HB}$")
    bx.semilogx(lows, ks, "s-", ms=3, label="n")
    bx.semilogx(lows, rs, "^-", ms=3, label=r"$\dot\gamma^*$")
    bx.axhline(yield_stress(model), color="0.6", ls=":", lw=0.8)  # exact
    bx.axvline(WINDOW[0], color="0.6", lw=0.6)
    bx.set_xlabel(rf"lower end of the fitted window (upper: {WINDOW[1]:g})")
    bx.set_ylabel(r"HB fit of $\nu$ = 2 (model units)")
    bx.set_title(
        f"dotted: exact $\\sigma_y$ = {yield_stress(model):.3f}; vertical: window used"
    )
    bx.legend()
    tab.add("b", "sigma_y", lows, ys)
    tab.add("b", "n", lows, ks)
    tab.add("b", "gdot*", lows, rs)
    panel_label(bx, "b")
    png = save_png(fig, out, NAME, fast)
    f = fits[2.0]
    csv_path = tab.write(
        out,
        NAME,
        comments=[
            "[Owens 2025, Fig. 2b] simulated nu=2 (and nu=1), l0=0.65, eps=0; "
            f"HB fit over {WINDOW}: sigma_y={f.sigma_y:.6g} k={f.k:.6g} n={f.n:.6g} "
            f"gdot*={f.rate_scale:.6g}",
            "measured: Carbopol in glycerin (Caggioni, rheopy-rheodata), NOT the "
            "paper's samples",
        ],
    )
    caption = (
        f"nu = 2 model flow curve (HB fit sigma_y = {f.sigma_y:.3f}, n = {f.n:.3f}, "
        f"gdot* = {f.rate_scale:.3f} in model units) collapsed with three measured "
        f"Carbopol-in-glycerin curves (not the paper's samples; n = 0.52, nearer "
        f"the nu = 1 model, dashed); chosen fit window 1e-4..1e3, (b) shows how the "
        f"fit moves with it."
    )
    return {"files": [png, csv_path], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
