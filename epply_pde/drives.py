"""What the rheometer imposes during one stretch of time: a rate, an oscillation or a
stress.

Rate-controlled drives are explicit: the shear rate is a known function of time and
so is the strain it accumulates. The stress-controlled drives (a hold, a ramp, an
oscillation of the stress) are implicit: the rate follows from making the stress
follow its target (see :func:`control_law` and :func:`stress_target`).
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from .wells import check_parameter, finite

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

# drive kinds understood by the compiled kernels
KIND_RATE, KIND_OSCILLATION, KIND_STRESS = 0, 1, 2


@dataclasses.dataclass(frozen=True)
class ShearRate:
    """A constant shear rate (either sign; 0 is rest)."""

    rate: float = 0.0

    kind = KIND_RATE
    stress_controlled = False

    def __post_init__(self):
        object.__setattr__(self, "rate", finite("rate", self.rate))

    @property
    def params(self) -> np.ndarray:
        """The compiled loops' drive parameters [rate, 0, 0]."""
        return np.array([self.rate, 0.0, 0.0])

    def shear_rate(self, t: float) -> float:
        """The constant rate."""
        return self.rate

    def strain(self, t0: float, t1: float) -> float:
        """The strain accumulated from `t0` to `t1`."""
        return self.rate * (t1 - t0)

    @property
    def linear(self) -> bool:
        """bool: the strain grows linearly in time (exact path integrals apply)."""
        return True


@dataclasses.dataclass(frozen=True)
class Oscillation:
    """A strain-controlled oscillation :math:`\\gamma(t) = \\gamma_0\\sin(\\omega
    (t - t_0) + \\phi)`, rate :math:`\\gamma_0\\omega\\cos(\\ldots)`.

    Args:
        amplitude: the strain amplitude :math:`\\gamma_0 \\ge 0`
        omega: the angular frequency :math:`\\omega > 0` (per model time)
        phase: the phase :math:`\\phi` in radians
        t0: the time origin of the oscillation
    """

    amplitude: float
    omega: float
    phase: float = 0.0
    t0: float = 0.0

    kind = KIND_OSCILLATION
    stress_controlled = False
    linear = False

    def __post_init__(self):
        a = check_parameter("amplitude", self.amplitude)
        object.__setattr__(self, "amplitude", a)
        w = check_parameter("omega", self.omega, strict=True)
        object.__setattr__(self, "omega", w)
        for name in ("phase", "t0"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    @property
    def params(self) -> np.ndarray:
        """The compiled loops' drive parameters [amplitude, omega, phase - omega t0]."""
        return np.array([self.amplitude, self.omega, self.phase - self.omega * self.t0])

    def shear_rate(self, t: float) -> float:
        """The shear rate gamma_0 omega cos(omega (t - t0) + phase) at `t`."""
        return (
            self.amplitude
            * self.omega
            * math.cos(self.omega * (t - self.t0) + self.phase)
        )

    def strain(self, t0: float, t1: float) -> float:
        """The strain accumulated from `t0` to `t1` (difference of sines, stable)."""
        w = self.omega
        mid = 0.5 * w * (t0 + t1) - w * self.t0 + self.phase
        return 2.0 * self.amplitude * math.cos(mid) * math.sin(0.5 * w * (t1 - t0))


class _StressDrive:
    """What the stress-controlled drives share: a target stress
    :math:`\\sigma_T(t) = c_0 + c_1 t + a\\sin(\\omega t + \\phi)` in absolute time,
    carried as ``params = [c0, c1, a, omega, phi]`` (see :func:`stress_target`)."""

    kind = KIND_STRESS
    stress_controlled = True
    linear = False

    @property
    def params(self) -> np.ndarray:
        """[c0, c1, a, omega, phi] of the target stress (each drive gives them)."""
        raise NotImplementedError  # pragma: no cover - every drive overrides

    def target(self, t: float) -> tuple[float, float]:
        """The target stress at `t` and its rate of change (model units)."""
        s, ds = stress_target(self.params, float(t))
        return float(s), float(ds)


@dataclasses.dataclass(frozen=True)
class HoldStress(_StressDrive):
    """Hold the stress at `stress`: creep, and at 0 the paper's *training*."""

    stress: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "stress", finite("stress", self.stress))

    @property
    def params(self) -> np.ndarray:
        """The compiled loops' stress parameters [stress, 0, 0, 0, 0]."""
        return np.array([self.stress, 0.0, 0.0, 0.0, 0.0])


