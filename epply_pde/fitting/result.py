"""The one result type of every fit: :class:`FitResult`, its parameters, the model
comparison it made, and its JSON."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..model import EPPLY
from ..wells import well_parameters

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any

    from numpy.typing import ArrayLike

    from ..accuracy import Accuracy
    from ..protocols import ResidualStressProbe
    from ..units import HBFit
    from .curves import Curve
    from .posterior import Posterior

METHOD = (
    "least squares on ln(model) - ln(data); 1-sigma errors from the Jacobian at the "
    "optimum scaled by the residual variance"
)


def nan_to_none(v: object):
    """`v`, or None if it is a float that is not finite (for the JSON)."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def with_error(value: float, error: float | None) -> str:
    """`value +/- error` with the digits the error allows (two significant
    digits of the error)."""
    if error is None or not (math.isfinite(error) and error > 0):
        return f"{value:.4g}"
    place = math.floor(math.log10(error)) - 1  # the error's second digit
    if value != 0 and 1e-3 <= abs(value) < 1e5 and -10 <= place <= 0:
        d = -place
        return f"{value:.{d}f} +/- {error:.{d}f}"
    if value != 0 and 1e-3 <= abs(value) < 1e5:
        return f"{round(value, -place):.0f} +/- {round(error, -place):.0f}"
    digits = max(0, math.floor(math.log10(abs(value))) - place) if value else 0
    return f"{value:.{digits}e} +/- {error:.1e}"


@dataclasses.dataclass(frozen=True)
class FitParameter:
    """A fitted (or fixed, or derived) parameter.

    Args:
        name: the parameter name
        value: the best-fit value (the optimum, where the model curves are
            computed, also when it is undetermined)
        error: the linearised 1-sigma error (None when fixed, at a bound or not
            determined)
        unit: the unit ("" for dimensionless, "l_y" or "1/model time" for model
            units)
        fixed: held fixed in the fit
        at_bound: the optimum is at a bound of the search
        description: what it is
        median: the posterior median (None without a posterior)
        credible_95: the central 95 % credible interval (lo, hi), or None
        why: None when the data determine it; else why they do not (a relative
            error above 100 %, at a bound, a quantity of an undetermined
            parameter, or one the data kind cannot see). An undetermined quantity
            is printed and written as such, never as a number
    """

    name: str
    value: float
    error: float | None
    unit: str
    fixed: bool = False
    at_bound: bool = False
    description: str = ""
    median: float | None = None
    credible_95: tuple[float, float] | None = None
    why: str | None = None

    @property
    def determined(self) -> bool:
        """Whether the data determine the parameter (fixed, or no reason against)."""
        return self.fixed or self.why is None

    def to_dict(self) -> dict:
        """The parameter for the JSON (value and error None where undetermined)."""
        out = {
            "value": nan_to_none(float(self.value)) if self.determined else None,
            "uncertainty": None
            if self.error is None or not self.determined
            else nan_to_none(float(self.error)),
            "unit": self.unit,
            "fixed": self.fixed,
            "at_bound": self.at_bound,
            "description": self.description,
        }
        if not self.determined:
            out["why"] = self.why
            out["optimum"] = nan_to_none(float(self.value))
            out["optimum_note"] = (
                "the point the model curves were computed at; not a measured value"
            )
        if self.median is not None:
            out["median"] = nan_to_none(float(self.median))
            out["credible_95"] = [nan_to_none(float(v)) for v in self.credible_95 or ()]
        return out

    def __str__(self) -> str:
        unit = f" {self.unit}" if self.unit and "model" not in self.unit else ""
        if self.fixed:
            return f"{self.name} = {self.value:.6g}{unit} (fixed)"
        post = ""
        if self.credible_95 is not None:
            lo, hi = self.credible_95
            post = f"; posterior {self.median:.3g} [{lo:.3g}, {hi:.3g}]{unit} (95 %)"
        if not self.determined:
            return (f"{self.name}: undetermined ({self.why}); at the optimum "
                    f"{self.value:.1g}{unit}{post}")  # fmt: skip
        flag = " (at bound)" if self.at_bound else ""
        return f"{self.name} = {with_error(self.value, self.error)}{unit}{flag}{post}"


