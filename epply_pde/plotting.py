"""Plots of flow curves, stress histories, P(l) and kymographs on a log time axis.

Every function returns a matplotlib Figure and draws nothing on import. The Agg
backend is selected when no display is available.
"""

from __future__ import annotations

import numpy as np

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from typing import Any

    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from .model import EPPLY


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - an interactive session
            pass
    import matplotlib.pyplot as plt

    return plt


def plot_flow_curve(
    rates: ArrayLike,
    stress: ArrayLike,
    model: EPPLY | None = None,
    *,
    ax: Axes | None = None,
    label: str | None = None,
):
    """Log-log flow curve sigma(gdot)."""
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
    else:
        fig = ax.figure
    rates = np.asarray(rates, float)
    stress = np.asarray(stress, float)
    sign = np.sign(rates)
    ax.loglog(np.abs(rates), np.abs(stress), "o-", ms=3, label=label)
    ax.set_xlabel(r"shear rate $|\dot\gamma|$")
    ax.set_ylabel(r"stress $|\sigma|$")
    if np.any(sign < 0):
        ax.set_title("|values| shown; negative rates give negative stress")
    elif model is not None:
        ax.set_title(model.describe(), fontsize=7)
    return fig


def _log_edges(times):
    """Cell edges for positive, increasing `times` on a log axis."""
    lt = np.log(np.asarray(times, float))
    if len(lt) == 1:
        return np.exp(np.array([lt[0] - 0.5, lt[0] + 0.5]))
    mid = 0.5 * (lt[1:] + lt[:-1])
    return np.exp(np.concatenate([[2 * lt[0] - mid[0]], mid, [2 * lt[-1] - mid[-1]]]))


def _lin_edges(x):
    x = np.asarray(x, float)
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])


def plot_kymograph(
    times: ArrayLike,
    x: ArrayLike,
    values: ArrayLike,
    *,
    label: str = "P",
    track_max: bool = False,
    diverging: bool = False,
    ax: Axes | None = None,
    xlim: tuple[float, float] | None = None,
):
    """A time-strain plot with time on a log axis (geometric cell edges).

    Args:
        times: positive times of the frames (e.g. time since the step)
        x: local strains of the cells
        values: array (len(times), len(x))
        track_max: draw the position of the maximum of each frame (dashed)
        diverging: a symmetric colour scale about zero (for dP/d ln t)
    """
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
    else:
        fig = ax.figure
    values = np.asarray(values, float)
    kw: dict[str, Any] = {"shading": "flat"}
    if diverging:
        vmax = np.max(np.abs(values)) or 1.0
        kw.update(cmap="RdBu_r", vmin=-vmax, vmax=vmax)
    mesh = ax.pcolormesh(_lin_edges(x), _log_edges(times), values, **kw)
    fig.colorbar(mesh, ax=ax, label=label)
    if track_max:
        ax.plot(np.asarray(x)[np.argmax(values, axis=1)], times, "k--", lw=1)
    ax.set_yscale("log")
    ax.set_xlabel(r"local strain $\ell$")
    ax.set_ylabel("time since step start")
    if xlim is None:  # the strains where anything happens
        prof = np.max(np.abs(values), axis=0)
        busy = np.nonzero(prof > 1e-3 * prof.max())[0]
        if busy.size:
            x = np.asarray(x)
            pad = 0.05 * (x[busy[-1]] - x[busy[0]])
            xlim = (x[busy[0]] - pad, x[busy[-1]] + pad)
    if xlim is not None:
        ax.set_xlim(*xlim)
    return fig


def plot_reading(
    t: ArrayLike,
    stress: ArrayLike,
    *,
    title: str | None = None,
    ax: Axes | None = None,
    label: str | None = None,
):
    """The reading stress against the time since the step, on log-log axes where the
    stress is positive (symlog otherwise)."""
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(4.5, 3.5), layout="constrained")
    else:
        fig = ax.figure
    t, stress = np.asarray(t), np.asarray(stress)
    ax.plot(t, stress, label=label)
    ax.set_xscale("log")
    if np.all(stress > 0):
        ax.set_yscale("log")
        top = stress.max()
        ax.set_ylim(max(stress.min(), 1e-3 * top) / 1.2, 1.5 * top)
    else:
        floor = np.max(np.abs(stress)) * 1e-4
        ax.set_yscale("symlog", linthresh=floor)
    ax.set_xlabel("time since the step (model units)")
    ax.set_ylabel("stress")
    if title:
        ax.set_title(title, fontsize=7)
    return fig
