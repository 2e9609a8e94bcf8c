"""Building aerodynamic models from the pipeline's artifacts.

The models themselves (:mod:`hvtfc.aero`) are built from arrays by the
method registry; this module hands the registry those arrays from the
surrogate artifacts (``xi.h5``, ``lookup.h5``), each read once.
"""

from __future__ import annotations

from pathlib import Path

from hvtfc.aero import AeroModel, DirectAero, registry
from hvtfc.errors import ArtifactError, InputError
from hvtfc.pipeline.base import artifact_path, load_input


def artifact_source(artifacts: str | Path | None = None) -> registry.Source:
    """A registry ``source`` reading groups of arrays from the folder ``artifacts`` (each file once)."""
    folder = Path(artifacts or "artifacts")
    opened = {}

    def source(stage: str, group: str):
        if stage not in opened:
            opened[stage] = load_input(folder, stage)
        arrays = opened[stage].group(group)
        if not arrays:  # e.g. an artifact written before a group was renamed
            raise ArtifactError(f"{artifact_path(folder, stage)} has no group '{group}': "
                                f"rebuild it with 'hvtfc {stage} --force'")
        return arrays

    return source


def load_aero(method: str, cfg, artifacts: str | Path | None = None, vehicle=None,
              outside: str = "raise") -> AeroModel:
    """The aerodynamic model ``method`` for ``cfg``, surrogates read from the artifacts folder.

    Args:
        method: a method of :data:`hvtfc.aero.METHODS` (``direct``, ``tfc``, ...).
        cfg: the loaded config.
        artifacts: the artifacts folder (default ``artifacts``).
        vehicle: a :class:`~hvtfc.physics.vehicle.Vehicle` (default: the config's).
        outside: the surrogates' out-of-domain policy (``raise`` by default).

    Raises:
        InputError: an unknown method, or a surrogate asked for another vehicle than it was built for.
        ArtifactError: a surrogate artifact is missing or corrupt (naming the command that makes it).
    """
    from hvtfc.physics import atmosphere_from_config, vehicle_from_config

    spec = registry.method(method)
    vehicle = vehicle or vehicle_from_config(cfg)
    if spec.stages and vehicle.s_cg != cfg.vehicle.s_cg[cfg.vehicle.variant]:
        raise InputError(
            f"the surrogates were built for the {cfg.vehicle.variant} vehicle; the {vehicle.name} "
            "vehicle needs the direct model (or a config with vehicle.variant set to it)"
        )
    return registry.build(method, vehicle, atmosphere_from_config(cfg), cfg.constants,
                          artifact_source(artifacts), outside)


def aero_model(cfg, method: str, vehicle: str | None = None, artifacts_dir=None) -> AeroModel:
    """The aero model ``method`` for a vehicle variant (default: the config's).

    The panel method, or a surrogate from :func:`load_aero` (read from the
    artifacts folder ``artifacts_dir``; the surrogates exist for the config's
    vehicle variant only). The simulation stage and ``hvtfc simulate`` build
    the models the scenarios fly with it. ``cfg`` is the loaded config and
    ``vehicle`` a variant name (``stable``, ``unstable``).

    Raises:
        ArtifactError: a surrogate whose artifacts are missing.
        InputError: an unknown method, or a surrogate for another vehicle variant.
    """
    from hvtfc.physics import atmosphere_from_config, vehicle_from_config

    if method not in registry.METHODS:
        raise InputError(f"aero method {method!r} is unknown; allowed: {', '.join(registry.METHODS)}")
    veh = vehicle_from_config(cfg, vehicle)
    if method == "direct":
        return DirectAero(veh, atmosphere_from_config(cfg), cfg.constants.gamma)
    if artifacts_dir is None:
        raise ArtifactError(f"aero method {method!r} needs the artifacts folder of the surrogates")
    try:
        return load_aero(method, cfg, Path(artifacts_dir), veh)
    except FileNotFoundError as exc:
        raise ArtifactError(
            f"surrogate artifacts for {method!r} are missing in {artifacts_dir} ({exc}); "
            "build them first (hvtfc fit-xi / build-lookup, or hvtfc run)"
        ) from None
