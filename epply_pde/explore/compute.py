"""The explorer's one door into the package: every call into epply_pde is here.

The page (:mod:`.app`) holds widgets and plots and calls only this module, so that
when the core moves or renames something only
this file changes. Everything here is plain Python and numpy: no web library is
imported, and the functions can be tested, timed and called from a notebook.

What the page shows is computed from the *scene* the settings describe, the very
scene "Export scene" writes: :func:`scene` builds it through the package's own
validation (:meth:`epply_pde.scenes.Scene.from_dict`), and :func:`reading` and
:func:`states` run its model-unit protocol. ``epply run`` of the exported file
therefore repeats the explorer's numbers (to round-off: the explorer's reading is
the exact survivor sum, ``epply run`` time-steps it; ``tests/test_explore.py``).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from .errors import ExploreError
from .format import num

if TYPE_CHECKING:  # the package loads on first use (a fast start of the page)
    from ..accuracy import Accuracy
    from ..cache import ResultCache
    from ..model import EPPLY
    from ..scenes import Scene

# --------------------------------------------------------------------- choices

#: the accuracy levels offered (the package has a third, "accurate", too slow to
#: drag a slider over)
ACCURACY_LEVELS = ("fast", "default")
#: conditioning directions: (+,+), (-,+) and (0,+) (no conditioning, from rest)
DIRECTIONS = {"+": 1.0, "-": -1.0, "none": 0.0}
UNITS = ("physical", "model")
#: the shipped scenes the steps of the paper's figures go with; other scenes start
#: with their own step [Owens 2025, Fig. 1d (benchmark S2), Fig. 4, Fig. SI-dir.]
MATERIAL_STEPS = {
    "young_foam": (0.001, 0.01, 0.1, 0.3),
    "old_foam": (0.003, 0.03, 0.24),
    "carbopol": (0.024, 0.24),
    "carbopol_mixed": (0.024, 0.24),
}
DEFAULT_MATERIAL = "young_foam"
#: the model rates of the flow-curve view (Fig. 2b's window)
FLOW_WINDOW = (1e-4, 1e3)
FLOW_POINTS = 19


def draft_accuracy() -> Accuracy:
    """The accuracy a slider being dragged is computed at: the ``fast`` level with
    a 100x looser step tolerance and half its cells, about twice as fast; the
    reading of the default probe moves by 0.2 % of its peak (a line width). The
    page refines at the accuracy chosen when the slider is let go."""
    from ..accuracy import LEVELS

    fast = LEVELS["fast"]
    return fast.replace(rtol=0.1, cells_per_l0=3, cells_per_ly=15, name="draft")


def _accuracy(level: str, draft: bool = False) -> dict:
    """The keyword the package's run functions take for an accuracy level."""
    return {"accuracy": draft_accuracy() if draft else level}


# ------------------------------------------------------------------ parameters


@dataclasses.dataclass(frozen=True)
class Param:
    """One numeric control: its name (as the package spells it), label and range.

    Args:
        name: the keyword of :meth:`EPPLY.from_params` (material), of
            :class:`~epply_pde.units.Scaling` (scales) or of :class:`Settings`
        label: what the page shows
        default: the starting value
        low, high: the slider's range (typed values may leave it; the package
            checks them)
        log: a log slider
        unit: the unit of the value (model units: "")
    """

    name: str
    label: str
    default: float
    low: float
    high: float
    log: bool = False
    unit: str = ""


