"""The relaxation fit: :func:`fit_relaxation`, a thin wrapper over the one
pipeline (:func:`~epply_pde.fitting.pipeline.fit`).

The test is a :class:`~epply_pde.protocols.ResidualStressProbe` in SI units: rate
[1/s] (0: a step from the fully relaxed rest state), t_train [s], step [strain;
None: unknown, read as linear response, modulus data only] and t_read [s]. It is
converted to model units with the fit's current scales at every evaluation
(:func:`~epply_pde.fitting.readings.probe_in_model_units`). From rest the reading is
an exact quadrature; after conditioning it is the probe's fast path at
``options.accuracy``, refined to ``options.check_accuracy`` by a defect
correction. The fit keeps the trained states it computed for its own lifetime.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .curves import FlowCurve, RelaxationCurve, check_curve
from .options import UNSET, FitOptions
from .pipeline import fit

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from ..protocols import ResidualStressProbe
    from .curves import Curve
    from .options import _Unset
    from .posterior import PosteriorOptions

__all__ = ["fit_relaxation"]


def fit_relaxation(
    times_s: ArrayLike,
    values: ArrayLike,
    *,
    kind: str = "modulus",
    probe: ResidualStressProbe | None = None,
    nu: float | str | _Unset | None = UNSET,
    well: str | _Unset = UNSET,
    flow_curve: tuple | None = None,
    solvent: str | bool | _Unset = UNSET,
    fixed: Mapping[str, float] | _Unset | None = UNSET,
    bounds: Mapping[str, tuple[float, float]] | _Unset | None = UNSET,
    options: FitOptions | None = None,
    posterior: bool | PosteriorOptions = False,
    source: dict | None = None,
):
    """Fit EP-PLY to a relaxation curve (stress or G(t)) after a known test.

    Args:
        times_s: times since the step [s], positive and increasing
        values: the stress [Pa] (kind="stress") or the relaxation modulus G(t)
            [Pa] (kind="modulus")
        kind: "stress" or "modulus"
        probe: the test, a ResidualStressProbe(rate [1/s], t_train [s], step
            [strain] or None, t_read [s]); default: a step of unknown size from
            the rest state, read as linear response (modulus data)
        nu: as :class:`FitOptions` ("auto": held at 2, the paper's value, alone;
            fitted with `flow_curve`, whose shape fixes it)
        flow_curve: optional (rates [1/s], stress [Pa]) of the same material: a
            joint fit with every parameter shared and strain_scale fitted
        well, solvent, fixed, bounds: as :class:`FitOptions`
        options: a :class:`FitOptions`
        posterior: True or a :class:`~.posterior.PosteriorOptions`
        source: where the data came from (written to the JSON)

    Returns:
        FitResult with kind "relaxation" or "joint"
    """
    if kind not in ("stress", "modulus"):
        raise ValueError(f"kind={kind!r}: use 'stress' or 'modulus'")
    t, v = check_curve(times_s, values, "times_s", "values", 4)
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        msg = (
            f"times_s[{i}] = {t[i]:g} is not after times_s[{i - 1}] = {t[i - 1]:g}; "
            "times must increase strictly"
        )
        raise ValueError(msg)
    if kind == "stress" and (probe is None or getattr(probe, "step", 0) is None):
        msg = (
            "stress data need the step strain: give probe=ResidualStressProbe("
            "rate, t_train, STEP, t_read) (or --step)"
        )
        raise ValueError(msg)
    curves: list[Curve] = [RelaxationCurve(t, v, probe, kind)]
    if flow_curve is not None:
        try:
            rates, stress = flow_curve
        except (TypeError, ValueError):
            msg = "flow_curve must be a pair (rates [1/s], stress [Pa])"
            raise ValueError(msg) from None
        curves.append(FlowCurve(rates, stress))
    return fit(curves, options, posterior=posterior, source=source, nu=nu,
               well=well, solvent=solvent, fixed=fixed, bounds=bounds)  # fmt: skip
