"""epply-pde: the EP-PLY elastoplastic model of soft glassy materials on py-pde.

The model [C. E. Owens, "Anomalous shear stress growth during relaxation of a soft
glass"] evolves the distribution P(l, t) of local strains l:

    dP/dt + gdot dP/dl = -r(l) P + P0(l) Y(t),   Y = int r P dl,   sigma = G int l P dl.

Main entry points: :class:`EPPLY` (the material), :func:`steady_state` and
:func:`flow_curve` (exact), :class:`EPPLYPDE` (the equation for py-pde), the solver
``"epply"`` and the protocols in :mod:`epply_pde.protocols`.
"""

# the user-facing subpackages and modules, importable as ep.protocols etc.
from . import (
    analytic,
    observables,
    protocols,
    response,
    rheology,
    trackers,
    units,
    wells,
)
from .accuracy import LEVELS, Accuracy
from .drives import HoldStress, Oscillation, ShearRate
from .engine import DomainError
from .gap import Gap
from .grid import scene_grid
from .model import EPPLY
from .pde import EPPLYPDE
from .solvers import EPPLYSolver
from .steady import SteadyState, flow_curve, make_grid, rest_state, steady_state

__all__ = [
    "EPPLY",
    "EPPLYPDE",
    "LEVELS",
    "Accuracy",
    "DomainError",
    "EPPLYSolver",
    "Gap",
    "HoldStress",
    "Oscillation",
    "ShearRate",
    "SteadyState",
    "analytic",
    "flow_curve",
    "make_grid",
    "observables",
    "protocols",
    "response",
    "rest_state",
    "rheology",
    "scene_grid",
    "steady_state",
    "trackers",
    "units",
    "wells",
]
__version__ = "0.1.0"
