"""Imports every stage module so that each registers its stages, in pipeline order."""

from hvtfc.pipeline import stages_surrogates  # noqa: F401  build-mesh, fit-xi, build-lookup, compare

for _name in ("stages_simulate", "stages_ocp", "stages_carleman", "stages_report"):
    try:
        __import__(f"hvtfc.pipeline.{_name}")
    except ModuleNotFoundError as _exc:  # a stage module not written yet
        if _exc.name != f"hvtfc.pipeline.{_name}":
            raise
