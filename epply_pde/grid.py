"""Choose the l-domain and resolution a scene needs: model only what it requires.

The domain must hold P and P0 at all times of the scene with negligible mass at the
edges, and the grid must resolve l0, the well and, at low rates, the boundary layer
beyond l_y. Under steady shear at rate gdot the tail beyond l_y decays over the
strain delta at which the accumulated yielding int r dl / gdot reaches one e-fold;
for the power law delta = ((nu + 1) gdot)**(1/(nu + 1)), so the tail reaches
l_y (1 + (c (nu + 1) |gdot|)**(1/(nu + 1))) for c e-folds.

How far P reaches is followed step by step (:class:`Reach`): each protocol step
says how it moves the material (``Step.reach``), so a short or small-amplitude step
gets a grid for the strain it imposes, not one sized for steady flow at its rate.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pde import CartesianGrid

from .accuracy import Accuracy
from .accuracy import resolve as _accuracy
from .model import EPPLY

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from .engine import Lattice

TAIL_EFOLDS = 40.0  # P < e^-40 beyond the domain
P0_SIGMAS = 9.0  # P0 < 3e-18 P0(0) beyond this many l0
MARGIN_CELLS = 32  # empty cells beyond the reach (room for the engine's edge watch)
NOISE_SIGMAS = 8.0  # noise spreads P by this many sqrt(2 D t) beyond its advection


def _decay_length(model: EPPLY, gdot: float, efolds: float) -> float:
    """Distance beyond l_y where int_{l_y} r dl / |gdot| reaches `efolds`."""
    ly = model.l_y
    start = ly
    width = 1e-3 * ly
    for _ in range(200):
        if model.rate_integral(start, start + width) / abs(gdot) >= efolds:
            break
        width *= 2.0
    from scipy.optimize import brentq

    def gap(w: float):
        """int r dl / |gdot| over [ly, ly + w], less `efolds`."""
        return model.rate_integral(start, start + w) / abs(gdot) - efolds

    # the crossing in [width/2, width] to round-off: Brent takes ~10 integrals
    # where bisection took 60 (the same length to ~1e-15)
    lo, hi = width / 2, width
    if gap(lo) >= 0:  # crossed within the first width already
        return lo
    if gap(hi) < 0:  # not crossed in 200 doublings
        return hi
    return brentq(gap, lo, hi, xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps)


STIFF_RATE = 1e13
"""The largest yield rate, where P0 puts reborn elements or the state has weight,
that time stepping is tested for: a steep well with a wide P0 (nu = 14 with l0 =
2 has r ~ 1e13 at 4.8 l0, where P0 is 1e-5 of its peak) makes the reborn elements
yield again within 1e-13 time units, and the engine then needs ~3e5 steps for a
unit of time (1e4 at r ~ 1e8 there, 400 at 4e5); the steady state has no such
limit. Where P0 and the state have no weight at the accuracy asked, r may be as
large as it likes: the exact decay takes it."""


def check_stiffness(
    model: EPPLY, accuracy: str | Accuracy | None = None, lattice: Lattice | None = None
) -> None:
    """Refuse to time-step a well too stiff where P0 or the state has weight.

    Where a density has weight, at the accuracy asked: where it is at least the
    accuracy's step tolerance (rtol) times its peak. P0 has weight out to
    l0 sqrt(2 ln(1/rtol)) (4.8 l0 at rtol = 1e-5); the lattice's state where it
    is. r must stay below :data:`STIFF_RATE` there.

    Raises:
        ValueError: naming the rate, the region and the fix
    """
    tol = _accuracy(accuracy).rtol
    if model.l0 == 0:  # rebirth exactly at 0
        _refuse_stiff(model, np.zeros(1), np.ones(1), "P0 (rebirth at 0)", tol)
    else:
        edge = model.l0 * math.sqrt(2.0 * math.log(1.0 / tol))
        x = np.linspace(-edge, edge, 2001)
        _refuse_stiff(model, x, np.exp(-0.5 * (x / model.l0) ** 2), "P0", tol)
    if lattice is not None:
        _refuse_stiff(model, lattice.x, lattice.P, "the state", tol)


def _refuse_stiff(model: EPPLY, x, density, what: str, tol: float) -> None:
    """Refuse if r > STIFF_RATE where `density` (at strains `x`) has weight; the
    message names the stiff strain nearest 0 and the extent of the weight."""
    held = density >= tol * density.max()
    with np.errstate(over="ignore", invalid="ignore"):
        r = np.asarray(model.rate(x[held]), float)
    stiff = ~(r <= STIFF_RATE)
    if not stiff.any():
        return
    xs = x[held]
    i = np.flatnonzero(stiff)[np.argmin(np.abs(xs[stiff]))]
    reach = float(np.max(np.abs(xs)))
    msg = (
        f"r(l) = {r[i]:.3g} at |l| = {abs(xs[i]):.3g}, where {what} has weight (up "
        f"to |l| = {reach:.3g} it is at least the accuracy's rtol {tol:g} of its "
        f"peak): too stiff to time-step (tested up to r = {STIFF_RATE:.0e} there); "
        "lower nu or l0, make the well less steep there, or use the exact steady "
        "state (epply_pde.steady_state, flow_curve)"
    )
    raise ValueError(msg)


def core_extent(model: EPPLY) -> float:
    """Half-width of the region that P0 and the rest state fill (with noise, the
    rest state of a liquid reaches beyond l_y by its diffusive tails)."""
    core = max(P0_SIGMAS * model.l0, 1.5 * model.l_y)
    if model.alpha > 0:
        core = max(core, _noise_rest_extent(model))
    return core


def steady_tail(model: EPPLY, gdot: float, core: float | None = None) -> float:
    """How far beyond 0 the steady state at `gdot` reaches (TAIL_EFOLDS e-folds);
    `core`: :func:`core_extent` of the model, if already known."""
    tail = max(
        core_extent(model) if core is None else core,
        model.l_y + _decay_length(model, gdot, TAIL_EFOLDS) + 2 * model.l0,
    )
    if model.alpha > 0:  # noise slows the downstream decay (see _noise_lengths)
        down = _noise_lengths(model, gdot, TAIL_EFOLDS)[1]
        tail = max(tail, model.l_y + down + 2 * model.l0)
    return tail


# ------------------------------------------------ noise (alpha > 0): its lengths
# Beyond l_y a drift-diffusion with decay r decays locally (WKB) at the rates
# kappa = (+-gdot + sqrt(gdot^2 + 4 D r))/(2D), D = alpha Y: faster upstream (+),
# slower downstream (-) than the advective r/gdot. These size the noise layers
# and tails of the grid; the engine's edge watch widens a grid that falls short.


def _efolds_length(model: EPPLY, kappa, efolds: float) -> float:
    """Distance beyond l_y over which int kappa(r(l)) dl reaches `efolds`."""
    ly = model.l_y

    def integral(w: float):
        """int kappa(r(l)) dl over [ly, ly + w] (trapezoids)."""
        u = ly + w * np.linspace(0.0, 1.0, 201)
        k = kappa(model.rate(u))
        return float(np.sum(0.5 * (k[1:] + k[:-1])) * w / 200)

    width = 1e-6 * ly
    for _ in range(200):
        if integral(width) >= efolds:
            break
        width *= 2.0
    lo, hi = width / 2, width
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if integral(mid) >= efolds else (mid, hi)
    return hi


def _noise_lengths(model: EPPLY, gdot: float, efolds: float) -> tuple[float, float]:
    """(upstream, downstream) lengths beyond l_y of `efolds` e-folds of the steady
    state at `gdot` with noise."""
    from .steady import steady_state

    g = abs(float(gdot))
    D = model.alpha * steady_state(model, g, rtol=1e-6).yield_rate
    if not D > 0:
        return 0.0, 0.0

    def up(r: float | np.ndarray):
        """(g + sqrt(g^2 + 4 D r)) / 2D: the upstream decay rate per unit strain at
        rate r."""
        return (g + np.sqrt(g * g + 4.0 * D * r)) / (2.0 * D)

    def down(r: float | np.ndarray):
        """2 r / (g + sqrt(g^2 + 4 D r)): the downstream decay rate per unit strain at
        rate r."""
        return 2.0 * r / (g + np.sqrt(g * g + 4.0 * D * r))

    return _efolds_length(model, up, efolds), _efolds_length(model, down, efolds)


def _noise_rest_extent(model: EPPLY) -> float:
    """How far the rest state of a liquid reaches (TAIL_EFOLDS e-folds of
    sqrt(r/D0)); 0 for a glass (Y = 0 at rest, see epply_pde.noise.rest)."""
    from .noise.rest import rest_diffusivity_on

    ly = model.l_y
    half = ly * (1.5 + TAIL_EFOLDS * math.sqrt(model.alpha) / ly)
    n = 1200
    dl = 2 * half / n
    x = -half + dl * (np.arange(n) + 0.5)
    D0 = rest_diffusivity_on(model, x, dl)
    if not D0 > 0:
        return 0.0
    return ly + _efolds_length(model, lambda r: np.sqrt(r / D0), TAIL_EFOLDS)


@dataclasses.dataclass(frozen=True)
class Reach:
    """Where P is (``lo``, ``hi``) and has been (``low``, ``high``) in a scene.

    Steps update it through the methods below; :func:`scene_grid` takes the
    envelope. ``stress`` is the estimated stress (model units) that a stress hold
    jumps from, and ``rates`` the (signed) shear rates whose boundary layers the
    grid must resolve. ``core`` is :func:`core_extent` of the model (computed
    when the first Reach of a scene is made; the ones its steps derive from it
    carry it on, so a scene's grid computes it once and nothing keeps it after).
    """

    model: EPPLY
    lo: float
    hi: float
    low: float
    high: float
    stress: float = 0.0
    rates: tuple[float, ...] = ()
    core: float = math.nan

    def __post_init__(self) -> None:
        if math.isnan(self.core):
            object.__setattr__(self, "core", core_extent(self.model))

    @classmethod
    def start(
        cls, model: EPPLY, state: tuple[np.ndarray, np.ndarray, float] | None = None
    ) -> Reach:
        """The reach of a starting state: the rest state, P0, or the support of a
        given P (x, P arrays)."""
        c = core_extent(model)
        lo, hi, stress = -c, c, 0.0
        if state is not None:
            x, P, stress = state
            held = np.nonzero(P > 1e-30 * P.max())[0]
            if held.size:
                lo, hi = min(lo, float(x[held[0]])), max(hi, float(x[held[-1]]))
        return cls(model, lo, hi, lo, hi, stress, core=c)

    def _moved(self, lo, hi, **kw) -> Reach:
        return dataclasses.replace(
            self, lo=lo, hi=hi, low=min(self.low, lo), high=max(self.high, hi), **kw
        )

    def shifted(self, strain: float) -> Reach:
        """After an instantaneous strain step (elastic: the stress follows)."""
        G = self.model.modulus
        return self._moved(
            self.lo + strain, self.hi + strain, stress=self.stress + G * strain
        )

    def sheared(
        self,
        rate: float,
        strain: float | None = None,
        resolve: bool = True,
        stress: float | None = None,
    ) -> Reach:
        """After shear at `rate` by `strain` (None: until steady). Elements move
        with the shear until they yield; the steady tail bounds how far they get.
        `resolve`: the grid resolves the boundary layer of this rate; `stress`: the
        stress reached, if known (else estimated, from the flow curve for a long
        shear)."""
        m = self.model
        tail = steady_tail(m, rate, self.core)
        c = self.core
        rates = (*self.rates, rate) if resolve else self.rates
        if stress is None and (strain is None or abs(strain) > 2 * m.l_y):
            from .steady import flow_curve

            stress = float(flow_curve(m, [rate])[0])
        elif stress is None and strain is not None:
            stress = self.stress + m.modulus * strain
        if m.alpha > 0:  # noise carries P upstream beyond l_y too
            c = max(c, m.l_y + _noise_lengths(m, rate, TAIL_EFOLDS)[0])
        if strain is None:  # the steady state replaces P
            lo, hi = (-c, tail) if rate > 0 else (-tail, c)
            return self._moved(lo, hi, stress=stress, rates=rates)
        spread = 0.0
        if m.alpha > 0:  # noise spreads P by ~sqrt(2 D t) beyond where it is carried
            from .steady import steady_state

            D = m.alpha * steady_state(m, rate, rtol=1e-6).yield_rate
            spread = NOISE_SIGMAS * math.sqrt(2.0 * D * abs(strain / rate))
        if rate > 0:
            lo = min(self.lo + strain, -c)
            hi = min(self.hi + strain + spread, max(self.hi, tail))
        else:
            lo = max(self.lo + strain - spread, min(self.lo, -tail))
            hi = max(self.hi + strain, c)
        return self._moved(lo, hi, stress=stress, rates=rates)

    def oscillated(self, amplitude: float, omega: float) -> Reach:
        """During an oscillation of strain amplitude gamma0: elements move within
        +-2 gamma0 of where they start (or are reborn), up to the steady tail at the
        peak rate gamma0 omega."""
        if amplitude == 0:
            return self
        m = self.model
        c = self.core
        tail = steady_tail(m, amplitude * omega, self.core)
        lo = max(min(self.lo, -c) - 2 * amplitude, min(self.lo, -tail))
        hi = min(max(self.hi, c) + 2 * amplitude, max(self.hi, tail))
        return self._moved(lo, hi, rates=(*self.rates, amplitude * omega))

    def creep(self, stress: float, duration: float, rate: float | None = None) -> Reach:
        """During a hold at `stress` for `duration`: the elastic jump to it, then
        the creep at the steady rate of that stress, if the flow curve reaches it
        (the boundary layer is resolved only for holds that flow far, see
        :data:`FLOWS_FAR`). `rate`: that steady rate if already known
        (:func:`steady_rate`), else computed."""
        G = self.model.modulus
        out = self.shifted((stress - self.stress) / G)
        if rate is None:
            rate = steady_rate(self.model, stress)
        if rate != 0.0:
            far = abs(rate) * duration > FLOWS_FAR * self.model.l_y
            out = out.sheared(rate, rate * duration, resolve=far, stress=stress)
        return dataclasses.replace(out, stress=stress)

    @property
    def symmetric(self) -> bool:
        """Whether the scene shears both ways or not at all (a symmetric domain then
        keeps mirror symmetry exact)."""
        return not self.rates or (max(self.rates) > 0 and min(self.rates) < 0)


FLOWS_FAR = 50.0
"""A stress hold flows far when its steady flow strains the material by more than
this (in l_y); such holds are resolved like steady shear, and continued exactly
once steady (:class:`~epply_pde.protocols.Hold`)."""


def steady_rate(
    model: EPPLY, stress: float, rtol: float = 1e-6, method: str = "panels"
) -> float:
    """The steady shear rate whose stress is `stress`: the inverse of the
    (monotonic) flow curve, 0 below its low-rate end (the yield stress for eps = 0)
    or for asymmetric wells at negative stress.

    `method`: how the root is found, the steady stresses both to 1e-7:

    * "panels": bisection-secant (Brent) over the whole rate range, each stress by
      :func:`~epply_pde.steady.steady_state` (~5 ms a rate);
    * "march": Brent on ln(stress) against ln(rate), in a decade bracket found
      outward from a unit rate, each stress by the compiled march of
      :func:`~epply_pde.steady.flow_curve` (~0.7 ms a rate once loaded; a
      built-in well without noise, others take "panels"). It asks for the range's
      low end (where the march hands over to the panels) only when the bracket
      reaches it. The rate is the same to ~1e-6 (the root's `rtol`; the two
      searches take different paths). The march costs its compilation (or its
      cache's loading) once per process, so it pays off for many inversions (a
      fit), not for one.
    """
    from scipy.optimize import brentq

    from .characteristics import rate_range
    from .steady import steady_state

    if method not in ("panels", "march"):
        raise ValueError(f"method={method!r}: use 'panels' or 'march'")
    if stress == 0 or (stress < 0 and not model.well.symmetric):
        return 0.0
    s = abs(stress)
    lo, hi = math.log(max(1e-12, rate_range(model)[0])), math.log(1e6)
    march = (
        method == "march"
        and model.well.kernel_id is not None
        and model.alpha == 0
        and model.l0 > 0
    )
    if march:
        return _march_rate(model, s, lo, hi, rtol, stress)

    seen = {}  # brentq evaluates the ends again: they cost the most

    def gap(lg: float):
        """The steady stress at rate e^lg less the target (memoised)."""
        if lg not in seen:
            seen[lg] = steady_state(model, math.exp(lg), rtol=1e-7).stress - s
        return seen[lg]

    if gap(lo) >= 0:
        return 0.0
    if gap(hi) < 0:
        return math.copysign(1e6, stress)
    return math.copysign(math.exp(brentq(gap, lo, hi, rtol=rtol)), stress)


def _march_rate(model, s, lo, hi, rtol, stress) -> float:
    """:func:`steady_rate` by the march (see there)."""
    from scipy.optimize import brentq

    from .steady import flow_curve

    seen = {}

    def gap(lg: float):  # ln sigma(rate) - ln s: smooth and nearly straight
        """ln sigma(e^lg) - ln s by the marching flow curve (memoised)."""
        if lg not in seen:
            f = flow_curve(model, [math.exp(lg)], rtol=1e-7, method="march")
            seen[lg] = math.log(max(float(f[0]), 1e-300) / s)
        return seen[lg]

    decade = math.log(10.0)
    a = min(max(0.0, lo), hi)
    ga = gap(a)
    b = a
    while True:  # one decade at a time, towards the root
        b = max(lo, b - decade) if ga >= 0 else min(hi, b + decade)
        if (gap(b) >= 0) != (ga >= 0):
            break
        if b <= lo:  # the low end still above s: no flow
            return 0.0
        if b >= hi:
            return math.copysign(1e6, stress)
        a, ga = b, gap(b)
    lg = brentq(gap, min(a, b), max(a, b), rtol=rtol)
    return math.copysign(math.exp(lg), stress)


def scene_grid(
    model: EPPLY,
    *,
    reach: Reach | None = None,
    rates: ArrayLike = (),
    strain_range: tuple[float, float] = (0.0, 0.0),
    accuracy: str | Accuracy | None = "default",
    cells_per_l0: float | None = None,
    cells_per_ly: float | None = None,
    bounds: tuple[float, float] | None = None,
    cells: int | None = None,
    max_cells: int | None = None,
    symmetric: bool | None = None,
) -> CartesianGrid:
    """Return a 1D grid for a scene of `model`.

    Args:
        model: the material
        reach: where P goes during the scene (:class:`Reach`, from a protocol's
            steps); without it, the domain holds the steady states at `rates` and
            P0 moved by `strain_range`
        rates: the shear rates the scene imposes (their boundary layers are
            resolved; without `reach`, their steady tails fit)
        strain_range: without `reach`: (lowest, highest) strain the material is
            moved by relative to a state born by P0 or sheared at `rates`
        accuracy: the accuracy (level name or :class:`Accuracy`) that sets the
            resolution and the largest grid
        cells_per_l0, cells_per_ly, max_cells: override the accuracy's
        bounds, cells: override the domain and the number of cells
        symmetric: make the domain symmetric about 0 (default: when the scene
            shears both ways or not at all)

    Raises:
        ValueError: if the scene needs more than `max_cells` cells (the message gives
            the numbers and how to relax them), before anything is allocated
    """
    acc = _accuracy(
        accuracy,
        cells_per_l0=cells_per_l0,
        cells_per_ly=cells_per_ly,
        max_cells=max_cells,
    )
    model.check_rates()  # a plugin well's rate, before it sizes anything
    check_stiffness(model, acc)
    ly = model.l_y
    given = [float(r) for r in np.atleast_1d(rates)]
    for r in given:
        if not math.isfinite(r):
            msg = f"rate {r!r} is not finite"
            raise ValueError(msg)
    rates = [r for r in given if r != 0.0]
    if reach is None:
        reach = _reach_of_rates(model, rates, strain_range)
    slow = [abs(r) for r in (*rates, *reach.rates) if r != 0.0]
    sym_default = dataclasses.replace(reach, rates=(*reach.rates, *rates)).symmetric
    dl = _spacing(model, acc, slow)
    if bounds is None:
        sym = symmetric if symmetric is not None else sym_default
        lo, hi, dl = _domain(reach, ly, dl, sym)
    else:
        lo, hi = (float(b) for b in bounds)
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            msg = f"bounds {bounds!r} must be finite and increasing"
            raise ValueError(msg)
    n = int(cells) if cells is not None else int(round((hi - lo) / dl))
    _check_cells(n, lo, hi, acc)
    grid = CartesianGrid([(lo, hi)], [n])
    model.check_rates(grid.cell_coords[:, 0], "on the grid")
    return grid


def _spacing(model: EPPLY, acc: Accuracy, slow: list[float]) -> float:
    """The cell size: l0 (none for rebirth exactly at 0), the well, and the
    boundary layer at the slowest of the rates `slow` (> 0; with noise the
    thinner, upstream, noise layer) resolved at the accuracy's cells per length."""
    ly, l0 = model.l_y, model.l0
    dl = ly / acc.cells_per_ly
    if l0 > 0:
        dl = min(dl, l0 / acc.cells_per_l0)
    if model.well.length_scale is not None:  # e.g. the smoothed well's edge width
        dl = min(dl, 30.0 * ly * model.well.length_scale / acc.cells_per_ly)
    if slow:
        if model.alpha > 0:  # the downstream noise layer, ~sqrt(D/r) when slow
            layer = _noise_lengths(model, min(slow), 1.0)[1]
        else:
            layer = _decay_length(model, min(slow), 1.0)
        # the layer holds a mass ~ P(l_y) * layer: refine for it, but at most 8x
        dl = min(dl, max(layer / 2.0, dl / 8.0))
    return dl


def _domain(
    reach: Reach, ly: float, dl: float, symmetric: bool
) -> tuple[float, float, float]:
    """(low, high, spacing) of the domain that holds `reach`, about 0 if
    `symmetric`, with cell faces on 0 and +-l_y."""
    lo, hi = reach.low, reach.high
    if symmetric:
        half = max(-lo, hi)
        lo, hi = -half, half
    # room beyond the watched edge cells (engine.EDGE_CELLS), and cell faces on
    # 0 and +-l_y: a rest state truncated at the well edge (eps = 0) is then
    # represented exactly, and it stays on faces when P is shifted by whole cells
    dl = ly / math.ceil(ly / dl)
    lo = dl * math.floor(lo / dl - MARGIN_CELLS)
    hi = dl * math.ceil(hi / dl + MARGIN_CELLS)
    return lo, hi, dl


def _check_cells(n: int, lo: float, hi: float, acc: Accuracy) -> None:
    """Refuse fewer than 8 cells, or more than the accuracy's max_cells, before
    anything is allocated (ValueError giving the numbers and the fixes)."""
    if n < 8:
        msg = f"cells={n} is too few; use at least 8"
        raise ValueError(msg)
    if n > acc.max_cells:
        msg = (
            f"the scene needs {n} cells (domain [{lo:.4g}, {hi:.4g}] at spacing "
            f"{(hi - lo) / n:.3g}), more than max_cells={acc.max_cells}; the domain "
            "spans the strains the steps reach (rates x durations, step strains, "
            "stresses): use smaller ones, a coarser accuracy, lower cells_per_l0, "
            "or raise max_cells"
        )
        raise ValueError(msg)


def _reach_of_rates(model: EPPLY, rates, strain_range) -> Reach:
    """The reach of steady states at `rates`, then moved by `strain_range`."""
    lo_s, hi_s = (float(v) for v in strain_range)
    if not (math.isfinite(lo_s) and math.isfinite(hi_s)):
        msg = f"strain_range {strain_range!r} must be finite"
        raise ValueError(msg)
    lo_s, hi_s = min(lo_s, hi_s, 0.0), max(lo_s, hi_s, 0.0)
    c = core_extent(model)
    left = right = c
    for r in rates:
        if r > 0:
            right = max(right, steady_tail(model, r, c))
        else:
            left = max(left, steady_tail(model, r, c))
    lo, hi = -left + lo_s, right + hi_s
    return Reach(model, lo, hi, lo, hi, rates=tuple(rates), core=c)
