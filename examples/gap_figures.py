"""The three figures of docs/gap.md: EP-PLY across the rheometer gap.

    python examples/gap_figures.py --out docs/gap [--fast]

1. ``couette_plug.png``: a Couette cell (R_o/R_i = 1.5) of a true yield-stress
   material (nu = 2, eps = 0, l0 = 0.5), presheared, then sheared at an apparent
   rate of 0.01: the stress against the 1/r^2 profile and the yield stress, and
   the local rates against the flow curve's (the inverse of ``flow_curve`` at the
   local stress), with the plug's edge at sigma(r) = sigma_y.
2. ``transient_band.png``: a seeded start-up (perturbation 1e-3, cooperativity
   0.05, which damps the short modes) of a brittle material (eps = 0, l0 = 0.3):
   a kymograph of the local rate's departure from
   the wall's, and the growth of its first mode against the tangent-linear
   theory (:mod:`epply_pde.gap.stability`), beside the stress.
3. ``cooperativity.png``: steady planar flow of the young foam beside a wall
   that fluidises (m = 3), for several cooperativity lengths: the fluidity
   profile against the Bocquet-Colin-Ajdari equation's cosh.

``--fast`` runs coarse versions (fewer layers, the "fast" accuracy) for CI.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

import epply_pde as ep
from epply_pde import analytic
from epply_pde.protocols import Protocol, Record, Shear, StartUp


def couette_plug(fast: bool = False):
    """The Couette plug run and what it is compared with."""
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.0, l0=0.5)
    cells, duration = (8, 600.0) if fast else (32, 3000.0)
    gap = ep.Gap(cells=cells, geometry="couette", radius_ratio=1.5)
    proto = Protocol([Shear(0.5, 40.0, record=Record(points=2)),
                      Shear(0.01, duration, record=Record(spacing="linear",
                                                          points=20))])  # fmt: skip
    acc = ep.LEVELS["fast"].replace(rtol=1e-3 if fast else 1e-5)
    res = proto.run(model, accuracy=acc, gap=gap)
    sigma_y = analytic.yield_stress(model.l0)
    rates = np.geomspace(1e-7, 1.0, 200)
    curve = ep.flow_curve(model, rates)
    return model, gap, res, sigma_y, (rates, curve)


def plot_couette_plug(path, fast=False):
    from epply_pde.plotting import _pyplot

    _, gap, res, sigma_y, (rates, curve) = couette_plug(fast)
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
    rho = gap.radius(gap.positions)
    fine = np.linspace(1.0, gap.kappa, 200)
    inner = res["stress"][-1]
    ax1.plot(rho, res.profiles["stress"][-1] / sigma_y, "o", label="layers")
    ax1.plot(fine, inner / fine**2 / sigma_y, "-", label=r"$\sigma_i (R_i/r)^2$")
    ax1.axhline(1.0, color="k", lw=0.8, ls=":", label=r"$\sigma_y$")
    edge = math.sqrt(inner / sigma_y)
    for ax in (ax1, ax2):
        ax.axvline(edge, color="grey", lw=0.8, ls="--")
        ax.set_xlabel(r"$r/R_i$")
    ax1.set_ylabel(r"$\sigma/\sigma_y$")
    ax1.legend(fontsize=8)
    local = res.profiles["shear_rate"][-1]
    stress = res.profiles["stress"][-1]
    predicted = np.where(stress > sigma_y, np.interp(stress, curve, rates), 0.0)
    ax2.plot(rho, local, "o", label="layers")
    ax2.plot(rho, predicted, "-", label="flow curve at the local stress")
    ax2.set_yscale("symlog", linthresh=1e-4)
    ax2.set_ylabel("local shear rate")
    ax2.set_title("plug beyond the dashed line, where sigma(r) = sigma_y", fontsize=8)
    ax2.legend(fontsize=8)
    fig.savefig(path, dpi=50 if fast else 120)
    return res


def transient_band(fast: bool = False):
    """The seeded start-up and its tangent-linear growth."""
    from epply_pde.gap.geometry import dct_amplitudes, perturbation_factors
    from epply_pde.gap.stability import mode_wavenumber, tangent_linear

    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.0, l0=0.3)
    rate, cells, xi = 0.05, (8 if fast else 32), 0.05
    gap = ep.Gap(cells=cells, perturbation=1e-3, seed=3, cooperativity=xi)
    acc = "fast" if fast else "default"
    res = StartUp(rate, 8.0, initial="post_hop", points=160).run(
        model, accuracy=acc, gap=gap
    )
    t, first = np.unique(res["time"], return_index=True)
    amp = dct_amplitudes(res.profiles["shear_rate"][first])[:, 1]
    amp /= dct_amplitudes(perturbation_factors(gap) - 1.0)[1]
    k = mode_wavenumber(1, cells)
    tl = tangent_linear(model, rate, t, wavenumber=k, cooperativity=xi)
    return res, t, first, amp, tl, rate


def plot_transient_band(path, fast=False):
    from epply_pde.plotting import _lin_edges, _pyplot

    res, t, first, amp, tl, rate = transient_band(fast)
    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.5, 3.8), layout="constrained")
    moving = t > 0  # (at t = 0 the wall is still at rest)
    rel = res.profiles["shear_rate"][first][moving] / rate - 1.0
    top = np.abs(rel).max()
    edges = _lin_edges(res.positions), _lin_edges(t[moving] * rate)
    mesh = ax1.pcolormesh(*edges, rel, cmap="RdBu_r", vmin=-top, vmax=top)
    fig.colorbar(mesh, ax=ax1, label=r"$\dot\gamma(y)/\dot\Gamma - 1$")
    ax1.set_xlabel("y")
    ax1.set_ylabel("wall strain")
    ax2.semilogy(t * rate, np.abs(amp), "o", ms=3, label="gap: mode 1")
    ax2.semilogy(t * rate, np.abs(tl["rate_perturbation"]), "-",
                 label="tangent-linear theory")  # fmt: skip
    ax2.set_xlabel("wall strain")
    ax2.set_ylabel(r"$|\delta\dot\gamma_1|$ per unit perturbation")
    ax2.set_ylim(1e-4 * np.abs(amp).max(), 3 * np.abs(amp).max())
    twin = ax2.twinx()
    twin.plot(t * rate, res["stress"][first], "k-", lw=0.8)
    twin.set_ylabel("wall stress", fontsize=8)
    ax2.legend(fontsize=8, loc="lower right")
    fig.savefig(path, dpi=50 if fast else 120)
    return res


def cooperativity(fast: bool = False):
    """Steady fluidity profiles beside a fluidising wall, for several xi."""
    model = ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8)
    cells = 16 if fast else 48
    out = {}
    for xi in (0.0, 0.05, 0.1, 0.2):
        gap = ep.Gap(cells=cells, cooperativity=xi, walls=(3.0, "no-flux"))
        res = Protocol([Shear(0.1, until_steady=True)]).run(
            model, accuracy="fast", gap=gap
        )
        out[xi] = res
    return out


def plot_cooperativity(path, fast=False):
    from epply_pde.plotting import _pyplot

    runs = cooperativity(fast)
    model = next(iter(runs.values())).model
    rates = np.geomspace(1e-4, 10.0, 300)
    curve = ep.flow_curve(model, rates)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
    fine = np.linspace(0.0, 1.0, 200)
    for xi, res in runs.items():
        stress = res.profiles["stress"][-1]
        f = res.profiles["shear_rate"][-1] / stress
        bulk = np.interp(stress[0], curve, rates) / stress[0]  # g(sigma)/sigma
        line = ax.plot(res.positions, f / bulk, "o", ms=3, label=f"xi = {xi:g}")[0]
        if xi > 0:  # BCA with f = 3 f_b at the wall, no flux at the far one
            bca = 1.0 + 2.0 * np.cosh((1.0 - fine) / xi) / np.cosh(1.0 / xi)
            ax.plot(fine, bca, "-", color=line.get_color(), lw=0.8)
    ax.set_xlabel("y (0: the fluidising wall, m = 3)")
    ax.set_ylabel(r"fluidity $\dot\gamma/\sigma$ / the bulk's")
    ax.set_title("steady flow; lines: the Bocquet-Colin-Ajdari equation", fontsize=8)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=50 if fast else 120)
    return runs


def main(out, fast: bool = False) -> dict:
    """Write the three figures into `out`; returns their results."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return {
        "couette_plug": plot_couette_plug(out / "couette_plug.png", fast),
        "transient_band": plot_transient_band(out / "transient_band.png", fast),
        "cooperativity": plot_cooperativity(out / "cooperativity.png", fast),
    }


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/gap")
    ap.add_argument("--fast", action="store_true")
    args = ap.parse_args()
    main(args.out, fast=args.fast)
