r"""Fitting EP-PLY to measured flow curves and relaxation curves.

Two fits, one result type (:class:`FitResult`):

* :func:`fit_flow_curve`: a steady flow curve :math:`\hat\sigma(\hat{\dot\gamma})`
  [Pa vs 1/s] gives the well (:math:`\nu`, :math:`\varepsilon`), :math:`\ell_0`
  and the scales ``stress_scale`` [Pa per model stress unit] and ``tau0`` [s per
  model time unit]; by default it compares EP-PLY without and with a solvent term
  :math:`\eta_s\hat{\dot\gamma}` and keeps the lower BIC (:mod:`.flow`); a
  Herschel-Bulkley fit is made for comparison;
* :func:`fit_relaxation`: a relaxation curve (stress or :math:`G(t)`) with the
  test that produced it (a :class:`~epply_pde.protocols.ResidualStressProbe` in SI
  units) gives :math:`\ell_0`, :math:`\varepsilon`, ``tau0`` and ``stress_scale``
  at a given :math:`\nu`; with ``flow_curve=(rates, stress)`` a joint fit in which
  both curves share every parameter and the strain scale is fitted too.

* :func:`fit_saos`, :func:`fit_startup`, :func:`fit_creep`, :func:`fit_probe`
  and :func:`fit_joint` (:mod:`.joint`): SAOS of the rest state, a start-up, a
  creep, residual-stress-probe readings, alone or jointly with each other and a
  flow curve (shared parameters, per-curve weights); which parameters each
  curve determines is tabulated in :mod:`.curves`.

How the search runs is one :class:`FitOptions`; ``posterior=True`` (or a
:class:`PosteriorOptions`) samples the posterior with emcee (:mod:`.posterior`).

The model in physical units [Owens 2025, "In order to compare between simulation
and experiments"] is a :class:`~epply_pde.units.Scaling`: a rate
:math:`\hat{\dot\gamma}` is the model rate :math:`\hat{\dot\gamma}\tau_0/s`
(``s = strain_scale``), a time :math:`\hat t/\tau_0`, a stress
:math:`\hat\sigma = S\sigma` (``S = stress_scale``); the model modulus is 1, so the
physical modulus is :math:`S/s`.

Modules: :mod:`.problem` (parameters, transforms, residuals, Jacobian),
:mod:`.optimise` (options, screen, multi-start), :mod:`.readings` (the one bridge
to the protocols and the steady state), :mod:`.uncertainty` (errors, derived
quantities), :mod:`.result` (FitResult, JSON), :mod:`.plot`, :mod:`.flow`,
:mod:`.relaxation`, :mod:`.posterior`.
"""

from .choice import information_criteria
from .curves import (
    CreepCurve,
    Curve,
    FlowCurve,
    RelaxationCurve,
    SAOSCurve,
    StartUpCurve,
    curve_from,
)
from .flow import fit_flow_curve
from .joint import fit_creep, fit_joint, fit_probe, fit_saos, fit_startup
from .options import FitOptions
from .parameters import PARAMETERS
from .pipeline import fit
from .posterior import Posterior, PosteriorOptions
from .readings import probe_in_model_units, relaxation_prediction
from .relaxation import fit_relaxation
from .result import FitParameter, FitResult, ModelChoice, Variant

__all__ = [
    "PARAMETERS",
    "CreepCurve",
    "Curve",
    "FitOptions",
    "FitParameter",
    "FitResult",
    "FlowCurve",
    "ModelChoice",
    "Posterior",
    "PosteriorOptions",
    "RelaxationCurve",
    "SAOSCurve",
    "StartUpCurve",
    "Variant",
    "curve_from",
    "fit",
    "fit_creep",
    "fit_flow_curve",
    "fit_joint",
    "fit_probe",
    "fit_relaxation",
    "fit_saos",
    "fit_startup",
    "information_criteria",
    "probe_in_model_units",
    "relaxation_prediction",
]
