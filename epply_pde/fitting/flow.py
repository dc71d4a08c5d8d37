"""The flow-curve fit: :func:`fit_flow_curve`, a thin wrapper over the one
pipeline (:func:`~epply_pde.fitting.pipeline.fit`).

The model stress is :math:`\\hat\\sigma = S\\,\\sigma_{EP}(\\hat{\\dot\\gamma}\\tau_0/s)
+ \\eta_s\\hat{\\dot\\gamma}` with the exact steady state :math:`\\sigma_{EP}` of
[Owens 2025, eq. 1], ``S = stress_scale`` and ``s = strain_scale = 1`` (a flow
curve determines S and tau0/s only, the paper's choice). By default the fit
compares EP-PLY without and with the solvent term and keeps the lower BIC
(:mod:`.choice`); Herschel-Bulkley, Bingham and Casson are fitted to the same
points for comparison (:mod:`.reference`).
"""

from __future__ import annotations

from collections.abc import Mapping

from .choice import information_criteria
from .curves import FlowCurve, check_curve
from .options import UNSET, FitOptions
from .pipeline import fit

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .options import _Unset
    from .posterior import PosteriorOptions

__all__ = ["fit_flow_curve", "information_criteria"]


def fit_flow_curve(
    rates_per_s: ArrayLike,
    stress_pa: ArrayLike,
    *,
    well: str | _Unset = UNSET,
    fixed: Mapping[str, float] | _Unset | None = UNSET,
    bounds: Mapping[str, tuple[float, float]] | _Unset | None = UNSET,
    solvent: str | bool | _Unset | None = UNSET,
    compare_nu: float | _Unset | None = UNSET,
    options: FitOptions | None = None,
    posterior: bool | PosteriorOptions = False,
    source: dict | None = None,
):
    """Fit the EP-PLY steady flow curve to measured data, choosing between the
    model variants by BIC.

    Args:
        rates_per_s: shear rates [1/s] (positive)
        stress_pa: steady stresses [Pa] (positive)
        well, fixed, bounds, solvent, compare_nu: as :class:`FitOptions` (given
            here, they override `options`); ``solvent=None`` is "compare"
        options: a :class:`FitOptions`
        posterior: True or a :class:`~.posterior.PosteriorOptions`
        source: where the data came from (written to the JSON)

    Returns:
        FitResult of kind "flow_curve" for the chosen variant; the comparison in
        ``model_choice``, the HB fit in ``herschel_bulkley``
    """
    g, s = check_curve(rates_per_s, stress_pa, "rates_per_s", "stress_pa", 4)
    return fit([FlowCurve(g, s)], options, posterior=posterior, source=source,
               well=well, fixed=fixed, bounds=bounds, solvent=solvent,
               compare_nu=compare_nu)  # fmt: skip
