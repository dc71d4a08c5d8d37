"""Plots of a fit: each curve's data against the fit with the residuals below (log
axes), the closed-form reference models beside it, the posterior-predictive band,
and the corner plot of a posterior. Matplotlib only.

The model drawn is the fit's own prediction at every row (``FitResult.predictions``,
at the check accuracy and checked against a finer solve), and for a flow curve the
exact steady state on a fine grid of rates between them.
"""

from __future__ import annotations

import numpy as np

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

    from .posterior import Posterior
    from .result import FitResult

#: (x label, y labels) of each curve kind
AXES = {
    "flow_curve": ("shear rate [1/s]", ("stress [Pa]",)),
    "saos": ("angular frequency [rad/s]", ("G' [Pa]", "G'' [Pa]")),
    "startup": ("time since the start [s]", ("stress [Pa]",)),
    "creep": ("time since the load [s]", ("strain",)),
    "relaxation": ("time since the step [s]", ("stress [Pa]",)),
}


def plot_fit(
    result: FitResult,
    axes: Sequence[Any] | None = None,
    title: str | None = None,
    band: bool = True,
):
    """See :meth:`FitResult.plot`."""
    from ..plotting import _pyplot

    keys = list(result.rms_by_curve)
    if axes is None:
        plt = _pyplot()
        fig, grid = plt.subplots(
            2, len(keys), figsize=(4.6 * len(keys), 4.6), sharex="col",
            gridspec_kw={"height_ratios": [3, 1.2]}, layout="constrained",
            squeeze=False,
        )  # fmt: skip
        axes = [(grid[0, j], grid[1, j]) for j in range(len(keys))]
    else:
        single = (
            len(keys) == 1 and len(axes) == 2 and not isinstance(axes[0], (tuple, list))
        )
        axes = [axes] if single else axes
        fig = axes[0][0].figure
    post = result.posterior if band else None
    for (ax, axr), key, curve in zip(axes, keys, result.curves):
        _plot_curve(result, curve, key, ax, axr, post)
    if title:
        fig.suptitle(title, fontsize=9)
    return fig


def _plot_curve(result, curve, key, ax, axr, post):
    """Data, fit, references and residuals of one curve (log axes)."""
    x = curve.x
    xlabel, ylabels = AXES[curve.label]
    if curve.label == "relaxation" and curve.kind == "modulus":
        ylabels = ("G(t) [Pa]",)
    through_zero = curve.sign == 0  # symlog axis, asinh residuals
    sign = 1.0 if through_zero else curve.sign
    pred = result.predictions.get(key)
    if pred is None:
        pred = result.curve_prediction(curve)
    d, m = sign * curve.data, sign * pred
    n = len(x)
    if post is not None and curve.label in ("flow_curve", "relaxation"):
        _band(ax, axr, result, curve, key, post)
    for k, ylabel in enumerate(ylabels):
        part = slice(k * n, (k + 1) * n)
        c = f"C{k}"
        ax.loglog(x, d[part], "o", ms=3, mfc="none", c=c, label=f"{ylabel} data")
        if curve.label == "flow_curve":
            fine = np.geomspace(x.min(), x.max(), 80)
            ax.loglog(fine, result.flow_stress(fine), "-", c=c, lw=1.2,
                      label="EP-PLY")  # fmt: skip
        else:
            ax.loglog(x, m[part], "-", c=c, lw=1.2, label=f"{ylabel} EP-PLY")
        axr.semilogx(x, _residual(curve, m[part], d[part]), ".-", ms=3, lw=0.8, c=c)
    _references(result, key, curve, ax, axr, sign)
    if through_zero:
        ax.set_yscale("symlog", linthresh=curve.floor)
    axr.axhline(0, c="k", lw=0.6)
    axr.set_xlabel(xlabel)
    axr.set_ylabel("asinh residual" if through_zero else "ln(model/data)")
    ax.set_ylabel(" ".join(ylabels) if sign > 0 else "-" + ylabels[0])
    ax.legend(fontsize=7)
    text = f"{key}: rms ln {result.rms_by_curve[key]:.3f}"
    if result.model_choice is not None and len(result.model_choice.variants) > 1:
        text += f"; {result.model_choice.chosen} (by BIC)"
    ax.set_title(text, fontsize=8)


