"""EP-PLY across the rheometer gap: N layers, each with its own P(l, t), coupled
by the stress profile (uniform, or 1/r^2 in a Couette cell) and, optionally, by
cooperativity.

``Protocol.run(model, ..., gap=Gap(...))`` runs any protocol across a gap
(:mod:`.run`); :mod:`.geometry` holds the gap, the stress profile and the local
rates in closed form, :mod:`.kernels` the compiled step of all layers,
:mod:`.cooperativity` the nonlocal activity and its Bocquet-Colin-Ajdari limit.
"""

from .geometry import GEOMETRIES, Gap, local_rates

__all__ = ["GEOMETRIES", "Gap", "local_rates"]
