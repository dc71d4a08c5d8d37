r"""The rheometer gap: its layers, the stress profile and the local rates.

The gap is split into N layers of equal width at positions :math:`y \in [0, 1]`
(layer centres :math:`y_j = (j + 1/2)/N`), measured from the moving wall of a
planar gap or from the inner (rotating) cylinder of a Couette cell. Each layer
carries its own :math:`P_j(\ell, t)` and shears at its own local rate
:math:`\dot\gamma_j(t)`.

**The stress profile.** Without inertia the momentum balance fixes the stress:
uniform in a planar gap, :math:`\sigma(r) = \sigma_i (R_i/r)^2` in a Couette cell
(:math:`r` from :math:`R_i` to :math:`R_o = \kappa R_i`,
:math:`r/R_i = \rho(y) = 1 + (\kappa - 1)y`). With the weight
:math:`w_j = \rho_j^{-2}` (1 in a planar gap), :math:`\sigma_j = w_j \sigma_i`.

**The wall's rate.** In a planar gap the wall rate is the mean local rate. In a
Couette cell it is the *apparent rate* :math:`\dot\Gamma = \Omega R_i/(R_o -
R_i)` (Omega: the inner cylinder's angular velocity, the outer one fixed): from
:math:`\dot\gamma = -r\,d\omega/dr`,
:math:`\Omega = \int_{R_i}^{R_o}\dot\gamma\,dr/r`, so
:math:`\dot\Gamma = \int_0^1 \dot\gamma(y)\,dy/\rho(y)`. Both are
:math:`\dot\Gamma = \sum_j a_j \dot\gamma_j` with :math:`a_j` the integral of
:math:`1/\rho` over layer j (:math:`1/N` in a planar gap). The wall strain is
:math:`\sum_j a_j\gamma_j` (:math:`\theta R_i/(R_o - R_i)` in a Couette cell, the
inner cylinder turned by :math:`\theta`).

**The local rates, in closed form** (:func:`local_rates`, the one copy). With
:math:`\sigma_j = G\int\ell P_j`, :math:`\int P_j = 1` and :math:`\int\ell P_0 =
0`, each layer obeys

.. math::
    \dot\sigma_j/G = \dot\gamma_j - h_j, \qquad
    h_j = \int \ell\, r_j P_j\,d\ell - Y_j\int\ell P_0\,d\ell,

where :math:`h_j` is the rate that would hold layer j's stress (the exact
control law of the engine, :func:`epply_pde.drives.control_law`, exact for the
discrete system too). The profile :math:`\sigma_j = w_j\sigma_i` then gives
:math:`\dot\gamma_j - h_j = w_j \dot\sigma_i/G`, and the wall's rate
:math:`\sum_j a_j\dot\gamma_j = \dot\Gamma` closes it:

.. math::
    \dot\gamma_j = c_j\dot\Gamma + h_j - c_j\sum_k a_k h_k, \qquad
    c_j = \frac{w_j}{\sum_k a_k w_k}
    \qquad\text{(rate or oscillation imposed)},

the layer's own plastic rate, plus the mean rate, minus the mean plastic rate
(planar: :math:`c_j = 1`); under an imposed stress :math:`\dot\sigma_i = 0` and
:math:`\dot\gamma_j = h_j`.
"""

from __future__ import annotations

import dataclasses
import math

import numba as nb
import numpy as np

from ..wells import check_parameter

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Mapping
    from typing import Any

    from numpy.typing import ArrayLike

GEOMETRIES = ("planar", "couette")
NO_FLUX = "no-flux"
RADIUS_RATIO_MAX = 100.0  # kappa: beyond it a Couette cell is no rheometer gap
CELLS_MAX = 4096
TABLE_KEYS = ("cells", "geometry", "radius_ratio", "cooperativity", "walls",
              "perturbation", "seed")  # fmt: skip
"""The keys of a scene's ``[geometry]`` table: the fields of :class:`Gap`."""


