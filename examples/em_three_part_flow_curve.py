"""The analytic l0 -> 0 flow curve and its three parts beside a Herschel-Bulkley
fit [Owens 2025, end matter, Fig. EM-multipart-flow-curve].

For l0 -> 0, eps = 0 the exact steady state of the power-law well is (derived in
:func:`epply_pde.analytic.flow_curve_l0_zero`)

    sigma = (1/2 + beta + kappa beta^2)/(1 + beta),
    beta = ((nu+1) gdot)^(1/(nu+1)) Gamma(1 + 1/(nu+1)),
    kappa = (nu+1) Gamma(2/(nu+1)) / Gamma(1/(nu+1))^2,

whose parts are the paper's elastic (1/2)/(1+beta), plastic beta/(1+beta) and
viscous kappa beta^2/(1+beta) contributions [end matter]. The paper prints
eq. (3curve) with beta_p = (gdot/(nu+1)^nu)^(1/(nu+1)) and kappa = 1/(nu+1)^2;
that form does not solve the model (:func:`~epply_pde.analytic.paper_three_part`,
red dashed, "as printed"). For nu = 1 the paper's eq. (nu1) holds and coincides
with the derived curve (panel b).

(a) nu = 2: the three parts, their sum, the HB fit of the sum (gdot = 1e-4 to
    1e4), the printed eq. (3curve), and the exact numerical steady state
    (:func:`epply_pde.flow_curve`) at l0/l_y = 0.02 as a check (circles);
(b) the same for nu = 1, with the printed eq. (nu1);
(c) the relative deviation from the derived curve of the HB fit, of the printed
    eq. (3curve) (nu = 2) and of the numerical steady state.

Stress is sigma/sigma_y with sigma_y = 1/2, the l0 -> 0 yield stress; the rate is
in model units. The figure's nu is not stated in the paper: nu = 2 (the paper's
choice for every material) and nu = 1 (where eq. (nu1) applies) are drawn.
"""

from __future__ import annotations

import numpy as np
from _common import Table, cli, output_folder, panel_label, pyplot, save_png
from scipy.special import gamma

from epply_pde import EPPLY, analytic, flow_curve
from epply_pde.units import fit_herschel_bulkley

NAME = "em_three_part_flow_curve"
FIGURE = "Fig. EM-multipart-flow-curve"
L0_CHECK = 0.02
SIGMA_Y = 0.5


def parts(rates, nu):
    """(elastic, plastic, viscous) parts of the derived l0 -> 0 flow curve."""
    m = nu + 1.0
    b = analytic.beta(rates, nu)
    kappa = m * gamma(2 / m) / gamma(1 / m) ** 2
    return 0.5 / (1 + b), b / (1 + b), kappa * b**2 / (1 + b)


