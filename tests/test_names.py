"""One meaning per name: the renamed modules keep their old import paths for one
release (a DeprecationWarning, the same objects), and the package's DomainError
is py-pde's, so one ``except`` catches both."""

from __future__ import annotations

import importlib
import sys

import pytest

MOVED = [
    ("epply_pde.pde", "epply_pde.equation", ["EPPLYPDE", "GridEdgeWarning", "_rhs"]),
    ("epply_pde.io", "epply_pde.atomic", ["write_csv", "OutputExistsError"]),
    ("epply_pde.gap.pde", "epply_pde.gap.equation", ["GapPDE"]),
]


@pytest.mark.parametrize(("old", "new", "names"), MOVED)
def test_old_path_warns_and_gives_the_same_objects(old, new, names):
    """Importing the old path warns, naming the new one, and every name,
    private ones included, is the new module's object."""
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=f"import {new} instead"):
        alias = importlib.import_module(old)
    target = importlib.import_module(new)
    for name in names:
        assert getattr(alias, name) is getattr(target, name)
    assert set(dir(target)) <= set(dir(alias))
    with pytest.raises(AttributeError):
        alias.no_such_name  # noqa: B018


def test_from_import_of_an_old_path():
    """``from old import name`` works, and the warning points at that line."""
    sys.modules.pop("epply_pde.io", None)
    with pytest.warns(DeprecationWarning, match="epply_pde.io is deprecated") as w:
        from epply_pde.io import write_text
    from epply_pde.atomic import write_text as new

    assert write_text is new
    assert w[0].filename == __file__


def test_domain_error_is_pydes_and_a_runtime_error(young_foam):
    """A grid too narrow for a strain step raises the package's DomainError,
    which ``except pde.DomainError`` (py-pde's, a ValueError) and ``except
    RuntimeError`` (what it was before) both catch."""
    import pde

    import epply_pde as ep

    assert issubclass(ep.DomainError, pde.DomainError)
    assert issubclass(ep.DomainError, ValueError)
    assert issubclass(ep.DomainError, RuntimeError)
    from epply_pde import engine

    grid = ep.make_grid((-7, 3), 250)
    for catch in (pde.DomainError, RuntimeError):
        lat = engine.lattice_from_field(ep.rest_state(young_foam, grid))
        run = engine.Engine(young_foam, ep.ShearRate(1.0), engine.Controls(rtol=1e-4))
        with pytest.raises(catch, match="upper edge"):
            run.advance(lat, 50.0)


def test_domain_error_crosses_a_process_boundary():
    """A sweep worker's DomainError reaches the parent as itself: pickled and
    unpickled, it keeps its class, fields and message."""
    import pickle

    from epply_pde.engine.errors import DomainError

    err = DomainError("upper", 0.02, 3.5)
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is DomainError
    assert (back.side, back.mass, back.position) == ("upper", 0.02, 3.5)
    assert str(back) == str(err)