def _residual(curve, m, d):
    if curve.sign == 0:
        f = curve.floor
        return np.arcsinh(m / f) - np.arcsinh(d / f)
    return np.log(m / d)


def _references(result, key, curve, ax, axr, sign):
    """The best closed-form model of the curve, dashed (the Herschel-Bulkley fit of
    a flow curve when there are no references)."""
    fits = result.references.get(key) or ()
    x = curve.x
    if fits:
        best = fits[0]
        m = sign * np.ravel(np.asarray(best.predict(x), float))
        n = len(x)
        for k in range(m.size // n):
            part = slice(k * n, (k + 1) * n)
            ax.loglog(x, m[part], "--", c=f"C{k}", lw=0.9, alpha=0.7,
                      label=f"{best.name}" if k == 0 else None)  # fmt: skip
            axr.semilogx(x, np.log(np.abs(m[part] / (sign * curve.data[part]))),
                         "--", c=f"C{k}", lw=0.7, alpha=0.7)  # fmt: skip
    elif curve.label == "flow_curve" and result.herschel_bulkley is not None:
        hb = result.herschel_bulkley
        fine = np.geomspace(x.min(), x.max(), 80)
        ax.loglog(fine, hb(fine), "--", c="C1", lw=1.2, label="Herschel-Bulkley")
        axr.semilogx(x, np.log(hb(x) / curve.data), "s--", ms=2.5, c="C1", lw=0.8)


def _band(ax, axr, result, curve, key, post):
    """The 95 % model band and posterior-predictive band on the curve, and on the
    residual panel as ln(fit/prediction) (where ln(fit/data) should fall)."""
    x = np.geomspace(curve.x.min(), curve.x.max(), 40)
    if curve.label == "flow_curve":
        fit = result.flow_stress(x)
    else:
        fit = result.relaxation(x)
    lo, _, hi, plo, phi = post.band(key if key in ("flow_curve",) else "relaxation",
                                    x)  # fmt: skip
    ax.fill_between(x, plo, phi, color="C0", alpha=0.12, lw=0,
                    label="95 % posterior predictive")  # fmt: skip
    ax.fill_between(x, lo, hi, color="C0", alpha=0.3, lw=0, label="95 % model band")
    axr.fill_between(x, np.log(fit / phi), np.log(fit / plo), color="C0",
                     alpha=0.12, lw=0)  # fmt: skip
    axr.fill_between(x, np.log(fit / hi), np.log(fit / lo), color="C0", alpha=0.3,
                     lw=0)  # fmt: skip


def corner_plot(
    posterior: Posterior, names: Sequence[str] | None = None, bins: int = 30
):
    """Pairwise 2-D histograms and 1-D marginals of the posterior samples (log
    axes for the log-transformed parameters), with the 95 % intervals and the
    least-squares optimum marked."""
    from ..plotting import _pyplot
    from .parameters import PARAMETERS

    plt = _pyplot()
    names = list(names or posterior.names)
    data = {n: posterior.samples_of(n) for n in names}
    logs = {n: PARAMETERS.get(n, ("log",))[0] == "log" for n in names}
    k = len(names)
    fig, axes = plt.subplots(k, k, figsize=(1.7 * k + 1, 1.7 * k + 1),
                             squeeze=False, layout="constrained")  # fmt: skip
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            _corner_cell(axes[i, j], i, j, k, a, b, data, logs, posterior, bins)
    fig.suptitle(
        f"posterior: {posterior.samples.shape[0]} samples, "
        f"ESS {posterior.diagnostics['ess_min']:.0f} (min), "
        f"acceptance {posterior.diagnostics['acceptance']:.2f}; "
        "dashed: 95 % intervals, red: least squares",
        fontsize=8,
    )
    return fig


def _corner_cell(ax, i, j, k, a, b, data, logs, posterior, bins):
    if j > i:
        ax.set_axis_off()
        return
    xa = np.log10(data[a]) if logs[a] else data[a]
    xb = np.log10(data[b]) if logs[b] else data[b]
    if i == j:
        ax.hist(xa, bins=bins, color="C0", histtype="stepfilled", alpha=0.6)
        for q in np.percentile(xa, [2.5, 97.5]):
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