#: material parameters beside the well's own; a new model parameter is one line
MATERIAL_PARAMETERS = (Param("l0", "l0, post-hop width", 0.8, 0.05, 3.0),)
#: ranges of the built-in wells' parameters; a plugin well's others get a log range
WELL_HINTS = {
    "nu": Param("nu", "ν, well incline", 2.0, 0.0, 4.0),
    "eps": Param("eps", "ε, background fluidity", 0.007, 1e-5, 1.0, log=True),
    "tau": Param("tau", "τ, yield time outside the well", 1.0, 1e-2, 1e2, log=True),
    "width": Param("width", "edge width", 0.05, 1e-3, 0.5, log=True),
}
SCALE_PARAMETERS = (
    Param("tau0", "τ0, seconds per model time", 22.0, 0.1, 1e4, log=True, unit="s"),
    Param("stress_scale", "stress scale", 32.85, 1e-2, 1e5, log=True, unit="Pa"),
)
PROTOCOL_PARAMETERS = (
    Param("rate", "conditioning rate |γ̇|", 0.01, 1e-4, 10.0, log=True, unit="1/τ0"),
    Param("t_train", "training time", 1.0, 1e-2, 1e3, log=True, unit="τ0"),
)
READING_PARAMETERS = (
    Param("t_first", "reading from", 1e-3, 1e-4, 1.0, log=True, unit="τ0"),
    Param("t_read", "reading to", 1e4, 1.0, 1e6, log=True, unit="τ0"),
)
STEP_PARAMETER = Param("step", "step strain", 0.01, 1e-4, 1.0, log=True)


def wells() -> list[str]:
    """The registered wells, plugins included."""
    from ..wells import available_wells

    return available_wells()


def well_controls(well: str) -> tuple[Param, ...]:
    """The controls of a well's parameters, with the well's own defaults."""
    from ..wells import get_well, well_parameters

    try:
        instance = get_well(well)
    except (TypeError, ValueError) as err:
        raise ExploreError(str(err), "well") from None
    out = []
    for name in well_parameters(well):
        default = float(getattr(instance, name))
        hint = WELL_HINTS.get(name)
        if hint is None:
            v = abs(default) or 1.0
            hint = Param(name, name, default, v * 1e-3, v * 1e3, log=True)
        out.append(dataclasses.replace(hint, default=default))
    return tuple(out)


def materials() -> dict[str, str]:
    """The shipped scenes to start from: ``{name: description}``."""
    from ..scenes import available_materials

    return available_materials()


# -------------------------------------------------------------------- settings


@dataclasses.dataclass(frozen=True)
class Settings:
    """Everything the page shows is a function of these (model units).

    Args:
        material_name: the scene the settings started from (names the export)
        well: a registered well
        material: the flat material parameters, ``(name, value)`` pairs: the
            well's and :data:`MATERIAL_PARAMETERS` (what ``from_params`` takes)
        tau0, stress_scale, strain_scale: the physical scales (s, Pa, strain) of
            the model units, a :class:`~epply_pde.units.Scaling`
        direction: "+", "-" or "none" (no conditioning: the (0,+) probe)
        rate: the conditioning rate's magnitude
        t_train: the training time at zero stress (0: none)
        steps: the step strains; each gets its own reading
        focus: the index of the step shown in P(l) and the kymograph, compared
            with data and exported
        t_first, t_read: the reading window (first recorded time, duration)
        accuracy: "fast" or "default"
        mirror: also compute the opposite conditioning, (-,+) beside (+,+)
    """

    material_name: str = DEFAULT_MATERIAL
    well: str = "power_law"
    material: tuple = (("nu", 2.0), ("eps", 0.007), ("l0", 0.8))
    tau0: float = 22.0
    stress_scale: float = 1.0
    strain_scale: float = 1.0
    direction: str = "+"
    rate: float = 0.01
    t_train: float = 1.0
    steps: tuple = MATERIAL_STEPS[DEFAULT_MATERIAL]
    focus: int = 1
    t_first: float = 1e-3
    t_read: float = 1e4
    accuracy: str = "fast"
    mirror: bool = False

    @property
    def params(self) -> dict[str, float]:
        """The material parameters by name (model units)."""
        return dict(self.material)

    @property
    def focus_step(self) -> float:
        """The strain of the step shown in detail (the nearest valid index)."""
        return self.steps[min(max(self.focus, 0), len(self.steps) - 1)]

    def replace(self, **changes) -> Settings:
        """A copy with settings or material parameters (by name) changed."""
        params = dict(changes.pop("material", self.material))
        own = {f.name for f in dataclasses.fields(self)}
        for name in [k for k in changes if k not in own]:
            params[name] = changes.pop(name)
        if "steps" in changes:
            changes["steps"] = tuple(float(x) for x in changes["steps"])
        return dataclasses.replace(self, material=tuple(params.items()), **changes)


