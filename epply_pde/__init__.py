"""epply-pde: the EP-PLY elastoplastic model of soft glassy materials on py-pde.

The model [C. E. Owens, "Anomalous shear stress growth during relaxation of a soft
glass"] evolves the distribution P(l, t) of local strains l:

    dP/dt + gdot dP/dl = -r(l) P + P0(l) Y(t),   Y = int r P dl,   sigma = G int l P dl.

Main entry points: :class:`EPPLY` (the material), :func:`steady_state` and
:func:`flow_curve` (exact), :class:`EPPLYPDE` (the equation for py-pde), the solver
``"epply"`` and the protocols in :mod:`epply_pde.protocols`.

Every name here is imported when it is first used (PEP 562), so ``import
epply_pde`` and the ``epply`` command line start without py-pde and numba;
``epply_pde.X`` works for every name of ``__all__`` and every submodule.
"""

from __future__ import annotations

import importlib

from . import _numba_cache

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (~5 ms)

_numba_cache.configure()  # a writable numba cache, read-only installs included

# the user-facing subpackages and modules, importable as ep.protocols etc.
_SUBMODULES = (
    "analytic",
    "observables",
    "protocols",
    "response",
    "rheology",
    "trackers",
    "units",
    "wells",
)
# name -> the module that defines it
_ATTRIBUTES = {
    "LEVELS": "accuracy",
    "Accuracy": "accuracy",
    "HoldStress": "drives",
    "Oscillation": "drives",
    "ShearRate": "drives",
    "DomainError": "engine",
    "Gap": "gap",
    "scene_grid": "grid",
    "EPPLY": "model",
    "EPPLYPDE": "pde",
    "EPPLYSolver": "solvers",
    "SteadyState": "steady",
    "flow_curve": "steady",
    "make_grid": "steady",
    "rest_state": "steady",
    "steady_state": "steady",
}

__all__ = sorted([*_ATTRIBUTES, *_SUBMODULES], key=lambda s: (s.islower(), s))
__version__ = "0.1.0"


def __getattr__(name: str):
    """Import a name of ``__all__``, or any submodule, on first use."""
    if name in _ATTRIBUTES:
        module = importlib.import_module(f".{_ATTRIBUTES[name]}", __name__)
        if name == "EPPLYPDE":  # its solver "epply" registers itself with py-pde
            importlib.import_module(".solvers", __name__)
        value = getattr(module, name)
        globals()[name] = value  # later look-ups skip this function
        return value
    from importlib.util import find_spec

    if not name.startswith("_") and find_spec(f"{__name__}.{name}"):
        return importlib.import_module(f".{name}", __name__)
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # what static checkers and IDEs see
    from . import (  # noqa: F401
        analytic,
        observables,
        protocols,
        response,
        rheology,
        trackers,
        units,
        wells,
    )
    from .accuracy import LEVELS, Accuracy  # noqa: F401
    from .drives import HoldStress, Oscillation, ShearRate  # noqa: F401
    from .engine import DomainError  # noqa: F401
    from .gap import Gap  # noqa: F401
    from .grid import scene_grid  # noqa: F401
    from .model import EPPLY  # noqa: F401
    from .pde import EPPLYPDE  # noqa: F401
    from .solvers import EPPLYSolver  # noqa: F401
    from .steady import (  # noqa: F401
        SteadyState,
        flow_curve,
        make_grid,
        rest_state,
        steady_state,
    )
