"""Directional memory: (+,+) and (-,+) readings of an old foam [Owens 2025, Fig. 4b,c].

(b) the reading sigma/sigma_y against the time since the step [s] for steps of
    0.3 %, 3 % and 24 % after conditioning in the same direction as the step,
    (+,+), or the opposite one, (-,+) [SI: conditioning at +0.01 or -0.01 until
    steady, t_train = 1]. The stress changes sign, so the axis is symmetric-log
    (linear within +-1e-3 sigma_y). The grey bar at 3e4 s is the experiments'
    practical limit [Fig. 4a caption].
(c) over steps of 0.1 % to 100 %: the initial stress (at 0.1 s), the stress at
    1e3 s for both directions (hollow: negative, plotted as |sigma|), and the
    (+,+)/(-,+) difference.

Parameters: old foam, nu = 2, eps = 5e-4, l0/l_y = 0.35, tau0 = 22 s [SI table].

Choices:

* "the difference between the stress maximum in (+,+) and the minimum in (-,+)"
  [Fig. 4c caption] is read as the largest gap between the two curves at equal
  times, max_t[sigma(+,+) - sigma(-,+)] (solid); the literal max_t sigma(+,+) -
  min_t sigma(-,+) within 3e4 s is dashed. They coincide for small steps; for
  large steps the literal one grows with the step (the two extrema sit at
  different times);
* conditioning rate +-0.01 (SI table); dotted in (c): the difference for +-0.1;
* strain one to one; sigma_y = analytic.yield_stress(0.35) = 0.441 (plateau of the
  eps = 0 well, see _common); right axis in Pa with the quoted 10 Pa.
"""

from __future__ import annotations

import numpy as np
from _common import (
    CONDITIONING_RATE,
    MATERIALS,
    STRESS_LABEL,
    Table,
    cli,
    output_folder,
    pa_axis,
    panel_label,
    pyplot,
    reading_axes,
    readings,
    save_png,
    step_colors,
    times_s,
)

NAME = "fig4_directionality"
FIGURE = "Fig. 4b,c"
STEPS = (0.003, 0.03, 0.24)
T_LIMIT_S = 3e4
T_EARLY_S = 0.1
T_LATE_S = 1e3
ALT_RATE = 0.1


def differences(mat, steps, t, rate, fast):
    """(+,+) and (-,+) readings and the two difference measures (see module)."""
    plus = readings(mat, steps, t, rate=abs(rate), fast=fast)
    minus = readings(mat, steps, t, rate=-abs(rate), fast=fast)
    win = t <= T_LIMIT_S
    gap = np.max((plus - minus)[:, win], axis=1)
    literal = plus[:, win].max(axis=1) - minus[:, win].min(axis=1)
    return plus, minus, gap, literal


