"""What a scene file holds, and how it is checked: :class:`Scene`.

A scene is everything a run needs, written the way a rheologist states an
experiment: seconds, pascals, strains (fractions, or ``%``)::

    [scene]
    name = "young_foam"
    description = "young Gillette foam, Fig. 1 of Owens 2025"

    [material]
    well = "power_law"
    nu = 2
    eps = 0.007
    l0 = 0.8
    tau0 = "22 s"          # seconds per model time unit
    sigma_y = "12 Pa"      # the physical yield stress (or stress_scale = "... Pa")

    [protocol]
    steps = [
        "shear at 4.5454545e-4 1/s until steady",
        "hold stress 0 Pa for 22 s",
        "step 1 %",
        "relax for 2.2e5 s",
    ]

    [run]
    accuracy = "default"   # fast, default or accurate

    [output]
    folder = "young_foam"
    kymograph = true

Quantities are read by :func:`epply_pde.quantities.parse_quantity` and the steps
by the one step grammar (:func:`epply_pde.protocols.parse_step` with the scene's
:class:`~epply_pde.units.Scaling`), so the units are converted once, here, and the
protocol is an ordinary :class:`~epply_pde.protocols.Protocol` in model units.

The stress scale. With ``sigma_y`` the stress scale is
``sigma_y / sigma_y_model``, where the model yield stress is the dynamic yield
stress of the same well without background fluidity,
``sigma_y_model = G l_y analytic.yield_stress(l0 / l_y)`` [Owens 2025, end
matter]. For eps > 0 the model has no true yield stress (the flow curve falls to
zero as the rate does), so this is a definition: the plateau the flow curve shows
for rates well above eps. It needs a well that vanishes inside ``|l| < l_y`` apart
from eps (``power_law``, ``top_hat``); for other wells give ``stress_scale``.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
import warnings
from collections.abc import Mapping

import numpy as np

from ..accuracy import LEVELS
from ..atomic import figure_format
from ..model import EPPLY
from ..protocols import Protocol, parse_step, step_table
from ..protocols.grammar import StepError
from ..protocols.long import check_steps
from ..quantities import QuantityError, parse_quantity, si_unit
from ..units import Scaling
from ..wells import available_wells, well_parameters

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import os
    from typing import Any, NoReturn

    from ..gap import Gap

__all__ = [
    "Scene",
    "SceneError",
    "dumps_toml",
    "known_yield_stress",
    "model_yield_stress",
]

SECTIONS = ("scene", "material", "protocol", "run", "output", "geometry")
MATERIAL_KEYS: tuple[str, ...] = (
    "well",
    "l0",
    "l_y",
    "modulus",
    "tau0",
    "sigma_y",
    "stress_scale",
)
MATERIAL_KEYS += ("strain_scale", "alpha")
RUN_KEYS = ("accuracy", "preset", "rtol", "progress", "live_plot")
OUTPUT_KEYS = ("folder", "csv", "png", "kymograph")
PROTOCOL_KEYS = ("initial", "steps")
SCENE_KEYS = ("name", "description", "source")
PROBE = {"rate": "rate", "t_train": "time", "step": "strain", "t_read": "time"}

# the model yield stress is known in closed form for wells that vanish inside
# |l| < l_y apart from eps [Owens 2025, end matter]
YIELD_STRESS_WELLS = ("power_law", "top_hat")


class SceneError(ValueError):
    """A scene that cannot be read or run; the message is one line with the fix."""


def fail(where: str, msg: str) -> NoReturn:
    """Raise a :class:`SceneError` of `msg`, prefixed by `where` if given."""
    raise SceneError(f"{where}: {msg}" if where else msg)


def _quantity(value, dim: str, where: str) -> float:
    try:
        return parse_quantity(value, dim, where)
    except QuantityError as err:
        raise SceneError(str(err)) from None


def _positive(v: float, where: str, what: str, *, strict=True) -> float:
    if not math.isfinite(v):
        fail(where, f"{what} {v!r} is not finite; give a finite number")
    if v < 0 or (strict and v == 0):
        rel = "positive" if strict else "zero or positive"
        fail(where, f"{what} {v:g} must be {rel}")
    return v


def _check_keys(table, known, where: str) -> None:
    if not isinstance(table, Mapping):
        fail(where, f"must be a table, not {type(table).__name__}")
    unknown = [k for k in table if k not in known]
    if unknown:
        fail(
            where, f"unknown key {unknown[0]!r}; the known keys are: {', '.join(known)}"
        )


def _section(data, name, where, required=False) -> Mapping:
    if name not in data:
        if required:
            fail(
                where,
                f"no [{name}] section; a scene needs [material] and [protocol] "
                "(see `epply materials --show young_foam`)",
            )
        return {}
    sec = data[name]
    if not isinstance(sec, Mapping):
        fail(where, f"[{name}] must be a table, not {type(sec).__name__}")
    return sec


def _float_param(table, key, where, *, dim=None, strict=True):
    value = table[key]
    if dim is None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            fail(where, f"{key} = {value!r} must be a number")
        value = float(value)
    else:
        value = _quantity(value, dim, f"{where} {key}")
    return _positive(value, where, key, strict=strict)


def model_yield_stress(model: EPPLY, where: str = "") -> float:
    r"""The model yield stress that ``sigma_y`` is matched to.

    :math:`\sigma_{y,model} = G\,\ell_y\,\sigma_y(\ell_0/\ell_y)` with the
    end-matter formula :func:`epply_pde.analytic.yield_stress` [Owens 2025, end
    matter]: the rate -> 0 limit of the eps = 0 flow curve, for any well that
    vanishes inside the yield strain. With eps > 0 it is the plateau of the flow
    curve above rates ~ eps (a definition, see the module docstring).

    Raises:
        SceneError: for wells whose yield stress has no closed form
    """
    value = known_yield_stress(model)
    if value is not None:
        return value
    if model.alpha > 0:
        fail(
            where,
            "sigma_y needs the model yield stress; with alpha > 0 it is known in "
            "closed form only for HL (top_hat, l0 = 0, eps = 0, alpha < l_y^2/2); "
            "give stress_scale (Pa per model stress unit)",
        )
    fail(
        where,
        f"sigma_y needs the model yield stress, known in closed form only for "
        f"the wells {', '.join(YIELD_STRESS_WELLS)}; for well "
        f"{model.well.name!r} give stress_scale (Pa per model stress unit)",
    )


def known_yield_stress(model: EPPLY) -> float | None:
    """The model yield stress of :func:`model_yield_stress`, or None where it has
    no closed form (other wells; noise other than HL's)."""
    from ..analytic import yield_stress

    if model.alpha > 0:  # with noise: HL's closed form (top hat, rebirth at 0)
        from ..noise import hl

        if model.well.name == "top_hat" and model.l0 == 0 and model.eps == 0:
            y = hl.yield_stress(model.alpha, l_y=model.l_y, modulus=model.modulus)
            if y > 0:
                return float(y)
        return None
    if model.well.name not in YIELD_STRESS_WELLS:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):  # l0 = 0: the limit
        return float(model.modulus * model.l_y * yield_stress(model.l0 / model.l_y))


