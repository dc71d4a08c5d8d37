"""Scene files: a material, a protocol in physical units and the outputs, in TOML.

A *scene* is everything a run needs, written the way a rheologist states an
experiment (seconds, pascals, strains). Its parts, by role:

* :mod:`.schema`: what a scene holds and how it is checked (:class:`Scene`);
* :mod:`.materials`: the paper's materials shipped as scenes, and
  :func:`load_scene`;
* :mod:`.run`: :func:`run_scene`, which is :meth:`Protocol.run` with a checkpoint
  after every step, resumable;
* :mod:`.outputs`: the files a run writes, as one consistent set.
"""

import importlib as _importlib
import warnings as _warnings

from .materials import available_materials, load_scene, material_text

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (~5 ms)

# the rest is imported on first use (PEP 562): `epply materials` lists the
# materials without the model, the protocols and py-pde
_LAZY = {
    "UNFINISHED": "outputs",
    "check_outputs": "outputs",
    "physical_table": "outputs",
    "SceneResult": "run",
    "run_scene": "run",
    "Scene": "schema",
    "SceneError": "schema",
    "dumps_toml": "schema",
    "model_yield_stress": "schema",
}


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(_importlib.import_module(f".{_LAZY[name]}", __name__), name)
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:
    from .outputs import UNFINISHED, check_outputs, physical_table
    from .run import SceneResult, run_scene
    from .schema import Scene, SceneError, dumps_toml, model_yield_stress

__all__ = [
    "UNFINISHED",
    "Scene",
    "SceneError",
    "SceneResult",
    "available_materials",
    "check_outputs",
    "dumps_toml",
    "load_scene",
    "material_text",
    "model_yield_stress",
    "physical_table",
    "run_scene",
]


def available_presets():
    """Old name of :func:`available_materials` (goes in 0.3)."""
    _warnings.warn(
        "available_presets() is now available_materials()", FutureWarning, stacklevel=2
    )
    return available_materials()


def preset_text(name: str):
    """Old name of :func:`material_text` (goes in 0.3)."""
    _warnings.warn("preset_text() is now material_text()", FutureWarning, stacklevel=2)
    return material_text(name)
