"""The ``report`` stage: every reproduced table and figure as ``report/index.html`` and ``index.md``.

It reads the artifacts of ``compare``, ``simulate``, ``solve-ocp`` and
``carleman`` (its inputs in :mod:`hvtfc.pipeline.stages`), so it re-renders
whenever one of their keys changes. Tables 2.2 and 2.3 and Figures 2.6–2.9 (and 3.5) come from the
config; all config sections are part of the key because the report prints them.

Its key covers the SHA-256 of ``<artifacts>/bench.json`` (whoever runs it:
make, ``hvtfc run`` or ``hvtfc report``), so new benchmark results re-render the page.

The report never reads artifacts: this stage loads them (:func:`report_inputs`)
and hands the data to :func:`hvtfc.report.build.build_report`, which draws
every figure and writes both pages. :func:`render` does the same for the
artifacts found in a folder (``hvtfc report --partial``).

The artifact itself is small: ``meta`` lists the tables and figures rendered
(with row counts and file sizes), what was not run and why, and the paths of
the two pages relative to the artifacts folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from hvtfc.config import Config
from hvtfc.errors import HvtfcError
from hvtfc.pipeline.base import FILES, StageOutput, load_input
from hvtfc.report.inputs import SOURCES, ReportInputs, StageRecord

#: every config section: the report prints the whole config
SECTIONS = tuple(f.name for f in dataclasses.fields(Config) if f.name != "source")


def bench_digest(artifacts: str | Path) -> str | None:
    """SHA-256 of ``<artifacts>/bench.json`` (None when absent), for the stage options.

    Args:
        artifacts: the artifacts folder.
    """
    path = Path(artifacts) / "bench.json"
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def load_inputs(artifacts: str | Path) -> tuple[dict, dict]:
    """The report's input artifacts from a folder: ({stage: Artifact}, {stage: why missing}).

    Args:
        artifacts: the artifacts folder.
    """
    found, missing = {}, {}
    for name in SOURCES:
        try:
            found[name] = load_input(Path(artifacts), name)
        except HvtfcError as exc:  # unknown stage or missing/corrupt artifact: say why
            missing[name] = str(exc)
    return found, missing


def load_bench(artifacts: str | Path) -> tuple[list[dict] | None, str]:
    """Rows of ``<artifacts>/bench.json`` or None, with a note: why not, or the rows' provenance.

    bench.json is ``{"provenance": {...}, "rows": [...]}`` (an older file is the bare list of rows).

    Args:
        artifacts: the artifacts folder.
    """
    path = Path(artifacts) / "bench.json"
    if not path.exists():
        return None, (f"no benchmark results: {path} does not exist; run `make bench` "
                      f"(or `python -m benchmarks --artifacts {Path(artifacts)}`) and re-render")
    try:
        doc = json.loads(path.read_text())
        rows, prov = (doc.get("rows"), doc.get("provenance")) if isinstance(doc, dict) else (doc, None)
        if not isinstance(rows, list) or not all(isinstance(r, dict) and "name" in r for r in rows):
            raise ValueError("expected a list of rows with a 'name'")
    except (OSError, ValueError) as exc:
        return None, f"benchmark results {path} are unreadable ({exc}); re-run `make bench`"
    return rows, bench_provenance_note(prov)


def bench_provenance_note(prov) -> str:
    """One line naming the commit, date, machine and config the benchmark rows were measured with.

    Args:
        prov: ``bench.json``'s ``provenance`` object (anything else: unknown provenance).
    """
    if not isinstance(prov, dict):
        return "Measured with no recorded provenance (an older bench.json): commit, date and machine unknown."
    m = prov.get("machine") or {}
    cfg = prov.get("config") or {}
    commit = str(prov.get("commit") or "unknown")[:12] + (" (uncommitted changes)" if prov.get("dirty") else "")
    return (f"Measured at commit {commit} on {prov.get('date', 'an unknown date')}, machine "
            f"{m.get('node', '?')} ({m.get('platform', '?')}, {m.get('cpus', '?')} CPUs), config "
            f"{cfg.get('path', '?')} (sha256 {str(cfg.get('sha256', '?'))[:12]}).")


def light_attrs(path: Path) -> dict:
    """Root attributes and provenance of an artifact without reading its datasets ({} if damaged).

    Args:
        path: the artifact file.
    """
    from hvtfc.errors import ArtifactError
    from hvtfc.pipeline.store import read_header

    try:  # through the store: its digest is checked before h5py parses anything
        attrs, prov = read_header(path)
    except ArtifactError:
        return {}
    attrs["provenance"] = prov
    return attrs


def stage_records(artifacts: Path, inputs: dict) -> list[StageRecord]:
    """Every stage but the report, in pipeline order: read as input, found upstream, or missing.

    Args:
        artifacts: the artifacts folder.
        inputs: ``{stage: artifact}`` already read.
    """
    out = []
    for name, filename in FILES.items():
        if name == "report":
            continue
        path = artifacts / filename
        if name in inputs:
            a = inputs[name]
            out.append(StageRecord(name, filename, "input", dict(a.attrs), a.provenance))
        elif path.exists():
            attrs = light_attrs(path)
            prov = attrs.pop("provenance", {})
            out.append(StageRecord(name, filename, "upstream", attrs, prov))
        else:
            out.append(StageRecord(name, filename, "missing"))
    return out


def report_inputs(artifacts: str | Path, inputs: dict | None = None, missing: dict | None = None) -> ReportInputs:
    """Everything the report shows from an artifacts folder.

    ``inputs`` ({stage: Artifact}) None reads whichever of the report's stages are
    on disk; ``missing`` ({stage: reason}) says why others are not given.

    Args:
        artifacts: the artifacts folder.
        inputs: ``{stage: artifact}`` already read (the rest is loaded).
        missing: ``{stage: why}`` of the inputs that are missing.
    """
    from hvtfc.pipeline.stages_simulate import load_results
    from hvtfc.pipeline.store import git_commit, package_versions

    art = Path(artifacts)
    if inputs is None:
        inputs, found_missing = load_inputs(art)
        missing = {**found_missing, **(missing or {})}
    inputs = dict(inputs)
    bench, note = load_bench(art)
    sim = inputs.get("simulate")
    return ReportInputs(
        artifacts=art, inputs=inputs, missing=dict(missing or {}),
        trajectories=load_results(sim) if sim is not None else None,
        bench=bench, bench_note=note, stages=stage_records(art, inputs),
        versions=package_versions(), git_commit=git_commit(),
    )


def render(cfg, artifacts: str | Path, inputs: dict | None = None, missing: dict | None = None,
           progress=None) -> dict:
    """Load what the report shows (see :func:`report_inputs`) and render both pages; returns their summary.

    Args:
        cfg: the loaded config.
        artifacts: the artifacts folder.
        inputs: ``{stage: artifact}`` already read.
        missing: ``{stage: why}`` of the inputs that are missing.
        progress: optional ``progress(description, fraction)`` callback.
    """
    from hvtfc.report.build import build_report

    return build_report(cfg, report_inputs(artifacts, inputs, missing), progress=progress)


def make_report(cfg, inputs, options, progress, artifacts=None) -> StageOutput:
    """Stage ``report``: ``report/index.html`` and ``index.md`` from every upstream artifact.

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    art = Path(artifacts or "artifacts")
    meta = render(cfg, art, inputs=dict(inputs), missing={}, progress=progress)
    data = {"figure_bytes": np.array([f["bytes"] for f in meta["figures"]], dtype=np.int64),
            "table_rows": np.array([t["rows"] for t in meta["tables"]], dtype=np.int64)}
    units = {"figure_bytes": "byte", "table_rows": "1"}
    return StageOutput(data, units, meta)