@dataclasses.dataclass(frozen=True)
class Scene:
    """A validated scene: the material, its physical scales, the protocol, outputs.

    Build one with :func:`~epply_pde.scenes.load_scene` (a file or a material
    name) or :meth:`from_dict`; vary it with :meth:`replace`.

    Attributes:
        data: the scene as read (the TOML tables)
        name, description: from [scene] (the name defaults to the file stem)
        model: the :class:`~epply_pde.EPPLY` material (model units)
        scaling: the :class:`~epply_pde.units.Scaling` (tau0 [s], stress_scale [Pa],
            strain_scale)
        steps: the protocol's steps, in model units (the one step vocabulary of
            :mod:`epply_pde.protocols`)
        initial: the starting state, "rest" or "post_hop"
        run_options: [run]: accuracy, rtol, progress, live_plot
        output: [output]: folder, csv, png, kymograph
        gap: [geometry]: the rheometer gap (:class:`~epply_pde.Gap`), or None for
            one material point (homogeneous flow)
        source: the file it came from (None if built in Python)
        text: the TOML text it was read from (None if built in Python)
    """

    data: dict
    name: str
    description: str
    model: EPPLY
    scaling: Scaling
    steps: tuple
    initial: str
    run_options: dict
    output: dict
    source: str | None = None
    text: str | None = dataclasses.field(default=None, repr=False, compare=False)
    gap: Gap | None = None

    # --------------------------------------------------------------- reading
    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        *,
        name: str = "scene",
        source: str | os.PathLike[str] | None = None,
        text: str | None = None,
    ) -> Scene:
        """Validate a scene given as nested dicts (the parsed TOML).

        Raises:
            SceneError: naming the section, key and value that are wrong, and the fix
        """
        where = str(source) if source else name
        if not isinstance(data, Mapping):
            fail(where, "a scene must be a table of sections")
        _check_keys(data, SECTIONS, where)
        meta = _section(data, "scene", where)
        _check_keys(meta, SCENE_KEYS, f"{where} [scene]")
        for key in SCENE_KEYS:
            if key in meta and not isinstance(meta[key], str):
                fail(f"{where} [scene]", f"{key} = {meta[key]!r} must be a string")
        name = meta.get("name", name)
        if not name or "/" in name or name.startswith("."):
            fail(f"{where} [scene]", f"name {name!r} must be a plain, non-empty name")
        model, scaling = _material(data, where)
        pw = f"{where} [protocol]"
        prot = _section(data, "protocol", where, required=True)
        _check_keys(prot, PROTOCOL_KEYS, pw)
        initial = prot.get("initial", "rest")
        if initial not in ("rest", "post_hop"):
            fail(pw, f"initial = {initial!r}: use 'rest' or 'post_hop'")
        entries = prot.get("steps")
        if not isinstance(entries, list) or not entries:
            fail(
                pw,
                "needs steps, a non-empty list, e.g. steps = ['step 1 %', "
                "'relax for 1000 s']",
            )
        steps = []
        for i, entry in enumerate(entries):
            at = (
                f"{pw} step {i} ({entry!r})"
                if isinstance(entry, str)
                else f"{pw} step {i}"
            )
            try:
                steps.append(parse_step(entry, scaling=scaling, where=at))
            except StepError as err:
                raise SceneError(str(err)) from None
        try:
            check_steps(steps, where=pw, scaling=scaling)
        except ValueError as err:
            raise SceneError(str(err)) from None
        run_options = _run_options(data, where)
        data = copy.deepcopy(dict(data))
        if "preset" in data.get("run", {}):  # the old key, noted once: keep the new
            data["run"]["accuracy"] = data["run"].pop("preset")
        return cls(
            data=data,
            name=name,
            description=meta.get("description", ""),
            model=model,
            scaling=scaling,
            steps=tuple(steps),
            initial=initial,
            run_options=run_options,
            output=_outputs(data, where, name),
            source=str(source) if source else None,
            text=text,
            gap=_geometry(data, where),
        )

    # ----------------------------------------------------------- model units
    def protocol(self) -> Protocol:
        """The :class:`~epply_pde.protocols.Protocol` in model units."""
        return Protocol(list(self.steps), initial=self.initial)

    def labels(self) -> list[str]:
        """The steps in words, in physical units."""
        return [s.describe(self.scaling) for s in self.steps]

    @property
    def model_yield_stress(self) -> float:
        """float: the model yield stress the stress scale refers to (see module)."""
        return model_yield_stress(self.model, self.name)

    @property
    def sigma_y(self) -> float:
        """float: the physical yield stress [Pa] (stress_scale * model yield stress)."""
        return self.scaling.stress_scale * self.model_yield_stress

    def fingerprint(self) -> str:
        """str: a hash of the material, scales and protocol (not of the outputs)."""
        key = {
            "model": self.model.parameters,
            "scaling": dataclasses.asdict(self.scaling),
            "steps": [[s.kind, dataclasses.asdict(s)] for s in self.steps],
            "initial": self.initial,
        }
        if self.gap is not None:
            key["gap"] = self.gap.to_table()
        blob = json.dumps(key, sort_keys=True, default=repr).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    # -------------------------------------------------------------- variants
    def probe_parameters(self) -> dict[str, tuple[int, str, str]]:
        """The residual-stress-probe parameters of this protocol, if it is one.

        Returns:
            ``{name: (step index, field, dimension)}`` for ``rate`` [1/s] (the
            conditioning rate), ``t_train`` [s], ``step`` [strain] and ``t_read``
            [s]; empty if the protocol is not conditioning (shear until steady),
            training (hold stress 0), a step and reading (relax) [Owens 2025,
            Fig. 1a], or a part of it ending in step and relax
        """
        kinds = [s.kind for s in self.steps]
        if len(kinds) < 2 or kinds[-2:] != ["step", "relax"] or self.initial != "rest":
            return {}
        out: dict[str, tuple[int, str, str]] = {}
        head = self.steps[:-2]
        if head:
            if head[0].kind != "shear" or not head[0].until_steady:
                return {}
            out["rate"] = (0, "rate", "rate")
            if len(head) == 2:
                if head[1].kind != "hold" or head[1].stress != 0:
                    return {}
                out["t_train"] = (1, "duration", "time")
            elif len(head) > 2:
                return {}
        n = len(self.steps)
        out["step"] = (n - 2, "strain", "strain")
        out["t_read"] = (n - 1, "duration", "time")
        return out

    def parameters(self) -> dict[str, str]:
        """The names :meth:`replace` (and a sweep) accepts, with their units."""
        out = {k: "" for k in self.model.parameters if k != "well"}
        out.update(tau0="s", strain_scale="")
        out["sigma_y" if "sigma_y" in self.data["material"] else "stress_scale"] = "Pa"
        for name, (_, _, dim) in self.probe_parameters().items():
            out[name] = si_unit(dim)
        return out

    def replace(self, **changes) -> Scene:
        """Return a copy with material parameters, scales or probe parameters changed.

        Material parameters (nu, eps, l0, l_y, modulus, ... in model units) and the
        scales (tau0 [s], sigma_y or stress_scale [Pa], strain_scale) go to
        [material]; the probe parameters rate [1/s], t_train [s], step [strain]
        and t_read [s] change the corresponding step (see
        :meth:`probe_parameters`). Everything is validated again.

        Raises:
            SceneError: for a name this scene has no parameter of (the message lists
                the ones it has) or an invalid value
        """
        known = self.parameters()
        data = copy.deepcopy(self.data)
        probe = self.probe_parameters()
        steps = list(data["protocol"]["steps"])
        for name, value in changes.items():
            if name not in known:
                hint = ""
                if name in PROBE:
                    hint = " (probe parameters need a residual stress probe protocol)"
                fail(
                    self.name,
                    f"no parameter {name!r}{hint}; the parameters are: "
                    f"{', '.join(known)}",
                )
            if name in probe:
                i, key, _ = probe[name]
                table = step_table(self.steps[i], self.scaling)
                table[key] = float(value)
                steps[i] = table
            else:
                data["material"][name] = float(value)
        data["protocol"]["steps"] = steps
        return Scene.from_dict(data, name=self.name, source=self.source)

    # ---------------------------------------------------------------- writing
    def to_toml(self) -> str:
        """The scene as TOML text (the text it was read from, if any, verbatim)."""
        return self.text if self.text is not None else dumps_toml(self.data)