def material_settings(name: str, accuracy: str = "fast") -> Settings:
    """The settings of a shipped scene (or a scene file): its material, scales,
    conditioning, training and reading, and the steps of the paper's figure."""
    from ..scenes import SceneError, load_scene

    try:
        sc = load_scene(name)
    except SceneError as err:
        raise ExploreError(str(err), "material_name") from None
    probe = sc.probe_parameters()
    if not probe:
        msg = (
            f"{sc.name} is not a residual stress probe (conditioning, training, "
            "step, reading); the explorer shows only those"
        )
        raise ExploreError(msg, "material_name")
    steps = sc.protocol().steps
    relax = steps[-1]
    rate = steps[0].rate if "rate" in probe else 0.0
    params = {k: v for k, v in sc.model.parameters.items() if k not in ("well",)}
    for k in ("l_y", "modulus"):  # defaults: not controls
        if params.get(k) == 1.0:
            params.pop(k)
    first = relax.record.first
    own_step = steps[-2].strain
    return Settings(
        material_name=sc.name,
        well=sc.model.well.name,
        material=tuple(params.items()),
        tau0=sc.scaling.tau0,
        stress_scale=sc.scaling.stress_scale,
        strain_scale=sc.scaling.strain_scale,
        direction="+" if rate > 0 else "-" if rate < 0 else "none",
        rate=abs(rate) if rate else 0.01,
        t_train=steps[1].duration if "t_train" in probe else 0.0,
        steps=MATERIAL_STEPS.get(sc.name, (own_step,)),
        focus=_nearest(MATERIAL_STEPS.get(sc.name, (own_step,)), own_step),
        t_first=first if first is not None else min(1e-3, relax.duration / 10),
        t_read=relax.duration,
        accuracy=accuracy,
    )


def _nearest(values, x) -> int:
    return int(np.argmin([abs(math.log(v / x)) if v > 0 else np.inf for v in values]))


def default_settings() -> Settings:
    """Where the page starts: the settings of :data:`DEFAULT_MATERIAL`'s scene."""
    return material_settings(DEFAULT_MATERIAL)


# ----------------------------------------------------------------- the scene


def _num(x) -> str:
    return repr(float(x))  # round-trips exactly through the scene reader


def scene_data(s: Settings, step: float | None = None) -> dict:
    """The scene (TOML tables) of the settings, with the focus step (or `step`).

    Quantities are written in seconds and pascals with every digit, so that the
    scene reader converts them back to the same model-unit values.
    """
    tau0, ss, gs = s.tau0, s.stress_scale, s.strain_scale
    step = s.focus_step if step is None else step
    sign = DIRECTIONS.get(s.direction)
    if sign is None:
        msg = f"direction {s.direction!r}: use one of {', '.join(DIRECTIONS)}"
        raise ExploreError(msg, "direction")
    steps: list = []
    if sign:
        rate = sign * s.rate * gs / tau0  # 1/s
        steps.append(f"shear at {_num(rate)} 1/s until steady")
        if s.t_train != 0:
            steps.append(f"hold stress 0 Pa for {_num(s.t_train * tau0)} s")
    steps.append(f"step {_num(step * gs)}")
    relax = f"relax for {_num(s.t_read * tau0)} s"
    if s.t_first != min(1e-3, s.t_read / 10):
        steps.append(
            {"step": relax, "record": {"first": f"{_num(s.t_first * tau0)} s"}}
        )
    else:
        steps.append(relax)
    name = s.material_name.removesuffix("_explored") + "_explored"
    notation = f"({s.direction.replace('none', '0')},+)"
    desc = (
        f"from the explorer: {notation} probe, step {num(step)}, started from "
        f"{s.material_name}"
    )
    return {
        "scene": {"name": name, "description": desc},
        "material": {
            "well": s.well,
            **{k: float(v) for k, v in s.material},
            "tau0": f"{_num(tau0)} s",
            "stress_scale": f"{_num(ss)} Pa",
            "strain_scale": float(gs),
        },
        "protocol": {"initial": "rest", "steps": steps},
        "run": {"accuracy": s.accuracy},
        # the numbers only: set png or kymograph to true for plots of the run
        "output": {"folder": name, "csv": True, "png": False, "kymograph": False},
    }


