r"""The response at zero rate: survivors decay, reborn elements carry no stress.

After a step strain :math:`\gamma` the rate is zero, so every element decays at its
own rate and elements reborn by :math:`P_0` are symmetric and carry no stress (for
a symmetric well) [Owens 2025, eq. 1]. The stress is then the *survivor sum*

.. math::
    \sigma(t) = G\int (x+\gamma)\,P(x)\,e^{-r(x+\gamma)t}\,dx,

over the state P before the step: on a lattice (:func:`survivor_stress` with the
weights P dl) or by quadrature over the rest state (:func:`rest_response`). This
module is the one home of that formula, of its Laplace transform (the moduli,
:func:`survivor_moduli`); the rest-state density is
:meth:`epply_pde.EPPLY.rest_density`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .model import EPPLY

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from numpy.typing import ArrayLike
    from pde import CartesianGrid, ScalarField

    from .engine import Lattice
    from .protocols.result import Result

__all__ = [
    "Moduli",
    "Relaxation",
    "graded_nodes",
    "moduli_from_waveform",
    "nodes_moduli",
    "nodes_response",
    "relaxation_modulus",
    "rest_response",
    "saos",
    "state_moduli",
    "survivor_moduli",
    "survivor_stress",
]

CHUNK = 2048  # times per block of the (times x nodes) survivor matrix


class Relaxation(NamedTuple):
    """A relaxation modulus: times and G(t) (model units)."""

    time: np.ndarray
    modulus: np.ndarray


class Moduli(NamedTuple):
    """Linear moduli at angular frequencies omega: G' (storage), G'' (loss)."""

    omega: np.ndarray
    storage: np.ndarray
    loss: np.ndarray


def _chunked(t, fn, size=None):
    """Evaluate fn over blocks of the 1D array t (bounds the (times x nodes) memory)."""
    size = size or CHUNK
    flat = np.atleast_1d(t).ravel()
    out = np.concatenate(
        [fn(flat[i : i + size]) for i in range(0, max(flat.size, 1), size)]
    )
    return out[: flat.size].reshape(np.shape(t))


def survivor_stress(
    model: EPPLY,
    x: np.ndarray,
    weights: np.ndarray,
    times: ArrayLike,
    shift: float = 0.0,
):
    """The stress at `times` after a step `shift` at zero rate, as the survivor sum
    :math:`G\\sum_i (x_i+\\gamma)w_i e^{-r(x_i+\\gamma)t}` over nodes `x` with
    `weights` (P dl on a lattice, P w for quadrature); see the module docstring.
    Exact for symmetric wells; memory bounded by blocks of times."""
    y = np.asarray(x, float) + float(shift)
    r, wy = model.rate(y), y * np.asarray(weights, float)
    t = np.asarray(times, float)
    with np.errstate(over="ignore"):  # r t beyond the float range: exp(-inf) = 0
        return model.modulus * _chunked(t, lambda tc: np.exp(-np.outer(tc, r)) @ wy)


def survivor_moduli(
    model: EPPLY,
    x: np.ndarray,
    weights: np.ndarray,
    omegas: ArrayLike,
    shift: float = 0.0,
):
    """The transform :math:`i\\omega\\int_0^\\infty \\sigma(t)e^{-i\\omega t}dt` of
    :func:`survivor_stress`: each survivor :math:`e^{-rt}` becomes
    :math:`i\\omega/(r + i\\omega)`."""
    y = np.asarray(x, float) + float(shift)
    r, wy = model.rate(y), y * np.asarray(weights, float)
    iw = 1j * np.asarray(omegas, float)[:, None]
    return model.modulus * ((iw / (r[None, :] + iw)) @ wy)


_GL_U, _GL_W = np.polynomial.legendre.leggauss(12)
_GL_U, _GL_W = 0.5 * (_GL_U + 1.0), 0.5 * _GL_W


