"""Steady flow curves for well exponents nu = 0 to 3 [Owens 2025, Fig. 2a].

The exact steady state of EP-PLY (:func:`epply_pde.flow_curve`, no time stepping)
for l0/l_y = 0.65, eps = 0 [SI table], nu = 0 (top hat), 0.5, 1, 2, 3. The paper:
"high-gdot power laws of n = (1 + nu)^-1" [Fig. 2a caption; end matter]. Dotted
guide lines of slope n = 1/(1+nu) are drawn through the highest-rate point; panel
(b) is the local slope d ln sigma / d ln gdot, which approaches n from below (the
yield stress still adds to sigma at the highest rate shown).

Stress is sigma/sigma_y with the exact sigma_y(l0 = 0.65) = 0.379 of the end
matter, which does not depend on nu (it is the low-rate limit of every curve).
The rate is in model units (1/tau0); Fig. 2b collapses by the HB rate instead.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from _common import (
    Table,
    cli,
    output_folder,
    panel_label,
    pyplot,
    save_png,
    step_colors,
    yield_stress,
)

from epply_pde import EPPLY, flow_curve

NAME = "fig2a_flow_curves"
FIGURE = "Fig. 2a"
NUS = (0.0, 0.5, 1.0, 2.0, 3.0)
L0 = 0.65


def main(out, fast=False):
    """Write ``fig2a_flow_curves.png`` and ``.csv``; return paths and caption."""
    out = output_folder(out)
    rates = np.geomspace(1e-5, 1e4, 19 if fast else 64)
    nus = NUS[::2] if fast else NUS
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(
        1, 2, figsize=(8.5, 3.6), layout="constrained", width_ratios=(1.4, 1)
    )
    tab = Table()
    tab.panel("a", "shear rate gdot (model units)", "sigma/sigma_y")
    tab.panel("b", "shear rate gdot (model units)", "d ln sigma / d ln gdot")
    ends = []
    for c, nu in zip(step_colors(len(nus), "plasma"), nus, strict=True):
        model = EPPLY.from_params("power_law", nu=nu, eps=0.0, l0=L0)
        sy = yield_stress(model)
        s = flow_curve(model, rates) / sy
        n = 1.0 / (1.0 + nu)
        ax.loglog(rates, s, color=c, lw=1.6, label=rf"$\nu$ = {nu:g}")
        guide = rates[rates > 1e1]
        ax.loglog(guide, 1.6 * s[-1] * (guide / rates[-1]) ** n, ":", color=c, lw=1.2)
        ax.text(
            rates[-1] * 1.3,
            1.6 * s[-1],
            f"n = {Fraction(n).limit_denominator(9)}",
            color=c,
            va="center",
        )
        slope = np.gradient(np.log(s), np.log(rates))
        bx.semilogx(rates, slope, color=c, lw=1.4)
        bx.axhline(n, color=c, ls=":", lw=1.0)
        tab.add("a", f"nu={nu:g}", rates, s)
        tab.add("b", f"nu={nu:g}", rates, slope)
        ends.append(f"nu={nu:g}: {slope[-1]:.3f} (n={n:.3f})")
    ax.axhline(1.0, color="0.6", lw=0.6)
    ax.set_xlim(rates[0], rates[-1] * 40)
    ax.set_xlabel(r"shear rate $\dot\gamma\,\hat\tau_0$ (model units)")
    ax.set_ylabel(r"$\sigma/\sigma_y$")
    ax.set_title(rf"exact steady states, $\ell_0/\ell_y$ = {L0:g}, $\varepsilon$ = 0")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, 0.9))
    panel_label(ax, "a")
    bx.set_xlabel(r"shear rate $\dot\gamma\,\hat\tau_0$ (model units)")
    bx.set_ylabel(r"local slope $d\ln\sigma/d\ln\dot\gamma$")
    bx.set_title(r"dotted: $n = 1/(1+\nu)$")
    bx.set_ylim(0, 1.05)
    panel_label(bx, "b")
    png = save_png(fig, out, NAME, fast)
    csv = tab.write(
        out,
        NAME,
        comments=[
            f"[Owens 2025, Fig. 2a] exact steady states, l0={L0:g}, eps=0; "
            f"sigma_y = {yield_stress(model):.6g} (model units)"
        ],
    )
    caption = (
        f"Exact flow curves for nu = {', '.join(f'{v:g}' for v in nus)} "
        f"(l0 = {L0:g}, eps = 0), sigma/sigma_y against the model rate; guide lines "
        f"n = 1/(1+nu). Local slope at gdot = 1e4: " + "; ".join(ends) + "."
    )
    return {"files": [png, csv], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
