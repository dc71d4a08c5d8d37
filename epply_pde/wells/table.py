"""Plugin wells at built-in speed: the rate tabulated once per grid.

A plugin well gives a numpy ``rate(x)``; calling it (and its quadrature
``integral``) from Python at every step made a run ~800 times slower than a
built-in well. The engine instead tabulates it once over the reduced strains the
run can reach: piecewise Chebyshev interpolants of degree :data:`DEGREE`, split at
the well's breakpoints and jumps and bisected until they meet the rate to
:data:`TABLE_RTOL` of each piece's largest rate, and their exact antiderivatives.
The table is a :class:`Tabulated` well with a compiled kernel like the built-in
ones (``kernel_id = KERNEL_TABLE``), so a plugin well runs the compiled loop.

The packed parameters (``Tabulated.params``, what the compiled kernels take) are
``[m, D, edges (m + 1), coefficients of r (m (D + 1)), of its antiderivative
(m (D + 2)), piece integrals (m)]``. Beyond the table the rate is continued by
its end values: the engine makes the table reach past every node's path.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numba as nb
import numpy as np
from llvmlite import ir
from numba.extending import intrinsic
from numpy.polynomial import chebyshev as C

from .base import Well

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from typing import Any

    from numpy.typing import ArrayLike

DEGREE = 12
"""the degree of each piece's Chebyshev interpolant"""
TABLE_RTOL = 1e-12
"""each piece meets the rate to this fraction of the piece's largest rate, far
below the error of any accuracy level (the results agree with the well's exact
form to ~1e-11 and better; ``tests/test_plugin_wells.py``)"""
MAX_PIECES = 100_000
RATE_CAP = 1e300  # an infinite rate (overflow far out) is tabulated as this

_NODES = np.cos(np.pi * (np.arange(DEGREE + 1) + 0.5) / (DEGREE + 1))
# coefficients from values at the nodes (discrete cosine transform)
_FIT = np.cos(np.outer(np.arange(DEGREE + 1), np.arccos(_NODES))) * 2 / (DEGREE + 1)
_FIT[0] /= 2
# where the interpolant is checked: between the nodes, and the piece's ends
_CHECK = np.cos(np.pi * np.arange(DEGREE + 2) / (DEGREE + 1))
_AT_CHECK = C.chebvander(_CHECK, DEGREE)


@dataclasses.dataclass(frozen=True)
class Table:
    """Piecewise Chebyshev interpolants of r(x) and of its integral.

    Attributes:
        edges: the piece edges, shape (m + 1,), reduced strain
        coef: the Chebyshev coefficients of r on each piece, shape (m, D + 1),
            in the piece's variable t in [-1, 1]
        icoef: those of int_{left edge} r dx / half width, shape (m, D + 2)
        totals: the integral of r over each piece, shape (m,)
    """

    edges: np.ndarray
    coef: np.ndarray
    icoef: np.ndarray
    totals: np.ndarray

    def packed(self) -> np.ndarray:
        """The table as one float array (the layout of the module docstring)."""
        m, d = self.coef.shape[0], self.coef.shape[1] - 1
        parts = [[m, d], self.edges, self.coef.ravel(), self.icoef.ravel(), self.totals]
        return np.concatenate([np.asarray(p, float) for p in parts])


def _samples(rate, a, b, t):
    """The rate at t (in [-1, 1]) on each piece [a, b], shape (pieces, len(t))."""
    x = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * t[None, :]
    with np.errstate(over="ignore"):
        r = np.asarray(rate(x.ravel()), float).reshape(x.shape)
    bad = np.isnan(r) | (r < 0)
    if bad.any():
        i = np.argmax(bad.ravel())
        msg = (
            f"the rate r(x={x.ravel()[i]:.6g}) = {r.ravel()[i]!r} cannot be "
            "tabulated; a well's rate must be >= 0 and not nan"
        )
        raise ValueError(msg)
    return np.minimum(r, RATE_CAP)