def graded_nodes(
    breaks: Sequence[float] | np.ndarray, grade: float = 1e-10, ratio: float = 2.0
):
    """Gauss-Legendre nodes and weights on the intervals between sorted `breaks`,
    with panels graded geometrically toward every breakpoint (kinks of r and P)."""
    xs, ws = [], []
    for a, b in zip(breaks[:-1], breaks[1:]):
        h = b - a
        if not h > 0:
            continue
        k = int(math.ceil(math.log(0.5 / grade) / math.log(ratio)))
        left = a + 0.5 * h * ratio ** -np.arange(k, -1, -1.0)
        edges = np.unique(np.concatenate([[a], left, b - (left - a)[::-1], [b]]))
        lo, hi = edges[:-1], edges[1:]
        xs.append((lo[:, None] + (hi - lo)[:, None] * _GL_U).ravel())
        ws.append(((hi - lo)[:, None] * _GL_W).ravel())
    return np.concatenate(xs), np.concatenate(ws)


def _rest_nodes(model, step=0.0):
    ly, g = model.l_y, float(step)
    kinks = [b * ly for b in model.well.breakpoints]
    if model.eps > 0:
        span = max(1.5 * ly, 9.0 * model.l0) + 2.0 * abs(g)
        br = {-span, span, -ly, ly, -ly - g, ly - g, *kinks, *(k - g for k in kinks)}
        breaks = np.array(sorted(b for b in br if -span <= b <= span))
    else:  # P0 truncated to the well
        br = {-ly, ly, -ly - g, ly - g}
        breaks = np.array(sorted(b for b in br if -ly <= b <= ly))
    x, w = graded_nodes(breaks)
    p = model.rest_density(x)
    return x, w, p / (p @ w)


def _rest_jumps(model):
    """(position b, P(b-), r(b-), r(b+)) at every jump of r, for the rest state.

    Shifting by gamma moves the elements within gamma below b across it; they then
    decay at r(b+) instead of r(b-), which adds b P(b-) (e^{-r(b+) t} - e^{-r(b-) t})
    to d sigma / d gamma. Continuous wells (power law with nu > 0, smoothed) have
    none; the top hat has two. They are the jumps the well declares
    (``Well.jumps``): telling a jump from a steep rise numerically gave the power
    law a spurious one of height r(1 + 1e-12) = 1e-24, which took 11 % off G' at
    omega = 1e-30 and gave G'' ~ 1e-25/omega where it is 0.
    """
    if not model.well.jumps:
        return []
    x, w, _ = _rest_nodes(model)
    norm = model.rest_density(x) @ w
    out = []
    for b in (j * model.l_y for j in model.well.jumps):
        d = 1e-12 * model.l_y
        rm, rp = float(model.rate(b - d)), float(model.rate(b + d))
        out.append((b, float(model.rest_density(np.array(b - d))) / norm, rm, rp))
    return out


def rest_response(
    model: EPPLY, times: ArrayLike, step: float | None = None
) -> np.ndarray:
    r"""The reading after a step from the rest state, by exact quadrature.

    After a step :math:`\gamma` at zero rate every element decays at its own rate and
    reborn elements carry no stress [Owens 2025, eq. 1], so

    .. math::
        \sigma(t) = G\int (x+\gamma) P(x) e^{-r(x+\gamma)t}dx, \qquad
        G(t) = G\int P e^{-rt}(1 - x r' t)\,dx
        + G\sum_b b\,P(b^-)\left(e^{-r(b^+)t} - e^{-r(b^-)t}\right),

    the sum running over jumps of r (the top hat's edges). The integrals use
    Gauss-Legendre panels graded toward the kinks of r and P, on nodes that move
    smoothly with the parameters (unlike a grid, so a fit can differentiate it), and
    they resolve the thin layer beyond the well edge for nu < 1.

    Args:
        model: a material with a symmetric well
        times: times since the step (model units)
        step: the step strain; None for the linear relaxation modulus G(t)

    Returns:
        sigma(t) for a step, or G(t) (in units of the modulus) for None
    """
    model.check_supported("the rest-state response", delta=False)
    if not model.well.symmetric:
        msg = f"rest_response needs a symmetric well; {model.well.name!r} is not"
        raise ValueError(msg)
    t = np.asarray(times, float)
    if model.l0 == 0:  # the rest state is the delta at 0 (P0/r with P0 = delta)
        g = 0.0 if step is None else float(step)
        r = float(model.rate(np.array([g]))[0])
        return model.modulus * (1.0 if step is None else g) * np.exp(-r * t)
    return nodes_response(model, lambda g: _rest_nodes(model, g), t, step,
                          _rest_jumps(model))  # fmt: skip