@dataclasses.dataclass(frozen=True)
class Variant:
    """One model the flow-curve fit compared.

    Args:
        name: e.g. "no_solvent", "solvent", "solvent_nu_fixed"
        description: what it adds or holds
        free: its free parameters
        n: the number of data points
        rms_log_residual: of the exact model at its optimum
        bic, aic: the information criteria (see :mod:`epply_pde.fitting.flow`)
        fit: its FitResult
    """

    name: str
    description: str
    free: tuple[str, ...]
    n: int
    rms_log_residual: float
    bic: float
    aic: float
    fit: FitResult | None = None

    @property
    def k(self) -> int:
        """The number of free parameters, the noise variance included."""
        return len(self.free) + 1  # the noise variance is estimated too

    def to_dict(self, best_bic: float, chosen: bool) -> dict:
        """The variant for the JSON, its BIC difference to the best (`best_bic`)."""
        out = {
            "description": self.description,
            "free": list(self.free),
            "k": self.k,
            "n": self.n,
            "rms_log_residual": nan_to_none(float(self.rms_log_residual)),
            "bic": nan_to_none(float(self.bic)),
            "delta_bic": nan_to_none(float(self.bic - best_bic)),
            "aic": nan_to_none(float(self.aic)),
            "chosen": chosen,
        }
        if self.fit is not None:
            out["parameters"] = {
                k: nan_to_none(float(p.value)) for k, p in self.fit.parameters.items()
            }
            out["poorly_determined"] = sorted(self.fit.poorly_determined)
        return out


@dataclasses.dataclass(frozen=True)
class ModelChoice:
    """The variants a flow-curve fit compared and the one it chose.

    Args:
        criterion: "BIC"
        chosen: the name of the chosen variant
        why: one sentence: the criterion's numbers
        variants: every variant compared, by name (the chosen one included)
        reference: the Herschel-Bulkley fit on the same criterion (not a choice)
        solvent: what the chosen variant's eta_s implies (None without one)
    """

    criterion: str
    chosen: str
    why: str
    variants: dict[str, Variant]
    reference: Variant | None = None
    solvent: str | None = None

    def to_dict(self) -> dict:
        """The model choice for the JSON (each variant with its criteria)."""
        best = self.variants[self.chosen].bic
        out: dict[str, object] = {
            "criterion": self.criterion,
            "definition": (
                "BIC = N ln(RSS/N) + k ln N on the log residuals (Gaussian errors "
                "in ln stress of one fitted variance; k counts the free parameters "
                "and the variance); the smallest BIC is chosen"
            ),
            "chosen": self.chosen,
            "why": self.why,
            "variants": {
                k: v.to_dict(best, k == self.chosen) for k, v in self.variants.items()
            },
        }
        if self.reference is not None:
            out["reference_herschel_bulkley"] = self.reference.to_dict(best, False)
        out["solvent"] = self.solvent
        return out


