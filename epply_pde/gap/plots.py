"""Figures and tables of a gap run: the velocity kymograph, profiles at times,
and ``profiles.csv`` in physical units."""

from __future__ import annotations

import numpy as np

from ..atomic import write_csv

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os

    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from ..protocols.result import Result
    from ..units import Scaling

PROFILE_COLUMNS = ("time_s", "y", "shear_rate_1/s", "stress_Pa", "velocity")


def _check(result) -> np.ndarray:
    """The layer positions of a gap run's result (refusing a result without)."""
    positions = getattr(result, "positions", None)
    if not getattr(result, "profiles", None) or positions is None:
        msg = "this result has no profiles; run the protocol with gap=Gap(...)"
        raise ValueError(msg)
    return positions


def profile_table(
    result: Result, scaling: Scaling | None = None
) -> dict[str, np.ndarray]:
    """The profiles as long columns, one row per recorded time and layer:
    ``time_s, y, shear_rate_1/s, stress_Pa, velocity`` (with a
    :class:`~epply_pde.units.Scaling`; model units, same names, without one).
    ``y`` is 0..1 from the moving (inner) wall, the velocity is the moving wall's
    fraction."""
    positions = _check(result)
    p = result.profiles
    times = np.repeat(result["time"], len(positions))
    y = np.tile(positions, len(result))
    rate, stress = p["shear_rate"].ravel(), p["stress"].ravel()
    if scaling is not None:
        times, rate = scaling.time_s(times), scaling.rate_per_s(rate)
        stress = scaling.stress_pa(stress)
    return dict(zip(PROFILE_COLUMNS, (times, y, rate, stress, p["velocity"].ravel())))


def write_profiles_csv(
    path: str | os.PathLike[str],
    result: Result,
    scaling: Scaling | None = None,
    *,
    force: bool = True,
):
    """Write :func:`profile_table` as CSV (atomically)."""
    tab = profile_table(result, scaling)
    return write_csv(path, list(tab), zip(*[v.tolist() for v in tab.values()]),
                     force=force)  # fmt: skip


def plot_velocity_kymograph(
    result: Result,
    *,
    quantity: str = "velocity",
    time_scale: float = 1.0,
    ax: Axes | None = None,
):
    """A kymograph of a profile: `quantity` (``"velocity"``, ``"shear_rate"``,
    ...) against the position y and the time (times `time_scale`, e.g. tau0 in
    seconds)."""
    from ..plotting import _lin_edges, _pyplot

    positions = _check(result)
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.0, 3.8), layout="constrained")
    else:
        fig = ax.figure
    t, first = np.unique(result["time"], return_index=True)
    values = result.profiles[quantity][first]
    if t.size < 2:
        t, values = np.array([0.0, 1.0]), np.repeat(values, 2, axis=0)
    mesh = ax.pcolormesh(_lin_edges(positions), _lin_edges(t * time_scale),
                         values, shading="flat", cmap="viridis")  # fmt: skip
    fig.colorbar(mesh, ax=ax, label=quantity.replace("_", " "))
    ax.set_xlabel("y (0: moving or inner wall)")
    ax.set_ylabel("time" + (" (s)" if time_scale != 1.0 else " (model units)"))
    return fig


def plot_profiles(
    result: Result,
    times: ArrayLike | None = None,
    *,
    quantity: str = "velocity",
    time_scale: float = 1.0,
    ax: Axes | None = None,
):
    """`quantity` across the gap at chosen times (default: five, spread over the
    run), one line each."""
    from ..plotting import _pyplot

    positions = _check(result)
    plt = _pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.0, 3.6), layout="constrained")
    else:
        fig = ax.figure
    t = result["time"]
    if times is None:
        times = np.linspace(t[0], t[-1], 5)
    for when in np.atleast_1d(times):
        i = int(np.argmin(np.abs(t - when)))
        ax.plot(positions, result.profiles[quantity][i], "o-", ms=3,
                label=f"t = {t[i] * time_scale:.3g}")  # fmt: skip
    ax.set_xlabel("y (0: moving or inner wall)")
    ax.set_ylabel(quantity.replace("_", " "))
    ax.legend(fontsize=7)
    return fig


__all__ = [
    "PROFILE_COLUMNS",
    "plot_profiles",
    "plot_velocity_kymograph",
    "profile_table",
    "write_profiles_csv",
]