def nodes_response(
    model: EPPLY,
    nodes: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    times: ArrayLike,
    step: float | None,
    jumps: Sequence[tuple[float, float, float, float]],
) -> np.ndarray:
    """The reading after a step from a symmetric state given by quadrature:
    `nodes(step)` gives (nodes, weights, density) graded for that step, `jumps`
    the (b, P(b-), r(b-), r(b+)) of the top hat's edges; the formulas of
    :func:`rest_response`, written once for the rest and the aged state."""
    t = np.asarray(times, float)
    if step is not None:
        x, w, p = nodes(step)
        return survivor_stress(model, x, p * w, t, float(step))
    x, w, p = nodes(0.0)
    r, xdr = model.rate(x), x * model.rate_derivative(x)

    def part(tc: np.ndarray):
        """The smooth part of G(t)/G at times `tc` (n,): the sum over the nodes of
        P w e^{-r tc} (1 - x r' tc)."""
        return np.exp(-np.outer(tc, r)) * (1.0 - np.outer(tc, xdr)) @ (p * w)

    out = _chunked(t, part)
    for b, pb, rm, rp in jumps:
        out = out + b * pb * (np.exp(-rp * t) - np.exp(-rm * t))
    return model.modulus * out


def _rest_saos(model, w):
    model.check_supported("the rest-state moduli", delta=False)
    if model.l0 == 0:  # the delta at 0: one Maxwell mode of rate r(0)
        return model.modulus * 1j * w / (float(model.rate(np.array([0.0]))[0]) + 1j * w)
    return nodes_moduli(model, _rest_nodes(model), w, _rest_jumps(model))


def nodes_moduli(
    model: EPPLY,
    nodes: tuple[np.ndarray, np.ndarray, np.ndarray],
    w: np.ndarray,
    jumps: Sequence[tuple[float, float, float, float]],
) -> np.ndarray:
    """G* of a symmetric state given by quadrature (nodes, weights, density):
    the transform of :func:`nodes_response`'s G(t), each e^{-rt} to
    i w/(r + i w) and t e^{-rt} to i w/(r + i w)^2."""
    x, wq, p = nodes
    r, dr = model.rate(x), model.rate_derivative(x)
    iw = 1j * w[:, None]
    smooth = (iw / (r + iw) - x * dr * iw / (r + iw) ** 2) @ (p * wq)
    for b, pb, rm, rp in jumps:
        smooth = smooth + b * pb * (1j * w / (rp + 1j * w) - 1j * w / (rm + 1j * w))
    return model.modulus * smooth


def _lattice_of(model: EPPLY, state, grid=None):
    """The exact lattice of a state: a Result (its end), a Lattice, a field, or
    ``"post_hop"`` (P = P0 on `grid`, or on a grid chosen for the model)."""
    from .engine import Lattice, lattice_from_field

    if isinstance(state, Lattice):
        return state
    if hasattr(state, "final") and isinstance(state.final, Lattice):  # a Result
        return state.final
    if isinstance(state, str):
        if state != "post_hop":
            msg = f"state={state!r}: use 'rest', 'post_hop', a Result or a field"
            raise ValueError(msg)
        from pde import ScalarField

        from .grid import scene_grid

        grid = grid if grid is not None else scene_grid(model)
        x = grid.cell_coords[:, 0]
        state = ScalarField(grid, model.post_hop_on(x, grid.discretization[0]))
    return lattice_from_field(state)