@dataclasses.dataclass(frozen=True)
class FitResult:
    """The result of a fit (flow curve, relaxation, or joint).

    Attributes:
        kind: "flow_curve", "relaxation" or "joint"
        well: the well name
        parameters: every model and scale parameter (free and fixed)
        derived: yield stress, modulus, rate scale (with propagated errors)
        rms_log_residual: RMS of ln(model) - ln(data) over all data, exact model
            (relaxation: at the check accuracy); per curve in `rms_by_curve`
        rms_by_curve: {"flow_curve": ..., "relaxation": ...}
        correlation: (names, matrix) of the free parameters not at a bound
        poorly_determined: {name: reason}
        herschel_bulkley: the HB fit of the flow curve, or None
        starts: one dict per polished start (start values, result, rms, time)
        data: the arrays fitted ("rates", "stress"; "times", "values")
        probe: the relaxation test (a ResidualStressProbe in SI units) or None
        kind_of_values: "stress"/"modulus" for a relaxation
        notes: plain-language remarks (identifiability, checks, the model choice)
        seed, runtime: the seed and the wall time [s]
        source: where the data came from (for the JSON)
        covariance: (names, matrix) of the free parameters, transformed
        model_choice: the variants a flow-curve fit compared, or None
        posterior: the posterior samples and diagnostics, or None
        curves: the measured curves fitted (every row: FlowCurve, SAOSCurve,
            StartUpCurve, CreepCurve, RelaxationCurve)
        predictions: {curve key: the model at every row of that curve, at the
            check accuracy} (what the plot draws)
        references: {curve key: the field's closed-form models fitted to the same
            rows (:class:`~.reference.ReferenceFit`), best first}
        comparison: sentences on how EP-PLY compares with them (where it loses,
            with the likely reason)
        options: the options the fit used (:meth:`~.options.FitOptions.record`)
        rows: {curve key: {"read", "used", "dropped": [{"line", "reason"}],
            "binned"}}: every row of the data accounted for
    """

    kind: str
    well: str
    parameters: dict[str, FitParameter]
    derived: dict[str, FitParameter]
    rms_log_residual: float
    rms_by_curve: dict[str, float]
    correlation: tuple[tuple[str, ...], np.ndarray]
    poorly_determined: dict[str, str]
    herschel_bulkley: HBFit | None
    starts: tuple[dict, ...]
    data: dict[str, np.ndarray]
    probe: ResidualStressProbe | None = None
    kind_of_values: str | None = None
    notes: tuple[str, ...] = ()
    seed: int = 0
    runtime: float = 0.0
    source: dict | None = None
    covariance: tuple[tuple[str, ...], np.ndarray] | None = None
    model_choice: ModelChoice | None = None
    posterior: Posterior | None = None
    curves: tuple = ()
    predictions: dict = dataclasses.field(default_factory=dict)
    references: dict = dataclasses.field(default_factory=dict)
    comparison: tuple[str, ...] = ()
    options: dict | None = None
    rows: dict = dataclasses.field(default_factory=dict)

    # -- the fitted material --------------------------------------------------------
    def value(self, name: str) -> float:
        """The fitted value of parameter `name` (natural units)."""
        return self.parameters[name].value

    @property
    def values(self) -> dict[str, float]:
        """{name: fitted value} of every parameter (natural units)."""
        return {k: p.value for k, p in self.parameters.items()}

    @property
    def model(self) -> EPPLY:
        """EPPLY: the fitted material in model units."""
        shape = {k: self.value(k) for k in well_parameters(self.well)}
        return EPPLY.from_params(self.well, l0=self.value("l0"), **shape)

    @property
    def scaling(self):
        """units.Scaling: the fitted physical scales."""
        from ..units import Scaling

        return Scaling(
            tau0=self.value("tau0"),
            stress_scale=self.value("stress_scale"),
            strain_scale=self.value("strain_scale"),
        )

    def flow_stress(self, rates_per_s: ArrayLike) -> np.ndarray:
        """The fitted steady stress [Pa] at `rates_per_s` (exact), solvent included."""
        from .readings import model_flow_curve

        g = np.asarray(rates_per_s, float)
        x = self.scaling.rate_model(g)
        return (
            self.value("stress_scale") * model_flow_curve(self.model, x)
            + self.value("eta_s") * g
        )

    def relaxation(
        self, times_s: ArrayLike, accuracy: Accuracy | str = "default"
    ) -> np.ndarray:
        """The fitted relaxation curve [Pa] at `times_s` for the fitted probe."""
        from .readings import relaxation_prediction

        if self.probe is None or self.kind_of_values is None:
            raise ValueError("this fit has no relaxation probe")
        return relaxation_prediction(
            self.model,
            self.probe,
            times_s,
            kind=self.kind_of_values,
            scaling=self.scaling,
            accuracy=accuracy,
        )

    def curve_prediction(
        self, curve: Curve, accuracy: Accuracy | str = "default"
    ) -> np.ndarray:
        """The fitted model's prediction of one of :attr:`curves` (SI units; SAOS:
        G' then G'')."""
        return curve.predict(self.model, self.scaling, self.value("eta_s"), accuracy)

    # -- reporting --------------------------------------------------------------
    def summary(self) -> str:
        """The printout: the model choice, the parameters (undetermined ones said
        so), the rms and what it is, the reference models, the flags."""
        from .report import summary_lines

        return "\n".join(summary_lines(self))

    def to_dict(self) -> dict:
        """A JSON-ready dict: parameters with value, uncertainty and unit."""
        from .readings import describe_probe

        names, corr = self.correlation
        out = {
            "fit": self.kind,
            "well": self.well,
            "parameters": {k: p.to_dict() for k, p in self.parameters.items()},
            "derived": {k: p.to_dict() for k, p in self.derived.items()},
            "rms_log_residual": nan_to_none(float(self.rms_log_residual)),
            "rms_log_residual_by_curve": {
                k: nan_to_none(float(v)) for k, v in self.rms_by_curve.items()
            },
            "correlation": {
                "parameters": list(names),
                "matrix": [[nan_to_none(float(v)) for v in row] for row in corr],
            },
            "poorly_determined": dict(self.poorly_determined),
            "notes": list(self.notes),
            "points": {k: int(len(v)) for k, v in self.data.items()},
            "seed": self.seed,
            "starts": [
                {
                    k: (nan_to_none(v) if isinstance(v, float) else v)
                    for k, v in s.items()
                }
                for s in self.starts
            ],
            "runtime_s": round(self.runtime, 3),
            "method": METHOD,
        }
        if self.curves:
            out["curves"] = [c.describe() for c in self.curves]
        if self.rows:
            out["rows"] = self.rows
        if self.options is not None:
            out["options"] = self.options
        if self.references:
            out["references"] = {
                k: [f.to_dict() for f in fits] for k, fits in self.references.items()
            }
            out["comparison"] = list(self.comparison)
        if self.model_choice is not None:
            out["model_choice"] = self.model_choice.to_dict()
        if self.posterior is not None:
            out["posterior"] = self.posterior.to_dict()
        if self.source:
            out["data"] = self.source
        hb = self.herschel_bulkley
        if hb is not None:
            e = hb.errors
            out["herschel_bulkley"] = {
                "parameters": {
                    name: {
                        "value": v,
                        "uncertainty": nan_to_none(float(err)),
                        "unit": unit,
                    }
                    for name, v, err, unit in zip(
                        ("sigma_y", "k", "n"),
                        (hb.sigma_y, hb.k, hb.n),
                        e,
                        ("Pa", "Pa s^n", ""),
                    )
                },
                "rms_log_residual": hb.rms_log_residual,
                "nu_from_n": 1.0 / hb.n - 1.0,
            }
        if self.probe is not None:
            out["probe"] = {
                "rate_per_s": self.probe.rate,
                "t_train_s": self.probe.t_train,
                "step": self.probe.step,
                "t_read_s": self.probe.t_read,
                "values": self.kind_of_values,
                "description": describe_probe(self.probe),
            }
        return out

    def to_json(self) -> str:
        """The result as JSON text (no NaN)."""
        return json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"

    def plot(
        self,
        axes: Sequence[Any] | None = None,
        title: str | None = None,
        band: bool = True,
    ):
        """Data against the fit, with the residuals below (log axes); with a
        posterior and `band`, its 95 % posterior-predictive band.

        Args:
            axes: optional (main, residual) axes pairs: one pair per curve
                (flow curve first); new figure if None
            title: the figure title
            band: draw the posterior-predictive band when there is a posterior
        """
        from .plot import plot_fit

        return plot_fit(self, axes=axes, title=title, band=band)
