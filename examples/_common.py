"""Shared helpers of the figure scripts: materials, physical axes, output files.

Every figure script in this folder defines ``main(out, fast=False)``, which writes a
PNG and the CSV behind it into the folder `out` and returns a dict with the paths
and a one-line caption. Nothing here runs or writes on import.

Conventions (the paper's axes [Owens 2025, Figs. 1-4, SI]):

* time in seconds, ``time_s = t_model * tau0`` with ``tau0 = 22 s`` for foam and
  ``44 s`` for Carbopol (:data:`epply_pde.units.TAU0_FOAM`,
  :data:`~epply_pde.units.TAU0_CARBOPOL`, via :class:`~epply_pde.units.Scaling`);
* stress as :math:`\\sigma/\\sigma_y`, where :math:`\\sigma_y` is the model's yield
  stress :func:`epply_pde.analytic.yield_stress` of :math:`\\ell_0/\\ell_y`
  [Owens 2025, end matter]. It is exact for eps = 0. For eps > 0 the model has no
  true yield stress (the flow curve falls to zero below a rate of order eps); the
  same number is then the height of the plateau the flow curve shows above that
  rate, i.e. the yield stress of the same well without background fluidity;
* flow curves are collapsed by their own Herschel-Bulkley fit
  (:func:`epply_pde.units.fit_herschel_bulkley`): :math:`\\sigma/\\sigma_y^{HB}`
  against :math:`\\dot\\gamma/\\dot\\gamma^*`, :math:`\\dot\\gamma^* =
  (\\sigma_y^{HB}/k)^{1/n}`;
* strain: one model strain unit is one unit of physical strain (``strain_scale =
  1``, so a "1 %" step is a model step of 0.01 with :math:`\\ell_y = 1`); the
  paper compares strains one to one. :mod:`em_carbopol` shows the other choice;
* conditioning at :math:`\\dot\\gamma = 0.01` until steady, training for
  :math:`t_{train} = 1` at zero stress [Owens 2025, SI parameter table].

Gaps in the core API worked around here: a run that starts from a
:class:`~epply_pde.protocols.Result` needs that result's own grid
(:func:`continue_grid`), and the strain column of such a run mixes relative and
absolute strains (:mod:`si_startup` takes the strain as rate * time).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from epply_pde import EPPLY, analytic
from epply_pde.atomic import save_figure, write_csv
from epply_pde.protocols import ResidualStressProbe
from epply_pde.units import TAU0_CARBOPOL, TAU0_FOAM, Scaling

#: the conditioning rate and training time of every simulation [Owens 2025, SI]
CONDITIONING_RATE = 0.01
T_TRAIN = 1.0
#: PNG resolution: the gallery (full) and the CI run (fast)
DPI_FULL = 110
DPI_FAST = 50


@dataclasses.dataclass(frozen=True)
class Material:
    """One of the paper's simulated materials [Owens 2025, SI parameter table].

    Attributes:
        key: a short name
        label: a readable name for legends
        model: the EP-PLY parameters (model units, l_y = G = 1)
        tau0: seconds per model time unit
        sigma_y_pa: the measured yield stress the paper quotes for the sample [Pa]
            (None where it quotes none)
    """

    key: str
    label: str
    model: EPPLY
    tau0: float
    sigma_y_pa: float | None = None

    @property
    def sigma_y(self) -> float:
        """The model yield stress used to normalise stresses (see module)."""
        return yield_stress(self.model)

    @property
    def scaling(self) -> Scaling:
        """Model to physical units: tau0 [s], Pa from the quoted sigma_y (else
        stresses in units of sigma_y), strain one to one."""
        pa = self.sigma_y_pa if self.sigma_y_pa is not None else 1.0
        return Scaling.from_yield_stress(self.sigma_y, pa, self.tau0)

    def replace(self, **changes) -> Material:
        """A copy with model parameters changed (``l0``, ``eps``, ``nu``)."""
        return dataclasses.replace(self, model=self.model.replace(**changes))

    def describe(self) -> str:
        p = self.model.parameters
        return (
            f"nu={p['nu']:g}, eps={p['eps']:g}, l0/l_y={self.model.l0:g}, "
            f"tau0={self.tau0:g} s"
        )


def _power_law(nu, eps, l0):
    return EPPLY.from_params("power_law", nu=nu, eps=eps, l0=l0)


#: the four materials of the parameter table [Owens 2025, SI]
MATERIALS = {
    # Figs. 1b,d and 3; sigma_y = 12 Pa [Fig. 1 caption]
    "young_foam": Material(
        "young_foam", "young foam", _power_law(2, 0.007, 0.8), TAU0_FOAM, 12.0
    ),
    # Fig. 4b; sigma_y = 10 Pa [Fig. 4 caption]
    "old_foam": Material(
        "old_foam", "old foam", _power_law(2, 5e-4, 0.35), TAU0_FOAM, 10.0
    ),
    # Fig. 2 uses eps = 0, the end-matter Carbopol panel eps = 0.01; 10 Pa [EM]
    "carbopol": Material(
        "carbopol", "standard Carbopol", _power_law(2, 0.01, 0.65), TAU0_CARBOPOL, 10.0
    ),
    # Fig. SI-directionality
    "mixed_carbopol": Material(
        "mixed_carbopol",
        "highly mixed Carbopol",
        _power_law(2, 0.0034, 0.5),
        TAU0_CARBOPOL,
    ),
}


def yield_stress(model: EPPLY) -> float:
    """The model's yield stress G l_y sigma_y(l0/l_y) [Owens 2025, end matter]."""
    return float(
        model.modulus * model.l_y * analytic.yield_stress(model.l0 / model.l_y)
    )