def model(s: Settings) -> EPPLY:
    """The :class:`~epply_pde.EPPLY` material; bad values raise the package's
    message, attributed to the parameter it names."""
    from ..model import EPPLY

    if s.well not in wells():
        known = ", ".join(wells())
        raise ExploreError(f"unknown well {s.well!r}; known wells are: {known}", "well")
    try:
        return EPPLY.from_params(s.well, **s.params)
    except (TypeError, ValueError) as err:
        raise ExploreError(str(err), _named_field(str(err), s)) from None


def scene(s: Settings, step: float | None = None) -> Scene:
    """The validated :class:`~epply_pde.scenes.Scene` of the settings."""
    from ..scenes import Scene, SceneError
    from ..units import Scaling

    model(s)  # the material's own messages first, without the scene's prefix
    try:  # the scales' own check, before scene_data divides by them
        Scaling(tau0=s.tau0, stress_scale=s.stress_scale, strain_scale=s.strain_scale)
    except ValueError as err:
        raise ExploreError(str(err), _named_field(str(err), s)) from None
    try:
        return Scene.from_dict(scene_data(s, step), name=scene_data(s)["scene"]["name"])
    except SceneError as err:
        raise ExploreError(str(err), _named_field(str(err), s)) from None


def scene_toml(s: Settings) -> str:
    """The scene file "Export scene" writes (``epply run`` reproduces the page)."""
    from ..scenes import dumps_toml

    scene(s)  # only valid settings are exported
    head = (
        "# written by `epply explore`; run it with `epply run <this file>`\n"
        f"# model units: conditioning {num(DIRECTIONS[s.direction] * s.rate)}, "
        f"training {num(s.t_train)}, step {num(s.focus_step)}, reading "
        f"{num(s.t_first)}..{num(s.t_read)}\n"
    )
    return head + dumps_toml(scene_data(s))


def protocol_text(s: Settings) -> list[str]:
    """The protocol of the exported scene in physical units (s, Pa, 1/s), one
    label a step, as the scene reader describes it."""
    return scene(s).labels()


def validate(s: Settings) -> None:
    """Raise the package's :class:`ExploreError` for settings it refuses, without
    computing anything (the material, the scales, the scene, the accuracy): what
    the page checks before it shows a result it already has."""
    if not s.steps:
        raise ExploreError("add a step", "steps")
    _run_kw(s)  # the accuracy first: the scene's message would name no control
    _model_steps(s, scene(s))


_FIELD_WORDS = {
    "hold stress": "t_train",
    "shear at": "rate",
    "relax for": "t_read",
    "record first": "t_first",
    "step ": "steps",
}


def _named_field(message: str, s: Settings) -> str | None:
    """The control a package message is about, if it names one."""
    head = message.split(":")[-1].strip()
    for name in (*s.params, "tau0", "stress_scale", "strain_scale"):
        if head.startswith((f"{name}=", f"{name} ")) or f" {name}=" in message:
            return name
    for words, field in _FIELD_WORDS.items():
        if words in message:
            return field
    return None


def _run_kw(s: Settings, draft: bool = False) -> dict:
    if s.accuracy not in ACCURACY_LEVELS:
        msg = f"accuracy {s.accuracy!r}: use one of {', '.join(ACCURACY_LEVELS)}"
        raise ExploreError(msg, "accuracy")
    return _accuracy(s.accuracy, draft)


def _package_call(fn, *args, **kwargs):
    """Call the package; its ValueError (bad value, grid cap) and
    NotImplementedError (a path that lacks a feature) become an ExploreError with
    the same message."""
    from ..engine import DomainError

    try:
        return fn(*args, **kwargs)
    except ExploreError:
        raise
    except (ValueError, NotImplementedError, DomainError) as err:
        raise ExploreError(str(err).splitlines()[0]) from None


