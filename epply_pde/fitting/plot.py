"""Plots of a fit: data against the fit with residuals (and the posterior-
predictive band), and the corner plot of a posterior. Matplotlib only."""

from __future__ import annotations

import numpy as np


def plot_fit(result, axes=None, title=None, band=True):
    """See :meth:`FitResult.plot`."""
    from ..plotting import _pyplot

    panels = [k for k in ("flow_curve", "relaxation") if k in result.rms_by_curve]
    others = [c for c in result.curves if c.label != "flow_curve"]
    if others:  # a fit_joint: its flow curve, then every other curve
        panels = [p for p in panels if p == "flow_curve"] + others
    if axes is None:
        plt = _pyplot()
        fig, grid = plt.subplots(
            2,
            len(panels),
            figsize=(4.6 * len(panels), 4.6),
            sharex="col",
            gridspec_kw={"height_ratios": [3, 1.2]},
            layout="constrained",
            squeeze=False,
        )
        axes = [(grid[0, j], grid[1, j]) for j in range(len(panels))]
    else:
        single = (
            len(panels) == 1
            and len(axes) == 2
            and not isinstance(axes[0], (tuple, list))
        )
        axes = [axes] if single else axes
        fig = axes[0][0].figure
    post = result.posterior if band else None
    keys = list(result.rms_by_curve)[len(result.rms_by_curve) - len(others) :]
    n_other = 0  # by position: curves of one kind compare equal field by field
    for (ax, axr), panel in zip(axes, panels):
        if isinstance(panel, str) and panel == "flow_curve":
            _plot_flow(result, ax, axr, post)
        elif isinstance(panel, str) and panel == "relaxation":
            _plot_relax(result, ax, axr, post)
        else:
            _plot_curve(result, panel, keys[n_other], ax, axr)
            n_other += 1
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def _band(ax, axr, x, fit, post, key):
    """The 95 % model band and posterior-predictive band on the curve, and on the
    residual panel as ln(fit/prediction) (where ln(fit/data) should fall)."""
    lo, _, hi, plo, phi = post.band(key, x)
    ax.fill_between(x, plo, phi, color="C0", alpha=0.12, lw=0,
                    label="95 % posterior predictive")  # fmt: skip
    ax.fill_between(x, lo, hi, color="C0", alpha=0.3, lw=0, label="95 % model band")
    axr.fill_between(x, np.log(fit / phi), np.log(fit / plo), color="C0",
                     alpha=0.12, lw=0)  # fmt: skip
    axr.fill_between(x, np.log(fit / hi), np.log(fit / lo), color="C0", alpha=0.3,
                     lw=0)  # fmt: skip


def _plot_flow(result, ax, axr, post):
    g, s = result.data["rates"], result.data["stress"]
    fine = np.geomspace(g.min(), g.max(), 60)
    if post is not None:
        _band(ax, axr, fine, result.flow_stress(fine), post, "flow_curve")
    ax.loglog(g, s, "o", ms=3.5, mfc="none", c="k", label="data")
    ax.loglog(fine, result.flow_stress(fine), "-", c="C0", label="EP-PLY fit")
    if result.value("eta_s") > 0:
        ax.loglog(fine, result.value("eta_s") * fine, ":", c="C0", lw=1,
                  label=r"$\eta_s\dot\gamma$")  # fmt: skip
    hb = result.herschel_bulkley
    if hb is not None:
        ax.loglog(fine, hb(fine), "--", c="C1", lw=1.2, label="Herschel-Bulkley")
    ax.set_ylabel("stress [Pa]")
    ax.legend(fontsize=7)
    axr.semilogx(g, np.log(result.flow_stress(g) / s), "o-", ms=3, c="C0", lw=0.8,
                 label="EP-PLY")  # fmt: skip
    if hb is not None:
        axr.semilogx(g, np.log(hb(g) / s), "s--", ms=2.5, c="C1", lw=0.8, label="HB")
    axr.axhline(0, c="k", lw=0.6)
    axr.set_xlabel(r"shear rate [1/s]")
    axr.set_ylabel("ln(model/data)")
    text = f"rms ln: EP-PLY {result.rms_by_curve['flow_curve']:.3f}"
    if hb is not None:
        text += f", HB {hb.rms_log_residual:.3f}"
    if result.model_choice is not None:
        text += f"\nmodel: {result.model_choice.chosen} (by BIC)"
    ax.text(0.03, 0.97, text, transform=ax.transAxes, va="top", fontsize=7)


