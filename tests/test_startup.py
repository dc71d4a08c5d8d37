"""What starting the package costs: the command line's help and listings, and
``import epply_pde``, import neither py-pde nor numba (nor numpy, scipy or
matplotlib); every public name still resolves. The times themselves are in
``benchmarks/startup_time.py`` (no wall-clock asserts here)."""

from __future__ import annotations

import json
import subprocess
import sys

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