# ------------------------------------------------------------------ simulations


def accuracy_level(fast: bool) -> str:
    """The accuracy level: "fast" for CI, "default" for the gallery."""
    return "fast" if fast else "default"


def times_s(t_min_s, t_max_s, per_decade):
    """Geometric times [s] from `t_min_s` to `t_max_s`."""
    n = max(2, int(math.ceil(per_decade * math.log10(t_max_s / t_min_s))) + 1)
    return np.geomspace(t_min_s, t_max_s, n)


def readings(
    material: Material,
    steps,
    t_s,
    *,
    rate=CONDITIONING_RATE,
    t_train=T_TRAIN,
    fast=False,
):
    """Reading stress / sigma_y at times `t_s` [s] after each step strain.

    Uses the exact survivor sum of :meth:`ResidualStressProbe.reading_stress`,
    with one conditioning and training shared by all the steps.

    Returns:
        array (len(steps), len(t_s))
    """
    t_model = material.scaling.time_model(t_s)
    steps = [float(s) for s in steps]
    probe = ResidualStressProbe(rate, t_train, steps[0], float(t_model[-1]))
    s = probe.reading_stress(
        material.model, t_model, steps=steps, accuracy=accuracy_level(fast)
    )  # conditioning and training once for all the steps
    return np.atleast_2d(s) / material.sigma_y


def continue_grid(result):
    """The grid to pass to ``Protocol.run(grid=...)`` when it starts from `result`.

    ``Protocol.run(initial=result)`` otherwise builds a fresh grid whose size need
    not match the result's lattice (a ValueError from py-pde).
    """
    return result.final_state.grid


# ------------------------------------------------------------------ plotting


def pyplot():
    """matplotlib.pyplot on a non-interactive backend (imported on first use)."""
    from epply_pde.plotting import _pyplot

    plt = _pyplot()
    plt.rcParams.update(
        {
            "font.size": 8,
            "axes.titlesize": 8,
            "axes.labelsize": 8,
            "legend.fontsize": 6.5,
            "xtick.labelsize": 7,
            "ytick.labelsize": 7,
        }
    )
    return plt


TIME_LABEL = r"time since the step $\hat t$ [s]"
STRESS_LABEL = r"$\sigma/\sigma_y$"


def reading_axes(ax, *, signed=False, linthresh=1e-3):
    """Log time axis [s] and sigma/sigma_y (log, or symlog for signed stress)."""
    ax.set_xscale("log")
    if signed:
        ax.set_yscale("symlog", linthresh=linthresh, linscale=0.6)
        ax.axhline(0, color="0.6", lw=0.5)
    else:
        ax.set_yscale("log")
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(STRESS_LABEL + (" (symlog)" if signed else ""))


def pa_axis(ax, sigma_y_pa):
    """A right-hand axis in Pa for sigma/sigma_y, with the quoted sigma_y [Pa]."""
    sec = ax.secondary_yaxis(
        "right", functions=(lambda v: v * sigma_y_pa, lambda v: v / sigma_y_pa)
    )
    if ax.get_yscale() == "symlog":
        thresh = ax.yaxis.get_transform().linthresh
        sec.set_yscale("symlog", linthresh=thresh * sigma_y_pa, linscale=0.6)
    else:
        sec.set_yscale(ax.get_yscale())
    sec.set_ylabel(rf"$\hat\sigma$ [Pa] ($\hat\sigma_y$ = {sigma_y_pa:g} Pa)")
    return sec


def rise(stress):
    """sigma_max / sigma(first time) - 1 of reading curves (rows): 0 if the
    reading is monotonic."""
    s = np.atleast_2d(stress)
    return s.max(axis=1) / s[:, 0] - 1.0


def panel_label(ax, letter):
    """The paper's panel letter in the upper left corner."""
    ax.text(
        0.02,
        0.97,
        f"({letter})",
        transform=ax.transAxes,
        va="top",
        fontweight="bold",
        bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1},
        zorder=10,
    )


def step_colors(n, cmap="viridis"):
    """`n` colours along a sequential colour map (small to large)."""
    plt = pyplot()
    return [plt.get_cmap(cmap)(v) for v in np.linspace(0.0, 0.85, n)]