def _plot_relax(result, ax, axr, post):
    from .readings import describe_probe

    t, v = result.data["times"], result.data["values"]
    fit = result.relaxation(t)
    if post is not None:
        tt = np.geomspace(t.min(), t.max(), 40)
        _band(ax, axr, tt, result.relaxation(tt), post, "relaxation")
    ax.loglog(t, v, ".", ms=2, c="k", label="data")
    ax.loglog(t, fit, "-", c="C0", label="EP-PLY fit")
    label = "G(t) [Pa]" if result.kind_of_values == "modulus" else "stress [Pa]"
    ax.set_ylabel(label)
    ax.legend(fontsize=7)
    axr.semilogx(t, np.log(fit / v), ".", ms=2, c="C0")
    axr.axhline(0, c="k", lw=0.6)
    axr.set_xlabel("time since the step [s]")
    axr.set_ylabel("ln(model/data)")
    ax.text(0.03, 0.03, f"rms ln {result.rms_by_curve['relaxation']:.3f}; "
            f"{describe_probe(result.probe)}",
            transform=ax.transAxes, fontsize=7)  # fmt: skip


#: (x label, [(y label, slice of the data)]) of each curve kind
AXES = {
    "saos": ("angular frequency [rad/s]", ("G' [Pa]", "G'' [Pa]")),
    "startup": ("time since the start [s]", ("stress [Pa]",)),
    "creep": ("time since the load [s]", ("strain",)),
    "relaxation": ("time since the step [s]", ("stress [Pa]",)),
}


def _plot_curve(result, curve, key, ax, axr):
    """Data, fit and residuals of one curve of a fit_joint (log axes)."""
    x = curve.omega if curve.label == "saos" else curve.times
    xlabel, ylabels = AXES[curve.label]
    through_zero = curve.sign == 0  # symlog axis, asinh residuals
    sign = 1.0 if through_zero else curve.sign
    d, m = sign * curve.data, sign * result.curve_prediction(curve)
    n = len(x)
    for k, ylabel in enumerate(ylabels):
        part = slice(k * n, (k + 1) * n)
        c = f"C{k}"
        ax.loglog(x, d[part], "o", ms=3, mfc="none", c=c, label=f"{ylabel} data")
        ax.loglog(x, m[part], "-", c=c, lw=1.2, label=f"{ylabel} EP-PLY")
        if through_zero:
            f = curve.floor
            res = np.arcsinh(m[part] / f) - np.arcsinh(d[part] / f)
        else:
            res = np.log(m[part] / d[part])
        axr.semilogx(x, res, ".-", ms=3, lw=0.8, c=c)
    if through_zero:
        ax.set_yscale("symlog", linthresh=curve.floor)
    axr.axhline(0, c="k", lw=0.6)
    axr.set_xlabel(xlabel)
    axr.set_ylabel("asinh residual" if through_zero else "ln(model/data)")
    ax.set_ylabel(" ".join(ylabels) if sign > 0 else "-" + ylabels[0])
    ax.legend(fontsize=7)
    ax.set_title(f"{key}: rms ln {result.rms_by_curve[key]:.3f}", fontsize=8)


def corner_plot(posterior, names=None, bins=30):
    """Pairwise 2-D histograms and 1-D marginals of the posterior samples (log
    axes for the log-transformed parameters), with the 95 % intervals and the
    least-squares optimum marked."""
    from ..plotting import _pyplot
    from .problem import PARAMETERS

    plt = _pyplot()
    names = list(names or posterior.names)
    data = {n: posterior.samples_of(n) for n in names}
    logs = {n: PARAMETERS.get(n, ("log",))[0] == "log" for n in names}
    k = len(names)
    fig, axes = plt.subplots(k, k, figsize=(1.7 * k + 1, 1.7 * k + 1),
                             squeeze=False, layout="constrained")  # fmt: skip
    for i, a in enumerate(names):
        xa = np.log10(data[a]) if logs[a] else data[a]
        for j, b in enumerate(names):
            ax = axes[i, j]
            if j > i:
                ax.set_axis_off()
                continue
            xb = np.log10(data[b]) if logs[b] else data[b]
            if i == j:
                ax.hist(xa, bins=bins, color="C0", histtype="stepfilled", alpha=0.6)
                lo, hi = np.percentile(xa, [2.5, 97.5])
                for q in (lo, hi):
                    ax.axvline(q, c="k", lw=0.7, ls="--")
                best = posterior.best.get(a)
                if best is not None:
                    ax.axvline(np.log10(best) if logs[a] else best, c="C3", lw=1)
                ax.set_yticks([])
            else:
                ax.hist2d(xb, xa, bins=bins, cmap="Blues")
            if i == k - 1:
                ax.set_xlabel(("log10 " if logs[b] else "") + b, fontsize=8)
            else:
                ax.set_xticklabels([])
            if j == 0 and i > 0:
                ax.set_ylabel(("log10 " if logs[a] else "") + a, fontsize=8)
            elif j > 0:
                ax.set_yticklabels([])
            ax.tick_params(labelsize=6)
    fig.suptitle(
        f"posterior: {posterior.samples.shape[0]} samples, "
        f"ESS {posterior.diagnostics['ess_min']:.0f} (min), "
        f"acceptance {posterior.diagnostics['acceptance']:.2f}; "
        "dashed: 95 % intervals, red: least squares",
        fontsize=8,
    )
    return fig
