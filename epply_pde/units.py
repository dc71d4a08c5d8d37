"""Physical units: the map between model units and seconds, pascals and strain.

The paper [Owens 2025] collapses flow curves by the Herschel-Bulkley (HB) rate
:math:`\\dot\\gamma^* = (\\sigma_y/k)^{1/n}` and the yield stress, and takes
:math:`\\tau_0 = 1/\\dot\\gamma^*` as the time scale. A :class:`Scaling` holds

* ``tau0`` [s]: the physical duration of one model time unit;
* ``stress_scale`` [Pa]: the physical stress of one model stress unit;
* ``strain_scale``: the physical strain of one model strain unit (the paper compares
  strains one to one, ``strain_scale = 1``; a choice it leaves open).

:meth:`Scaling.from_flow_curves` derives ``tau0`` and ``stress_scale`` by matching
the HB fits of a model flow curve and a measured one: equal :math:`\\sigma/\\sigma_y`
at equal :math:`\\dot\\gamma/\\dot\\gamma^*`. This gives
:math:`\\tau_0 = s\\,\\dot\\gamma^*_{model}/\\hat{\\dot\\gamma}^*` and
:math:`\\sigma_{scale} = \\hat\\sigma_y/\\sigma_{y,model}`; it reduces to the paper's
:math:`\\tau_0 = 1/\\hat{\\dot\\gamma}^*` only if the model's own
:math:`\\dot\\gamma^*` is 1.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .wells import check_parameter

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

# the scales the paper's parameter table gives [Owens 2025, SI table]
TAU0_FOAM = 22.0  # s
TAU0_CARBOPOL = 44.0  # s


@dataclasses.dataclass(frozen=True)
class HBFit:
    """A Herschel-Bulkley fit sigma = sigma_y + k gdot^n, with 1-sigma errors."""

    sigma_y: float
    k: float
    n: float
    errors: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    rms_log_residual: float = math.nan

    @property
    def rate_scale(self) -> float:
        """:math:`\\dot\\gamma^* = (\\sigma_y/k)^{1/n}`, the HB characteristic rate."""
        return (self.sigma_y / self.k) ** (1.0 / self.n)

    def __call__(self, rates):
        return self.sigma_y + self.k * np.asarray(rates, float) ** self.n


def fit_herschel_bulkley(
    rates: ArrayLike, stress: ArrayLike, *, n_bounds: tuple[float, float] = (0.05, 1.5)
) -> HBFit:
    """Fit HB to a flow curve by least squares in log stress: the reference model
    ``herschel_bulkley`` of :func:`epply_pde.fitting.reference.fit_reference`.

    Args:
        rates, stress: positive shear rates and stresses (any consistent units)
        n_bounds: the admissible range of the index n

    Raises:
        ValueError: for fewer than 4 points, or non-positive or non-finite values
    """
    from .fitting.reference import fit_reference

    g = np.asarray(rates, float)
    s = np.asarray(stress, float)
    if g.shape != s.shape or g.ndim != 1 or len(g) < 4:
        raise ValueError("need at least 4 (rate, stress) pairs of equal length")
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(s))):
        raise ValueError("rates and stresses must be finite")
    if np.any(g <= 0) or np.any(s <= 0):
        raise ValueError("HB fits need positive rates and stresses")
    fit = fit_reference("flow_curve", "herschel_bulkley", {"rates": g, "stress": s},
                        bounds={"n": (n_bounds[0], n_bounds[1])})  # fmt: skip
    (sy, e_sy, _), (k, e_k, _), (n, e_n, _) = fit.parameters.values()
    e_sy, e_k, e_n = (math.nan if e is None else e for e in (e_sy, e_k, e_n))
    return HBFit(sy, k, n, (e_sy, e_k, e_n), fit.rms_log_residual)


@dataclasses.dataclass(frozen=True)
class Scaling:
    """Physical scales of the model units.

    Args:
        tau0: seconds per model time unit
        stress_scale: pascals per model stress unit
        strain_scale: physical strain per model strain unit
    """

    tau0: float = 1.0
    stress_scale: float = 1.0
    strain_scale: float = 1.0

    def __post_init__(self):
        for name in ("tau0", "stress_scale", "strain_scale"):
            v = check_parameter(name, getattr(self, name), strict=True)
            object.__setattr__(self, name, v)

    @classmethod
    def from_yield_stress(
        cls,
        model_sigma_y: float,
        sigma_y_pa: float,
        tau0: float,
        strain_scale: float = 1.0,
    ):
        """Scales from a physical yield stress [Pa] matched to the model's, and tau0."""
        return cls(
            tau0=tau0,
            stress_scale=sigma_y_pa / model_sigma_y,
            strain_scale=strain_scale,
        )

    @classmethod
    def from_flow_curves(
        cls,
        model_rates: ArrayLike,
        model_stress: ArrayLike,
        rates_per_s: ArrayLike,
        stress_pa: ArrayLike,
        *,
        strain_scale: float = 1.0,
    ):
        """Match the HB fits of a model flow curve and a measured one (see module)."""
        m = fit_herschel_bulkley(model_rates, model_stress)
        d = fit_herschel_bulkley(rates_per_s, stress_pa)
        tau0 = strain_scale * m.rate_scale / d.rate_scale
        return cls(
            tau0=tau0, stress_scale=d.sigma_y / m.sigma_y, strain_scale=strain_scale
        )

    # conversions (vectorised); the one place where units are converted
    def factor(self, dim: str | None) -> float:
        """The SI value of one model unit of dimension `dim` (see
        :data:`epply_pde.quantities.DIMENSIONS`; ``None`` is a plain number)."""
        s, t, g = self.stress_scale, self.tau0, self.strain_scale
        factors = {
            None: 1.0,
            "time": t,
            "rate": g / t,
            "stress": s,
            "modulus": s / g,
            "strain": g,
            "frequency": 1.0 / t,
            "viscosity": s * t / g,
        }
        try:
            return factors[dim]
        except KeyError:
            msg = f"no model unit for dimension {dim!r}; use one of {list(factors)}"
            raise ValueError(msg) from None

    def to_model(self, value: ArrayLike, dim: str | None):
        """An SI value (s, 1/s, Pa, strain, rad/s, Pa s) in model units."""
        return np.asarray(value, float) / self.factor(dim)

    def to_si(self, value: ArrayLike, dim: str | None):
        """A model value in SI units."""
        return np.asarray(value, float) * self.factor(dim)

    def time_s(self, t_model: ArrayLike):
        """Model times in seconds (times tau0)."""
        return self.to_si(t_model, "time")

    def time_model(self, t_s: ArrayLike):
        """Times [s] in model units (over tau0)."""
        return self.to_model(t_s, "time")

    def stress_pa(self, s_model: ArrayLike):
        """Model stresses in Pa (times stress_scale)."""
        return self.to_si(s_model, "stress")

    def stress_model(self, s_pa: ArrayLike):
        """Stresses [Pa] in model units (over stress_scale)."""
        return self.to_model(s_pa, "stress")

    def strain(self, g_model: ArrayLike):
        """Model strains as strains (times strain_scale)."""
        return self.to_si(g_model, "strain")

    def strain_model(self, g: ArrayLike):
        """Strains in model units (over strain_scale)."""
        return self.to_model(g, "strain")

    def rate_per_s(self, rate_model: ArrayLike):
        """Model rates in 1/s (times strain_scale/tau0)."""
        return self.to_si(rate_model, "rate")

    def rate_model(self, rate_per_s: ArrayLike):
        """Rates [1/s] in model units (over strain_scale/tau0)."""
        return self.to_model(rate_per_s, "rate")

    def viscosity_pa_s(self, eta_model: ArrayLike):
        """Model viscosity (stress * time / strain) in Pa s."""
        return self.to_si(eta_model, "viscosity")

    def model_units(self, obj: object):
        """A copy of a step or protocol dataclass whose quantity fields (declared in
        its ``quantities``) are given in SI, with those fields in model units: e.g.
        ``scaling.model_units(ResidualStressProbe(0.44, 22, 0.01, 1e4))`` for a
        probe at 0.44 1/s, 22 s of training, a 1 % step and 1e4 s of reading."""
        return _convert(obj, self.to_model)

    def si_units(self, obj: object):
        """The inverse of :meth:`model_units`."""
        return _convert(obj, self.to_si)


def _convert(obj, fn):
    """A copy of a step or protocol dataclass with its quantity fields, and the
    times of every Record it holds, converted by `fn(value, dimension)`."""
    changes = {}
    for name, dim in type(obj).quantities.items():
        value = getattr(obj, name)
        if value is not None and dim is not None:
            changes[name] = float(fn(value, dim))
    for field in dataclasses.fields(obj):
        record = getattr(obj, field.name)
        if not (hasattr(record, "times") and hasattr(record, "first")):
            continue  # not a Record
        rec = {}
        if record.first is not None:
            rec["first"] = float(fn(record.first, "time"))
        if record.times is not None:
            rec["times"] = tuple(fn(np.asarray(record.times), "time").tolist())
        if rec:
            changes[field.name] = dataclasses.replace(record, **rec)
    return dataclasses.replace(obj, **changes)
