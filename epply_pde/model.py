"""The EP-PLY material: a well, the yield strain, the post-hop width and the modulus.

:class:`EPPLY` is a frozen dataclass; every other part of the package takes one.
Variants come from :meth:`EPPLY.replace`. The equation it parametrises is
[Owens 2025, eq. 1]

.. math::
    \\partial_t P + \\dot\\gamma\\,\\partial_\\ell P = -r(\\ell)P + P_0(\\ell)Y(t),
    \\qquad Y = \\int r P\\,d\\ell, \\qquad \\sigma = G\\int \\ell P\\,d\\ell,

with :math:`r(\\ell) = r_{\\rm well}(\\ell/\\ell_y)` and the normalised post-hop
Gaussian :math:`P_0(\\ell) = e^{-\\ell^2/2\\ell_0^2}/(\\ell_0\\sqrt{2\\pi})`. The paper
prints :math:`\\exp(+\\ldots)`, which is not normalisable: a typo.

Mechanical noise (the Hebraud-Lequeux family [Hebraud & Lequeux 1998]) adds
:math:`\\alpha Y(t)\\,\\partial_\\ell^2 P` to the right-hand side; for the top hat
with :math:`\\tau = 1` this is HL's :math:`D = \\alpha\\Gamma`. ``l0 = 0`` is rebirth
exactly at :math:`\\ell = 0` (a delta), as in HL. The steady states, the engine
and every protocol support both; the survivor-sum responses of the rest state do
not and refuse them through :meth:`EPPLY.check_supported`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .wells import Well, check_parameter, get_well

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

SQRT2PI = math.sqrt(2.0 * math.pi)
# the ranges the package computes correctly, and tests (tests/test_ranges.py)
L0_MAX = 100.0  # l0 / l_y
SCALE = (1e-6, 1e6)  # l_y and the modulus: model units are near 1
ALPHA_MAX = 2.0  # alpha / l_y^2


@dataclasses.dataclass(frozen=True)
class EPPLY:
    """Parameters of the EP-PLY model in model units.

    Model units: strains in units of the strain scale (``l_y = 1`` by default),
    times in the model time unit (rates of the well are per model time), stresses in
    units of the modulus times the strain scale.

    Args:
        well: a :class:`~epply_pde.wells.Well` or the name of a registered well (its
            default parameters are used; see :meth:`from_params`)
        l0: the post-hop width :math:`\\ell_0 \\ge 0` (same units as ``l_y``); 0 is
            rebirth exactly at 0 (a delta)
        l_y: the yield strain :math:`\\ell_y > 0`
        modulus: the elastic modulus :math:`G > 0`
        alpha: the mechanical-noise coupling :math:`\\alpha \\ge 0` (units of
            ``l_y**2``): the diffusivity of l is :math:`\\alpha Y(t)`
    """

    well: Well
    l0: float
    l_y: float = 1.0
    modulus: float = 1.0
    alpha: float = 0.0

    if TYPE_CHECKING:  # the constructor takes a well's name too (resolved below)

        def __init__(
            self,
            well: Well | str,
            l0: float,
            l_y: float = 1.0,
            modulus: float = 1.0,
            alpha: float = 0.0,
        ) -> None: ...

    def __post_init__(self) -> None:
        object.__setattr__(self, "well", get_well(self.well))
        lo, hi = SCALE
        units = "model units are near 1: use l_y = modulus = 1 and give Scaling"
        ly = check_parameter("l_y", self.l_y, minimum=lo, maximum=hi, why=units)
        object.__setattr__(self, "l_y", ly)
        far = f"{L0_MAX:g} l_y: P0 far outside the well"
        l0 = check_parameter("l0", self.l0, maximum=L0_MAX * ly, why=far)
        object.__setattr__(self, "l0", l0)
        g = check_parameter("modulus", self.modulus, minimum=lo, maximum=hi, why=units)
        object.__setattr__(self, "modulus", g)
        tested = f"{ALPHA_MAX:g} l_y^2, the range tested"
        a = check_parameter("alpha", self.alpha, maximum=ALPHA_MAX * ly**2, why=tested)
        object.__setattr__(self, "alpha", a)

    @classmethod
    def from_params(
        cls,
        well: str | Well = "power_law",
        *,
        l0: float,
        l_y: float = 1.0,
        modulus: float = 1.0,
        alpha: float = 0.0,
        **well_params,
    ) -> EPPLY:
        """Create a model from flat parameters, e.g. ``from_params("power_law",
        nu=2, eps=0.007, l0=0.8)``. Well parameters are checked against the well."""
        well = get_well(well, **well_params)
        return cls(well, l0=l0, l_y=l_y, modulus=modulus, alpha=alpha)

    def __repr__(self) -> str:
        # the dataclass repr, with alpha only when it is not zero (as before it was)
        noise = f", alpha={self.alpha!r}" if self.alpha else ""
        return (
            f"EPPLY(well={self.well!r}, l0={self.l0!r}, l_y={self.l_y!r}, "
            f"modulus={self.modulus!r}{noise})"
        )

    # -- parameters -----------------------------------------------------------------
    @property
    def parameters(self) -> dict[str, float | str]:
        """dict: flat parameters: the well name, its parameters, l0, l_y, modulus,
        and alpha when it is not zero (so that alpha = 0 keeps every hash)."""
        out: dict[str, float | str] = {"well": self.well.name}
        for f in dataclasses.fields(self.well):
            out[f.name] = float(getattr(self.well, f.name))
        out.update(l0=self.l0, l_y=self.l_y, modulus=self.modulus)
        if self.alpha:
            out["alpha"] = self.alpha
        return out

    def replace(self, **changes) -> EPPLY:
        """Return a copy with flat parameters changed (well ones included)."""
        names = ("l0", "l_y", "modulus", "alpha", "well")
        own = {k: changes.pop(k) for k in names if k in changes}
        well = own.pop("well", self.well)
        well = get_well(well) if not isinstance(well, Well) else well
        if changes:
            well = well.replace(**changes)
        return dataclasses.replace(self, well=well, **own)

    @property
    def eps(self) -> float:
        """float: the background fluidity (rate inside the well)."""
        return self.well.floor

    def describe(self) -> str:
        """str: a one-line description (alpha only when it is not zero)."""
        noise = f", alpha={self.alpha:g}" if self.alpha else ""
        return (
            f"EPPLY({self.well.describe()}, l0={self.l0:g}, l_y={self.l_y:g}, "
            f"G={self.modulus:g}{noise})"
        )

    def check_supported(self, what: str, *, delta: bool = True) -> None:
        """Refuse mechanical noise (and delta rebirth) in a path that lacks them.

        Call it at the entry of every computation that handles only ``alpha = 0``
        (and ``l0 > 0``): the survivor-sum responses, which assume that elements
        only decay between rebirths, and the zero-shear identities. The steady
        states, the engine and every protocol handle both.

        Args:
            what: the refusing computation, named in the message
            delta: also refuse ``l0 = 0``

        Raises:
            NotImplementedError: if ``alpha > 0`` (or ``l0 = 0`` with `delta`)
        """
        bad = []
        if self.alpha > 0:
            bad.append(f"alpha={self.alpha:g} (mechanical noise)")
        if delta and self.l0 == 0:
            bad.append("l0=0 (rebirth exactly at 0)")
        if bad:
            msg = (
                f"{what} does not support {' and '.join(bad)} yet; the steady state "
                "(epply_pde.steady_state, flow_curve) and time stepping "
                "(Protocol.run: e.g. a Relax step for a response) do. Use alpha=0 "
                f"and l0>0 for {what}"
            )
            raise NotImplementedError(msg)

    # -- the functions of the equation ------------------------------------------------
    def rate(self, l: ArrayLike):
        """Return the yield rate r(l), vectorised (the well's numpy method; the
        compiled loops use its kernel, the same formula)."""
        return self.well.rate(np.asarray(l, float) / self.l_y)

    def rate_integral(self, a: ArrayLike, b: ArrayLike):
        """Return the integral of r from `a` to `b` (vectorised, cancellation-free;
        the well's numpy method)."""
        ly = self.l_y
        a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
        return ly * self.well.integral(a / ly, b / ly)

    def rate_derivative(self, l: ArrayLike):
        """Return dr/dl, vectorised."""
        return self.well.derivative(np.asarray(l, float) / self.l_y) / self.l_y

    def post_hop(self, l: ArrayLike):
        """Return the continuous, normalised post-hop density P0(l).

        Raises:
            ValueError: for ``l0 = 0``, where P0 is a delta at 0 and has no values
        """
        self._check_density("post_hop")
        l = np.asarray(l, float)
        return np.exp(-0.5 * (l / self.l0) ** 2) / (self.l0 * SQRT2PI)

    def check_rates(self, l: ArrayLike | None = None, where: str = "") -> None:
        """Check the well's rate where the package is about to use it.

        A plugin well whose rate is nan, infinite, negative, or zero beyond the
        yield strain would give nan results, a grid sized for an endless tail, or a
        run that does not end; this finds it first. Built-in wells are correct by
        construction (and tested), so they are not evaluated again.

        Args:
            l: the local strains to check (a grid's cells); None: a probe of the
                well from 0 to 100 l_y, on both sides (what sizes a grid)
            where: what the check is for, for the message (e.g. "on the grid")

        Raises:
            ValueError: naming the well, the strain and the value found, and the fix
        """
        if self.well.kernel_id is not None:
            return
        if l is None:
            ly = self.l_y
            out = ly * (1.0 + np.geomspace(1e-6, 1e2, 49))
            l = np.concatenate([np.linspace(-ly, ly, 41), out, -out])
        l = np.asarray(l, float).ravel()
        name = self.well.name
        at = f" {where}" if where else ""
        with np.errstate(all="ignore"):
            r = np.asarray(self.rate(l), float)
        if r.shape != l.shape:
            msg = (
                f"well {name!r}: rate() returned shape {r.shape} for {l.shape} "
                "strains; it must return one rate per strain (vectorised)"
            )
            raise ValueError(msg)
        problems = (
            (~np.isfinite(r), "is not finite", "return finite rates"),
            (r < 0, "is negative", "a yield rate must be >= 0"),
            (
                (np.abs(l) > self.l_y) & (r <= 0),
                "is zero beyond the yield strain",
                "make r positive for |l| > l_y, or elements there never yield and "
                "P piles up without end",
            ),
        )
        for bad, what, fix in problems:
            if np.any(bad):
                i = int(np.argmax(bad))
                msg = (
                    f"well {name!r}: r(l={l[i]:.6g}) = {r[i]!r} {what}{at} "
                    f"(l_y = {self.l_y:g}); {fix}"
                )
                raise ValueError(msg)

    def rest_density(self, l: ArrayLike):
        """The unnormalised fully relaxed state: :math:`P \\propto P_0/r`, the
        stationary state at zero rate; for a zero rate inside the well (eps = 0)
        P0 truncated to the well, the limit of relaxation from any state born by
        P0. The one implementation: the rest state on a grid, the lattices and the
        exact rest-state response use it."""
        l = np.asarray(l, float)
        if self.l0 == 0 or self.alpha > 0:
            self._check_rest_density()
        p0 = self.post_hop(l)
        r = self.rate(l)
        if self.eps > 0:
            return p0 / r
        return np.where(r == 0, p0, 0.0)

    @property
    def critical_alpha(self) -> float:
        """alpha_c: above it the noise sustains itself at rest (eps = 0; 0 for
        eps > 0).

        :math:`\\int_{|s|<\\ell_y} P_0(s)(\\ell_y^2 - s^2)/2\\,ds`, in closed form for
        the Gaussian P0 (``l_y**2 / 2`` for ``l0 = 0``); derivation in
        :mod:`epply_pde.noise.rest`.
        """
        if self.eps > 0:
            return 0.0
        ly, l0 = self.l_y, self.l0
        if l0 == 0:
            return 0.5 * ly * ly
        z = ly / (l0 * math.sqrt(2.0))
        inside = math.erf(z)  # the mass of P0 in the well
        second = l0 * l0 * (inside - 2.0 * z / math.sqrt(math.pi) * math.exp(-z * z))
        return 0.5 * (ly * ly * inside - second)

    def _check_rest_density(self) -> None:
        """With noise the rest state is a density only for a glass (eps = 0 and
        alpha <= alpha_c: Y = 0 at rest, P0 truncated to the well, as at alpha =
        0); rebirth at 0 makes it a delta. Derivation: :mod:`epply_pde.noise.rest`."""
        where = "epply_pde.rest_state(model, grid) gives it on a grid"
        if self.l0 == 0:
            msg = f"rest_density: with l0=0 the rest state holds a delta at 0; {where}"
            raise ValueError(msg)
        if self.eps > 0 or self.alpha > self.critical_alpha:
            msg = (
                f"rest_density: with alpha={self.alpha:g} the noise sustains itself "
                "at rest (Y > 0), and the rest state solves alpha Y P'' - r P + P0 Y "
                f"= 0 self-consistently, not a closed form; {where}"
            )
            raise ValueError(msg)

    def post_hop_on(self, l: ArrayLike, dl: float):
        """Return P0 sampled at nodes `l` of spacing `dl`, normalised on the nodes.

        For ``l0 = 0`` (a delta at 0) the nodes are the uniform lattice ``l[0] + i
        dl``, and the unit mass is split between the two nodes around 0 by linear
        weights: exact in mass and first moment (and in the discrete Laplacian of
        the kink a delta source makes with noise).

        Raises:
            ValueError: for ``l0 = 0`` if 0 is not on the lattice
        """
        l = np.asarray(l, float)
        if self.l0 == 0:
            from .engine.kernels import delta_split

            out = np.empty(l.size)
            if l.size == 0 or not delta_split(float(l.flat[0]), float(dl), l.size, out):
                msg = "l0=0: the rebirth point l=0 lies outside the nodes"
                raise ValueError(msg)
            return out.reshape(l.shape)
        p = np.exp(-0.5 * (l / self.l0) ** 2)
        return p / (p.sum() * dl)

    def _check_density(self, name: str) -> None:
        if self.l0 == 0:
            msg = (
                f"{name}: l0=0 is rebirth exactly at l=0, a delta with no density "
                "values; give l0>0, or use steady_state()/flow_curve(), which "
                "treat the delta exactly"
            )
            raise ValueError(msg)
