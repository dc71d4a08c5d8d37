"""The reading of a Carbopol-like material for several steps [Owens 2025, end
matter, Fig. EM-Carbopol b].

Parameters [SI table]: nu = 2, eps = 0.01, l0/l_y = 0.65, tau0 = 44 s,
conditioning 0.01, t_train = 1. The end matter: the simulation presents "constant
stress at short times, decaying at longer times after higher probe strains,
gamma_step >= 10 %, and increasing after low probe strains, gamma_step < 10 %";
in the experiments the threshold is 2.4 %.

(a) sigma/sigma_y against the time since the step [s] for steps from 0.3 % to 50 %
    around the 10 % threshold.
(c) the rise sigma_max/sigma(0.1 s) - 1 against the step strain: the model reading
    becomes monotonic a little above 10 % (the rise at 10 % is about 1 %, too small
    to see on a log axis).

Choice: strain one to one (physical strain = model strain, strain_scale = 1). The
other choice, shown in (b): a strain scale s = 2.4 %/10 % = 0.24 chosen so that
the model threshold falls on the measured 2.4 %; then a physical step gamma is a
model step gamma/s, and the same physical steps relax as drawn there. sigma_y =
analytic.yield_stress(0.65) = 0.379 (the plateau of the eps = 0 well; with
eps = 0.01 the model has no true yield stress, see _common).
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

NAME = "em_carbopol"
FIGURE = "Fig. EM-Carbopol b"
STEPS = (0.003, 0.01, 0.024, 0.05, 0.1, 0.15, 0.24, 0.5)
PAPER_THRESHOLD = 0.10  # model [end matter]
MEASURED_THRESHOLD = 0.024  # Carbopol experiments [end matter]
ALT_STRAIN_SCALE = MEASURED_THRESHOLD / PAPER_THRESHOLD


def main(out, fast=False):
    """Write ``em_carbopol.png`` and ``.csv``; return paths and caption."""
    out = output_folder(out)
    mat = MATERIALS["carbopol"]
    t = times_s(0.1, 1e5, 6 if fast else 25)
    steps = STEPS[::3] if fast else STEPS
    main_curves = readings(mat, steps, t, fast=fast)
    alt_steps = np.array(steps) / ALT_STRAIN_SCALE
    alt_curves = readings(mat, alt_steps, t, fast=fast)
    scan = np.geomspace(1e-3, 0.5, 6 if fast else 26)
    rises = rise(readings(mat, scan, t, fast=fast))
    mono = scan[rises < 1e-3]
    threshold = float(mono[0]) if mono.size else float("nan")

    plt = pyplot()
    fig, (ax, bx, cx) = plt.subplots(
        1, 3, figsize=(12, 3.8), layout="constrained", width_ratios=(1.3, 1.3, 1)
    )
    tab = Table()
    tab.panel("a", "time since the step [s]", "sigma/sigma_y (strain one to one)")
    tab.panel("b", "time since the step [s]", "sigma/sigma_y (strain scale 0.24)")
    tab.panel("c", "step strain (model)", "sigma_max/sigma(0.1 s) - 1")
    colors = step_colors(len(steps))
    top = max(main_curves.max(), alt_curves.max())
    for axis, curves, what in ((ax, main_curves, "a"), (bx, alt_curves, "b")):
        for c, step, s in zip(colors, steps, curves, strict=True):
            ls = "--" if rise(s)[0] < 1e-3 else "-"
            axis.plot(t, s, ls, color=c, lw=1.5, label=f"{step:.1%}")
            tab.add(what, f"physical step {step:g}", t, s)
        reading_axes(axis)
        axis.set_ylim(1e-3, 15 * top)
        axis.set_xlim(t[0], t[-1])
        pa_axis(axis, mat.sigma_y_pa)
        axis.legend(
            title=r"physical $\gamma_{step}$ (dashed: monotonic)",
            ncol=4,
            loc="upper right",
        )
    ax.set_title(r"strain one to one (model step = $\gamma_{step}$)")
    fig.suptitle(
        f"End-matter Carbopol panel: {mat.label} ({mat.describe()})", fontsize=9
    )
    bx.set_title(
        rf"other choice: strain scale {ALT_STRAIN_SCALE:.2f} "
        r"(model step = $\gamma_{step}$/0.24)"
    )
    panel_label(ax, "a")
    panel_label(bx, "b")

    cx.semilogx(scan, 100 * rises, "o-", ms=3, color="k")
    cx.set_yscale("symlog", linthresh=1.0)
    cx.axvline(PAPER_THRESHOLD, color="C3", ls="--", lw=1)
    cx.text(PAPER_THRESHOLD * 1.05, 300, "10 % (paper,\nmodel)", color="C3", fontsize=6)
    cx.axvline(MEASURED_THRESHOLD, color="C0", ls=":", lw=1)
    cx.text(
        MEASURED_THRESHOLD * 1.05, 1e3, "2.4 %\n(experiment)", color="C0", fontsize=6
    )
    cx.set_xlabel(r"model step strain $\gamma_{step}$")
    cx.set_ylabel(r"rise $\sigma_{max}/\sigma(0.1\,s) - 1$ [%]")
    cx.set_title(f"reading monotonic from a step of {threshold:.3g}")
    tab.add("c", "rise", scan, rises)
    panel_label(cx, "c")
    png = save_png(fig, out, NAME, fast)
    csv = tab.write(
        out,
        NAME,
        comments=[
            f"[Owens 2025, end matter, Carbopol panel] {mat.label}: {mat.describe()}; "
            f"sigma_y = {mat.sigma_y:.6g}; alternative strain scale "
            f"{ALT_STRAIN_SCALE:g}",
        ],
    )
    i10 = int(np.argmin(np.abs(np.log(scan / 0.1))))
    caption = (
        f"Carbopol-like reading (nu=2, eps=0.01, l0=0.65, 44 s) for steps "
        f"{steps[0]:.1%}-{steps[-1]:.0%}, strain one to one: monotonic from a step "
        f"of {threshold:.2g} (rise {100 * rises[i10]:.1f} % at {scan[i10]:.2g}; paper: "
        f"10 %); (b) the other choice, strain scale 0.24, maps that onto the "
        f"measured 2.4 %."
    )
    return {"files": [png, csv], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
