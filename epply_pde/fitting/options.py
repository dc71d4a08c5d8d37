"""The options of a fit, one object for every data kind (Diffrax-style).

:class:`FitOptions` says what is fitted (the well, which parameters are held, the
bounds, the variants compared) and how the search runs (starts, accuracy, binning,
executors). Every fit function and every ``epply fit`` command takes the same
names with the same meanings; the JSON of a fit records the options it used
(:meth:`FitOptions.record`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

import numpy as np

from ..accuracy import resolve as resolve_accuracy
from ..wells import well_parameters
from .parameters import check_bounds, check_fixed

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from concurrent.futures import Executor

    from ..accuracy import Accuracy

__all__ = ["FitOptions", "resolve_options"]

#: nu of the paper, held where no curve determines the well's incline
NU_DEFAULT = 2.0


@dataclasses.dataclass(frozen=True)
class FitOptions:
    """What a fit fits and how it searches.

    The model:

    Args:
        well: the well ("power_law": nu, eps; "top_hat": tau, eps; "smoothed": ...)
        nu: the well incline: "auto" (default) fits it with a flow curve (its
            shape fixes it); otherwise holds it at 2, the paper's value, and, for
            curves computed exactly (SAOS, a relaxation from rest or aged), refits
            the chosen variant once with nu free, which BIC keeps only if the
            data show nu (through the spread of yield rates); None fits it; a
            number holds it there
        fixed: parameters held, e.g. ``{"l0": 0.65}``; ``{"eta_s": 1.4}`` holds a
            known solvent viscosity [Pa s]
        bounds: search bounds in natural units, e.g. ``{"nu": (1, 3)}``
        solvent: the solvent term eta_s*rate (added to a flow curve and a
            start-up's stress, to G'' as eta_s*omega): "compare" (default) fits
            without and with it and keeps the lower BIC, where a curve sees it
            (a creep and a relaxation at zero rate do not); True fits it; False
            holds eta_s = 0
        compare_nu: also fit each variant with nu held at this value and let BIC
            choose (None: no such comparison)
        state: the state before a SAOS sweep or a relaxation from rest whose state
            the curve does not state: "compare" (default) fits the rest state and
            an aged one (rejuvenated, then at rest for a fitted waiting time
            t_wait) and keeps the lower BIC; "rest" or "aged" only that one
        widen_bounds: when the optimum presses against a bound that the physics
            allows to move (:data:`~.parameters.WIDEST`), refit once with it
            widened and say whether the box was too narrow or the data do not
            determine the parameter
        references: fit the field's closed-form models to the same points and
            report them beside EP-PLY (:mod:`.reference`)

    The search:

    Args:
        starts: starting points polished (multi-start)
        screen: candidates screened for the starts (None: 12 with a flow curve,
            24 for exact curves, 16 for time-stepped ones, 8 for a conditioned
            probe)
        seed: the seed of the candidates (a fit is reproducible)
        executor: a :class:`concurrent.futures.Executor` for the screen and the
            starts (default: serial); the result is identical
        progress: called with one line per stage and per start
        accuracy: of the time-stepped curves inside the optimiser ("fast",
            "default", "accurate" or an :class:`~epply_pde.accuracy.Accuracy`)
        check_accuracy: of the reported numbers (rms, errors, plotted curves); the
            optimum is moved to it by a defect correction (:func:`.optimise.refine`)
        refine_evaluations: the optimiser-accuracy evaluations of that correction
        points_per_decade: a curve with more points than this many per decade of
            its independent variable is binned to it for the search: log-spaced
            bins, each point the geometric mean of its bin, weighted by the rows
            it holds (None: never binned); the rms reported uses every row
        rtol: the steady flow curve's tolerance inside the optimiser (None: 1e-3
            of the noise level read from the Herschel-Bulkley residuals, within
            1e-8 to 1e-5); the reported numbers use full accuracy
        nodes_per_decade: inside the optimiser the model flow curve is evaluated
            on this many Chebyshev nodes per decade of the data and interpolated
            (0: at every data rate)
        ftol: the relative cost change that ends a polish (None: 0.01/(N - p), a
            hundredth of a unit of chi^2; a tenth, 0.1/(N - p), when a curve is
            time-stepped: :data:`~.optimise.STEPPED_CHI2`)
    """

    well: str = "power_law"
    nu: float | str | None = "auto"
    fixed: Mapping[str, float] = dataclasses.field(default_factory=dict)
    bounds: Mapping[str, tuple[float, float]] = dataclasses.field(default_factory=dict)
    solvent: str | bool = "compare"
    compare_nu: float | None = None
    state: str = "compare"
    widen_bounds: bool = True
    references: bool = True
    starts: int = 3
    screen: int | None = None
    seed: int = 0
    executor: Executor | None = None
    progress: Callable[[str], None] | None = None
    accuracy: Accuracy | str = "fast"
    check_accuracy: Accuracy | str = "default"
    refine_evaluations: int = 6
    points_per_decade: float | None = 30
    rtol: float | None = None
    nodes_per_decade: float = 3.0
    ftol: float | None = None

    def __post_init__(self):
        self._check_model()
        self._check_search()

    def _check_model(self):
        well_parameters(self.well)  # an unknown well lists the known ones
        fixed = check_fixed(self.well, self.fixed)
        object.__setattr__(self, "fixed", fixed)
        bounds = {k: check_bounds(k, v) for k, v in dict(self.bounds or {}).items()}
        object.__setattr__(self, "bounds", bounds)
        solvent = {None: "compare", "yes": True, "no": False}.get(
            self.solvent, self.solvent
        )
        if not (isinstance(solvent, bool) or solvent == "compare"):
            msg = f"solvent={self.solvent!r}: use 'compare', True or False"
            raise ValueError(msg)
        object.__setattr__(self, "solvent", solvent)
        if self.nu not in ("auto", None):
            if "nu" not in well_parameters(self.well):
                msg = f"nu={self.nu!r}: the well {self.well!r} has no nu; drop it"
                raise ValueError(msg)
            object.__setattr__(
                self, "nu", check_fixed(self.well, {"nu": self.nu})["nu"]
            )
        if self.state not in ("compare", "rest", "aged"):
            msg = f"state={self.state!r}: use 'compare', 'rest' or 'aged'"
            raise ValueError(msg)
        if self.compare_nu is not None:
            if "nu" not in well_parameters(self.well):
                raise ValueError(f"compare_nu: the well {self.well!r} has no nu")
            if "nu" in fixed:
                msg = "compare_nu compares nu free with nu held; do not fix nu as well"
                raise ValueError(msg)
            value = check_fixed(self.well, {"nu": self.compare_nu})["nu"]
            object.__setattr__(self, "compare_nu", value)

    def _check_search(self):
        try:
            starts = int(self.starts)
            screen = None if self.screen is None else int(self.screen)
        except (TypeError, ValueError):
            msg = (
                f"starts={self.starts!r} and screen={self.screen!r} must be whole "
                "numbers"
            )
            raise ValueError(msg) from None
        if starts < 1:
            raise ValueError(f"starts={starts} must be at least 1")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "screen", screen)
        for name in ("accuracy", "check_accuracy"):
            resolve_accuracy(getattr(self, name))  # unknown levels list the known
        for name in ("rtol", "ftol"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and 0 < v < 1):
                raise ValueError(f"{name}={v!r} must be a number in (0, 1)")
        ppd = self.points_per_decade
        if ppd is not None and not (math.isfinite(ppd) and ppd >= 2):
            msg = f"points_per_decade={ppd!r} must be a number >= 2, or None"
            raise ValueError(msg)

    def replace(self, **changes) -> FitOptions:
        """A copy with `changes` applied (and checked)."""
        return dataclasses.replace(self, **changes)

    def screen_size(self, default: int) -> int:
        """The candidates to screen: ``screen`` (or `default`), at least ``starts``."""
        return max(self.screen if self.screen is not None else default, self.starts)

    def say(self, line: str) -> None:
        """Pass one line to ``progress``, if given."""
        if self.progress:
            self.progress(line)

    def record(self) -> dict:
        """The options as used, for the JSON (executors and callbacks by name)."""
        from .readings import accuracy_name

        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name in ("accuracy", "check_accuracy"):
                v = accuracy_name(v)
            elif f.name in ("executor", "progress"):
                v = None if v is None else type(v).__name__
            elif isinstance(v, Mapping):
                v = {k: list(b) if isinstance(b, tuple) else b for k, b in v.items()}
            elif isinstance(v, np.floating):
                v = float(v)
            out[f.name] = v
        return out


class _Unset:
    """The default of a wrapper's keyword: not given, so the options decide."""

    def __repr__(self) -> str:
        return "the FitOptions default"


UNSET = _Unset()


def resolve_options(options: FitOptions | None = None, **changes) -> FitOptions:
    """`options` (a FitOptions or None), with keyword `changes` applied; changes
    left at :data:`UNSET` (a wrapper's keyword not given) are dropped."""
    if options is None:
        options = FitOptions()
    elif not isinstance(options, FitOptions):
        raise TypeError(f"options={options!r}: give a FitOptions(...)")
    changes = {k: v for k, v in changes.items() if v is not UNSET}
    unknown = sorted(set(changes) - {f.name for f in dataclasses.fields(options)})
    if unknown:
        known = ", ".join(f.name for f in dataclasses.fields(options))
        raise TypeError(f"unknown fit option {unknown[0]!r}; the options are {known}")
    return options.replace(**changes) if changes else options


def statistical_ftol(n: int, p: int, chi2: float = 0.01) -> float:
    """The relative cost change worth `chi2` units of chi^2 (see :mod:`.optimise`):
    0.01 by default, :data:`~.optimise.STEPPED_CHI2` for a time-stepped search."""
    return float(np.clip(chi2 / max(1, n - p), 1e-8, 1e-3))