def _wall(value, which: str):
    """A wall condition: "no-flux", or a wall fluidity ratio m >= 0 (a number)."""
    if isinstance(value, str):
        if value.replace("_", "-").lower() == NO_FLUX:
            return NO_FLUX
        msg = (
            f"walls: the {which} wall {value!r} is not understood; give 'no-flux' "
            "or a wall fluidity ratio (a number >= 0)"
        )
        raise ValueError(msg)
    if isinstance(value, bool):
        msg = f"walls: the {which} wall {value!r} must be 'no-flux' or a number >= 0"
        raise ValueError(msg)
    return check_parameter(f"the {which} wall's fluidity ratio", value)


@dataclasses.dataclass(frozen=True)
class Gap:
    """A rheometer gap of `cells` layers, each with its own P(l, t).

    Args:
        cells: the number of layers N (>= 2)
        geometry: ``"planar"`` (uniform stress) or ``"couette"`` (stress falling
            as 1/r^2 from the inner cylinder)
        radius_ratio: kappa = R_o/R_i > 1 of a Couette cell (required there,
            not used for a planar gap)
        cooperativity: the cooperativity length xi >= 0, in units of the gap
            width (0: the layers couple only through the stress); see
            :mod:`epply_pde.gap.cooperativity`
        walls: the conditions at the moving (inner) and the fixed (outer) wall
            for the cooperativity: ``"no-flux"`` (the default) or a wall
            fluidity ratio m >= 0 (the wall's activity is m times the bare
            activity of the layer next to it; in steady planar flow the fluidity
            at the wall is m times the bulk's)
        perturbation: the relative size delta >= 0 of a seeded perturbation of
            the initial state: layer j's P is dilated about its mean by
            1 + delta * e_j, e_j standard normal (mass and stress kept exactly)
        seed: the seed of the perturbation's random numbers

    The wall rate of a Couette run is the apparent rate Omega R_i/(R_o - R_i)
    (see :mod:`epply_pde.gap.geometry`), and its stress the inner wall's.
    """

    cells: int = 64
    geometry: str = "planar"
    radius_ratio: float | None = None
    cooperativity: float = 0.0
    walls: tuple = (NO_FLUX, NO_FLUX)
    perturbation: float = 0.0
    seed: int | None = 0

    def __post_init__(self):
        n = self.cells
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
            msg = f"cells={n!r}: a gap needs a whole number of at least 2 layers"
            raise ValueError(msg)
        if n > CELLS_MAX:
            msg = f"cells={n}: at most {CELLS_MAX} layers; use fewer"
            raise ValueError(msg)
        object.__setattr__(self, "cells", int(n))
        if self.geometry not in GEOMETRIES:
            msg = f"geometry={self.geometry!r}: use one of {', '.join(GEOMETRIES)}"
            raise ValueError(msg)
        self._check_radius_ratio()
        xi = check_parameter("cooperativity", self.cooperativity)
        object.__setattr__(self, "cooperativity", xi)
        walls = self.walls
        if isinstance(walls, str | int | float) or len(walls) != 2:
            msg = f"walls={walls!r}: give two conditions, (moving or inner, fixed)"
            raise ValueError(msg)
        walls = (_wall(walls[0], "moving"), _wall(walls[1], "fixed"))
        object.__setattr__(self, "walls", walls)
        why = "a small perturbation, to see an instability grow from it"
        d = check_parameter("perturbation", self.perturbation, maximum=0.2, why=why)
        object.__setattr__(self, "perturbation", d)
        if self.seed is not None and (
            isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer)
        ):
            msg = f"seed={self.seed!r} must be a whole number or None"
            raise ValueError(msg)

    def _check_radius_ratio(self) -> None:
        k = self.radius_ratio
        if self.geometry == "planar":
            if k is not None and k != 1:
                msg = (
                    f"radius_ratio={k!r} is for a Couette cell; give "
                    "geometry='couette' or leave it out"
                )
                raise ValueError(msg)
            return
        if k is None:
            msg = "a Couette gap needs radius_ratio=R_o/R_i > 1, e.g. 1.1"
            raise ValueError(msg)
        k = check_parameter("radius_ratio", k, maximum=RADIUS_RATIO_MAX,
                            why="a rheometer gap")  # fmt: skip
        if not k > 1:
            msg = f"radius_ratio={k:g} must be > 1 (R_o/R_i of a Couette cell)"
            raise ValueError(msg)
        object.__setattr__(self, "radius_ratio", k)

    @property
    def kappa(self) -> float:
        """float: R_o/R_i (1 for a planar gap)."""
        return 1.0 if self.radius_ratio is None else float(self.radius_ratio)

    @property
    def edges(self) -> np.ndarray:
        """The layer edges, 0..1 (N + 1 values)."""
        return np.linspace(0.0, 1.0, self.cells + 1)

    @property
    def positions(self) -> np.ndarray:
        """The layer centres y_j = (j + 1/2)/N, 0..1 from the moving or inner wall."""
        return (np.arange(self.cells) + 0.5) / self.cells

    def radius(self, y: ArrayLike) -> np.ndarray:
        """r/R_i = 1 + (kappa - 1) y (1 in a planar gap)."""
        return 1.0 + (self.kappa - 1.0) * np.asarray(y, float)

    @property
    def stress_weights(self) -> np.ndarray:
        """w_j = sigma_j/sigma_i = (R_i/r_j)^2 at the layer centres (1: planar)."""
        return 1.0 / self.radius(self.positions) ** 2

    @property
    def rate_weights(self) -> np.ndarray:
        """a_j: the wall rate is sum_j a_j gdot_j (1/N planar; the integral of
        R_i/r over layer j for Couette, see the module docstring)."""
        return self._integral_of_inverse_radius(self.edges[:-1], self.edges[1:])

    def _integral_of_inverse_radius(self, lo, hi) -> np.ndarray:
        """int_lo^hi dy / rho(y)."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        if self.geometry == "planar":
            return hi - lo
        k1 = self.kappa - 1.0
        return np.log(self.radius(hi) / self.radius(lo)) / k1

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(a, c, b) of the closed form (:func:`local_rates`): the rate weights,
        c_j = w_j / sum a w and b_j = c_j sum(a) - 1 (both exact for a planar
        gap: c = 1, b = 0, so a homogeneous state keeps equal rates exactly)."""
        a = self.rate_weights
        if self.geometry == "planar":
            n = self.cells
            return a, np.ones(n), np.zeros(n)
        w = self.stress_weights
        c = w / float((a * w).sum())
        return a, c, c * float(a.sum()) - 1.0

    def velocity(self, rates: np.ndarray) -> np.ndarray:
        """The velocity at the layer centres, normalised by the moving wall's.

        `rates`: local rates, (..., N). Planar: v(y)/V = int_y^1 gdot / int_0^1
        gdot; Couette: v = r omega(r), omega(y) R_i/(R_o - R_i) = int_y^1 gdot
        dy/rho, normalised by the inner wall's speed. NaN where the wall is at
        rest."""
        rates = np.asarray(rates, float)
        y = self.positions
        full = self.rate_weights
        half = self._integral_of_inverse_radius(y, self.edges[1:])
        # int_y_j^1: the upper half of layer j and every layer beyond it
        beyond = np.cumsum((rates * full)[..., ::-1], axis=-1)[..., ::-1]
        upper = beyond - rates * full + rates * half
        wall = (rates * full).sum(axis=-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(wall != 0, self.radius(y) * upper / wall, np.nan)

    @classmethod
    def from_table(cls, table: Mapping[str, Any]) -> Gap:
        """A gap from a scene's ``[geometry]`` table (the keys of
        :data:`TABLE_KEYS`; ``walls`` a list of two)."""
        unknown = [k for k in table if k not in TABLE_KEYS]
        if unknown:
            known = ", ".join(TABLE_KEYS)
            msg = f"unknown key {unknown[0]!r}; the known keys are {known}"
            raise ValueError(msg)
        kw = dict(table)
        if "walls" in kw and isinstance(kw["walls"], list):
            kw["walls"] = tuple(kw["walls"])
        return cls(**kw)

    def to_table(self) -> dict:
        """The ``[geometry]`` table of this gap (for scene files)."""
        out = {"cells": self.cells, "geometry": self.geometry}
        if self.geometry == "couette":
            out["radius_ratio"] = self.kappa
        out.update(cooperativity=self.cooperativity, walls=list(self.walls),
                   perturbation=self.perturbation)  # fmt: skip
        if self.seed is not None:
            out["seed"] = int(self.seed)
        return out

    def describe(self) -> str:
        """str: a one-line description."""
        shape = (
            "planar"
            if self.geometry == "planar"
            else f"Couette, R_o/R_i = {self.kappa:g}"
        )
        extra = f", xi = {self.cooperativity:g}" if self.cooperativity else ""
        if self.perturbation:
            extra += f", perturbation {self.perturbation:g} (seed {self.seed})"
        return f"gap of {self.cells} layers, {shape}{extra}"


@nb.njit(cache=True)
def local_rates(
    h: np.ndarray,
    a: np.ndarray,
    c: np.ndarray,
    b: np.ndarray,
    wall_rate: float,
    stress_held: bool,
    out: np.ndarray,
):  # pragma: no cover
    """The local rates of the layers in closed form (the one copy).

    gdot_j = c_j wall_rate + h_j - c_j sum_k a_k h_k with a rate imposed, and
    gdot_j = h_j with the stress imposed (see the module docstring). Written
    about h_0, with b_j = c_j sum(a) - 1, so that equal h_j give exactly
    gdot_j = c_j wall_rate (b = 0 and c = 1 in a planar gap).

    Args:
        h: (N,) the layers' stress-holding rates (control law)
        a, c, b: (N,) the arrays of :meth:`Gap.arrays`
        wall_rate: the imposed wall rate (apparent rate for Couette)
        stress_held: True under an imposed stress
        out: (N,) receives the local rates
    """
    n = h.shape[0]
    if stress_held:
        for j in range(n):
            out[j] = h[j]
        return
    h0 = h[0]
    mean = 0.0
    for k in range(n):
        mean += a[k] * (h[k] - h0)
    for j in range(n):
        out[j] = c[j] * wall_rate + (h[j] - h0) - c[j] * mean - b[j] * h0


def dilation(P: np.ndarray, x: np.ndarray, dl: float, factor: float) -> np.ndarray:
    """P (on nodes x, spacing dl) dilated about its mean by `factor`, mass kept.

    P_s(l) = P(m + (l - m)/s)/s (linear interpolation). The mean moves by
    O(dl^2): the caller shifts the nodes to restore it exactly."""
    mass = P.sum() * dl
    m = float((x * P).sum() * dl / mass)
    out = np.interp(m + (x - m) / factor, x, P, left=0.0, right=0.0) / factor
    return out * (mass / (out.sum() * dl))


def perturbation_factors(gap: Gap) -> np.ndarray:
    """The seeded dilation factors 1 + delta e_j of the layers (e_j standard
    normal, clipped at 3 so that every factor stays positive)."""
    if not gap.perturbation:
        return np.ones(gap.cells)
    e = np.random.default_rng(gap.seed).standard_normal(gap.cells)
    return 1.0 + gap.perturbation * np.clip(e, -3.0, 3.0)


def dct_amplitudes(values: np.ndarray) -> np.ndarray:
    """The amplitudes A_m of values_j = sum_m A_m cos(m pi y_j) on the layer
    centres (DCT-II; the eigenmodes of the layers' Laplacian with no-flux walls).

    `values`: (..., N); returns (..., N), A_0 the mean."""
    values = np.asarray(values, float)
    n = values.shape[-1]
    y = (np.arange(n) + 0.5) / n
    basis = np.cos(math.pi * np.outer(np.arange(n), y))  # (m, j)
    amp = 2.0 * values @ basis.T / n
    amp[..., 0] *= 0.5
    return amp


__all__ = [
    "GEOMETRIES",
    "NO_FLUX",
    "Gap",
    "dct_amplitudes",
    "dilation",
    "local_rates",
    "perturbation_factors",
]
