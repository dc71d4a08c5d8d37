"""Protocols: lists of typed steps, and the rheometer repertoire composed from them.

.. autosummary::
   Protocol
   Shear
   Hold
   StepStrain
   Relax
   Oscillate
   parse_step
   ResidualStressProbe
"""

from .composed import (
    LAOS,
    Creep,
    FlowCurveSweep,
    ResidualStressProbe,
    StartUp,
    moduli_from_waveform,
    relaxation_modulus,
    saos,
)
from .result import Result, Snapshot, StepRecord
from .runner import Protocol
from .steps import (
    FORMS,
    Hold,
    Oscillate,
    Record,
    Relax,
    Shear,
    Step,
    StepStrain,
    parse_step,
)

__all__ = [
    "FORMS",
    "LAOS",
    "Creep",
    "FlowCurveSweep",
    "Hold",
    "Oscillate",
    "Protocol",
    "Record",
    "Relax",
    "ResidualStressProbe",
    "Result",
    "Shear",
    "Snapshot",
    "StartUp",
    "Step",
    "StepRecord",
    "StepStrain",
    "moduli_from_waveform",
    "parse_step",
    "relaxation_modulus",
    "saos",
]
