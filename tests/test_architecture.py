"""The map kept true (issue 23): ``docs/guide/architecture.md`` names every module
and subpackage of epply_pde, and no import breaks the layers it states.

The map's table "Who owns what" names each module: a top-level module as
``name.py`` and a subpackage as ``name/`` in its first column, each module of a
subpackage as ``name`` (or ``name.py``) in that row. Its table "Layers" puts each
top-level module and subpackage in one numbered layer; a module may import its own
layer and the ones below, at the top of a file or inside a function (imports are
read with ast, so lazy ones count), except the edges listed under "Stated
exceptions". Imports of the package root (``from .. import __version__``) are
free.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "epply_pde"
MAP = ROOT / "docs" / "guide" / "architecture.md"
TOKEN = re.compile(r"`([\w./]+)`")


def _section(text: str, title: str) -> str:
    """The text of the markdown section `title` (up to the next heading of its
    level or higher)."""
    m = re.search(rf"^(#+) {re.escape(title)}\s*$", text, re.M)
    assert m, f"the map has no section {title!r}"
    level = len(m.group(1))
    end = re.compile(rf"^#{{1,{level}}} ", re.M).search(text, m.end())
    return text[m.end() : end.start() if end else len(text)]


def _rows(section: str) -> list[list[str]]:
    """The cells of each body row of the first table in `section`."""
    rows = [
        [c.strip() for c in line.strip().strip("|").split("|")]
        for line in section.splitlines()
        if line.strip().startswith("|")
    ]
    return [r for r in rows[2:]]  # past the header and the rule


def _units() -> dict[str, Path]:
    """Top-level units: 'model' for model.py, 'engine' for engine/, '__init__'
    for the package's own __init__.py."""
    out = {"__init__": PACKAGE / "__init__.py"}
    for p in PACKAGE.iterdir():
        if p.suffix == ".py" and p.name != "__init__.py":
            out[p.stem] = p
        elif p.is_dir() and (p / "__init__.py").exists():
            out[p.name] = p
    return out


def _unit_token(token: str) -> str | None:
    if token in ("__init__.py", "epply_pde/__init__.py"):
        return "__init__"
    if token.endswith("/") and "/" not in token[:-1]:
        return token[:-1]
    if token.endswith(".py") and "/" not in token:
        return token[:-3]
    return None


def _layers(text: str) -> dict[str, int]:
    layers = {}
    for row in _rows(_section(text, "Layers")):
        number = int(row[0])
        for token in TOKEN.findall(row[2]):
            unit = _unit_token(token)
            if unit is not None:
                assert unit not in layers, f"{token} is in two layers"
                layers[unit] = number
    return layers


def _exceptions(text: str) -> set[tuple[str, str]]:
    found = re.findall(
        r"^[*-] `(\w+)` -> `(\w+)`", _section(text, "Stated exceptions"), re.M
    )
    return set(found)


def _peers(text: str) -> set[tuple[str, str]]:
    """Pairs of units that import neither way (the map's "Peers", if any)."""
    if "### Peers" not in text:
        return set()
    pairs = re.findall(r"^[*-] `(\w+)` <-> `(\w+)`", _section(text, "Peers"), re.M)
    return {p for a, b in pairs for p in ((a, b), (b, a))}


def _imports(path: Path, module: str, is_package: bool):
    """The epply_pde modules `path` imports at run time (dotted names), lazy ones
    included; those only a type checker reads (under ``if TYPE_CHECKING:``) are
    not a dependency and may name any layer."""
    package = module if is_package else module.rpartition(".")[0]
    tree = ast.parse(path.read_text())
    typing_only = set()  # imports under `if TYPE_CHECKING:`: no runtime dependency
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", "") == "TYPE_CHECKING":
            typing_only.update(id(n) for b in node.body for n in ast.walk(b))
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            yield base
            yield from (f"{base}.{a.name}" for a in node.names)


def _edges():
    """(from unit, to unit, file) for every import between two top-level units."""
    units = _units()
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("").parts
        is_package = rel[-1] == "__init__"
        module = ".".join(rel[:-1] if is_package else rel)
        source = "__init__" if module == "epply_pde" else rel[1]
        for name in _imports(path, module, is_package):
            parts = name.split(".")
            if parts[0] != "epply_pde" or len(parts) < 2 or parts[1] not in units:
                continue  # another library, or the package root itself
            if parts[1] != source:
                yield source, parts[1], path.relative_to(ROOT).as_posix()


