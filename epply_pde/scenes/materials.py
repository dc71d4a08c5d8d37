"""The paper's materials: the shipped scene files (``epply materials``).

Each is a scene of one of the four materials of [Owens 2025] with its
residual stress probe, in ``epply_pde/materials/``. (Accuracy levels are another
thing: :mod:`epply_pde.accuracy`.)
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (~5 ms)


if TYPE_CHECKING:
    from .schema import Scene

# the schema (the model, the protocols, py-pde) is imported when a scene is read:
# listing the materials (`epply materials`) does without it

__all__ = ["available_materials", "load_scene", "material_text"]


def _material_dir():
    return resources.files("epply_pde") / "materials"


def available_materials() -> dict[str, str]:
    """The shipped materials: ``{name: one-line description}``."""
    out = {}
    for entry in sorted(_material_dir().iterdir(), key=lambda p: p.name):
        if entry.name.endswith(".toml"):
            name = entry.name[: -len(".toml")]
            data = tomllib.loads(entry.read_text())
            out[name] = data.get("scene", {}).get("description", "")
    return out


def material_text(name: str) -> str:
    """The TOML text of a shipped material.

    Raises:
        SceneError: for an unknown name (the message lists the known ones)
    """
    if name not in available_materials():
        from .schema import fail

        fail("", f"unknown material {name!r}; the materials are: {_names()}")
    return (_material_dir() / f"{name}.toml").read_text()


def _names() -> str:
    return ", ".join(available_materials())


def load_scene(spec: Scene | str | os.PathLike[str]) -> Scene:
    """Load a scene from a TOML file path, a material name or TOML text (a Scene
    passes through).

    Raises:
        SceneError: for a missing file, unparseable TOML (with the line), or any
            invalid content
    """
    from .schema import Scene, fail

    if isinstance(spec, Scene):
        return spec
    if isinstance(spec, Mapping):
        return Scene.from_dict(spec)
    if not isinstance(spec, str | os.PathLike):
        fail("", f"a scene is a file, a material name or a Scene, not {spec!r}")
    text_spec = str(spec)
    if "\n" in text_spec or text_spec.lstrip().startswith("["):
        return _from_text(text_spec, "scene", None)
    path = Path(spec)
    if path.is_file():
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            fail(str(path), "is not a UTF-8 text file; save the scene as UTF-8 TOML")
        except OSError as err:
            fail(str(path), f"cannot be read ({err.strerror})")
        return _from_text(text, path.stem, path)
    materials = available_materials()
    if text_spec in materials:  # even beside a folder of that name (its outputs)
        return _from_text(material_text(text_spec), text_spec, None)
    if path.is_dir():
        fail(str(path), "is a folder; give a scene file (.toml) or a material name")
    if path.suffix == ".toml" or len(path.parts) > 1:
        fail(str(path), "no such scene file; check the path")
    fail(
        "",
        f"no scene file {text_spec!r} and no material of that name; the materials "
        f"are: {', '.join(materials)}",
    )


def _from_text(text: str, name: str, path) -> Scene:
    from .schema import Scene, fail

    where = str(path) if path else name
    if not text.strip():
        fail(where, "is empty; a scene needs [material] and [protocol] sections")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        fail(where, f"not valid TOML: {err}")
    return Scene.from_dict(data, name=name, source=path, text=text)
