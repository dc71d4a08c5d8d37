"""What starting the package costs: the command line's help and listings, and
``import epply_pde``, import neither py-pde nor numba (nor numpy, scipy or
matplotlib); every public name still resolves. The times themselves are in
``benchmarks/startup_time.py`` (no wall-clock asserts here)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("pde", "numba", "numpy", "scipy", "matplotlib", "h5py")

# every command's --help and the listings, in one fresh interpreter: for each,
# the heavy modules it left in sys.modules and its exit status
_PROBE = """
import json, sys, contextlib, io
HEAVY = HEAVY_NAMES
from epply_pde.cli import build_parser, main

parser = build_parser()
commands = []
for action in parser._subparsers._group_actions:
    for name, sub in action.choices.items():
        commands.append([name])
        for inner in sub._subparsers._group_actions if sub._subparsers else ():
            commands += [[name, leaf] for leaf in inner.choices]
runs = [["--help"], ["materials"], ["materials", "--show", "young_foam"]]
runs += [[*c, "--help"] for c in commands]
out = {}
for argv in runs:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        try:
            code = main(argv)
        except SystemExit as stop:
            code = stop.code
    loaded = [m for m in HEAVY if m in sys.modules]
    out[" ".join(argv)] = [code, loaded, len(buf.getvalue())]
print(json.dumps(out))
""".replace("HEAVY_NAMES", repr(HEAVY))


def _fresh(code: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    return proc.stdout


def test_help_and_materials_import_no_heavy_module():
    """`epply --help`, every subcommand's --help and `epply materials` print
    their text and exit 0 without importing py-pde, numba, numpy, scipy,
    matplotlib or h5py."""
    runs = json.loads(_fresh(_PROBE))
    assert len(runs) >= 3 + 12 + 7  # the listings, every command, every fit kind
    for argv, (code, loaded, chars) in runs.items():
        assert code in (0, None), argv
        assert chars > 100, argv  # it printed its help or its listing
        assert loaded == [], f"`epply {argv}` imported {loaded}"


def test_import_is_lazy_and_every_public_name_resolves():
    """`import epply_pde` loads no heavy module; then every name of __all__
    resolves (modules and objects), dir() lists them, and the solver "epply" is
    known to py-pde once the equation is used."""
    code = f"""
import json, sys
import epply_pde as ep
before = [m for m in {HEAVY!r} if m in sys.modules]
names = {{}}
for name in ep.__all__:
    names[name] = type(getattr(ep, name)).__name__
from epply_pde import *  # noqa: F403
from pde.solvers.base import SolverBase
print(json.dumps([before, names, sorted(dir(ep)), "epply" in SolverBase._subclasses,
                  ep.steady.__name__, ep.engine.Engine.__name__]))
"""
    before, names, listed, registered, steady, engine = json.loads(_fresh(code))
    assert before == []
    assert set(names) >= {"EPPLY", "EPPLYPDE", "steady_state", "protocols", "wells"}
    assert names["protocols"] == "module" and names["EPPLY"] == "type"
    assert set(names) <= set(listed)
    assert registered
    assert (steady, engine) == ("epply_pde.steady", "Engine")


def test_unknown_attribute_is_an_attribute_error():
    import epply_pde as ep

    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        ep.no_such_name  # noqa: B018
    assert not hasattr(ep, "_private")


_CACHE_PROBE = """
import os, sys
import epply_pde
from epply_pde.engine import kernels
assert kernels.step_factor(0.0, 1e-5) == 4.0  # compiles, and caches
print(os.environ.get("NUMBA_CACHE_DIR", ""))
"""


def _read_only_copy(tmp_path):
    """The package copied with every __pycache__ a file: numba cannot cache next
    to the sources, as in a read-only install (the tests run as any user)."""
    import shutil

    import epply_pde

    src = Path(epply_pde.__file__).parent
    dst = tmp_path / "site" / "epply_pde"
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__"))
    for folder in [dst, *(p for p in dst.rglob("*") if p.is_dir())]:
        (folder / "__pycache__").write_text("not a folder")
    return dst.parent


def _probe_cache(tmp_path, site, xdg):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(site), XDG_CACHE_HOME=str(xdg), HOME=str(xdg))
    env.update(TMPDIR=str(tmp_path / "tmp"), PYTHONDONTWRITEBYTECODE="1")
    (tmp_path / "tmp").mkdir(exist_ok=True)
    proc = subprocess.run(
        [sys.executable, "-c", _CACHE_PROBE],
        env=env,
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr[-1500:]
    return proc.stdout.strip()


def test_numba_cache_of_a_read_only_install(tmp_path):
    """Sources not writable: numba caches into the user's cache folder; that not
    writable either: into a per-user folder of the temporary directory, silently
    (numba alone would refuse to import the kernels)."""
    site = _read_only_copy(tmp_path)
    xdg = tmp_path / "cache"
    assert _probe_cache(tmp_path, site, xdg) == ""
    assert list((xdg / "numba").rglob("*step_factor*.nbi"))
    blocked = tmp_path / "blocked"
    blocked.write_text("a file, so nothing can be made below it")
    chosen = _probe_cache(tmp_path, site, blocked / "cache")
    assert chosen.startswith(str(tmp_path / "tmp"))
    assert list(Path(chosen).rglob("*step_factor*.nbi"))