def test_every_module_is_on_the_map():
    """Each module and subpackage is named in "Who owns what", and each top-level
    one has a layer."""
    text = MAP.read_text()
    rows = _rows(_section(text, "Who owns what"))
    named = {t for row in rows for t in TOKEN.findall(row[1])}
    missing = []
    for unit, path in sorted(_units().items()):
        if unit == "__init__":
            continue
        if path.is_file():
            missing += [] if f"{unit}.py" in named else [f"{unit}.py"]
            continue
        row = [r for r in rows if f"{unit}/" in TOKEN.findall(r[1])]
        if not row:
            missing.append(f"{unit}/")
            continue
        said = set(TOKEN.findall(" ".join(row[0])))
        for sub in sorted(path.iterdir()):
            name = sub.stem if sub.suffix == ".py" else sub.name
            if name.startswith("__") or not (sub.suffix == ".py" or sub.is_dir()):
                continue
            if sub.is_dir() and not (sub / "__init__.py").exists():
                continue
            if not said & {name, f"{name}.py", f"{name}/", f"{unit}/{name}.py"}:
                missing.append(f"{unit}/{sub.name}")
    assert missing == [], f"not on the map ({MAP.name}): {missing}"
    layers = _layers(text)
    assert set(_units()) - set(layers) == set(), "modules without a layer"
    assert set(layers) - set(_units()) == set(), "layers naming no module"


def test_no_import_breaks_a_layer():
    """Every import goes to the same layer or a lower one, or is a stated
    exception (and every stated exception still exists); no peer imports its
    peer."""
    text = MAP.read_text()
    layers, allowed, peers = _layers(text), _exceptions(text), _peers(text)
    broken, used = [], set()
    for a, b, where in _edges():
        if (a, b) in peers:
            broken.append(f"{where}: {a} imports its peer {b}")
        elif layers[b] > layers[a]:
            if (a, b) in allowed:
                used.add((a, b))
            else:
                broken.append(f"{where}: {a} (layer {layers[a]}) imports {b} "
                              f"(layer {layers[b]})")  # fmt: skip
    assert broken == []
    assert allowed - used == set(), "stated exceptions that no import makes"


def test_the_checks_see_a_broken_map(tmp_path, monkeypatch):
    """The checks themselves: a module missing from the map, and an import from
    the core into the command line, both fail."""
    import sys

    this = sys.modules[__name__]
    fake = tmp_path / "epply_pde"
    (fake / "cli").mkdir(parents=True)
    (fake / "__init__.py").write_text("")
    (fake / "cli" / "__init__.py").write_text("")
    (fake / "model.py").write_text("def f():\n    from .cli import main\n")
    (fake / "extra.py").write_text("")
    doc = tmp_path / "map.md"
    doc.write_text(
        "## Who owns what\n\n| layer | modules | owns |\n| --- | --- | --- |\n"
        "| core | `model.py` | the model |\n| cli | `cli/` | commands |\n\n"
        "## Layers\n\n| n | layer | modules | may import |\n| - | - | - | - |\n"
        "| 1 | core | `model.py`, `__init__.py` | nothing |\n"
        "| 2 | cli | `cli/` | all |\n\n### Stated exceptions\n\nnone\n"
    )
    monkeypatch.setattr(this, "ROOT", tmp_path)
    monkeypatch.setattr(this, "PACKAGE", fake)
    monkeypatch.setattr(this, "MAP", doc)
    with pytest.raises(AssertionError, match=r"extra\.py"):
        test_every_module_is_on_the_map()
    broken = r"model\.py: model \(layer 1\) imports cli"
    with pytest.raises(AssertionError, match=broken):
        test_no_import_breaks_a_layer()


OLD_PATHS = {"epply_pde.pde", "epply_pde.io", "epply_pde.gap.pde"}


def test_nothing_imports_a_deprecated_path():
    """The package, its tests, examples, benchmarks and validation import the
    renamed modules by their new names (only tests/test_names.py imports the
    old ones, to check them)."""
    found = []
    for folder in ("epply_pde", "tests", "examples", "benchmarks", "validation"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.name == "test_names.py":
                continue
            rel = path.relative_to(ROOT).with_suffix("").parts
            is_package = rel[-1] == "__init__"
            module = ".".join(rel[:-1] if is_package else rel)
            names = set(_imports(path, module, is_package))
            found += [f"{path.relative_to(ROOT)}: {n}" for n in names & OLD_PATHS]
    assert found == []