def tabulate(well: Well, lo: float, hi: float) -> Table:
    """Tabulate `well` over the reduced strains [lo, hi] (see the module text).

    Raises:
        ValueError: for a rate that is nan or negative there, or one that varies
            on scales the table cannot resolve (the message says where)
    """
    inner = (c for c in (*well.breakpoints, *well.jumps) if lo < c < hi)
    cuts = sorted({lo, hi, *inner})
    todo = []
    for left, right in zip(cuts[:-1], cuts[1:], strict=False):  # >= 4 pieces each
        k = max(4, math.ceil(8 * (right - left) / (hi - lo)))
        todo.append(np.linspace(left, right, k + 1))
    a = np.concatenate([e[:-1] for e in todo])
    b = np.concatenate([e[1:] for e in todo])
    done_a, done_b, done_c = [], [], []
    smallest = 1e-12 * max(1.0, abs(lo), abs(hi))
    while a.size:
        coef = _samples(well.rate, a, b, _NODES) @ _FIT.T
        check = _samples(well.rate, a, b, _CHECK)
        err = np.max(np.abs(coef @ _AT_CHECK.T - check), axis=1)
        scale = np.max(check, axis=1)
        ok = (err <= TABLE_RTOL * scale) | (b - a <= smallest)
        done_a.append(a[ok])
        done_b.append(b[ok])
        done_c.append(coef[ok])
        a, b = a[~ok], b[~ok]
        if sum(len(x) for x in done_a) + 2 * a.size > MAX_PIECES:
            where = ", ".join(f"{x:.4g}" for x in np.unique(np.round(a[:5], 4)))
            msg = (
                f"well {well.name!r}: its rate cannot be tabulated on [{lo:.4g}, "
                f"{hi:.4g}] to {TABLE_RTOL:g} near x = {where}; if r jumps or has a "
                "kink there, list the points in the well's `jumps` or `breakpoints`"
            )
            raise ValueError(msg)
        mid = 0.5 * (a + b)
        a, b = np.concatenate([a, mid]), np.concatenate([mid, b])
    a, b = np.concatenate(done_a), np.concatenate(done_b)
    order = np.argsort(a)
    a, b, coef = a[order], b[order], np.concatenate(done_c)[order]
    icoef = C.chebint(coef, lbnd=-1, axis=1)
    half = 0.5 * (b - a)
    totals = half * C.chebval(1.0, icoef.T)
    return Table(np.append(a, b[-1]), coef, icoef, totals)


def packed_table(well: Well, lo: float, hi: float) -> np.ndarray:
    """The packed table of `well` on [lo, hi] (about 1 ms): the
    :class:`Tabulated` well that holds it, which the engine makes once per
    lattice, computes it once (no module-level cache: issue 23)."""
    return tabulate(well, lo, hi).packed()


# ------------------------------------------------- evaluation (numpy and compiled)


def _unpack(p):
    m, d = int(p[0]), int(p[1])
    s = 2
    edges = p[s : s + m + 1]
    s += m + 1
    coef = p[s : s + m * (d + 1)].reshape(m, d + 1)
    s += m * (d + 1)
    icoef = p[s : s + m * (d + 2)].reshape(m, d + 2)
    s += m * (d + 2)
    return edges, coef, icoef, p[s : s + m]


def _clenshaw(c, t):
    """sum_k c[..., k] T_k(t), rows of c against t (vectorised Clenshaw)."""
    b1 = np.zeros_like(t)
    b2 = np.zeros_like(t)
    for k in range(c.shape[1] - 1, 0, -1):
        b1, b2 = c[:, k] + 2.0 * t * b1 - b2, b1
    return c[:, 0] + t * b1 - b2


def _locate(edges, x):
    """The piece of each x (clipped to the table) and its variable t in [-1, 1]."""
    xc = np.clip(x, edges[0], edges[-1])
    k = np.clip(np.searchsorted(edges, xc, side="right") - 1, 0, len(edges) - 2)
    a, b = edges[k], edges[k + 1]
    return k, (2.0 * xc - a - b) / (b - a), 0.5 * (b - a)


def table_rate(p: np.ndarray, x: ArrayLike):
    """r at reduced strains `x` from the packed table `p`: the numpy twin of the
    compiled kernels (:func:`kernel_table_rate`), the reference tests hold them to."""
    edges, coef, _, _ = _unpack(p)
    x = np.asarray(x, float)
    k, t, _ = _locate(edges, x.ravel())
    return _clenshaw(coef[k], t).reshape(x.shape)


def _from_left(edges, icoef, x):
    """(piece, int of r from the piece's left edge to x) of each x in the table."""
    k, t, half = _locate(edges, x)
    return k, half * _clenshaw(icoef[k], t)