def main(out, fast=False):
    """Write ``fig4_directionality.png`` and ``.csv``; return paths and caption."""
    out = output_folder(out)
    mat = MATERIALS["old_foam"]
    t = times_s(0.1, 1e6, 6 if fast else 20)
    # the sample times of panel (c) must be on the grid
    t = np.unique(np.concatenate([t, [T_EARLY_S, T_LATE_S, T_LIMIT_S]]))
    plus, minus, _, _ = differences(mat, STEPS, t, CONDITIONING_RATE, fast)
    scan = np.geomspace(1e-3, 1.0, 5 if fast else 19)
    sp, sm, gap, literal = differences(mat, scan, t, CONDITIONING_RATE, fast)
    _, _, gap_alt, _ = differences(mat, scan, t, ALT_RATE, fast)
    i_early = int(np.argmin(np.abs(t - T_EARLY_S)))
    i_late = int(np.argmin(np.abs(t - T_LATE_S)))

    plt = pyplot()
    fig, (bx, cx) = plt.subplots(
        1, 2, figsize=(10, 4.0), layout="constrained", width_ratios=(1.5, 1)
    )
    tab = Table()
    tab.panel("b", "time since the step [s]", "sigma/sigma_y")
    tab.panel("c", "step strain", "sigma/sigma_y")
    for c, step, p, m in zip(step_colors(len(STEPS)), STEPS, plus, minus, strict=True):
        bx.plot(t, p, "-", color=c, lw=1.8, label=f"{step:.1%} (+,+)")
        bx.plot(t, m, "--", color=c, lw=1.3, label=f"{step:.1%} (-,+)")
        tab.add("b", f"step {step:g} (+,+)", t, p)
        tab.add("b", f"step {step:g} (-,+)", t, m)
    reading_axes(bx, signed=True, linthresh=1e-3)
    bx.axvline(T_LIMIT_S, color="0.6", lw=3, alpha=0.4)
    bx.text(T_LIMIT_S * 1.1, 1e-3, "3e4 s", color="0.4", fontsize=6)
    bx.set_xlim(t[0], t[-1])
    bx.set_ylim(-0.1, 2.0)
    pa_axis(bx, mat.sigma_y_pa)
    bx.legend(loc="upper right", ncol=3, fontsize=6)
    bx.set_title(f"{mat.label} ({mat.describe()})")
    panel_label(bx, "b")

    def signed(ax, x, y, color, marker, label):
        pos = y > 0
        ax.loglog(x, np.abs(y), "-", color=color, lw=0.8)
        ax.loglog(x[pos], y[pos], marker, color=color, ms=5, label=label)
        ax.loglog(x[~pos], -y[~pos], marker, color=color, ms=5, mfc="white")

    signed(cx, scan, sp[:, i_early], "k", "o", "initial (0.1 s)")
    signed(cx, scan, sp[:, i_late], "C0", "s", "1e3 s, (+,+)")
    signed(cx, scan, sm[:, i_late], "C1", "^", "1e3 s, (-,+) (hollow: < 0)")
    cx.loglog(scan, gap, "-", color="C3", lw=2, label=r"max$_t$[(+,+) - (-,+)]")
    cx.loglog(scan, literal, "--", color="C3", lw=1, label="max(+,+) - min(-,+)")
    cx.loglog(
        scan, gap_alt, ":", color="C3", lw=1.2, label=f"gap, conditioning {ALT_RATE:g}"
    )
    cx.axhline(0.1, color="0.6", lw=0.6)
    cx.text(scan[0], 0.11, r"0.1 $\sigma_y$", color="0.4", fontsize=6)
    cx.set_xlabel(r"step strain $\gamma_{step}$ (= model strain)")
    cx.set_ylabel(STRESS_LABEL)
    cx.set_title("initial, late and difference stresses")
    cx.legend(loc="lower right", fontsize=5.5)
    for name, y in (
        ("initial 0.1 s (+,+)", sp[:, i_early]),
        ("1e3 s (+,+)", sp[:, i_late]),
        ("1e3 s (-,+)", sm[:, i_late]),
        ("max_t gap", gap),
        ("literal max(+,+)-min(-,+) t<=3e4 s", literal),
        (f"max_t gap, conditioning {ALT_RATE:g}", gap_alt),
    ):
        tab.add("c", name, scan, y)
    panel_label(cx, "c")
    png = save_png(fig, out, NAME, fast)
    csv = tab.write(
        out,
        NAME,
        comments=[
            f"[Owens 2025, Fig. 4b,c] {mat.label}: {mat.describe()}; "
            f"sigma_y = {mat.sigma_y:.6g}; conditioning +-{CONDITIONING_RATE:g}",
        ],
    )
    caption = (
        f"Old foam (+,+) solid, (-,+) dashed for steps 0.3 %, 3 %, 24 % "
        f"((-,+) at 0.3 % goes down to {minus[0].min():.3f} sigma_y); (c) over "
        f"0.1 %-100 %: max_t gap (+,+)-(-,+) from {gap.min():.3f} to "
        f"{gap.max():.3f} sigma_y (the paper: just under 0.1), literal "
        f"max-min dashed, conditioning 0.1 dotted."
    )
    return {"files": [png, csv], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
