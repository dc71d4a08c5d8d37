"""Plots of flow curves, stress histories, P(l) and kymographs on a log time axis.

Every function returns a matplotlib Figure and draws nothing on import. The Agg
backend is selected when no display is available.
"""

from __future__ import annotations

import numpy as np


def _pyplot():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps"):
        try:
            matplotlib.use("Agg")
        except Exception:  # pragma: no cover - an interactive session
            pass
    import matplotlib.pyplot as plt

    return plt


def plot_flow_curve(rates, stress, model=None, *, ax=None, label=None):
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
