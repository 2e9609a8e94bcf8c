"""The one registry of aerodynamic methods.

Every part of hvtfc that offers a choice of aerodynamics (the command line,
simulation, the optimal control problems, the comparison and the report)
takes the names, labels and capabilities from :data:`METHODS`. A method is
built from the vehicle, the atmosphere and a ``source`` of arrays: a callable
``source(stage, group) -> mapping`` that returns the named group of arrays
of a surrogate artifact (the pipeline provides it from its files; a user can
provide it from anywhere).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from hvtfc.aero.base import AeroModel
from hvtfc.aero.direct import DirectAero
from hvtfc.aero.surrogate import FourInputLookupAero, FourInputTFCAero, MachLookupAero, MachTFCAero
from hvtfc.errors import InputError
from hvtfc.surrogates.lookup import LookupTable
from hvtfc.surrogates.tfc import TFCSurrogate

#: ``source(stage, group)``: the arrays of one group of a surrogate artifact.
Source = Callable[[str, str], Mapping]

MODELS = ("full-state", "zero-moment")


@dataclass(frozen=True)
class Method:
    """One aerodynamic method.

    Attributes:
        name: its name on the command line and in files (``tfc``).
        label: its name in tables and figures (``TFC (Mach)``).
        models: the equations of motion it serves (``full-state``, ``zero-moment``).
        stages: the pipeline stages whose artifacts it is built from.
        build: ``build(vehicle, atmosphere, constants, source, outside) -> AeroModel``.
    """

    name: str
    label: str
    models: tuple[str, ...]
    stages: tuple[str, ...]
    build: Callable[..., AeroModel]

    def serves(self, model: str) -> bool:
        """True when the method has the ``full-state`` or ``zero-moment`` model ``model``."""
        return model in self.models


def _policy(surrogate, outside: str):
    return dataclasses.replace(surrogate, outside=outside)


def _tfc(source: Source, group: str, outside: str) -> TFCSurrogate:
    return _policy(TFCSurrogate.from_arrays(source("fit-xi", group)), outside)


def _table(source: Source, group: str, outside: str) -> LookupTable:
    return _policy(LookupTable.from_arrays(source("build-lookup", group)), outside)


def _build_direct(vehicle, atmosphere, constants, source, outside):
    return DirectAero(vehicle, atmosphere, constants.gamma)


def _build_tfc(vehicle, atmosphere, constants, source, outside):
    return MachTFCAero(vehicle, atmosphere, _tfc(source, "full", outside), _tfc(source, "temperature", outside),
                       _tfc(source, "trimmed", outside), constants.t_sl)


def _build_tfc4(vehicle, atmosphere, constants, source, outside):
    mach = _build_tfc(vehicle, atmosphere, constants, source, outside)
    return FourInputTFCAero(vehicle, atmosphere, _tfc(source, "four", outside), mach)


def _build_lookup_mach(vehicle, atmosphere, constants, source, outside):
    return MachLookupAero(vehicle, atmosphere, _table(source, "mach", outside), _table(source, "trimmed", outside),
                          constants.t_sl)


def _build_lookup4(vehicle, atmosphere, constants, source, outside):
    return FourInputLookupAero(vehicle, atmosphere, _table(source, "four", outside))


#: Every method, in the order tables list them.
METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("direct", "panel method", MODELS, (), _build_direct),
        Method("lookup4", "4-input lookup", ("full-state",), ("build-lookup",), _build_lookup4),
        Method("lookup-mach", "Mach lookup", MODELS, ("build-lookup",), _build_lookup_mach),
        Method("tfc", "TFC (Mach)", MODELS, ("fit-xi",), _build_tfc),
        Method("tfc4", "4-input TFC", ("full-state",), ("fit-xi",), _build_tfc4),
    )
}


def method(name: str, model: str | None = None) -> Method:
    """The method called ``name`` (checking that it serves ``model`` when given).

    Raises:
        InputError: an unknown method, or one without that model, naming what is allowed.
    """
    if name not in METHODS:
        raise InputError(f"aerodynamic method {name!r} is unknown; allowed: {', '.join(METHODS)}")
    m = METHODS[name]
    if model is not None and not m.serves(model):
        allowed = ", ".join(n for n, x in METHODS.items() if x.serves(model))
        raise InputError(f"aerodynamic method {name!r} has no {model} model; allowed: {allowed}")
    return m


def names(model: str | None = None) -> tuple[str, ...]:
    """The method names (those that serve ``model`` when given)."""
    return tuple(n for n, m in METHODS.items() if model is None or m.serves(model))


def build(name: str, vehicle, atmosphere, constants, source: Source | None = None,
          outside: str = "raise") -> AeroModel:
    """The model of method ``name`` (``constants`` gives ``gamma`` and ``t_sl``).

    Args:
        name: a key of :data:`METHODS` (``direct``, ``tfc``, ...).
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere`.
        constants: the config's ``[constants]`` section.
        source: the surrogate arrays (required by every method but ``direct``).
        outside: out-of-domain policy of the surrogates (``raise`` by default).
    """
    m = method(name)
    if m.stages and source is None:
        raise InputError(f"aerodynamic method {name!r} needs its surrogate arrays (from {', '.join(m.stages)})")
    return m.build(vehicle, atmosphere, constants, source, outside)


def label(name: str) -> str:
    """The method ``name``'s label in tables and figures."""
    return METHODS[name].label if name in METHODS else name
