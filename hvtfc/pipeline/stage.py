"""Pipeline stages: keys, caching and running, shared by every stage.

A stage is a function from (config, input artifacts, options) to one output
artifact. Its key is the SHA-256 of the canonical JSON of its config
sections, its options, the keys of its input artifacts and the package
version; an output on disk with the same key is reused (reported as cached)
unless forced. A corrupt, truncated or foreign output is reported and
rebuilt, never read as valid.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from hvtfc import __version__
from hvtfc.config import Config
from hvtfc.errors import ArtifactError
from hvtfc.pipeline.store import Artifact, read_artifact, write_artifact


@dataclass(frozen=True)
class StageOutput:
    """What a stage function returns: datasets with units and small metadata."""

    data: dict
    units: dict
    meta: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Stage:
    """A pipeline stage.

    Attributes:
        name: command name (``build-mesh``).
        filename: output file inside the artifacts folder.
        sections: config sections its output depends on.
        inputs: names of the stages whose artifacts it reads.
        func: ``func(cfg, inputs, options, progress, artifacts=folder) -> StageOutput``
            (figures go below ``artifacts/figures``).
        description: one line for ``hvtfc status`` and the docs.
    """

    name: str
    filename: str
    sections: tuple[str, ...]
    inputs: tuple[str, ...]
    func: Callable
    description: str = ""


REGISTRY: dict[str, Stage] = {}
ORDER: list[str] = []


def register(stage: Stage) -> Stage:
    """Add a stage to the registry (in pipeline order)."""
    REGISTRY[stage.name] = stage
    if stage.name not in ORDER:
        ORDER.append(stage.name)
    return stage


def get_stage(name: str) -> Stage:
    from hvtfc.pipeline import stages  # noqa: F401  (registers the stages)

    try:
        return REGISTRY[name]
    except KeyError:
        from hvtfc.errors import InputError

        raise InputError(f"unknown stage {name!r}; stages: {', '.join(ORDER)}") from None


def stage_key(stage: Stage, cfg: Config, input_keys: dict[str, str], options: dict) -> str:
    """SHA-256 of the stage's config sections, options, input keys and version."""
    payload = {
        "stage": stage.name,
        "config": cfg.section(*stage.sections),
        "options": options,
        "inputs": input_keys,
        "version": __version__,
    }
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def artifact_path(artifacts: Path, name: str) -> Path:
    return Path(artifacts) / get_stage(name).filename


def load_input(artifacts: Path, name: str) -> Artifact:
    """Read an input artifact, saying which command makes it when it is missing or bad."""
    path = artifact_path(artifacts, name)
    try:
        return read_artifact(path, stage=name)
    except ArtifactError as exc:
        if not path.exists():
            raise ArtifactError(
                f"input artifact {path} is missing: run 'hvtfc {name}' first (or 'hvtfc run')"
            ) from None
        raise ArtifactError(f"{exc}; rebuild it with 'hvtfc {name} --force'") from None


@dataclass(frozen=True)
class RunResult:
    artifact: Artifact
    cached: bool
    path: Path
    note: str = ""


def expected_key(name: str, cfg: Config, artifacts: Path, options: dict | None = None) -> str | None:
    """The key the stage would have now, from the inputs on disk (None if an input is missing)."""
    stage = get_stage(name)
    keys = {}
    for inp in stage.inputs:
        try:
            keys[inp] = read_artifact(artifact_path(artifacts, inp), stage=inp).key
        except ArtifactError:
            return None
    return stage_key(stage, cfg, keys, options or {})


def run_stage(
    name: str,
    cfg: Config,
    artifacts: str | Path,
    force: bool = False,
    options: dict | None = None,
    progress=None,
) -> RunResult:
    """Run one stage (or reuse its cached output) and return its artifact.

    Args:
        name: stage name.
        cfg: the loaded configuration.
        artifacts: the artifacts folder.
        force: rebuild even when the cached output's key matches.
        options: stage options that change the output (part of the key).
        progress: a callable ``progress(description, fraction)`` or None.
    """
    stage = get_stage(name)
    artifacts = Path(artifacts)
    options = dict(options or {})
    inputs = {inp: load_input(artifacts, inp) for inp in stage.inputs}
    key = stage_key(stage, cfg, {k: a.key for k, a in inputs.items()}, options)
    path = artifacts / stage.filename
    note = ""
    if path.exists():
        try:
            existing = read_artifact(path, stage=name)
            if existing.key == key and not force:
                return RunResult(existing, True, path)
            note = "forced rebuild" if existing.key == key else "config or inputs changed"
        except ArtifactError as exc:
            note = f"rebuilding: {exc}"
    t0 = time.perf_counter()
    out: StageOutput = stage.func(
        cfg, inputs, options, progress or (lambda *a, **k: None), artifacts=artifacts
    )
    elapsed = time.perf_counter() - t0
    artifact = Artifact(stage=name, key=key, data=out.data, units=out.units, meta=out.meta)
    provenance = {
        "config_section": cfg.section(*stage.sections),
        "options": options,
        "inputs": {k: {"key": a.key, "file": stage_file(k)} for k, a in inputs.items()},
        "elapsed_s": elapsed,
    }
    write_artifact(path, artifact, config_file=cfg.source, provenance=provenance)
    return RunResult(read_artifact(path, stage=name), False, path, note)


def stage_file(name: str) -> str:
    return get_stage(name).filename


def status(cfg: Config, artifacts: str | Path) -> list[dict]:
    """One row per stage: file, state (missing, corrupt, stale, current), created, key."""
    from hvtfc.pipeline import stages  # noqa: F401

    artifacts = Path(artifacts)
    rows = []
    for name in ORDER:
        stage = REGISTRY[name]
        path = artifacts / stage.filename
        row = {"stage": name, "file": str(path), "state": "missing", "created": "", "key": ""}
        if path.exists():
            try:
                a = read_artifact(path, stage=name)
                row["created"] = str(a.attrs.get("created", ""))
                row["key"] = a.key[:12]
                opts = a.provenance.get("options", {}) if a.provenance else {}
                row["state"] = "current" if expected_key(name, cfg, artifacts, opts) == a.key else "stale"
                row["config_file"] = str(a.attrs.get("config_file", ""))
            except ArtifactError as exc:
                row["state"] = f"corrupt ({exc})"
        rows.append(row)
    return rows
