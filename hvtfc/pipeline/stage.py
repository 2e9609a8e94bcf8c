"""Pipeline stages: keys, caching and running, shared by every stage.

A stage is a function from (config, input artifacts, options) to one output
artifact. The stages and their static inputs are one ordered tuple,
:data:`hvtfc.pipeline.stages.STAGES`; nothing is registered at import time.
This module runs them (it sits above the tuple); what the stage modules
themselves need (:class:`StageOutput`, :func:`load_input`) is in
:mod:`hvtfc.pipeline.base`, below it, and re-exported here.

A stage's key is the SHA-256 of the canonical JSON of its config sections,
its options *that differ from their defaults* (:func:`canonical_options`),
the keys of its input artifacts, digests of the other files it reads
(``bench.json`` for the report) and the package version, computed by
:func:`stage_key` whoever runs the stage (make, ``hvtfc run``, one command),
so they all agree. An output on disk with the same key is reused (reported
as cached) unless forced. A corrupt, truncated or foreign output is reported
and rebuilt, never read as valid.

Options that differ from the defaults select a variant (``solve-ocp
--problem 2``, ``simulate --scenario verification``, ``fit-xi --basis 3``):
its output goes to a separately named artifact (``ocp.problems-2.h5``) and
never replaces the pipeline's own, which downstream stages read.

:func:`status` says exactly what ``hvtfc run`` would do: it computes every
stage's expected key from the config alone (an input's expected key, not the
key of whatever is on disk), so a changed input makes everything downstream
stale.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from dataclasses import dataclass
from pathlib import Path

from hvtfc import __version__
from hvtfc.config import Config
from hvtfc.errors import ArtifactError, InputError
from hvtfc.pipeline import stages as _pipeline
from hvtfc.pipeline.base import (  # noqa: F401  (re-exported: the stage API in one place)
    FILES,
    Stage,
    StageOutput,
    artifact_path,
    load_input,
)
from hvtfc.pipeline.store import Artifact, read_artifact, write_artifact


def stages() -> tuple[Stage, ...]:
    """The pipeline's stages in order (:data:`hvtfc.pipeline.stages.STAGES`)."""
    return _pipeline.STAGES


def __getattr__(name: str):
    # ORDER and REGISTRY, read-only views of the one tuple, for code written against
    # the former registry (computed on access: no state filled at import time)
    if name == "ORDER":
        return tuple(s.name for s in stages())
    if name == "REGISTRY":
        from types import MappingProxyType

        return MappingProxyType({s.name: s for s in stages()})
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def get_stage(name: str) -> Stage:
    """The :class:`~hvtfc.pipeline.base.Stage` called ``name`` (InputError for an unknown name)."""
    for s in stages():
        if s.name == name:
            return s
    raise InputError(f"unknown stage {name!r}; stages: {', '.join(s.name for s in stages())}")


def _plain(value):
    """JSON-shaped value (tuples as lists), for comparing and hashing options."""
    return json.loads(json.dumps(value, sort_keys=True, default=str))


def canonical_options(stage: Stage, cfg: Config, options: dict | None) -> dict:
    """The options that differ from the stage's defaults (None and defaults dropped).

    Raises:
        InputError: an option the stage does not take.

    Args:
        stage: the :class:`~hvtfc.pipeline.base.Stage`.
        cfg: the loaded config.
        options: the options asked for.
    """
    defaults = stage.defaults(cfg)
    out = {}
    for k, v in (options or {}).items():
        if k not in defaults:
            allowed = ", ".join(defaults) or "none"
            raise InputError(f"stage '{stage.name}' has no option {k!r}; options: {allowed}")
        if v is not None and _plain(v) != _plain(defaults[k]):
            out[k] = _plain(v)
    return dict(sorted(out.items()))


def stage_key(stage: Stage, cfg: Config, input_keys: dict[str, str], options: dict | None = None,
              artifacts: str | Path | None = None) -> str:
    """SHA-256 of the stage's config sections, non-default options, input keys, files, version and layout.

    Args:
        stage: the :class:`~hvtfc.pipeline.base.Stage`.
        cfg: the loaded config.
        input_keys: ``{input stage: its key}``.
        options: the options asked for.
        artifacts: the artifacts folder.
    """
    payload = {
        "stage": stage.name,
        "config": cfg.section(*stage.sections),
        "options": canonical_options(stage, cfg, options),
        "inputs": dict(sorted(input_keys.items())),
        "version": __version__,
    }
    files = stage.files(Path(artifacts or "artifacts"))
    if files:
        payload["files"] = files
    if stage.layout != 1:  # (absent for layout 1, so the keys of unchanged stages stay as they were)
        payload["layout"] = stage.layout
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def variant_filename(stage: Stage, options: dict) -> str:
    """The file of the stage's output for (canonical) ``options``: its own file for none.

    Args:
        stage: the :class:`~hvtfc.pipeline.base.Stage`.
        options: canonical options.
    """
    if not options:
        return stage.filename
    parts = []
    for k, v in options.items():
        val = "+".join(map(str, v)) if isinstance(v, list) else str(v)
        parts.append(f"{k}-{val}")
    slug = re.sub(r"[^A-Za-z0-9.+_-]+", "_", ".".join(parts)).replace("..", "._")
    if len(slug) > 60:
        slug = slug[:40] + "-" + hashlib.sha256(slug.encode()).hexdigest()[:12]
    stem, dot, ext = stage.filename.rpartition(".")
    return f"{stem}.{slug}.{ext}" if dot else f"{stage.filename}.{slug}"


