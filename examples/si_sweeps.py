"""Sweeps of the reading over l0, t_train and eps, and the matching flow curves
[Owens 2025, SI, Fig. SI-simulation-sweep a-d].

(a) the reading sigma/sigma_y for l0/l_y = 0.03 to 2 (eps = 0, nu = 2), each
    normalised by its own sigma_y(l0);
(b) for t_train = 0.1, 0.3, 1, 3, 10 (l0/l_y = 0.65, eps = 0);
(c) for eps = 0, 1e-3, 1e-2, 1e-1 (l0/l_y = 0.65);
(d) the exact steady flow curves of the set (c): slope 1 at low rates for
    eps > 0, 1/3 at high rates [caption]. Dotted: the SI form (sigma_y + k
    gdot^n)/(1 + eps/2 gdot) with the HB fit of the eps = 0 curve; markers: where
    sigma reaches 90 % of the eps = 0 curve (the SI puts the plateau onset at
    "gdot >~ 30/eps").
(e), (f) how the open choices move the result: the rise sigma_max/sigma(0.1 s) - 1
    against l0 and against eps for steps of 0.3 %, 1 % and 3 % and for
    conditioning at 0.1 instead of 0.01.

Choices: the paper does not give the step strain of these sweeps: 1 % (as in
Figs. 1 and 3), alternatives in (e), (f); conditioning at 0.01 (SI table),
alternative in (e), (f). The table gives no tau0 for these runs: time is in seconds
for tau0 = 44 s (standard Carbopol, whose l0/l_y = 0.65 is the centre of the
sweeps), with model time t/tau0 on the top axis. sigma_y = analytic.yield_stress
of each l0 (exact at eps = 0; the eps = 0 plateau for eps > 0, see _common).
"""

from __future__ import annotations

import numpy as np
from _common import (
    CONDITIONING_RATE,
    MATERIALS,
    STRESS_LABEL,
    TIME_LABEL,
    Table,
    cli,
    output_folder,
    panel_label,
    pyplot,
    readings,
    rise,
    save_png,
    step_colors,
    times_s,
    yield_stress,
)

from epply_pde import analytic, flow_curve
from epply_pde.units import fit_herschel_bulkley

NAME = "si_sweeps"
FIGURE = "Fig. SI-simulation-sweep a-d"
L0S = (0.03, 0.1, 0.3, 0.5, 0.65, 1.0, 2.0)
T_TRAINS = (0.1, 0.3, 1.0, 3.0, 10.0)
EPSS = (0.0, 1e-3, 1e-2, 1e-1)
STEP = 0.01
ALT_STEPS = (0.003, 0.03)
ALT_RATE = 0.1


def _base():
    """nu = 2, l0 = 0.65, eps = 0, tau0 = 44 s (the sweeps' centre)."""
    return MATERIALS["carbopol"].replace(eps=0.0)


def _model_time_axis(ax, tau0):
    sec = ax.secondary_xaxis("top", functions=(lambda t: t / tau0, lambda t: t * tau0))
    sec.set_xlabel(r"model time $t = \hat t/\hat\tau_0$", fontsize=7)


