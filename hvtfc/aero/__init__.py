"""Aerodynamic models behind one interface (:class:`AeroModel`).

- :mod:`hvtfc.aero.base`: the interface, its result and validity box;
- :mod:`hvtfc.aero.direct`: the panel method and trim, evaluated directly;
- :mod:`hvtfc.aero.surrogate`: the TFC and lookup-table surrogates;
- :mod:`hvtfc.aero.registry`: the one registry of methods (:data:`METHODS`).

Models are built from arrays; :mod:`hvtfc.pipeline.aero_loading` builds them
from the pipeline's artifacts.
"""

from hvtfc.aero.base import (
    FULL_INPUTS,
    FULL_OUTPUTS,
    TRIMMED_INPUTS,
    TRIMMED_OUTPUTS,
    AeroModel,
    AeroResult,
    Validity,
)
from hvtfc.aero.direct import DirectAero
from hvtfc.aero.registry import METHODS, Method
from hvtfc.aero.surrogate import (
    FourInputLookupAero,
    FourInputTFCAero,
    MachLookupAero,
    MachTFCAero,
)

__all__ = [
    "FULL_INPUTS",
    "FULL_OUTPUTS",
    "METHODS",
    "TRIMMED_INPUTS",
    "TRIMMED_OUTPUTS",
    "AeroModel",
    "AeroResult",
    "DirectAero",
    "FourInputLookupAero",
    "FourInputTFCAero",
    "MachLookupAero",
    "MachTFCAero",
    "Method",
    "Validity",
]