# -------------------------------------------------------------------- results


@dataclasses.dataclass(frozen=True)
class Reading:
    """The reading of every step (model units).

    Attributes:
        times: times since the step, t > 0 (the exported scene's record)
        stress: one row per step
        mirrored: the same steps after the opposite conditioning (or None)
        notation, mirror_notation: e.g. "(+,+)" and "(-,+)"
        wall: seconds the package took
    """

    steps: tuple
    times: np.ndarray
    stress: np.ndarray
    mirrored: np.ndarray | None
    notation: str
    mirror_notation: str | None
    wall: float


def _probe(sc):
    """The probe of a scene, in model units, with the scene's reading times."""
    from ..protocols import ResidualStressProbe

    steps = sc.protocol().steps
    *head, step, relax = steps
    rate = head[0].rate if head else 0.0
    t_train = head[1].duration if len(head) > 1 else 0.0
    return ResidualStressProbe(
        rate, t_train, step.strain, relax.duration, reading=relax.record
    )


def _model_steps(s: Settings, sc: Scene) -> list[float]:
    """Every step strain in model units, each checked (the scene holds one)."""
    steps = [float(sc.scaling.strain_model(x)) for x in s.steps]
    for i, x in enumerate(steps):
        if not (math.isfinite(x) and x != 0):
            msg = (
                f"step {i + 1} strain {num(s.steps[i])}: give a finite, non-zero number"
            )
            raise ExploreError(msg, "steps")
    return steps


def reading(
    s: Settings, *, draft: bool = False, cache: ResultCache | None = None
) -> Reading:
    """The reading stress of every step, by the package's exact survivor sum
    (:meth:`ResidualStressProbe.reading_stress`: one conditioning and training for
    all steps, no time-stepping of the reading).

    Args:
        s: the settings
        draft: compute at :func:`draft_accuracy` (a slider being dragged)
        cache: a :class:`~epply_pde.cache.ResultCache` (owned by the caller, a
            browser session) keeping the trained state at the step, so that
            another step strain or reading window costs only the survivor sum
    """
    start = time.perf_counter()
    if not s.steps:
        raise ExploreError("add a step", "steps")
    sc = scene(s)
    kw = {**_run_kw(s, draft), "cache": cache}
    probe = _probe(sc)
    times = probe.reading.offsets(probe.t_read)[1:]
    steps = _model_steps(s, sc)
    stress = _package_call(probe.reading_stress, sc.model, times, steps=steps, **kw)
    mirrored = mirror_notation = None
    if s.mirror and probe.rate != 0:
        other = dataclasses.replace(probe, rate=-probe.rate)
        mirrored = _package_call(
            other.reading_stress, sc.model, times, steps=steps, **kw
        )
        mirror_notation = other.notation
    return Reading(
        tuple(s.steps),
        times,
        np.atleast_2d(stress),
        None if mirrored is None else np.atleast_2d(mirrored),
        probe.notation,
        mirror_notation,
        time.perf_counter() - start,
    )


@dataclasses.dataclass(frozen=True)
class States:
    """P(l, t) of the focus step's full, time-stepped run (model units).

    Attributes:
        snapshots: ``(kind, label, l, P)`` at the start ("rest") and at the end
            of each protocol step ("shear", "hold", "step", "relax"; Fig. 1b)
        times, x, P, dlnt: the reading's kymograph (t > 0), cropped to where P
            lives, and dP/d ln t (Fig. 3b, d)
        rate: the well r(l) on `x`
        cells: the grid's cells
        wall: seconds the package took
    """

    step: float
    snapshots: tuple
    times: np.ndarray
    x: np.ndarray
    P: np.ndarray
    dlnt: np.ndarray
    rate: np.ndarray
    cells: int
    wall: float