def main(out, fast=False):
    """Write ``em_three_part_flow_curve.png`` and ``.csv``; return paths, caption."""
    out = output_folder(out)
    g = np.geomspace(1e-4, 1e4, 41 if fast else 161)
    g_num = np.geomspace(1e-4, 1e4, 7 if fast else 17)
    plt = pyplot()
    fig, (ax, bx, cx) = plt.subplots(
        1, 3, figsize=(12, 3.9), layout="constrained", width_ratios=(1.2, 1.2, 1)
    )
    tab = Table()
    for p in "ab":
        tab.panel(p, "shear rate (model units)", "sigma/sigma_y (sigma_y = 1/2)")
    tab.panel("c", "shear rate (model units)", "relative deviation from the derived")
    fits = {}
    for axis, letter, nu in ((ax, "a", 2.0), (bx, "b", 1.0)):
        el, pl, vi = parts(g, nu)
        total = analytic.flow_curve_l0_zero(g, nu)
        hb = fit_herschel_bulkley(g, total)
        fits[nu] = hb
        num = flow_curve(
            EPPLY.from_params("power_law", nu=nu, eps=0.0, l0=L0_CHECK), g_num
        )
        printed = analytic.paper_three_part(g, nu) if nu != 1 else analytic.paper_nu1(g)
        pname = "eq. (3curve) as printed" if nu != 1 else "eq. (nu1) as printed"
        for y, lab, style, c, lw in (
            (el, "elastic 1/2/(1+β)", "-", "C0", 1.2),
            (pl, "plastic β/(1+β)", "-", "C2", 1.2),
            (vi, "viscous κβ²/(1+β)", "-", "C1", 1.2),
            (total, "sum (derived, exact)", "-", "k", 2.2),
            (hb(g), f"HB fit: n = {hb.n:.3f}", "-.", "0.5", 1.2),
            (printed, pname, "--", "C3", 1.2),
        ):
            axis.loglog(g, y / SIGMA_Y, style, color=c, lw=lw, label=lab)
            tab.add(letter, f"nu={nu:g} {lab}", g, y / SIGMA_Y)
        axis.loglog(
            g_num,
            num / SIGMA_Y,
            "o",
            mfc="none",
            color="k",
            ms=5,
            label=rf"numerical steady state, $\ell_0$ = {L0_CHECK:g}",
        )
        tab.add(letter, f"nu={nu:g} numerical l0={L0_CHECK:g}", g_num, num / SIGMA_Y)
        axis.set_ylim(1e-3 / SIGMA_Y * 5, 2 * total.max() / SIGMA_Y)
        axis.set_xlabel(r"shear rate $\dot\gamma\,\hat\tau_0$ (model units)")
        axis.set_ylabel(r"$\sigma/\sigma_y$ ($\sigma_y$ = 1/2 at $\ell_0 \to 0$)")
        kap = (nu + 1) * gamma(2 / (nu + 1)) / gamma(1 / (nu + 1)) ** 2
        axis.set_title(
            rf"$\nu$ = {nu:g}, $\ell_0 \to 0$, $\varepsilon$ = 0, κ = {kap:.3f}"
        )
        axis.legend(loc="upper left", bbox_to_anchor=(0.0, 0.92), fontsize=6)
        panel_label(axis, letter)
        if nu == 2.0:
            dev_hb = hb(g) / total - 1
            dev_printed = printed / total - 1
            dev_num = num / analytic.flow_curve_l0_zero(g_num, nu, l0=L0_CHECK) - 1
    cx.loglog(g, np.abs(dev_hb), "-.", color="0.5", label="HB fit")
    cx.loglog(g, np.abs(dev_printed), "--", color="C3", label="eq. (3curve) as printed")
    cx.loglog(
        g_num,
        np.maximum(np.abs(dev_num), 1e-17),
        "o",
        mfc="none",
        color="k",
        ms=4,
        label=rf"numerical steady state, $\ell_0$ = {L0_CHECK:g}",
    )
    cx.set_ylim(1e-17, 3)
    cx.set_xlabel(r"shear rate $\dot\gamma\,\hat\tau_0$ (model units)")
    cx.set_ylabel("|relative deviation| from the derived curve")
    cx.set_title(r"$\nu$ = 2 (numerical: vs the $\ell_0$-corrected curve)")
    cx.legend(fontsize=6, loc="center right")
    panel_label(cx, "c")
    tab.add("c", "HB fit", g, dev_hb)
    tab.add("c", "eq. (3curve) as printed", g, dev_printed)
    tab.add(
        "c", f"numerical l0={L0_CHECK:g} vs derived with l0 correction", g_num, dev_num
    )
    png = save_png(fig, out, NAME, fast)
    hb = fits[2.0]
    csv = tab.write(
        out,
        NAME,
        comments=[
            "[Owens 2025, end matter, three-part flow curve] derived l0->0 curve "
            "(epply_pde.analytic.flow_curve_l0_zero) and its parts; printed "
            "eq. (3curve) for comparison",
            f"HB fit nu=2 over 1e-4..1e4: sigma_y={hb.sigma_y:.6g} k={hb.k:.6g} "
            f"n={hb.n:.6g}, rms log residual {hb.rms_log_residual:.3g}",
        ],
    )
    caption = (
        f"Derived l0 -> 0 flow curve (nu = 2) = elastic + plastic + viscous parts; "
        f"HB fit n = {hb.n:.3f}, within {100 * np.max(np.abs(dev_hb)):.1f} %; the "
        f"printed eq. (3curve) is off by up to {100 * np.max(np.abs(dev_printed)):.0f} "
        f"%; numerical steady state at l0 = 0.02 agrees to "
        f"{np.max(np.abs(dev_num)):.0e}; nu = 1: eq. (nu1) holds. nu chosen (the paper "
        f"does not say): 2 and 1."
    )
    return {"files": [png, csv], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
