"""The ``report`` stage: every reproduced table and figure as ``report/index.html`` and ``index.md``.

It reads the artifacts of ``compare``, ``simulate``, ``solve-ocp`` and
``carleman`` (those registered when this module is imported: it is imported
last, after every other stage module), so it re-renders whenever one of their
keys changes. Tables 2.2 and 2.3 and Figures 2.6–2.9 come from the config;
all config sections are part of the key because the report prints them.

Option ``bench`` (set by ``hvtfc report``): the SHA-256 of
``<artifacts>/bench.json``, so new benchmark results re-render the page.

The artifact itself is small: ``meta`` lists the tables and figures rendered
(with row counts and file sizes), what was not run and why, and the paths of
the two pages relative to the artifacts folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np

from hvtfc.config import Config
from hvtfc.pipeline import stages as _stages  # noqa: F401  (every other stage registers first)
from hvtfc.pipeline.stage import REGISTRY, Stage, StageOutput, register

#: every stage the report reads, if registered (stages.py imports this module last)
WANTED = ("compare", "simulate", "solve-ocp", "carleman")
INPUTS = tuple(n for n in WANTED if n in REGISTRY)

#: every config section: the report prints the whole config
SECTIONS = tuple(f.name for f in dataclasses.fields(Config) if f.name != "source")


def bench_digest(artifacts: str | Path) -> str | None:
    """SHA-256 of ``<artifacts>/bench.json`` (None when absent), for the stage options."""
    path = Path(artifacts) / "bench.json"
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def make_report(cfg, inputs, options, progress, artifacts=None) -> StageOutput:
    from hvtfc.report.html import build_report

    art = Path(artifacts or "artifacts")
    missing = {n: f"stage `{n}` is not part of this installation" for n in WANTED if n not in REGISTRY}
    meta = build_report(cfg, art, inputs=dict(inputs), missing=missing, progress=progress)
    data = {"figure_bytes": np.array([f["bytes"] for f in meta["figures"]], dtype=np.int64),
            "table_rows": np.array([t["rows"] for t in meta["tables"]], dtype=np.int64)}
    units = {"figure_bytes": "byte", "table_rows": "1"}
    return StageOutput(data, units, meta)


REPORT = register(Stage(
    "report", "report.h5", SECTIONS, INPUTS, make_report,
    "report/index.html and index.md: every table and figure beside the thesis's",
))
