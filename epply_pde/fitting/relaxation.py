"""Fitting a relaxation curve (stress or G(t)) after a stated test, alone or
jointly with a flow curve.

The test is a :class:`~epply_pde.protocols.ResidualStressProbe` in SI units: rate
[1/s] (0: a step from the fully relaxed rest state), t_train [s], step [strain;
None: unknown, read as linear response, modulus data only] and t_read [s] (the
reading's length; the data's last time if longer). It is converted to model units
with the fit's current scales at every evaluation
(:func:`~epply_pde.fitting.readings.probe_in_model_units`). From rest the reading is
an exact quadrature; after conditioning it is the probe's fast path at
``options.accuracy``, and the best start is refined to ``options.check_accuracy``
by a defect correction (:func:`~epply_pde.fitting.optimise.refine`: the fast
problem plus the check-minus-fast residuals at the fast optimum, polished at the
fast cost, two evaluations at the check accuracy); the errors and the rms are
computed at the check accuracy. The probe keeps the trained states it computed
(one per material, probe and accuracy), so a stress scale, the screen's profiled
candidates and the final check reuse them.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping

import numpy as np

from ..wells import well_parameters
from .optimise import (
    distinct_starts,
    multistart,
    refine_to_check,
    resolve_options,
    run_many,
    screen_one,
)
from .problem import Problem, check_curve, setup
from .readings import accuracy_name, check_probe, describe_probe
from .uncertainty import assemble

__all__ = ["fit_relaxation"]


def thin(t, points_per_decade):
    """Indices of about `points_per_decade` log-spaced points (all if None)."""
    if points_per_decade is None or points_per_decade <= 0:
        return np.arange(len(t))
    lt = np.log10(t)
    n = max(2, int(math.ceil((lt[-1] - lt[0]) * points_per_decade)) + 1)
    if n >= len(t):
        return np.arange(len(t))
    targets = np.linspace(lt[0], lt[-1], n)
    return np.unique(np.clip(np.searchsorted(lt, targets), 0, len(t) - 1))


def fit_relaxation(
    times_s,
    values,
    *,
    kind: str = "modulus",
    probe=None,
    nu: float | None = 2.0,
    well: str = "power_law",
    flow_curve: tuple | None = None,
    solvent: bool = False,
    fixed: Mapping[str, float] | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    options=None,
    posterior=False,
    source: dict | None = None,
):
    """Fit EP-PLY to a relaxation curve (stress or G(t)) after a known test.

    Args:
        times_s: times since the step [s], positive and increasing
        values: the stress [Pa] (kind="stress") or the relaxation modulus G(t)
            [Pa] (kind="modulus"), positive
        kind: "stress" or "modulus"
        probe: the test, a ResidualStressProbe(rate [1/s], t_train [s], step
            [strain] or None, t_read [s]); default: a step of unknown size from
            the rest state, read as linear response (modulus data)
        nu: the well incline, held fixed (default 2, the paper's value); None to
            fit it (a relaxation curve alone constrains it weakly; a joint fit
            takes it from the flow curve's shape)
        well: the well name
        flow_curve: optional (rates [1/s], stress [Pa]) of the same material: a
            joint fit with every parameter shared and strain_scale fitted
        solvent: with `flow_curve`: fit a solvent viscosity eta_s too
        fixed, bounds: as for :func:`fit_flow_curve`
        options: a :class:`FitOptions` (accuracy, check_accuracy,
            points_per_decade, refine_evaluations, starts, ...)
        posterior: True or a :class:`PosteriorOptions` (see
            :mod:`epply_pde.fitting.posterior`)
        source: where the data came from (written to the JSON)

    Returns:
        FitResult with kind "relaxation" or "joint"
    """
    from ..protocols import ResidualStressProbe

    opts = resolve_options(options)
    if kind not in ("stress", "modulus"):
        raise ValueError(f"kind={kind!r}: use 'stress' or 'modulus'")
    joint = flow_curve is not None
    if solvent and not joint:
        msg = (
            "the solvent term needs a flow curve (flow_curve=(rates, stress)): it "
            "adds no stress at the zero rate of a relaxation"
        )
        raise ValueError(msg)
    fixed = dict(fixed or {})
    shape = well_parameters(well)
    if nu is not None and "nu" in shape:
        fixed.setdefault("nu", nu)
    n_free = len(shape) + 3 + joint - len(fixed)
    t_all, v_all = check_curve(times_s, values, "times_s", "values",
                               max(4, n_free + 2))  # fmt: skip
    bad = np.nonzero(np.diff(t_all) <= 0)[0]
    if bad.size:
        i = bad[0] + 1
        msg = (
            f"times_s[{i}] = {t_all[i]:g} is not after times_s[{i - 1}] = "
            f"{t_all[i - 1]:g}; times must increase strictly"
        )
        raise ValueError(msg)
    if probe is None:
        probe = ResidualStressProbe(0.0, 0.0, None, float(t_all[-1]))
    probe = check_probe(probe)
    if probe.step is None and kind == "stress":
        msg = (
            "stress data need the step strain: give probe=ResidualStressProbe("
            "rate, t_train, STEP, t_read) (or --step)"
        )
        raise ValueError(msg)
    probe = dataclasses.replace(probe, t_read=max(probe.t_read, float(t_all[-1])))
    conditioned = probe.rate != 0
    keep = thin(t_all, opts.points_per_decade)
    t, v = t_all[keep], v_all[keep]
    flow = None
    if joint:
        try:
            rates, stress = flow_curve
        except (TypeError, ValueError):
            raise ValueError(
                "flow_curve must be a pair (rates [1/s], stress [Pa])"
            ) from None
        flow = check_curve(rates, stress, "flow rates", "flow stress", 4)
    free = (*shape, "l0", "tau0", "stress_scale")
    if joint:
        free = free + ("strain_scale",) + (("eta_s",) if solvent else ())
    names, fixedd, lo, hi = setup(well, free, {"strain_scale": 1.0, "eta_s": 0.0},
                                  bounds, fixed)  # fmt: skip
    problem = Problem(
        well, names, tuple(fixedd.items()), lo, hi, flow=flow, relax=(t, v),
        kind=kind, probe=probe, accuracy=opts.accuracy,
        nodes_per_decade=opts.nodes_per_decade,
    )  # fmt: skip
    t0 = time.perf_counter()
    rng = np.random.default_rng(opts.seed)
    hb = None
    guess = {"nu": 2.0, "l0": 0.65, "eps": 0.01, "tau": 1.0, "width": 0.05,
             "eta_s": 0.0, "strain_scale": 1.0}  # fmt: skip
    if joint:
        from ..units import fit_herschel_bulkley

        hb = fit_herschel_bulkley(*flow)
        guess["nu"] = float(np.clip(1.0 / hb.n - 1.0, 0.15, 5.0))
    # the terminal time tau0/eps: about a tenth of the last time measured
    guess["tau0"] = 0.3 * float(t[-1]) / math.sqrt(10.0) * guess["eps"]
    guess["stress_scale"] = float(v[0])
    guess.update(fixedd)
    candidates = [problem.transformed(guess)]
    for _ in range(opts.screen_size(8 if conditioned else 24) - 1):
        c = dict(guess)
        c["l0"] = math.exp(rng.uniform(math.log(0.2), math.log(1.5)))
        c["eps"] = math.exp(rng.uniform(math.log(1e-4), math.log(0.3)))
        c["tau0"] = math.exp(rng.uniform(math.log(t[0] / 30), math.log(t[-1] * 3)))
        c["nu"] = guess["nu"] * math.exp(rng.uniform(-0.3, 0.3))
        c["tau"] = math.exp(rng.uniform(math.log(0.1), math.log(10)))
        c["width"] = math.exp(rng.uniform(math.log(0.01), math.log(0.3)))
        if joint:
            c["strain_scale"] = math.exp(rng.uniform(math.log(0.01), math.log(1.0)))
            c["stress_scale"] = guess["stress_scale"] * c["strain_scale"]
        c.update(fixedd)
        candidates.append(problem.transformed(c))
    ts = time.perf_counter()
    screened = run_many(screen_one, [(problem, c) for c in candidates], opts.executor)
    chosen = distinct_starts(screened, opts.starts)
    opts.say(f"screened {len(candidates)} candidates in "
             f"{time.perf_counter() - ts:.1f} s; polishing {len(chosen)}")  # fmt: skip
    x, polished, best = multistart(problem, chosen, opts)
    check = dataclasses.replace(problem, accuracy=opts.check_accuracy)
    refine_note = None
    if conditioned and accuracy_name(opts.accuracy) != accuracy_name(
        opts.check_accuracy
    ):
        # the conditioned probe runs on a grid: the fast optimum is refined with a
        # few steps at the check accuracy, which the errors and the rms use
        x, polished, best, refine_note = refine_to_check(
            check, problem, x, polished, opts
        )
    # final check at the check accuracy, on all the data
    r = check.residuals(x, exact=True)
    J = check.jacobian(x, central=not conditioned)
    vals = problem.natural(x)
    full = check.relax_model(vals, times=t_all)
    r_all = np.log(np.maximum(full, 1e-300)) - np.log(v_all)
    rms_by = {"relaxation": float(np.sqrt(np.mean(r_all**2)))}
    rf = None
    if joint:
        rf = check.flow_parts(vals, True)[0]
        rms_by["flow_curve"] = float(np.sqrt(np.mean(rf**2)))
    notes = [
        f"probe: {describe_probe(probe)}",
        f"fitted {len(t)} of {len(t_all)} points (about {opts.points_per_decade} "
        "per decade); the rms uses all",
    ]
    if "nu" in fixedd:
        notes.append(f"nu is fixed to {fixedd['nu']:g}")
    if not joint:
        notes.append(
            "strain_scale is fixed to 1: a relaxation curve determines the modulus "
            "stress_scale/strain_scale and tau0, not the yield stress"
        )
    if refine_note:
        notes.append(refine_note)
    result = assemble(
        problem, "joint" if joint else "relaxation", x, polished, best,
        time.perf_counter() - t0, r=r, J=J, rms_by_curve=rms_by, hb=hb,
        seed=opts.seed, notes=notes, source=source,
    )  # fmt: skip
    overall = r_all if rf is None else np.concatenate([r_all, rf])
    result = dataclasses.replace(
        result,
        rms_log_residual=float(np.sqrt(np.mean(overall**2))),
        data={**result.data, "times": t_all, "values": v_all},
    )
    if posterior:
        from .posterior import attach_posterior

        result = attach_posterior(result, posterior, opts, problem=check)
    opts.say(
        f"done in {result.runtime:.1f} s: rms log residual "
        f"{result.rms_log_residual:.4g}"
    )
    return result
