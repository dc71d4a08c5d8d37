"""Fits of any measured curves, alone or jointly: thin wrappers over the one
pipeline (:func:`~epply_pde.fitting.pipeline.fit`).

:func:`fit_joint` takes a list of curves (:mod:`.curves`, or
:mod:`epply_pde.datafiles` records) with per-curve weights: the residual blocks
:math:`\\sqrt{w_k}\\,(\\ln m - \\ln d)` of every curve are stacked, and every
parameter (the well, l0, tau0, stress_scale, strain_scale, eta_s) is shared. The
JSON reports the unweighted rms log residual of each curve
(``rms_log_residual_by_curve``). :func:`fit_saos`, :func:`fit_startup`,
:func:`fit_creep` and :func:`fit_probe` are the one-kind fits.

What a fit can determine follows from the curves (the table in :mod:`.curves`):
``strain_scale`` is fitted only when a curve separates S from S/s (a start-up,
a creep, a stress reading after a known step, or a flow curve with any other
curve) and is held at 1 otherwise; ``nu`` is held at 2 (the paper's value)
unless a flow curve, whose shape fixes it, is among the curves, or ``nu=None``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .curves import CreepCurve, RelaxationCurve, SAOSCurve, StartUpCurve
from .options import UNSET, FitOptions
from .pipeline import fit

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable
    from typing import Any

    from numpy.typing import ArrayLike

    from ..protocols import Protocol, ResidualStressProbe
    from ..protocols.steps import Step
    from .options import _Unset
    from .posterior import PosteriorOptions

__all__ = ["fit_creep", "fit_joint", "fit_probe", "fit_saos", "fit_startup"]


def fit_joint(
    curves: Sequence,
    *,
    weights: Sequence[float] | Mapping[str, float] | None = None,
    nu: float | str | _Unset | None = UNSET,
    well: str | _Unset = UNSET,
    solvent: str | bool | _Unset = UNSET,
    fixed: Mapping[str, float] | _Unset | None = UNSET,
    bounds: Mapping[str, tuple[float, float]] | _Unset | None = UNSET,
    options: FitOptions | None = None,
    posterior: bool | PosteriorOptions = False,
    source: dict | None = None,
):
    """Fit EP-PLY to several measured curves of one material at once.

    Args:
        curves: FlowCurve (at most one), SAOSCurve, StartUpCurve, CreepCurve,
            RelaxationCurve, or the :mod:`epply_pde.datafiles` records they come
            from (:func:`~epply_pde.fitting.curves.curve_from`)
        weights: per-curve weights (a sequence, one per curve, or {label:
            weight}); a curve's residuals count sqrt(weight) times
        nu, well, solvent, fixed, bounds: as :class:`FitOptions` (given here,
            they override `options`)
        options: a :class:`FitOptions`
        posterior: True or a :class:`~.posterior.PosteriorOptions`
        source: where the data came from (written to the JSON)

    Returns:
        FitResult of kind "joint" (or the one kind fitted); ``rms_by_curve`` per
        curve, unweighted; ``curves`` the curves fitted
    """
    return fit(curves, options, weights=weights, posterior=posterior, source=source,
               nu=nu, well=well, solvent=solvent, fixed=fixed,
               bounds=bounds)  # fmt: skip


def fit_saos(
    omega: ArrayLike,
    storage: ArrayLike,
    loss: ArrayLike,
    *,
    weight: float = 1.0,
    prior: ResidualStressProbe | Protocol | Step | Iterable[Step] | None = (),
    times: ArrayLike | None = None,
    **kw,
):
    """Fit the linear moduli to G'(omega), G''(omega) [Pa] at omega [rad/s], of
    the rest state or after a stated `prior` protocol (SI units), each point
    measured `times` [s] after it (see :class:`~.curves.SAOSCurve`). From rest
    it determines G = S/s, tau0/eps (the in-well lifetime) and l0; nu is held
    at 2 and s at 1 (SAOS of the rest state sees only S/s; a prior at a rate or
    stress sees s too). See :func:`fit_joint` for `kw`."""
    # the curve converts its arrays and prior (__post_init__)
    curve = SAOSCurve(omega, storage, loss, weight, prior, times)  # type: ignore[arg-type]
    if curve.prior and kw.get("options") is None:
        # after a prior the state is time-stepped: 'fast' is off by more than a
        # 1 % noise there (docs/fitting.md), so the optimiser runs at 'default'
        kw["options"] = FitOptions(accuracy="default")
    return fit_joint([curve], **kw)


def fit_startup(times: ArrayLike, stress: ArrayLike, *, rate: float, **kw):
    """Fit a start-up from rest: stress [Pa] at times [s] at `rate` [1/s].
    Determines G = S/s and l0 (the overshoot); at one rate S, s and tau0 slide
    along one valley (reported as correlated), which a flow curve
    (:func:`fit_joint`) removes; nu is held at 2, eps is weakly determined.
    See :func:`fit_joint` for `kw`."""
    return fit_joint([StartUpCurve(times, stress, rate)], **kw)  # type: ignore[arg-type]


def fit_creep(times: ArrayLike, strain: ArrayLike, *, stress: float, **kw):
    """Fit a creep from rest: strain at times [s] under `stress` [Pa] (the elastic
    jump included). Above the yield stress it determines G = S/s, S, s, tau0,
    l0 and eps (the delayed yielding and the flow); below it the creep is a
    slow fluidity-limited rise, and S, s are poorly determined. nu is held at
    2. See :func:`fit_joint` for `kw`."""
    return fit_joint([CreepCurve(times, strain, stress)], **kw)  # type: ignore[arg-type]


def fit_probe(readings: Iterable[Any], *, rate: float, t_train: float, **kw):
    """Fit residual-stress-probe readings: each (times [s], stress [Pa], step,
    conditioning sign +1/-1/0) after conditioning at ``sign * rate`` [1/s] and
    training for `t_train` [s]; the readings share every parameter. Accepts
    the :class:`~epply_pde.datafiles.ProbeReading` of a probe file too."""
    from ..protocols import ResidualStressProbe

    curves = []
    for item in readings:
        if hasattr(item, "times") and hasattr(item, "conditioning"):
            t, s, step, sign = item.times, item.stress, item.step, item.conditioning
        else:
            t, s, step, sign = item
        if step is None or sign is None:
            msg = (
                f"a reading without its step strain or conditioning direction "
                f"(step={step}, direction={sign}); state them in the file or "
                "the flags"
            )
            raise ValueError(msg)
        r = float(sign) * float(rate)
        probe = ResidualStressProbe(r, float(t_train) if r else 0.0, float(step),
                                    float(np.max(t)))  # fmt: skip
        curves.append(RelaxationCurve(t, s, probe, "stress"))
    return fit_joint(curves, **kw)
