r"""The exact-advection engine behind the package's own solvers.

The distribution is carried on a lattice of material points that moves with the
material: under a strain increment :math:`\Delta` every node moves by :math:`\Delta`,
which is the exact solution of the advection term, for any :math:`\Delta`, sub-grid
ones included. Whenever the lattice has drifted by a whole cell it is relabelled
(an exact permutation), so it stays on the py-pde grid's cells up to a fractional
offset. In the moving frame each node obeys the ODE

.. math::
    \dot P_i = -r(x_i(t))P_i + p_{0,i}(t)\,Y(t), \qquad
    Y = \sum_i r(x_i)P_i\,\Delta\ell,

coupled only through the scalar :math:`Y`. One step of length :math:`h` solves it by
*exponential collocation*: the decay :math:`e^{-\Lambda_i}` along each node's path is
exact (:math:`\Lambda_i = \int r\,dt`, closed form for linear motion), the rebirth
source :math:`p_{0,i}Y` is interpolated quadratically in time through the nodes
:math:`\theta = 0, 1/2, 1` (Lobatto IIIA), and the two unknown yield rates
:math:`Y_{1/2}, Y_1` follow from a 2x2 linear solve (the rebirth term is rank one).
Stiff decay (large r at the domain edges) therefore never limits the step. A
trapezoidal companion gives the error estimate for step-size control, which lets
relaxation take geometrically growing steps: cost grows like :math:`\log t`.
Total mass is restored to round-off after every step by rescaling the reborn part.

Under shear of the top hat the steps end where the nodes cross its jumps (every
node crosses at the same phase, one cell apart), and between two crossings r
takes only the values 0 and 1/tau along every path (eps = 0), so the yield rate
decays exactly as :math:`Y(0)\,e^{-\int\kappa\,dt}`,
:math:`\kappa = \sum r^2P/\sum rP - \sum r p_0\,\Delta\ell` (rebirth where
r > 0 slows it), :math:`\kappa` varying only as P0 moves under the nodes. The
collocation then interpolates :math:`Y e^{\kappa t}` instead of Y
(:func:`.kernels.fitted_decay`; ``Controls(fit_yield=False)`` is the old way),
and one step runs from one crossing to the next, where resolving the decay of Y
on the time tau took ~5 at rate 1e-3; the compiled loop keeps each node's start
rate along the step and takes P0 by its Gaussian recurrence. A slow start-up
then costs one step per crossing: StartUp(1e-3, 10) on the top hat (l0 = 0.65,
5682 cells) takes 4915 steps and 1.9x the time of the nu = 2 well in the same
run, where it took 23958 steps and 138x (``benchmarks/tophat_slow.py``). With a
background fluidity eps > 0, Y relaxes to a constant plus an exponential, which
the fit leaves to the collocation: the steps stay near the old count. What stays
is the lattice's own error: each node yields as a whole when it crosses, so the
stress under slow steady shear is a sawtooth of period dl/gdot, of peak-to-peak
~G dl when dl >> gdot tau, falling faster with dl once dl ~ gdot tau spreads each
yield over several crossings (``benchmarks/tophat_slow.py``, l0 = 0.65, in units
of G): at gdot = 1e-3, 1.7e-2 at dl = 0.02 and 5.3e-4 on the grid the start-up
picks (dl = 1/480); at gdot = 1e-2, 4.8e-3 at dl = 0.02 (4.7e-3 and 1.2e-3 at
dl = 0.01 in ``benchmarks/holds_and_jumps.py``) and 3.1e-4 on the picked grid
(dl = 0.005). The fit leaves it as it was: it is the lattice's, not the steps'.

Mechanical noise (``alpha > 0``) adds :math:`\alpha Y(t)\,\partial_\ell^2 P`,
which acts along the lattice as the three-point Laplacian with zero flux at its
ends (the lattice moves rigidly, so the material frame changes nothing). A step is
then a *linearly implicit exponential Euler* step, extrapolated: each Euler step
decays exactly, diffuses implicitly at the yield rate of its start and is reborn,
as one tridiagonal M-matrix solve for the survivors and one for the reborn part,
so P >= 0 for any step, the mass is restored to round-off by the reborn part, and
a stationary state is kept exactly (relaxation still takes geometric steps);
Richardson extrapolation of E(h/2)E(h/2) against E(h) makes it second order and
their difference is the error estimate (:func:`.kernels.noise_step`). Rebirth
exactly at 0 (``l0 = 0``) is the unit mass split between the two nodes around 0
(:func:`.kernels.delta_split`, exact in mass and first moment); under shear the
steps end where a node crosses 0, as they do at the jumps of r.

Modules: :mod:`.kernels` (the compiled maths and the pieces of a step),
:mod:`.loops` (the compiled time loops), :mod:`.lattice` (the state) and
:mod:`.stepper` (:class:`Engine`, which runs the loops).
"""

from .kernels import NEGATIVE, _moments, collocation_step, next_crossing, relabel
from .lattice import Lattice, lattice_from_field
from .loops import EDGE_CELLS, EDGE_MASS, moving_loop, relax_loop
from .stepper import (
    ACTIVE,
    INTERPRETED_STEPS,
    INTERPRETED_WORK,
    ORDER,
    Controls,
    Engine,
    hold_rate,
    node_arrays,
    stress,
    yield_rate,
)

__all__ = [
    "ACTIVE",
    "EDGE_CELLS",
    "EDGE_MASS",
    "INTERPRETED_STEPS",
    "INTERPRETED_WORK",
    "NEGATIVE",
    "ORDER",
    "Controls",
    "DomainError",
    "Engine",
    "Lattice",
    "_moments",
    "collocation_step",
    "hold_rate",
    "lattice_from_field",
    "moving_loop",
    "next_crossing",
    "node_arrays",
    "relabel",
    "relax_loop",
    "stress",
    "yield_rate",
]


def __getattr__(name: str) -> type:
    """``DomainError`` on first use: its module imports py-pde (PEP 562)."""
    if name == "DomainError":
        from .errors import DomainError

        return DomainError
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