@dataclasses.dataclass(frozen=True)
class StressRamp(_StressDrive):
    """A stress rising linearly in time, :math:`\\sigma(t) = \\sigma_0 +
    \\dot\\sigma\\,(t - t_0)` (a stress sweep; either sign).

    Args:
        rate: :math:`\\dot\\sigma`, the stress per model time
        stress0: the stress at `t0`
        t0: the time origin of the ramp
    """

    rate: float
    stress0: float = 0.0
    t0: float = 0.0

    def __post_init__(self):
        for name in ("rate", "stress0", "t0"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    @property
    def params(self) -> np.ndarray:
        """The compiled loops' stress parameters [c0, rate, 0, 0, 0]."""
        c0 = self.stress0 - self.rate * self.t0
        return np.array([c0, self.rate, 0.0, 0.0, 0.0])


@dataclasses.dataclass(frozen=True)
class StressOscillation(_StressDrive):
    """A stress-controlled oscillation :math:`\\sigma(t) = \\sigma_m +
    \\sigma_0\\sin(\\omega(t - t_0) + \\phi)` (stress-controlled SAOS/LAOS).

    Args:
        amplitude: the stress amplitude :math:`\\sigma_0 \\ge 0`
        omega: the angular frequency :math:`\\omega > 0` (per model time)
        phase: the phase :math:`\\phi` in radians
        t0: the time origin of the oscillation
        mean: the mean stress :math:`\\sigma_m`
    """

    amplitude: float
    omega: float
    phase: float = 0.0
    t0: float = 0.0
    mean: float = 0.0

    def __post_init__(self):
        a = check_parameter("amplitude", self.amplitude)
        object.__setattr__(self, "amplitude", a)
        w = check_parameter("omega", self.omega, strict=True)
        object.__setattr__(self, "omega", w)
        for name in ("phase", "t0", "mean"):
            object.__setattr__(self, name, finite(name, getattr(self, name)))

    @property
    def params(self) -> np.ndarray:
        """The compiled loops' stress parameters [mean, 0, amplitude, omega, phase]."""
        ph = self.phase - self.omega * self.t0
        return np.array([self.mean, 0.0, self.amplitude, self.omega, ph])


@nb.njit(cache=True)
def stress_target(dp: np.ndarray, t: float):  # pragma: no cover - compiled
    """The target stress of a stress drive's `dp` (``[c0, c1, a, omega, phi]``) at
    time `t`, and its rate: :math:`c_0 + c_1 t + a\\sin(\\omega t + \\phi)`. The one
    implementation: the py-pde right-hand side, the engine and the drives call it."""
    if dp.shape[0] < 5:
        return dp[0], 0.0
    arg = dp[3] * t + dp[4]
    return (
        dp[0] + dp[1] * t + dp[2] * math.sin(arg),
        dp[1] + dp[2] * dp[3] * math.cos(arg),
    )


def as_drive(drive: float | ShearRate | Oscillation | _StressDrive):
    """Return `drive` as a drive object; a number is a constant shear rate."""
    if isinstance(drive, ShearRate | Oscillation | _StressDrive):
        return drive
    if isinstance(drive, int | float | np.floating | np.integer):
        return ShearRate(float(drive))
    msg = (
        f"drive {drive!r} is not understood; give a shear rate (number), "
        "ShearRate(...), Oscillation(...), HoldStress(...), StressRamp(...) or "
        "StressOscillation(...)"
    )
    raise TypeError(msg)


@nb.njit(cache=True)
def control_law(
    P: np.ndarray, r: np.ndarray, q: np.ndarray, x0: float, dl: float
):  # pragma: no cover - compiled
    """The yield rate Y and the stress-holding shear rate of P on nodes x0 + i dl.

    Multiplying eq. 1 [Owens 2025] by :math:`\\ell` and integrating gives
    :math:`\\dot\\sigma/G = \\dot\\gamma\\int P - \\int \\ell rP + Y\\int\\ell P_0`, so
    the stress is stationary for
    :math:`\\dot\\gamma = (\\int\\ell rP - Y\\int\\ell P_0)/\\int P`. With `q` (P0)
    normalised on the nodes this is exact for the discrete system too. The one
    implementation of the law: the engine's loops (numpy and compiled), the
    protocols, the py-pde PDE and the observables all call it.

    Args:
        P, r, q: the distribution, the rates and the normalised P0 on the nodes
        x0, dl: the position of node 0 and the node spacing

    Returns:
        (Y, shear rate)
    """
    n = P.shape[0]
    y = 0.0
    mass = 0.0
    for i in range(n):
        y += r[i] * P[i]
        mass += P[i]
    Y = y * dl
    num = 0.0
    for i in range(n):
        num += (x0 + i * dl) * (r[i] * P[i] - Y * q[i])
    return Y, num / mass


def hold_rate(
    x: np.ndarray, P: ArrayLike, r: ArrayLike, p0: ArrayLike, dl: float
) -> float:
    """The shear rate that holds the stress of P on the uniform nodes `x`
    (see :func:`control_law`)."""
    P, r, p0 = (np.ascontiguousarray(a, dtype=float) for a in (P, r, p0))
    return float(control_law(P, r, p0, float(x[0]), float(dl))[1])