def _material(data, where):
    """The model and its scaling from [material]."""
    mw = f"{where} [material]"
    mat = _section(data, "material", where, required=True)
    well = mat.get("well", "power_law")
    if not isinstance(well, str) or well not in available_wells():
        known = ", ".join(available_wells())
        fail(mw, f"unknown well {well!r}; known wells are: {known}")
    accepted = well_parameters(well)
    _check_keys(mat, (*MATERIAL_KEYS, *accepted), mw)
    if "l0" not in mat:
        fail(mw, "needs l0, the post-hop width (units of the strain scale), e.g. 0.8")
    params = {k: _float_param(mat, k, mw, strict=False) for k in accepted if k in mat}
    geometry = {k: _float_param(mat, k, mw) for k in ("l_y", "modulus") if k in mat}
    for k in ("l0", "alpha"):  # l0 = 0: rebirth exactly at 0; alpha: the noise
        if k in mat:
            geometry[k] = _float_param(mat, k, mw, strict=False)
    try:
        model = EPPLY.from_params(well, **geometry, **params)
    except ValueError as err:
        fail(mw, str(err))
    if "tau0" not in mat:
        fail(
            mw,
            "needs tau0, the seconds per model time unit, e.g. tau0 = '22 s' "
            "(foam) or '44 s' (Carbopol) [Owens 2025, SI table]",
        )
    tau0 = _float_param(mat, "tau0", mw, dim="time")
    strain_scale = 1.0
    if "strain_scale" in mat:
        strain_scale = _float_param(mat, "strain_scale", mw, dim="strain")
    if ("sigma_y" in mat) == ("stress_scale" in mat):
        fail(
            mw,
            "give either sigma_y (the physical yield stress, e.g. '12 Pa') or "
            "stress_scale (pascals per model stress unit), not "
            + ("both" if "sigma_y" in mat else "neither"),
        )
    if "sigma_y" in mat:
        sigma_y = _float_param(mat, "sigma_y", mw, dim="stress")
        stress_scale = sigma_y / model_yield_stress(model, mw)
    else:
        stress_scale = _float_param(mat, "stress_scale", mw, dim="stress")
    scaling = Scaling(tau0=tau0, stress_scale=stress_scale, strain_scale=strain_scale)
    return model, scaling