def colored_line(ax, x, y, c, *, cmap="inferno", lw=1.8, norm=None):
    """A line through (x, y) coloured by `c` (normalised by `norm`, default its
    maximum): the paper's P(l) curves coloured by the local yielding r P."""
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    x, y, c = (np.asarray(v, float) for v in (x, y, c))
    pts = np.column_stack([x, y]).reshape(-1, 1, 2)
    segs = np.concatenate([pts[:-1], pts[1:]], axis=1)
    cmid = 0.5 * (c[1:] + c[:-1])
    norm = norm or Normalize(0.0, float(np.max(c)) or 1.0)
    lc = LineCollection(segs, cmap=cmap, norm=norm, linewidths=lw)
    lc.set_array(cmid)
    ax.add_collection(lc)
    ax.autoscale_view()
    return lc


def busy_range(x, values, frac=1e-3, pad=0.05):
    """The x-range where any of the rows of `values` exceeds `frac` of its max."""
    prof = np.max(np.abs(np.atleast_2d(values)), axis=0)
    idx = np.nonzero(prof > frac * prof.max())[0]
    lo, hi = x[idx[0]], x[idx[-1]]
    w = hi - lo
    return lo - pad * w, hi + pad * w


# ------------------------------------------------------------------ output


def output_folder(out) -> Path:
    """The output folder, created if missing.

    Raises:
        NotADirectoryError: if `out` exists and is not a folder
    """
    p = Path(out)
    if p.exists() and not p.is_dir():
        msg = f"output folder {p} exists and is not a folder; give a folder"
        raise NotADirectoryError(msg)
    p.mkdir(parents=True, exist_ok=True)
    return p


def save_png(fig, out, name, fast) -> Path:
    """Save `fig` as ``<out>/<name>.png`` (atomically) and close it."""
    plt = pyplot()
    path = save_figure(fig, output_folder(out) / f"{name}.png", dpi=_dpi(fast))
    plt.close(fig)
    return path


def _dpi(fast):
    return DPI_FAST if fast else DPI_FULL


class Table:
    """The long-format CSV behind a figure: one row per plotted point.

    Columns: ``panel, series, x, y``; what x and y are in each panel is written
    in ``# panel ...`` comment lines at the top.
    """

    def __init__(self):
        self.rows: list[tuple] = []
        self.axes: dict[str, tuple[str, str]] = {}

    def panel(self, panel, x, y):
        """Declare what x and y mean in `panel`."""
        self.axes[panel] = (x, y)

    def add(self, panel, series, x, y):
        if panel not in self.axes:
            msg = f"panel {panel!r} was not declared with Table.panel()"
            raise KeyError(msg)
        for xi, yi in zip(np.ravel(x), np.ravel(y), strict=True):
            # 7 significant digits: the CSVs stay small, the plots need fewer
            self.rows.append((panel, series, f"{xi:.7g}", f"{yi:.7g}"))

    def write(self, out, name, comments=()) -> Path:
        notes = [*comments]
        notes += [f"panel {p}: x = {x}; y = {y}" for p, (x, y) in self.axes.items()]
        return write_csv(
            output_folder(out) / f"{name}.csv",
            ["panel", "series", "x", "y"],
            self.rows,
            comments=notes,
        )


def read_table(path):
    """Read a :class:`Table` CSV back: {(panel, series): (x, y)} (for tests)."""
    import csv

    data: dict[tuple[str, str], list[list[float]]] = {}
    with open(path) as fh:
        rows = csv.DictReader(line for line in fh if not line.startswith("#"))
        for r in rows:
            xs, ys = data.setdefault((r["panel"], r["series"]), [[], []])
            xs.append(float(r["x"]))
            ys.append(float(r["y"]))
    return {k: (np.array(v[0]), np.array(v[1])) for k, v in data.items()}


def thin(x, y, lim=(-3.0, 3.0), n=240):
    """(x, y) restricted to `lim` and subsampled to about `n` points, for CSVs of
    P(l) curves (the plots use every cell)."""
    x, y = np.asarray(x), np.asarray(y)
    keep = np.nonzero((x >= lim[0]) & (x <= lim[1]))[0]
    stride = max(1, len(keep) // n)
    keep = keep[::stride]
    return x[keep], y[keep]


def write_grid_csv(out, name, t_s, x, values, *, comment, max_cols=121, max_rows=90):
    """A kymograph as a CSV: first column time [s], one column per strain l
    (subsampled to at most `max_cols` strains and `max_rows` times)."""
    t_s, x, values = np.asarray(t_s), np.asarray(x), np.asarray(values)
    ci = np.unique(np.linspace(0, len(x) - 1, min(max_cols, len(x))).astype(int))
    ri = np.unique(np.linspace(0, len(t_s) - 1, min(max_rows, len(t_s))).astype(int))
    header = ["time_s"] + [f"l={x[i]:.4g}" for i in ci]
    rows = [[f"{t_s[j]:.7g}"] + [f"{v:.6g}" for v in values[j, ci]] for j in ri]
    return write_csv(
        output_folder(out) / f"{name}.csv", header, rows, comments=[comment]
    )


def cli(main, doc):
    """The command line of a figure script: ``--out FOLDER [--fast]``."""
    import argparse

    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("--out", default="figures", help="output folder")
    parser.add_argument("--fast", action="store_true", help="low resolution (CI)")
    args = parser.parse_args()
    res = main(args.out, fast=args.fast)
    for p in res["files"]:
        print(p)
    print(res["caption"])