def main(out, fast=False):
    """Write ``si_sweeps.png`` and ``.csv``; return paths and caption."""
    out = output_folder(out)
    base = _base()
    t = times_s(0.1, 1e7, 5 if fast else 20)
    l0s = L0S[::3] if fast else L0S
    trains = T_TRAINS[::2] if fast else T_TRAINS
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(12, 7), layout="constrained")
    (ax, bx, cx), (dx, ex, fx) = axes
    tab = Table()
    for p in "abc":
        tab.panel(p, "time since the step [s] (tau0 = 44 s)", "sigma/sigma_y")
    tab.panel("d", "shear rate (model units)", "sigma/sigma_y")
    tab.panel("e", "l0/l_y", "rise sigma_max/sigma(0.1 s) - 1")
    tab.panel("f", "eps", "rise sigma_max/sigma(0.1 s) - 1")

    def sweep(axis, letter, mats, labels, title, legend_title, where):
        finals = []
        for c, m, lab in zip(step_colors(len(mats)), mats, labels, strict=True):
            s = readings(m, [STEP], t, fast=fast)[0]
            axis.plot(t, s, color=c, lw=1.5, label=lab)
            tab.add(letter, lab, t, s)
            finals.append(s)
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel(TIME_LABEL)
        axis.set_ylabel(STRESS_LABEL)
        axis.set_xlim(t[0], t[-1])
        axis.set_ylim(1e-3, 1.0)
        axis.set_title(title, pad=22)
        axis.legend(title=legend_title, ncol=2, loc=where)
        _model_time_axis(axis, base.tau0)
        panel_label(axis, letter)
        return np.array(finals)

    la = sweep(
        ax,
        "a",
        [base.replace(l0=v) for v in l0s],
        [f"{v:g}" for v in l0s],
        r"$\ell_0/\ell_y$ sweep ($\varepsilon$ = 0, $\nu$ = 2)",
        r"$\ell_0/\ell_y$",
        "lower right",
    )
    tb = [
        readings(base, [STEP], t, t_train=v, fast=fast)[0] for v in trains
    ]  # t_train is a protocol parameter, not a material one
    for c, v, s in zip(step_colors(len(trains)), trains, tb, strict=True):
        bx.plot(t, s, color=c, lw=1.5, label=f"{v:g}")
        tab.add("b", f"t_train={v:g}", t, s)
    bx.set_xscale("log")
    bx.set_yscale("log")
    bx.set_xlabel(TIME_LABEL)
    bx.set_ylabel(STRESS_LABEL)
    bx.set_xlim(t[0], t[-1])
    bx.set_ylim(1e-3, 1.0)
    bx.set_title(
        r"$t_{train}$ sweep ($\ell_0/\ell_y$ = 0.65, $\varepsilon$ = 0)", pad=22
    )
    bx.legend(title=r"$t_{train}$ (model units)", ncol=2, loc="lower right")
    _model_time_axis(bx, base.tau0)
    panel_label(bx, "b")
    sweep(
        cx,
        "c",
        [base.replace(eps=v) for v in EPSS],
        [f"{v:g}" for v in EPSS],
        r"$\varepsilon$ sweep ($\ell_0/\ell_y$ = 0.65)",
        r"$\varepsilon$",
        "lower left",
    )

    # (d) flow curves of the eps set
    g = np.geomspace(1e-6, 1e3, 25 if fast else 91)
    s0 = flow_curve(base.model, g)
    sy = yield_stress(base.model)
    hb = fit_herschel_bulkley(g[g > 1e-4], s0[g > 1e-4])
    onsets = {}
    for c, eps in zip(step_colors(len(EPSS)), EPSS, strict=True):
        s = s0 if eps == 0 else flow_curve(base.model.replace(eps=eps), g)
        dx.loglog(g, s / sy, color=c, lw=1.6, label=f"{eps:g}")
        tab.add("d", f"eps={eps:g}", g, s / sy)
        if eps > 0:
            form = analytic.eps_flow_curve(g, hb.sigma_y, hb.k, hb.n, eps)
            dx.loglog(g, form / sy, ":", color=c, lw=1.0)
            tab.add("d", f"SI form eps={eps:g}", g, form / sy)
            i = int(np.argmax(s / s0 > 0.9))
            onsets[eps] = g[i]
            dx.plot(g[i], s[i] / sy, "o", color=c, ms=5, mfc="none")
    low = g[g < 1e-4]
    dx.loglog(low, 3e2 * low, "k--", lw=0.7)
    dx.text(low[len(low) // 2], 3e2 * low[len(low) // 2] * 3, "slope 1", fontsize=6)
    high = g[g > 1]
    dx.loglog(high, 5 * high ** (1 / 3), "k--", lw=0.7)
    dx.text(high[0], 5 * 1.6, "slope 1/3", fontsize=6)
    dx.set_ylim(1e-3, 30)
    dx.set_xlabel(r"shear rate $\dot\gamma\,\hat\tau_0$ (model units)")
    dx.set_ylabel(STRESS_LABEL)
    dx.set_title("exact flow curves; dotted: SI form; o: 90 % of eps = 0", pad=22)
    dx.legend(title=r"$\varepsilon$", loc="lower right")
    panel_label(dx, "d")

    # (e), (f): the open choices
    variants = [(s, CONDITIONING_RATE) for s in (ALT_STEPS[0], STEP, ALT_STEPS[1])]
    variants.append((STEP, ALT_RATE))
    l0_scan = np.array((0.3, 1.0) if fast else L0S)
    eps_scan = np.array(
        (1e-3, 1e-1) if fast else (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1)
    )
    for axis, letter, scan, make, xlabel in (
        (ex, "e", l0_scan, lambda v: base.replace(l0=v), r"$\ell_0/\ell_y$"),
        (fx, "f", eps_scan, lambda v: base.replace(eps=v), r"$\varepsilon$"),
    ):
        for (step, rate), c in zip(variants, ("C0", "k", "C1", "C3"), strict=True):
            r = np.array(
                [
                    rise(readings(make(v), [step], t, rate=rate, fast=fast))[0]
                    for v in scan
                ]
            )
            ls = "--" if rate != CONDITIONING_RATE else "-"
            lab = f"step {step:.1%}, conditioning {rate:g}"
            axis.semilogx(scan, 100 * r, ls, marker="o", ms=3, color=c, label=lab)
            tab.add(letter, lab, scan, r)
        axis.set_yscale("symlog", linthresh=1.0)
        axis.set_xlabel(xlabel)
        axis.set_ylabel(r"rise $\sigma_{max}/\sigma(0.1\,s) - 1$ [%]")
        axis.set_title("the open choices: step strain and conditioning rate", pad=22)
        axis.legend(fontsize=6)
        panel_label(axis, letter)
    png = save_png(fig, out, NAME, fast)
    csv = tab.write(
        out,
        NAME,
        comments=[
            "[Owens 2025, Fig. SI-simulation-sweep] nu=2; base l0=0.65, eps=0, "
            f"t_train=1, step {STEP:g}, conditioning {CONDITIONING_RATE:g}; time "
            "in s with tau0 = 44 s",
            f"HB fit of the eps=0 flow curve (gdot>1e-4): sigma_y={hb.sigma_y:.6g} "
            f"k={hb.k:.6g} n={hb.n:.6g}",
            "90 % onsets: "
            + ", ".join(
                f"eps={e:g}: gdot={v:.3g} ({v / e:.2g} eps)" for e, v in onsets.items()
            ),
        ],
    )
    i = list(l0s).index(min(l0s))
    caption = (
        f"Reading after a 1 % step: (a) l0/l_y from {l0s[0]:g} (no rise: "
        f"max/start {la[i].max() / la[i][0]:.3f}) to {l0s[-1]:g}; (b) longer "
        f"training lowers the rise; (c) eps sets the terminal relaxation; (d) flow "
        f"curves reach 90 % of the eps = 0 curve at gdot ~ "
        f"{np.mean([v / e for e, v in onsets.items()]):.1f} eps (not 30/eps); "
        f"step 1 % and tau0 = 44 s chosen (unstated); (e, f) steps 0.3-3 % and "
        f"conditioning 0.1."
    )
    return {"files": [png, csv], "caption": caption}


if __name__ == "__main__":
    cli(main, __doc__)
