"""Fit EP-PLY to the shipped measured data; write the figures and tables of
docs/fitting.md.

* Carbopol in glycerin at 20, 30 and 40 C (flow curves): the free EP-PLY fit with a
  solvent term eta_s*rate, the same without the solvent term, the paper's Carbopol
  well and rebirth width (nu = 2, l0 = 0.65 [Owens 2025, SI table]) with only
  eps and the scales free, and Herschel-Bulkley;
* shaving foam (relaxation modulus G(t), step not reported): linear response of
  the rest state (no conditioning), and of a state conditioned at 10 1/s and
  trained 100 s, the paper's typical protocol [Owens 2025, SI "Experiment
  parameters"] (an assumption: the data's protocol is not reported).

and two further sections:

* a joint fit of a flow curve and SAOS (G', G'') of one material, both synthetic
  (no measured SAOS ships): the flow curve sees stress_scale and tau0/strain_scale,
  SAOS the modulus stress_scale/strain_scale and tau0, so together they give
  every parameter; recovered against the truth;
* the posterior of the foam's rest-state fit (emcee) and its corner plot.

Run ``python examples/fit_measured_data.py [out_folder] [--only PART,...]``
(default docs/fitting; parts shipped, joint, posterior; all by default): the
shipped data take about five minutes on two cores, joint and posterior about a
minute. Importing this module does nothing.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
CARBOPOL = DATA / "carbopol_glycerin_flow_curves.csv"
FOAM = DATA / "shaving_foam_relaxation.tsv"
SAMPLES = ("T_20", "T_30", "T_40")
PAPER_CARBOPOL = {"nu": 2.0, "l0": 0.65}
ASSUMED_PROBE = {"rate": 10.0, "t_train": 100.0}
# the synthetic material of the joint fit (model units, then the scales)
JOINT_TRUTH = {"nu": 2.0, "eps": 0.01, "l0": 0.6, "tau0": 20.0,
               "stress_scale": 50.0, "strain_scale": 0.1}  # fmt: skip
PARTS = ("shipped", "joint", "posterior")  # shipped: the Carbopol and the foam


def fit_carbopol(progress=print):
    """{sample: {variant: FitResult}} for the three temperatures."""
    from epply_pde.datafiles import read_flow_curve
    from epply_pde.fitting import FitOptions, fit_flow_curve

    out = {}
    for sid in SAMPLES:
        d = read_flow_curve(CARBOPOL, sample=sid)
        src = {"path": "examples/data/" + CARBOPOL.name, "sample": sid}
        variants = {
            "default": {},
            "paper_nu_l0": {"solvent": True, "fixed": PAPER_CARBOPOL},
        }
        out[sid] = {}
        for name, kw in variants.items():
            progress(f"Carbopol {sid}, {name}")
            out[sid][name] = fit_flow_curve(
                d.rates, d.stress, options=FitOptions(progress=progress), source=src,
                **kw,
            )  # fmt: skip
    return out


def fit_foam(progress=print):
    """{variant: FitResult} for the foam relaxation modulus."""
    from epply_pde.datafiles import read_relaxation
    from epply_pde.fitting import FitOptions, fit_relaxation
    from epply_pde.protocols import ResidualStressProbe

    d = read_relaxation(FOAM)
    src = {"path": "examples/data/" + FOAM.name}
    out = {}
    progress("foam, linear response of the rest state")
    opts = FitOptions(progress=progress)
    out["rest"] = fit_relaxation(d.times, d.values, options=opts, source=src)
    progress("foam, linear response after conditioning 10 1/s, training 100 s")
    out["conditioned"] = fit_relaxation(
        d.times,
        d.values,
        probe=ResidualStressProbe(**ASSUMED_PROBE, step=None, t_read=d.times[-1]),
        options=opts,
        source=src,
    )
    return out


def synthetic_joint_data(seed=0, noise=0.01):
    """(rates, stress), (omega, G', G'') of JOINT_TRUTH with log-normal noise."""
    import numpy as np

    import epply_pde as ep
    from epply_pde.response import saos

    t = JOINT_TRUTH
    m = ep.EPPLY.from_params("power_law", nu=t["nu"], eps=t["eps"], l0=t["l0"])
    rng = np.random.default_rng(seed)

    def noisy(v):
        return v * np.exp(noise * rng.standard_normal(v.shape))

    g = np.geomspace(1e-3, 30.0, 14)
    fc = t["stress_scale"] * ep.flow_curve(m, g * t["tau0"] / t["strain_scale"])
    w = np.geomspace(1e-3, 10.0, 16)
    mod = saos(m, w * t["tau0"])
    modulus = t["stress_scale"] / t["strain_scale"]
    return (g, noisy(fc)), (w, noisy(modulus * mod.storage), noisy(modulus * mod.loss))


def fit_joint_example(progress=print):
    """The joint fit of the synthetic flow curve and SAOS."""
    from epply_pde.fitting import FitOptions, FlowCurve, SAOSCurve, fit_joint

    (g, fc), (w, gp, gpp) = synthetic_joint_data()
    progress("joint fit: synthetic flow curve + SAOS")
    return fit_joint(
        [FlowCurve(g, fc), SAOSCurve(w, gp, gpp)],
        options=FitOptions(progress=progress),
        source={"data": "synthetic, examples/fit_measured_data.py JOINT_TRUTH"},
    )


def fit_foam_posterior(progress=print):
    """The foam's rest-state fit with its posterior (emcee, seeded)."""
    from epply_pde.datafiles import read_relaxation
    from epply_pde.fitting import FitOptions, PosteriorOptions, fit_relaxation

    d = read_relaxation(FOAM)
    progress("foam, rest state, posterior")
    return fit_relaxation(
        d.times, d.values, options=FitOptions(progress=progress),
        posterior=PosteriorOptions(seed=0),
        source={"path": "examples/data/" + FOAM.name},
    )  # fmt: skip


def shown(fits):
    """{"solvent", "no_solvent", "paper_nu_l0": FitResult} of one sample: the two
    variants the default fit compared, and the paper's nu and l0."""
    compared = fits["default"].model_choice.variants
    return {
        "solvent": compared["solvent"].fit,
        "no_solvent": compared["no_solvent"].fit,
        "paper_nu_l0": fits["paper_nu_l0"],
    }


def _rows(label, variant, fit):
    rows = []
    for group in (fit.parameters, fit.derived):
        for p in group.values():
            rows.append([
                label, variant, p.name, p.value,
                "" if p.error is None else p.error, p.unit,
                "fixed" if p.fixed else ("at bound" if p.at_bound else ""),
            ])  # fmt: skip
    rows.append([label, variant, "rms_log_residual", fit.rms_log_residual, "", "", ""])
    hb = fit.herschel_bulkley
    if hb is not None:
        for name, v, e, u in zip(
            ("hb_sigma_y", "hb_k", "hb_n"),
            (hb.sigma_y, hb.k, hb.n),
            hb.errors,
            ("Pa", "Pa s^n", ""),
        ):
            rows.append([label, variant, name, v, e, u, ""])
        rows.append(
            [label, variant, "hb_rms_log_residual", hb.rms_log_residual, "", "", ""]
        )
    return rows


def plot_carbopol(fits):
    """Data, the three EP-PLY variants and HB, with residuals below."""
    import numpy as np

    from epply_pde.plotting import _pyplot

    plt = _pyplot()
    fig, axes = plt.subplots(
        2, 3, figsize=(12, 5.6), sharex=True, sharey="row",
        gridspec_kw={"height_ratios": [3, 1.3]}, layout="constrained",
    )  # fmt: skip
    styles = {
        "solvent": ("-", "C0", "EP-PLY + $\\eta_s\\dot\\gamma$"),
        "no_solvent": ("-.", "C2", "EP-PLY, no solvent term"),
        "paper_nu_l0": (":", "C3", "EP-PLY, $\\nu=2$, $\\ell_0=0.65$ fixed"),
    }
    for j, sid in enumerate(SAMPLES):
        ax, axr = axes[0, j], axes[1, j]
        curves = shown(fits[sid])
        main = curves["solvent"]
        g, s = main.data["rates"], main.data["stress"]
        fine = np.geomspace(g.min(), g.max(), 90)
        ax.loglog(g, s, "o", ms=3.5, mfc="none", c="k", label="data")
        for name, (ls, c, label) in styles.items():
            f = curves[name]
            ax.loglog(fine, f.flow_stress(fine), ls, c=c, lw=1.4, label=label)
            axr.semilogx(
                g, np.log(f.flow_stress(g) / s), ls, c=c, lw=1.0, marker=".", ms=3
            )
        hb = main.herschel_bulkley
        ax.loglog(fine, hb(fine), "--", c="C1", lw=1.2, label="Herschel-Bulkley")
        axr.semilogx(g, np.log(hb(g) / s), "--", c="C1", lw=1.0, marker=".", ms=3)
        axr.axhline(0, c="k", lw=0.6)
        ax.set_title(f"Carbopol in glycerin, {sid[2:]} °C", fontsize=9)
        text = (
            "\n".join(f"rms ln {k}: {curves[k].rms_log_residual:.4f}" for k in styles)
            + f"\nrms ln HB: {hb.rms_log_residual:.4f}"
        )
        ax.text(0.97, 0.03, text, transform=ax.transAxes, ha="right", fontsize=7)
        axr.set_xlabel("shear rate [1/s]")
    axes[0, 0].set_ylabel("stress [Pa]")
    axes[1, 0].set_ylabel("ln(model/data)")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    return fig


def plot_foam(fits):
    from epply_pde.plotting import _pyplot

    plt = _pyplot()
    fig, axes = plt.subplots(
        2, 2, figsize=(9.5, 5.2), sharex=True, sharey="row",
        gridspec_kw={"height_ratios": [3, 1.3]}, layout="constrained",
    )  # fmt: skip
    titles = {
        "rest": "linear response of the rest state",
        "conditioned": "after 10 1/s and 100 s training (assumed)",
    }
    for j, (name, fit) in enumerate(fits.items()):
        fit.plot(axes=[(axes[0, j], axes[1, j])])
        axes[0, j].set_title(f"shaving foam G(t): {titles[name]}", fontsize=9)
        if j:
            axes[0, j].set_ylabel("")
            axes[1, j].set_ylabel("")
    return fig


def main_more(out, parts, progress=print):
    """The joint fit and the posterior: JSON and PNG files into `out`."""
    from epply_pde.atomic import save_figure, write_text
    from epply_pde.fitting.plot import corner_plot
    from epply_pde.plotting import _pyplot

    plt = _pyplot()
    files, fits = [], {}
    if "joint" in parts:
        t0 = time.perf_counter()
        fit = fits["joint"] = fit_joint_example(progress)
        d = {"truth": JOINT_TRUTH, "fit": fit.to_dict(),
             "wall_s": round(time.perf_counter() - t0, 1)}  # fmt: skip
        files.append(write_text(out / "joint.json", json.dumps(d, indent=1) + "\n"))
        fig = fit.plot(title="joint fit: synthetic flow curve + SAOS")
        files.append(save_figure(fig, out / "joint_flow_saos.png", dpi=110))
        plt.close(fig)
    if "posterior" in parts:
        t0 = time.perf_counter()
        fit = fits["posterior"] = fit_foam_posterior(progress)
        d = {"fit": fit.to_dict(), "wall_s": round(time.perf_counter() - t0, 1)}
        files.append(
            write_text(out / "foam_posterior.json", json.dumps(d, indent=1) + "\n")
        )
        fig = corner_plot(fit.posterior)
        files.append(save_figure(fig, out / "foam_posterior_corner.png", dpi=100))
        plt.close(fig)
    return files, fits


def main(out=None, progress=print, parts=PARTS):
    """Fit everything and write PNG, CSV and JSON files into `out`."""
    from epply_pde import atomic
    from epply_pde.plotting import _pyplot

    out = Path(out) if out is not None else HERE.parent / "docs" / "fitting"
    unknown = [p for p in parts if p not in PARTS]
    if unknown:
        raise ValueError(f"parts {unknown}: choose from {', '.join(PARTS)}")
    t0 = time.perf_counter()
    more, fits = main_more(out, parts, progress)
    if "shipped" not in parts:
        progress(f"wrote {', '.join(str(f) for f in more)} in "
                 f"{time.perf_counter() - t0:.0f} s")  # fmt: skip
        return {"files": more, **fits}
    carbopol = fit_carbopol(progress)
    t1 = time.perf_counter()
    foam = fit_foam(progress)
    t2 = time.perf_counter()
    rows = []
    for sid, variants in carbopol.items():
        for name, fit in shown(variants).items():
            rows += _rows(sid, name, fit)
    for name, fit in foam.items():
        rows += _rows("foam", name, fit)
    header = ["data", "variant", "parameter", "value", "uncertainty", "unit", "note"]
    files = [atomic.write_csv(out / "fits.csv", header, rows)]
    summary = {
        "carbopol": {
            s: {k: f.to_dict() for k, f in v.items()} for s, v in carbopol.items()
        },
        "foam": {k: f.to_dict() for k, f in foam.items()},
        "runtime_s": {"carbopol": round(t1 - t0, 1), "foam": round(t2 - t1, 1)},
    }
    files.append(
        atomic.write_text(
            out / "fits.json", json.dumps(summary, indent=1, allow_nan=False) + "\n"
        )
    )
    plt = _pyplot()
    for name, fig in (
        ("carbopol_flow_curves.png", plot_carbopol(carbopol)),
        ("foam_relaxation.png", plot_foam(foam)),
    ):
        files.append(atomic.save_figure(fig, out / name, dpi=110))
        plt.close(fig)
    files = more + files
    progress(
        f"wrote {', '.join(str(f) for f in files)} in {time.perf_counter() - t0:.0f} s"
    )
    return {"files": files, "carbopol": carbopol, "foam": foam, **fits}


if __name__ == "__main__":
    args = sys.argv[1:]
    chosen = PARTS
    if "--only" in args:
        i = args.index("--only")
        chosen = tuple(args[i + 1].split(","))
        args = args[:i] + args[i + 2 :]
    main(args[0] if args else None, parts=chosen)