@dataclass(frozen=True)
class RunResult:
    artifact: Artifact
    cached: bool
    path: Path
    note: str = ""


def expected_keys(cfg: Config, artifacts: str | Path) -> dict[str, str]:
    """Every stage's key as ``hvtfc run`` would make it now, from the config alone.

    Args:
        cfg: the loaded config.
        artifacts: the artifacts folder.
    """
    keys: dict[str, str] = {}
    for s in stages():
        keys[s.name] = stage_key(s, cfg, {i: keys[i] for i in s.inputs}, None, artifacts)
    return keys


def expected_key(name: str, cfg: Config, artifacts: Path, options: dict | None = None) -> str:
    """The key stage ``name`` would have after ``hvtfc run`` (with ``options``).

    Args:
        name: the stage name.
        cfg: the loaded config.
        artifacts: the artifacts folder.
        options: the options asked for.
    """
    stage = get_stage(name)
    keys = expected_keys(cfg, artifacts)
    return stage_key(stage, cfg, {i: keys[i] for i in stage.inputs}, options, artifacts)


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
        options: stage options (part of the key); any that differ from the
            defaults write a variant artifact instead of the stage's own file.
        progress: a callable ``progress(description, fraction)`` or None.
    """
    stage = get_stage(name)
    artifacts = Path(artifacts)
    options = canonical_options(stage, cfg, options)
    inputs = {inp: load_input(artifacts, inp) for inp in stage.inputs}
    key = stage_key(stage, cfg, {k: a.key for k, a in inputs.items()}, options, artifacts)
    path = artifacts / variant_filename(stage, options)
    note = ""
    if path.exists() or path.is_symlink():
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
    if stage.files(artifacts):
        provenance["files"] = stage.files(artifacts)
    write_artifact(path, artifact, config_file=cfg.source, provenance=provenance)
    return RunResult(read_artifact(path, stage=name), False, path, note)


def stage_file(name: str) -> str:
    """The output file name of the stage ``name``."""
    return get_stage(name).filename


def _stale_reason(stage: Stage, a: Artifact, keys: dict[str, str]) -> str:
    opts = (a.provenance or {}).get("options") or {}
    if opts:
        shown = ", ".join(f"{k}={v}" for k, v in opts.items())
        return f"built with non-default options ({shown}); 'hvtfc run' rebuilds it"
    recorded = (a.provenance or {}).get("inputs") or {}
    changed = [i for i in stage.inputs if (recorded.get(i) or {}).get("key") != keys[i]]
    if changed:
        return f"input {', '.join(changed)} changed or is stale"
    return "config, options or hvtfc version changed"


def status(cfg: Config, artifacts: str | Path) -> list[dict]:
    """One row per stage, in pipeline order: what ``hvtfc run`` would do with it.

    Each row: ``stage``, ``file``, ``state`` (``missing``, ``current``,
    ``stale`` or ``corrupt: REASON``), ``reason`` (why, for stale and
    corrupt), ``run`` (``cached``, ``build`` or ``rebuild``), ``created``,
    ``key`` (12 characters), ``expected_key`` (12) and ``config_file``.

    Args:
        cfg: the loaded config.
        artifacts: the artifacts folder.
    """
    artifacts = Path(artifacts)
    keys = expected_keys(cfg, artifacts)
    rows = []
    for s in stages():
        path = artifacts / s.filename
        row = {"stage": s.name, "file": str(path), "state": "missing", "reason": "", "run": "build",
               "created": "", "key": "", "expected_key": keys[s.name][:12], "config_file": ""}
        if path.exists() or path.is_symlink():
            try:
                a = read_artifact(path, stage=s.name)
            except ArtifactError as exc:
                reason = str(exc).removeprefix(f"{path}: ")
                row.update(state=f"corrupt: {reason}", reason=reason, run="rebuild")
            else:
                row.update(created=str(a.attrs.get("created", "")), key=a.key[:12],
                           config_file=str(a.attrs.get("config_file", "")))
                if a.key == keys[s.name]:
                    row.update(state="current", run="cached")
                else:
                    row.update(state="stale", reason=_stale_reason(s, a, keys), run="rebuild")
        rows.append(row)
    return rows


def variants(artifacts: str | Path) -> list[dict]:
    """The variant artifacts in the folder (non-default options), which no stage reads.

    Each: ``stage`` and ``file``; listed by name only (not read).

    Args:
        artifacts: the artifacts folder.
    """
    out = []
    for s in stages():
        stem, _, ext = s.filename.rpartition(".")
        for p in sorted(Path(artifacts).glob(f"{stem}.*.{ext}")):
            out.append({"stage": s.name, "file": str(p)})
    return out