def states(s: Settings, *, draft: bool = False) -> States:
    """The focus step's exported scene, time-stepped with a kymograph in memory
    (at :func:`draft_accuracy` with `draft`)."""
    start = time.perf_counter()
    sc = scene(s)
    kw = _run_kw(s, draft)
    res = _package_call(sc.protocol().run, sc.model, kymograph="memory", **kw)
    t, x, P = res.kymograph_data("relax", "P")
    _, _, dlnt = res.kymograph_data("relax", "dlnt")
    first = res.snapshots[0]
    snaps = [("rest", "rest", first.x, first.P)]  # the state the probe starts from
    for snap in res.snapshots:
        if snap.label.startswith("after"):
            kind = res.steps[snap.step].kind
            snaps.append((kind, snap.label.removeprefix("after "), snap.x, snap.P))
    # crop l to where P (any frame, any snapshot) is above 1e-6 of its peak
    peak = max(float(P.max()), *(float(p.max()) for *_, p in snaps))
    live = (P > 1e-6 * peak).any(axis=0)
    for *_, sx, sp in snaps:
        live |= np.interp(x, sx, sp, left=0, right=0) > 1e-6 * peak
    idx = np.nonzero(live)[0]
    lo, hi = (idx[0], idx[-1] + 1) if idx.size else (0, len(x))
    pad = max(2, (hi - lo) // 20)
    lo, hi = max(0, lo - pad), min(len(x), hi + pad)
    return States(
        step=s.focus_step,
        snapshots=tuple(snaps),
        times=t,
        x=x[lo:hi],
        P=P[:, lo:hi],
        dlnt=dlnt[:, lo:hi],
        rate=np.asarray(sc.model.rate(x[lo:hi]), float),
        cells=int(res.info["cells"]),
        wall=time.perf_counter() - start,
    )


@dataclasses.dataclass(frozen=True)
class FlowCurve:
    """The exact steady flow curve (model units) and its Herschel-Bulkley fit."""

    rates: np.ndarray
    stress: np.ndarray
    hb: object  # epply_pde.units.HBFit, or None where the fit failed
    fit_from: float  # the lowest rate of the fit
    hb_message: str
    wall: float


def flow(s: Settings, rates: np.ndarray | None = None) -> FlowCurve:
    """:func:`epply_pde.flow_curve` over `rates` (default :data:`FLOW_WINDOW`) and
    :func:`epply_pde.units.fit_herschel_bulkley` of it."""
    from ..steady import flow_curve
    from ..units import fit_herschel_bulkley

    start = time.perf_counter()
    m = model(s)
    g = np.geomspace(*FLOW_WINDOW, FLOW_POINTS) if rates is None else rates
    g = np.asarray(g, float)
    stress = _package_call(flow_curve, m, g)
    # with eps > 0 the curve turns Newtonian below rates ~ eps; HB describes the
    # plateau "well above eps" (scenes.model_yield_stress): fit from 10 eps, a choice
    low = max(float(g.min()), 10.0 * m.eps)
    fit = g >= low
    hb, note = None, f"HB fit over γ̇ ≥ {num(low)}" + (" (10 ε)" if m.eps > 0 else "")
    try:
        hb = fit_herschel_bulkley(g[fit], stress[fit])
    except ValueError as err:
        note = f"no Herschel-Bulkley fit: {err}"
    return FlowCurve(g, stress, hb, low, note, time.perf_counter() - start)


# ------------------------------------------- what each result depends on


def _model_units(s: Settings) -> Settings:
    # the results are in model units: the scales and the name only label them
    # (the scene converts through them and back, to round-off)
    return dataclasses.replace(s, material_name="", tau0=1.0, stress_scale=1.0)


def reading_key(s: Settings) -> Settings:
    """The settings the reading depends on (not the step shown in detail, not
    the physical scales)."""
    return dataclasses.replace(_model_units(s), focus=0)


def states_key(s: Settings) -> Settings:
    """The settings P(l) and the kymograph depend on (only the focus step)."""
    return dataclasses.replace(
        _model_units(s), steps=(s.focus_step,), focus=0, mirror=False
    )


def flow_key(s: Settings) -> Settings:
    """The settings the flow curve depends on (the material)."""
    return Settings(well=s.well, material=s.material)


def reading_job(
    s: Settings, draft: bool, cache: ResultCache | None
) -> tuple[Reading, ResultCache | None]:
    """:func:`reading` in a worker process, handing back the session's `cache`
    (a :class:`~epply_pde.cache.ResultCache`) with what it learnt: the session
    owns the cache, the worker keeps nothing between jobs."""
    return reading(s, draft=draft, cache=cache), cache


def snapshot_times(s: Settings) -> list[float]:
    """Whole decades of the reading window, the times P(l) can be shown at."""
    lo = math.ceil(math.log10(s.t_first) - 1e-9) if s.t_first > 0 else -3
    hi = math.floor(math.log10(s.t_read) + 1e-9) if s.t_read > 0 else 4
    return [10.0**k for k in range(lo, hi + 1)]


def sigma_y_text(s: Settings) -> str:
    """The physical yield stress the scales imply, where the well has one."""
    from ..scenes import SceneError, model_yield_stress

    try:
        m = model(s)
        sy = model_yield_stress(m)
    except (ExploreError, SceneError):
        return ""
    return (
        f"model yield stress {num(sy)}: σ_y = {num(sy * s.stress_scale)} Pa "
        f"(stress scale × model yield stress)"
    )


# ------------------------------------------------------------------ units


@dataclasses.dataclass(frozen=True)
class Units:
    """Factors from model units to what the page shows, the axis labels and the
    units themselves ("" in model units)."""

    time: float
    stress: float
    rate: float
    time_label: str
    stress_label: str
    rate_label: str
    time_unit: str = ""
    stress_unit: str = ""
    rate_unit: str = ""


def units(s: Settings, which: str) -> Units:
    """The units the page shows: "physical" (s, Pa, 1/s, by the settings'
    scales) or "model" (τ0, the stress scale of the model, 1/τ0)."""
    if which == "physical":
        return Units(
            s.tau0,
            s.stress_scale,
            s.strain_scale / s.tau0,
            "t [s]",
            "σ [Pa]",
            "γ̇ [1/s]",
            "s",
            "Pa",
            "1/s",
        )
    if which == "model":
        return Units(1.0, 1.0, 1.0, "t [τ0]", "σ (model)", "γ̇ [1/τ0]", "τ0", "", "1/τ0")
    raise ExploreError(f"units {which!r}: use one of {', '.join(UNITS)}", "units")


from .measured import Measured, csv_text, read_measured  # noqa: E402


def residual(s: Settings, data: Measured) -> tuple[np.ndarray, float]:
    """The model at the data's own points (SI) and the rms of ln(model/data).

    A reading is compared with the focus step (G(t) data with stress/step); a
    flow curve with the exact steady stress at the measured rates.
    """
    sc = scene(s)
    if data.kind == "reading":
        probe = _probe(sc)
        t = sc.scaling.time_model(data.x)
        if t[-1] > probe.t_read:
            t = t[t <= probe.t_read]
        sim = _package_call(probe.reading_stress, sc.model, t, **_run_kw(s))
        sim = sc.scaling.stress_pa(sim)
        if data.quantity == "modulus":
            sim = sim / s.focus_step
        y = data.y[: len(sim)]
    else:
        from ..steady import flow_curve

        g = sc.scaling.rate_model(data.x)
        sim = sc.scaling.stress_pa(_package_call(flow_curve, sc.model, g))
        y = data.y
    ok = (sim > 0) & (y > 0)
    rms = (
        float(np.sqrt(np.mean(np.log(sim[ok] / y[ok]) ** 2))) if ok.any() else math.nan
    )
    return sim, rms


# -------------------------------------------------------------------- output


__all__ = [
    "ACCURACY_LEVELS",
    "DIRECTIONS",
    "MATERIAL_PARAMETERS",
    "ExploreError",
    "FlowCurve",
    "Measured",
    "Param",
    "Reading",
    "Settings",
    "States",
    "Units",
    "csv_text",
    "default_settings",
    "draft_accuracy",
    "flow",
    "material_settings",
    "materials",
    "model",
    "read_measured",
    "reading",
    "residual",
    "scene",
    "scene_toml",
    "states",
    "units",
    "validate",
    "well_controls",
    "wells",
]
