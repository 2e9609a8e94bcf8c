"""What every stage module needs, below the pipeline's tuple of stages.

:class:`StageOutput` (what a stage function returns), :class:`Stage` (one
entry of :data:`hvtfc.pipeline.stages.STAGES`), :data:`FILES` (each stage's
output file, in pipeline order) and :func:`load_input` (an input artifact,
saying which command makes it). Nothing here knows the stage functions, so
the stage modules and the aerodynamics loader import it without a cycle.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from hvtfc.config import Config
from hvtfc.errors import ArtifactError, InputError
from hvtfc.pipeline.store import Artifact, read_artifact

#: each stage's output file in the artifacts folder, in pipeline order
#: (:data:`hvtfc.pipeline.stages.STAGES` takes its file names from here)
FILES: dict[str, str] = {
    "build-mesh": "mesh.h5",
    "fit-xi": "xi.h5",
    "build-lookup": "lookup.h5",
    "compare": "compare.h5",
    "simulate": "trajectories.h5",
    "solve-ocp": "ocp.h5",
    "carleman": "carleman.h5",
    "closed-loop": "closed_loop.h5",
    "report": "report.h5",
}


@dataclass(frozen=True)
class StageOutput:
    """What a stage function returns: datasets with units and small metadata.

    ``data`` values may be :class:`hvtfc.pipeline.store.Columns` (a stacked
    array stored one named column per dataset, its units inside).
    """

    data: dict
    units: dict
    meta: dict = field(default_factory=dict)


def _no_options(cfg: Config) -> dict:
    return {}


def _no_files(artifacts: Path) -> dict:
    return {}


@dataclass(frozen=True)
class Stage:
    """A pipeline stage.

    Attributes:
        name: command name (``build-mesh``).
        filename: output file inside the artifacts folder.
        sections: config sections its output depends on.
        inputs: names of the stages whose artifacts it reads.
        func: ``func(cfg, inputs, options, progress, artifacts=folder) -> StageOutput``.
        description: one line for ``hvtfc status`` and the docs.
        defaults: ``defaults(cfg) -> {option: default}``: every option it takes and
            its default (None: the config's value); options equal to it are dropped
            from the key, so spelling out a default changes nothing.
        files: ``files(artifacts) -> {name: digest}`` of files other than artifacts
            it reads; part of its key.
        layout: version of the artifact's dataset layout (1 first); raised when the
            layout changes, it changes the key (beyond 1), so an artifact of the old
            layout is rebuilt rather than read as current.
    """

    name: str
    filename: str
    sections: tuple[str, ...]
    inputs: tuple[str, ...]
    func: Callable
    description: str = ""
    defaults: Callable[[Config], dict] = _no_options
    files: Callable[[Path], dict] = _no_files
    layout: int = 1


def artifact_path(artifacts: Path, name: str) -> Path:
    """The pipeline's own artifact of stage ``name`` (default options).

    Args:
        artifacts: the artifacts folder.
        name: the stage name.
    """
    try:
        return Path(artifacts) / FILES[name]
    except KeyError:
        raise InputError(f"unknown stage {name!r}; stages: {', '.join(FILES)}") from None


def load_input(artifacts: Path, name: str) -> Artifact:
    """Read an input artifact, saying which command makes it when it is missing or bad.

    Args:
        artifacts: the artifacts folder.
        name: the stage name.
    """
    path = artifact_path(artifacts, name)
    try:
        return read_artifact(path, stage=name)
    except ArtifactError as exc:
        if "artifact is missing" in str(exc):
            raise ArtifactError(
                f"input artifact {path} is missing: run 'hvtfc {name}' first (or 'hvtfc run')"
            ) from None
        raise ArtifactError(f"{exc}; rebuild it with 'hvtfc {name} --force'") from None
