"""The column vocabulary: which header names mean which quantity, and header units.

Units themselves come from :mod:`epply_pde.quantities` (one table for the package);
this module only knows how rheometer software names its columns.
"""

from __future__ import annotations

import dataclasses
import re

from ..quantities import lookup_unit


@dataclasses.dataclass(frozen=True)
class Quantity:
    """A measured quantity a column can hold.

    Args:
        key: the name used in the readers ("rate", "storage", ...)
        word: how messages name it ("shear rate", "storage modulus G'")
        dim: its dimension in :data:`epply_pde.quantities.UNITS`
        names: normalised column names, in groups of falling priority
        assume_si: whether a column without a unit is taken in SI (a bare
            "Frequency" could be Hz or rad/s: it must state its unit)
    """

    key: str
    word: str
    dim: str
    names: tuple[tuple[str, ...], ...]
    assume_si: bool = True

    def matches(self, key: str) -> bool:
        """Whether the normalised column label `key` names this quantity."""
        return any(key in group for group in self.names)


_STRAIN = (
    "strain",
    "shear strain",
    "gamma",
    "γ",
    "deformation",
    "déformation",
    "déformation de cisaillement",
    "scherdeformation",
)
# The names rheometer software writes, in the user's language too: TA TRIOS,
# Anton Paar RheoCompass (English, French, German), Malvern/Netzsch rSpace
# ("Shear modulus (elastic component)(Pa)", "Time (action)(s)").
QUANTITIES = {
    q.key: q
    for q in (
        Quantity(
            "rate", "shear rate", "rate",
            (("shear rate", "gamma dot", "gammadot", "gdot", "γ̇", "shearrate",
              "gradient de cisaillement", "vitesse de cisaillement",
              "taux de cisaillement", "scherrate", "schergeschwindigkeit"),
             ("rate", "strain rate")),
        ),
        Quantity("stress", "stress", "stress",
                 (("stress", "shear stress", "sigma", "σ",
                   "contrainte de cisaillement", "contrainte", "schubspannung",
                   "scherspannung"),)),
        Quantity(
            "time", "time", "time",
            (("step time", "interval time", "time since step", "time since the step",
              "time (action)", "intervalle temps", "temps intervalle",
              "temps d'intervalle", "intervallzeit"),
             ("time", "t", "temps", "zeit"), ("total time", "time (sequence)")),
        ),
        Quantity(
            "modulus", "relaxation modulus", "stress",
            (("relaxation modulus", "g(t)", "gt", "g t", "relaxation modulus g(t)",
              "module de relaxation", "relaxationsmodul"),
             ("modulus", "shear modulus", "g")),
        ),
        Quantity(
            "storage", "storage modulus G'", "stress",
            (("storage modulus", "g'", "g′", "gp", "g prime", "elastic modulus",
              "shear modulus (elastic component)", "module de stockage",
              "module élastique", "speichermodul"),),
        ),
        Quantity(
            "loss", "loss modulus G''", "stress",
            (("loss modulus", "g''", "g″", "g′′", "gpp", "g double prime",
              "viscous modulus", "shear modulus (viscous component)",
              "module de perte", "module visqueux", "verlustmodul"),),
        ),
        Quantity(
            "omega", "angular frequency", "frequency",
            (("angular frequency", "omega", "ω", "angular freq", "ang frequency",
              "fréquence angulaire", "frequence angulaire", "pulsation",
              "kreisfrequenz"),),
        ),
        Quantity(
            "freq", "frequency", "frequency",
            (("frequency", "freq", "f", "oscillation frequency", "fréquence",
              "frequence", "frequenz"),), assume_si=False,
        ),
        Quantity("strain", "strain", "strain", (_STRAIN,)),
        Quantity(
            "amplitude", "strain amplitude", "strain",
            (("strain amplitude", "oscillation strain", "osc strain", "amplitude",
              "shear strain amplitude", "complex shear strain"), _STRAIN),
        ),
        Quantity(
            "compliance", "creep compliance", "compliance",
            (("creep compliance", "compliance", "j(t)", "jt", "j t",
              "shear compliance", "complaisance", "complaisance de fluage",
              "nachgiebigkeit", "kriechnachgiebigkeit"), ("j",)),
        ),
    )
}  # fmt: skip
SAMPLE_NAMES = (
    "sample id",
    "sample",
    "sampleid",
    "sample name",
    "id",
    "name",
    "curve",
    "series",
    "label",
)
# the probe's step strain and conditioning direction, when a column names them
STEP_NAMES = ("step strain", "step", "step size", "step amplitude", "strain step")
DIRECTION_NAMES = ("direction", "conditioning direction", "conditioning", "notation")
# the column that names the step of every row (Malvern/Netzsch rSpace)
ACTION_NAMES = ("action name", "action", "nom de l'action", "aktionsname")


def normalise(name: str) -> str:
    """A header name in lower case, with ``_ - .`` and runs of spaces as one space."""
    n = name.strip().lower().rstrip(":").strip()
    n = re.sub(r"[_\-.]+", " ", n)
    return re.sub(r"\s+", " ", n).strip()


def known_name(key: str) -> bool:
    """Whether a normalised name is one the readers look for (a header row)."""
    return (
        any(q.matches(key) for q in QUANTITIES.values())
        or key in SAMPLE_NAMES
        or key in STEP_NAMES
        or key in DIRECTION_NAMES
        or key in ACTION_NAMES
    )


_SUPERSCRIPTS = str.maketrans({"¹": "1", "²": "2", "³": "3", "⁻": "-", "−": "-"})


def unit_key(unit: str) -> str:
    """A unit as :func:`epply_pde.quantities.lookup_unit` knows it: rSpace's
    ``s-¹`` is ``s-1``, ``Pa⁻¹`` is ``Pa-1`` (the written unit is kept for display)."""
    return unit.translate(_SUPERSCRIPTS)


_BRACKET = re.compile(r"^(.*?)\s*[\[(]\s*([^\[\]()]*?)\s*[\])]\s*$")


def _is_unit(unit: str) -> bool:
    # a bare number ("sample_1") is not a unit, though "1" is a strain's unit
    return bool(unit) and not unit.isdigit() and lookup_unit(unit_key(unit)) is not None


def split_unit(header: str) -> tuple[str, str | None]:
    """Split ``'Stress [Pa]'``, ``'stress_Pa'`` or ``'time s'`` into (label, unit).

    A trailing token is a unit only if it is a known unit (``G(t)`` keeps its
    ``(t)``; ``sample_id`` keeps its ``id``), except in square brackets, which
    always hold a unit.
    """
    h = header.strip()
    m = _BRACKET.match(h)
    if m and m.group(1):
        label, unit = m.group(1).strip(), m.group(2).strip()
        if h.endswith("]") or _is_unit(unit):
            return label, unit or None
    for sep in ("_", " "):
        if sep in h:
            label, unit = h.rsplit(sep, 1)
            # "shear_rate_1/s": the unit may itself hold the separator ("1/s")
            if _is_unit(unit) and label.strip():
                return label.strip(), unit
    return h, None