def table_integral(p: np.ndarray, a: ArrayLike, b: ArrayLike):
    """int_a^b r dx from the packed table `p` (beyond the table the end rates
    continue): the numpy twin of :func:`kernel_table_integral`."""
    edges, _, icoef, totals = _unpack(p)
    a, b = np.broadcast_arrays(np.asarray(a, float), np.asarray(b, float))
    lo, hi = np.minimum(a, b).ravel(), np.maximum(a, b).ravel()
    ka, fa = _from_left(edges, icoef, lo)
    kb, fb = _from_left(edges, icoef, hi)
    total = np.where(ka == kb, fb - fa, totals[ka] - fa + fb)
    for s in range(1, int(np.max(kb - ka, initial=0))):
        total = total + np.where(ka + s < kb, totals[np.minimum(ka + s, kb)], 0.0)
    ends = table_rate(p, np.array([edges[0], edges[-1]]))
    total = total + ends[0] * (np.minimum(hi, edges[0]) - np.minimum(lo, edges[0]))
    total = total + ends[1] * (np.maximum(hi, edges[-1]) - np.maximum(lo, edges[-1]))
    return (np.where(b >= a, 1.0, -1.0) * total.reshape(a.shape)).astype(float)


@nb.njit(cache=True)
def _kernel_locate(p, x):  # pragma: no cover - compiled
    """(piece k, t in [-1, 1], half width, x clipped) of x in the packed table."""
    m = int(p[0])
    lo, hi = p[2], p[2 + m]
    xc = min(max(x, lo), hi)
    i, j = 0, m  # edges[i] <= xc < edges[j]
    while j - i > 1:
        mid = (i + j) >> 1
        if p[2 + mid] <= xc:
            i = mid
        else:
            j = mid
    a, b = p[2 + i], p[3 + i]
    return i, (2.0 * xc - a - b) / (b - a), 0.5 * (b - a), xc


@nb.njit(cache=True)
def _kernel_clenshaw(p, start, n, t):  # pragma: no cover - compiled
    b1 = 0.0
    b2 = 0.0
    for k in range(n - 1, 0, -1):
        b1, b2 = p[start + k] + 2.0 * t * b1 - b2, b1
    return p[start] + t * b1 - b2


@nb.njit(cache=True)
def kernel_table_rate(x: float, p: np.ndarray):  # pragma: no cover - compiled
    """r(x) from the packed table (scalar, reduced strain)."""
    m, d = int(p[0]), int(p[1])
    k, t, _, _ = _kernel_locate(p, x)
    return _kernel_clenshaw(p, 3 + m + k * (d + 1), d + 1, t)


@nb.njit(cache=True)
def _kernel_from_left(p, x):  # pragma: no cover - compiled
    m, d = int(p[0]), int(p[1])
    k, t, half, xc = _kernel_locate(p, x)
    start = 3 + m + m * (d + 1) + k * (d + 2)
    return k, half * _kernel_clenshaw(p, start, d + 2, t), xc


@nb.njit(cache=True)
def kernel_table_integral(
    p: np.ndarray, ly: float, la: float, lb: float
):  # pragma: no cover - compiled
    """int_la^lb r(l / ly) dl from the packed table (scalar)."""
    a, b, sign = la / ly, lb / ly, 1.0
    if b < a:
        a, b, sign = b, a, -1.0
    m, d = int(p[0]), int(p[1])
    totals = 3 + m + m * (d + 1) + m * (d + 2)
    ka, fa, ac = _kernel_from_left(p, a)
    kb, fb, bc = _kernel_from_left(p, b)
    if ka == kb:
        tot = fb - fa
    else:
        tot = p[totals + ka] - fa + fb
        for k in range(ka + 1, kb):
            tot += p[totals + k]
    if a < ac:  # beyond the table's ends the end rates continue
        tot += kernel_table_rate(ac, p) * (min(b, ac) - a)
    if b > bc:
        tot += kernel_table_rate(bc, p) * (b - max(a, bc))
    return sign * ly * tot


@nb.njit(cache=True)
def table_rate_array(
    p: np.ndarray, ly: float, l: np.ndarray, out: np.ndarray
):  # pragma: no cover - compiled
    """r(l / ly) at every l, into `out` (flat arrays)."""
    for i in range(l.shape[0]):
        out[i] = kernel_table_rate(l[i] / ly, p)


