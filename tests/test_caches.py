"""No module-level result caches (issue 23): a cache is an object with an owner
(:class:`epply_pde.cache.ResultCache`, a fit's own; a Reach's ``core``; a
tabulated well's table), so two models in one process never share a result, and
no test's order changes what another sees."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.cache import ResultCache
from epply_pde.protocols import ResidualStressProbe

PACKAGE = Path(ep.__file__).parent

# module-level stores that are not result caches, and why
KEPT = {
    # compiled functions: numba's C callbacks, kept alive for their addresses
    ("wells/table.py", "analytic_kernels"): "compiled callbacks of a well class",
    # pure constant tables: quadrature nodes and weights of an order n
    ("steady_kernels.py", "_RULES"): "Gauss-Legendre rules by order",
    ("steady_kernels.py", "_CHEB"): "Chebyshev-Lobatto nodes by order",
    ("noise/bvp.py", "_CHEB"): "Chebyshev-Lobatto nodes and transforms by order",
    # registrations and resources, not results
    ("wells/registry.py", "_REGISTRY"): "the registered well classes",
    # worker processes, not results: one pool per process, shut down at exit
    ("explore/workers.py", "_POOLS"): "the explorer's process pools",
}

CACHING = {"lru_cache", "cache", "memoize"}
STORES = {"dict", "OrderedDict", "defaultdict", "WeakKeyDictionary"}


def _name(node: ast.expr) -> str:
    while isinstance(node, ast.Call):
        node = node.func
    return node.attr if isinstance(node, ast.Attribute) else getattr(node, "id", "")


def _module_stores(tree: ast.Module):
    """Top-level functions under a caching decorator, and names bound at top
    level to an empty mutable mapping (a memo to be filled)."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            if any(_name(d) in CACHING for d in node.decorator_list):
                yield node.name
        target = value = None
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target, value = node.targets[0], node.value
        elif isinstance(node, ast.AnnAssign):
            target, value = node.target, node.value
        if not isinstance(target, ast.Name) or value is None:
            continue
        empty = isinstance(value, ast.Dict) and not value.keys
        made = isinstance(value, ast.Call) and _name(value) in STORES and not value.args
        if empty or made:
            yield target.id


def test_no_module_level_result_cache():
    """Every module-level memo or cached function of the package is listed in
    KEPT with its reason: a new one fails here (make it an owned ResultCache)."""
    found = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        for name in _module_stores(ast.parse(path.read_text())):
            found.add((rel, name))
    assert found - set(KEPT) == set()


def test_the_check_sees_a_module_level_cache():
    """The check itself: it finds a decorated function and an empty memo."""
    tree = ast.parse(
        "import functools\n_MEMO = {}\n_ALSO: dict = dict()\n"
        "@functools.lru_cache(maxsize=4)\ndef f(m): return m\n"
        "@cache\ndef g(m): return m\nTABLE = {1: 2}\n"
    )
    assert set(_module_stores(tree)) == {"_MEMO", "_ALSO", "f", "g"}


@pytest.fixture(scope="module")
def two_models():
    return (
        ep.EPPLY.from_params("power_law", nu=2, eps=0.007, l0=0.8),
        ep.EPPLY.from_params("power_law", nu=3, eps=0.0, l0=0.3),
    )


def test_two_models_one_cache_never_share_a_result(two_models):
    """One ResultCache serving two materials (as a fit's does across its
    parameter points): each gets the reading computed afresh for it, bit for
    bit, in either order, and the second ask of each is a hit."""
    probe = ResidualStressProbe(0.1, 5.0, 0.05, 10.0)
    t = np.geomspace(0.01, 10.0, 6)
    fresh = [probe.reading_stress(m, t, accuracy="fast") for m in two_models]
    assert not np.allclose(fresh[0], fresh[1], rtol=1e-3)  # they differ
    cache = ResultCache()
    for m, expect in [*zip(two_models, fresh), *zip(two_models[::-1], fresh[::-1])]:
        got = probe.reading_stress(m, t, accuracy="fast", cache=cache)
        np.testing.assert_array_equal(got, expect)
    assert (cache.misses, cache.hits) == (2, 2)


def test_grid_planning_keeps_no_state_between_models():
    """A noise liquid's rest extent (what sizes its grid) is the Reach's own:
    planning a second material between two plannings of the first changes
    nothing, and each Reach a step derives carries its model's extent."""
    from epply_pde.grid import Reach, core_extent

    liquid = ep.EPPLY.from_params("power_law", nu=2, eps=0.05, l0=0.1, alpha=0.05)
    other = ep.EPPLY.from_params("power_law", nu=2, eps=0.05, l0=0.1, alpha=0.2)
    first = Reach.start(liquid).sheared(0.5, 3.0)
    between = Reach.start(other).sheared(0.5, 3.0)
    again = Reach.start(liquid).sheared(0.5, 3.0)
    assert first == again != between
    assert first.core == core_extent(liquid) and between.core == core_extent(other)
    assert between.core > first.core  # more noise, wider tails at rest
