"""The reading step for several step strains, young foam [Owens 2025, Fig. 1d].

Stress relaxation sigma/sigma_y against the time since the step [s] after the
Residual Stress Probe (conditioning at 0.01 until steady, training at zero stress
for t_train = 1, step, reading) [Owens 2025, Fig. 1a; SI table: nu = 2,
eps = 0.007, l0/l_y = 0.8, tau0 = 22 s]. The paper: "constant stress at short
times, rising for low strains, and decaying at longer times for all strains".

Choices:

* conditioning rate 0.01 (the SI table); dashed: the same steps after
  conditioning at 0.1, the rate the caption of Fig. SI-directionality names. The
  model is *not* insensitive to the rate: at 0.1 the rise is larger;
* strain one to one: a step of 1 % is a model step of 0.01 (l_y = 1). Panel (b)
  gives the rise sigma_max/sigma(1 s) - 1 against the step: a different strain
  scale s (physical strain = s * model strain) only relabels its axis, and moves
  the step above which the reading is monotonic;
* sigma_y = analytic.yield_stress(0.8) = 0.365, the plateau of the eps = 0 well
  (see _common); the right axis gives Pa with the quoted 12 Pa.
"""

from __future__ import annotations

import numpy as np
from _common import (
    MATERIALS,
    Table,
    cli,
    output_folder,
    pa_axis,
    panel_label,
    pyplot,
    reading_axes,
    readings,
    rise,
    save_png,
    step_colors,
    times_s,
)

NAME = "fig1d_reading"
FIGURE = "Fig. 1d"
STEPS = (0.001, 0.003, 0.01, 0.03, 0.1, 0.3)
FAST_STEPS = (0.003, 0.01, 0.3)
ALT_RATE = 0.1


def main(out, fast=False):
    """Write ``fig1d_reading.png`` and ``.csv`` into `out`; return paths, caption."""
    out = output_folder(out)
    mat = MATERIALS["young_foam"]
    t = times_s(0.1, 1e5, 6 if fast else 25)
    steps = FAST_STEPS if fast else STEPS
    main_curves = readings(mat, steps, t, fast=fast)
    alt_curves = readings(mat, steps, t, rate=ALT_RATE, fast=fast)
    scan = np.geomspace(1e-3, 0.5, 6 if fast else 24)
    rise_main = rise(readings(mat, scan, t, fast=fast))
    rise_alt = rise(readings(mat, scan, t, rate=ALT_RATE, fast=fast))

    plt = pyplot()
    fig, (ax, bx) = plt.subplots(
        1, 2, figsize=(9, 3.8), layout="constrained", width_ratios=(1.7, 1)
    )
    tab = Table()
    tab.panel("a", "time since the step [s]", "sigma/sigma_y")
    tab.panel("b", "step strain", "sigma_max/sigma(0.1 s) - 1")
    for c, step, s, s2 in zip(
        step_colors(len(steps)), steps, main_curves, alt_curves, strict=True
    ):
        ax.plot(t, s, color=c, lw=1.6, label=f"{step:.1%}")
        ax.plot(t, s2, "--", color=c, lw=0.9)
        tab.add("a", f"step {step:g}, rate 0.01", t, s)
        tab.add("a", f"step {step:g}, rate {ALT_RATE:g}", t, s2)
    ax.plot([], [], "k-", label="cond. 0.01 (SI table)")
    ax.plot([], [], "k--", lw=0.9, label=f"cond. {ALT_RATE:g}")
    reading_axes(ax)
    top = max(main_curves.max(), alt_curves.max())
    ax.set_ylim(2e-3, 12 * top)
    ax.set_xlim(t[0], t[-1])
    pa_axis(ax, mat.sigma_y_pa)
    ax.legend(title=r"$\gamma_{step}$", loc="upper right", ncol=4)
    ax.set_title(f"reading, {mat.label} ({mat.describe()})")
    panel_label(ax, "a")

    bx.semilogx(scan, 100 * rise_main, "o-", ms=3, label="conditioning 0.01")
    bx.semilogx(scan, 100 * rise_alt, "s--", ms=3, label=f"conditioning {ALT_RATE:g}")
    tab.add("b", "rate 0.01", scan, rise_main)
    tab.add("b", f"rate {ALT_RATE:g}", scan, rise_alt)
    thr = scan[np.argmax(rise_main < 1e-3)] if np.any(rise_main < 1e-3) else np.nan
    bx.set_yscale("symlog", linthresh=1.0)
    bx.set_xlabel(r"step strain $\gamma_{step}$ (= model strain, $\ell_y$ = 1)")
    bx.set_ylabel(r"rise $\sigma_{max}/\sigma(0.1\,s) - 1$ [%]")
    bx.set_title("monotonic reading where the rise is 0")
    bx.legend()
    panel_label(bx, "b")
    png = save_png(fig, out, NAME, fast)
    csv = tab.write(
        out,
        NAME,
        comments=[
            f"[Owens 2025, Fig. 1d] {mat.label}: {mat.describe()}; "
            f"sigma_y = {mat.sigma_y:.6g} (model units)",
        ],
    )
    i = list(steps).index(0.01) if 0.01 in steps else 0
    k = int(np.argmax(main_curves[i]))
    caption = (
        f"Reading after steps of {steps[0]:.1%} to {steps[-1]:.0%}, {mat.label}: "
        f"after 1 % the stress rises from {main_curves[i][0]:.3f} to "
        f"{main_curves[i][k]:.3f} sigma_y at {t[k]:.0f} s; monotonic from a step of "
        f"about {thr:.2g}; dashed: conditioning at {ALT_RATE:g} instead of 0.01 "
        f"(larger rise). Strain one to one."
    )
    return {"files": [png, csv], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