@nb.njit(cache=True)
def table_integral_array(
    p: np.ndarray, ly: float, a: np.ndarray, b: np.ndarray, out: np.ndarray
):  # pragma: no cover - compiled
    """int_a^b r(l / ly) dl for every pair, into `out` (flat arrays)."""
    for i in range(a.shape[0]):
        out[i] = kernel_table_integral(p, ly, a[i], b[i])


# ------------------------------------------------ the wells the engine runs instead


@dataclasses.dataclass(frozen=True, eq=False)
class StandIn(Well):
    """What the engine runs for a plugin well: everything but how the rate and
    its integral are evaluated is the source well's.

    Args:
        source: the plugin well
    """

    source: Well

    @property  # a class's name in Well, the source's here
    def name(self) -> str:  # type: ignore[override]
        """The source well's name."""
        return self.source.name

    @property
    def breakpoints(self):
        """The source well's breakpoints (reduced strain)."""
        return self.source.breakpoints

    @property  # as name
    def symmetric(self) -> bool:  # type: ignore[override]
        """Whether the source well is symmetric."""
        return self.source.symmetric

    @property
    def jumps(self):
        """The source well's jumps (reduced strain)."""
        return self.source.jumps

    @property
    def length_scale(self):
        """The source well's length scale (reduced strain)."""
        return self.source.length_scale

    @property
    def floor(self) -> float:
        """The source well's floor rate."""
        return self.source.floor

    def derivative(self, x: ArrayLike):
        """The source well's dr/dx at `x`."""
        return self.source.derivative(x)

    def _call(self, kernel, *arrays, extra=()):
        """`kernel`(*extra, params, 1.0, *flat arrays, out), shaped as the arrays."""
        arrays = np.broadcast_arrays(*(np.asarray(v, float) for v in arrays))
        out = np.empty(arrays[0].size)
        flat = (np.ascontiguousarray(v.ravel()) for v in arrays)
        kernel(*extra, self.params, 1.0, *flat, out)
        return out.reshape(arrays[0].shape)


@dataclasses.dataclass(frozen=True, eq=False)
class Tabulated(StandIn):
    """A plugin well tabulated over [lo, hi] (reduced strain; see the module text).

    Args:
        source: the well tabulated
        lo, hi: the reduced strains the table spans
    """

    lo: float = -1.0
    hi: float = 1.0

    @functools.cached_property
    def params(self) -> np.ndarray:  # the packed table
        """The packed table of the source well over [lo, hi]."""
        return packed_table(self.source, float(self.lo), float(self.hi))

    # the compiled kernels serve the numpy loop too: Clenshaw's recurrence in numpy
    # costs ~0.25 ms a call on 900 nodes, ten times a built-in well's numpy rate
    def rate(self, x: ArrayLike):
        """r(x) from the table (vectorised)."""
        return self._call(table_rate_array, x)

    def integral(self, a: ArrayLike, b: ArrayLike):
        """int_a^b r dx from the table (vectorised)."""
        return self._call(table_integral_array, a, b)

    def describe(self) -> str:
        """The source well, tabulated on [lo, hi]."""
        return f"{self.source.describe()} tabulated on [{self.lo:g}, {self.hi:g}]"


# ------------------------------------------------------- a plugin's analytic form
# A plugin well may give `rate_kernel(x, p)` and `integral_kernel(a, b, p)`: plain
# functions numba compiles (nopython), of reduced strains and the well's `params`
# (p[0], p[1], ... in field order). They are compiled as C callbacks (numba
# cfuncs); the compiled loops call them by address, so one compiled loop, cached
# on disk, serves every such well, and nothing is re-typed per call.

RATE_SIGNATURE = nb.types.float64(nb.types.float64, nb.types.CPointer(nb.types.float64))
INTEGRAL_SIGNATURE = nb.types.float64(
    nb.types.float64, nb.types.float64, nb.types.CPointer(nb.types.float64)
)


def _cfunc(fn, signature):
    fn = getattr(fn, "py_func", fn)  # an njit function, or its Python source
    try:
        return nb.cfunc(signature, cache=True)(fn)
    except RuntimeError:  # nowhere to cache it (or a function defined in a REPL)
        return nb.cfunc(signature)(fn)


