"""epply-pde: the EP-PLY elastoplastic model of soft glassy materials on py-pde."""

from .model import EPPLY
from .steady import SteadyState, flow_curve, make_grid, rest_state, steady_state

__all__ = [
    "EPPLY",
    "SteadyState",
    "flow_curve",
    "make_grid",
    "rest_state",
    "steady_state",
]
__version__ = "0.1.0"
