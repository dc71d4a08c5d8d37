"""The numpy twins of the engine's compiled kernels (epply_pde.engine.vectorised),
which a short run takes so that a cold start compiles nothing, against the
compiled kernels: the same numbers to round-off, on random and edge inputs."""

from __future__ import annotations

import numpy as np
import pytest

from epply_pde import drives
from epply_pde.engine import kernels as K
from epply_pde.engine import vectorised as V

RNG = np.random.default_rng(22)
N = 301


def _arrays(decays):
    P = RNG.random(N)
    r0, rh, r1 = (RNG.random(N) * 3 for _ in range(3))
    q0, qh, q1 = (RNG.random(N) for _ in range(3))
    lamh = decays * RNG.random(N)
    lam1 = 2.0 * lamh + 0.1 * decays * RNG.random(N)
    return P, r0, rh, r1, q0, qh, q1, lamh, lam1


@pytest.mark.parametrize("kappa", [None, 0.0, 2.0, 400.0])
@pytest.mark.parametrize("decays", [1e-9, 0.3, 1.0, 50.0])
def test_collocation_step_twin(decays, kappa):
    """Every regime of the moments (series below |a| = 1/2, closed form above,
    the fitted yield's reversed moments, its clipping at FIT_MAX)."""
    args = (*_arrays(decays), 0.4, 0.3, 0.05)
    out_c, out_v = np.empty(N), np.empty(N)
    got = K.collocation_step(*args, out_c, kappa)
    want = V.collocation_step(*args, out_v, kappa)
    assert np.allclose(got, want, rtol=1e-12, atol=1e-300)
    assert np.max(np.abs(out_c - out_v)) <= 1e-12 * np.max(np.abs(out_c))


def test_moments_twin_across_the_series_switch():
    a = np.concatenate([[0.0, 1e-300, 1e-12], np.linspace(-0.5, 0.5, 401), [0.5001]])
    a = np.concatenate([a, np.geomspace(0.5, 1e4, 50), -np.linspace(0.01, 30, 50)])
    got = np.array(V.moments(a))
    want = np.array([K._moments(x) for x in a]).T
    assert np.all(np.abs(got - want) <= 2e-15 * np.abs(want))


def test_step_pieces_twins():
    P, r0, rh, r1, q0, *_ = _arrays(1.0)
    for x0, dl in [(-3.1, 0.02), (0.7, 1e-3)]:
        assert np.allclose(
            drives.control_law(P, r0, q0, x0, dl),
            V.control_law(P, r0, q0, x0, dl),
            rtol=1e-12,
        )
    assert V.fitted_decay(P, r0, q0, 0.02) == pytest.approx(
        K.fitted_decay(P, r0, q0, 0.02), rel=1e-13
    )
    assert V.fitted_decay(0 * P, r0, q0, 0.02) == K.fitted_decay(0 * P, r0, q0, 0.02)
    lams = [np.empty(N) for _ in range(4)]
    K.simpson_decays(0.3, r0, rh, r1, lams[0], lams[1])
    V.simpson_decays(0.3, r0, rh, r1, lams[2], lams[3])
    assert np.array_equal(lams[0], lams[2]) and np.array_equal(lams[1], lams[3])
    for Q in (P, P - 1e-12, P - 0.5):
        assert K.negative(Q) == V.negative(Q)


@pytest.mark.parametrize("shift", [0.0, 0.3, 0.6, -0.6, 5.2, -5.2, 400.0, -400.0])
def test_relabel_and_subcell_twins(shift):
    """Relabelling by whole cells (mass leaving the grid kept in the end cell)
    and the sub-cell interpolation, both ways."""
    dl, anchor = 0.1, -2.0
    P = RNG.random(N)
    a, b = P.copy(), P.copy()
    xa = K.relabel(a, anchor + shift * dl, anchor, dl)
    xb = V.relabel(b, anchor + shift * dl, anchor, dl)
    assert xa == xb
    assert np.allclose(a, b, rtol=1e-14, atol=1e-14) and b.sum() == pytest.approx(
        P.sum(), rel=1e-14
    )
    f = shift - round(shift)
    out_c, out_v = np.empty(N), np.empty(N)
    K.subcell(P, f, out_c)
    V.subcell(P, f, out_v)
    assert np.allclose(out_c, out_v, rtol=1e-15, atol=1e-16)