@functools.cache
def analytic_kernels(cls: type) -> tuple | None:
    """The compiled (rate, integral) callbacks of a well class's analytic form
    (kept alive here), or None if it gives none."""
    rate, integral = (getattr(cls, k, None) for k in ("rate_kernel", "integral_kernel"))
    if rate is None or integral is None:
        return None
    return _cfunc(rate, RATE_SIGNATURE), _cfunc(integral, INTEGRAL_SIGNATURE)


def has_analytic_form(cls: type) -> bool:
    """Whether a well class gives both kernels of an analytic form."""
    return all(
        getattr(cls, k, None) is not None for k in ("rate_kernel", "integral_kernel")
    )


@intrinsic
def call_rate(
    typingctx: Any, address: Any, x: Any, data: Any
):  # pragma: no cover - compiled
    """r(x) by the rate callback at `address`, its parameters at `data`."""
    sig = nb.types.float64(nb.types.int64, nb.types.float64, nb.types.intp)

    def codegen(context: Any, builder: Any, signature: Any, args: Any):
        """Call the C function at the address with (x, data)."""
        fn, xv, d = args
        real = ir.DoubleType()
        kind = ir.FunctionType(real, [real, real.as_pointer()])
        callee = builder.inttoptr(fn, kind.as_pointer())
        return builder.call(callee, [xv, builder.inttoptr(d, real.as_pointer())])

    return sig, codegen


@intrinsic
def call_integral(
    typingctx: Any, address: Any, a: Any, b: Any, data: Any
):  # pragma: no cover - compiled
    """int_a^b r dx by the integral callback at `address` (see :func:`call_rate`)."""
    sig = nb.types.float64(
        nb.types.int64, nb.types.float64, nb.types.float64, nb.types.intp
    )

    def codegen(context: Any, builder: Any, signature: Any, args: Any):
        """Call the C function at the address with (a, b, data)."""
        fn, av, bv, d = args
        real = ir.DoubleType()
        kind = ir.FunctionType(real, [real, real, real.as_pointer()])
        callee = builder.inttoptr(fn, kind.as_pointer())
        return builder.call(callee, [av, bv, builder.inttoptr(d, real.as_pointer())])

    return sig, codegen


@nb.njit(cache=True)
def analytic_rate_array(
    fr: int, fi: int, p: np.ndarray, ly: float, l: np.ndarray, out: np.ndarray
):  # pragma: no cover - compiled
    """r(l / ly) at every l by the rate callback at address `fr`, into `out`."""
    data = p.ctypes.data
    for i in range(l.shape[0]):
        out[i] = call_rate(fr, l[i] / ly, data)


@nb.njit(cache=True)
def analytic_integral_array(
    fr: int,
    fi: int,
    p: np.ndarray,
    ly: float,
    a: np.ndarray,
    b: np.ndarray,
    out: np.ndarray,
):  # pragma: no cover
    """int_a^b r(l / ly) dl for every pair by the callback at address `fi`."""
    data = p.ctypes.data
    for i in range(a.shape[0]):
        out[i] = ly * call_integral(fi, a[i] / ly, b[i] / ly, data)


@dataclasses.dataclass(frozen=True, eq=False)
class Analytic(StandIn):
    """A plugin well run by its analytic form (`rate_kernel`, `integral_kernel`)."""

    @functools.cached_property
    def params(self) -> np.ndarray:
        """The source well's parameters as a contiguous float array."""
        return np.ascontiguousarray(self.source.params, dtype=float)

    @functools.cached_property
    def kernels(self) -> tuple[int, int]:
        """The addresses of the compiled rate and integral callbacks."""
        found = analytic_kernels(type(self.source))
        if found is None:  # pragma: no cover - Analytic wraps wells that give one
            raise TypeError(f"{type(self.source).__name__} gives no analytic form")
        rate, integral = found
        return rate.address, integral.address

    def rate(self, x: ArrayLike):
        """r(x) by the well's compiled analytic form (vectorised)."""
        return self._call(analytic_rate_array, x, extra=self.kernels)

    def integral(self, a: ArrayLike, b: ArrayLike):
        """int_a^b r dx by the well's compiled analytic form (vectorised)."""
        return self._call(analytic_integral_array, a, b, extra=self.kernels)

    def describe(self) -> str:
        """The source well, by its analytic form."""
        return f"{self.source.describe()} (its analytic form)"