def relaxation_modulus(
    model: EPPLY,
    state: str | Result | Lattice | ScalarField = "rest",
    times: ArrayLike | None = None,
    *,
    strain: float = 1e-6,
    grid: CartesianGrid | None = None,
):
    r"""The linear relaxation modulus :math:`G(t) = d\sigma(t)/d\gamma` of a state.

    For the rest state (the stationary state of linear viscoelasticity) it is the
    exact quadrature :func:`rest_response`. For any other state (a Result, a
    Lattice, a field, "post_hop") the response to a step :math:`\gamma` at zero
    rate is the survivor sum over its lattice (:func:`survivor_stress`), and G(t)
    its central difference in :math:`\gamma` (reborn elements carry no stress).
    That "instantaneous" modulus of a non-stationary state depends on its age
    (aging).

    Returns:
        :class:`Relaxation` (time, modulus), a named tuple
    """
    times = np.logspace(-3, 5, 161) if times is None else np.asarray(times, float)
    model.check_supported("the survivor-sum relaxation modulus", delta=False)
    if isinstance(state, str) and state == "rest":
        return Relaxation(times, rest_response(model, times))
    lat = _lattice_of(model, state, grid)
    w = lat.P * lat.dl
    up = survivor_stress(model, lat.x, w, times, strain)
    down = survivor_stress(model, lat.x, w, times, -strain)
    return Relaxation(times, (up - down) / (2 * strain))


def saos(
    model: EPPLY,
    omegas: ArrayLike,
    state: str | Result | Lattice | ScalarField = "rest",
    *,
    strain: float = 1e-6,
    grid: CartesianGrid | None = None,
):
    r"""Storage and loss moduli :math:`G'(\omega), G''(\omega)` of a state.

    From the exact relaxation modulus, :math:`G^*(\omega) = i\omega\int_0^\infty
    G(t)e^{-i\omega t}dt`, in closed form: each survivor term :math:`e^{-rt}`
    transforms to :math:`i\omega/(r + i\omega)` (and :math:`t e^{-rt}` to
    :math:`i\omega/(r+i\omega)^2`). The rest state uses the exact quadrature of
    :func:`rest_response`; other states their lattice.

    Returns:
        :class:`Moduli` (omega, storage, loss), a named tuple
    """
    w = np.asarray(omegas, float)
    if np.any(w <= 0) or not np.all(np.isfinite(w)):
        raise ValueError("omegas must be positive and finite")
    model.check_supported("the survivor-sum moduli", delta=False)
    if isinstance(state, str) and state == "rest":
        gstar = _rest_saos(model, w)
        return Moduli(w, gstar.real, gstar.imag)
    lat = _lattice_of(model, state, grid)
    gstar = state_moduli(model, lat.x, lat.P * lat.dl, w, strain=strain)
    return Moduli(w, gstar.real, gstar.imag)


def state_moduli(
    model: EPPLY,
    x: np.ndarray,
    weights: np.ndarray,
    omegas: ArrayLike,
    *,
    strain: float = 1e-6,
) -> np.ndarray:
    r"""The complex modulus :math:`G^*(\omega)` of a state given as nodes `x` with
    `weights` (P dl): the central difference in the step of
    :func:`survivor_moduli`, the transform of the state's exact step response.

    A state that is not stationary ages while it is measured. At zero rate its
    oscillatory response at time t is, to within the transient of a few
    periods, the moduli of the state at t (not of the state when the
    oscillation began); see :class:`~epply_pde.fitting.SAOSCurve`."""
    w = np.asarray(omegas, float)
    return (
        survivor_moduli(model, x, weights, w, strain)
        - survivor_moduli(model, x, weights, w, -strain)
    ) / (2 * strain)


def moduli_from_waveform(
    t: ArrayLike, strain: ArrayLike, stress: ArrayLike, omega: float
):
    """G', G'' (and the offset) by least squares of sigma = gamma0 (G' sin + G''
    cos) + c over whole cycles of a strain waveform gamma0 sin(omega t)."""
    t = np.asarray(t, float)
    A = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    coef_strain = np.linalg.lstsq(A, np.asarray(strain, float), rcond=None)[0]
    gamma0 = math.hypot(coef_strain[0], coef_strain[1])
    phase = math.atan2(coef_strain[1], coef_strain[0])
    A = np.column_stack(
        [np.sin(omega * t + phase), np.cos(omega * t + phase), np.ones_like(t)]
    )
    coef = np.linalg.lstsq(A, np.asarray(stress, float), rcond=None)[0]
    return coef[0] / gamma0, coef[1] / gamma0