def _geometry(data, where):
    """The rheometer gap from [geometry] (None without it)."""
    if "geometry" not in data:
        return None
    from ..gap import Gap

    table = _section(data, "geometry", where)
    try:
        return Gap.from_table(table)
    except (TypeError, ValueError) as err:
        fail(f"{where} [geometry]", str(err))


def _run_options(data, where) -> dict:
    rw = f"{where} [run]"
    run = dict(_section(data, "run", where))
    _check_keys(run, RUN_KEYS, rw)
    if "preset" in run:
        if "accuracy" in run:
            fail(rw, "give accuracy, not both accuracy and its old name preset")
        warnings.warn(
            f"{rw}: preset = {run['preset']!r} is now accuracy = "
            f"{run['preset']!r}; the old key goes in 0.3",
            FutureWarning,
            stacklevel=4,
        )
        run["accuracy"] = run.pop("preset")
    run.setdefault("accuracy", "default")
    if run["accuracy"] not in LEVELS:
        fail(
            rw,
            f"unknown accuracy {run['accuracy']!r}; the levels are: "
            + ", ".join(LEVELS),
        )
    if "rtol" in run:
        run["rtol"] = _float_param(run, "rtol", rw)
    run.setdefault("rtol", None)
    if not isinstance(run.setdefault("progress", False), bool):
        fail(rw, f"progress = {run['progress']!r} must be true or false")
    if "live_plot" in run:
        if not isinstance(run["live_plot"], str) or not run["live_plot"].strip():
            fail(rw, f"live_plot = {run['live_plot']!r} must be a file name")
        try:
            figure_format(run["live_plot"], "live_plot")
        except ValueError as err:
            fail(rw, str(err))
    run.setdefault("live_plot", None)
    return run


def _outputs(data, where, name) -> dict:
    ow = f"{where} [output]"
    out = dict(_section(data, "output", where))
    _check_keys(out, OUTPUT_KEYS, ow)
    out.setdefault("folder", name)
    if not isinstance(out["folder"], str) or not out["folder"]:
        fail(ow, f"folder = {out['folder']!r} must be a folder name")
    for key, default in (("csv", True), ("png", True), ("kymograph", False)):
        out.setdefault(key, default)
        if not isinstance(out[key], bool):
            fail(ow, f"{key} = {out[key]!r} must be true or false")
    return out


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {v!r} as TOML")


def dumps_toml(data: Mapping) -> str:
    """Write a scene (tables of values) as TOML; lists of steps one per line."""
    lines = []
    for section, table in data.items():
        lines.append(f"[{section}]")
        for key, value in table.items():
            if isinstance(value, list) and value and section == "protocol":
                lines.append(f"{key} = [")
                lines += [f"    {_toml_value(x)}," for x in value]
                lines.append("]")
            else:
                lines.append(f"{key} = {_toml_value(value)}")
        lines.append("")
    return "\n".join(lines)
