"""Assemble the report: every section from the data, both pages written, what they contain returned.

:func:`build_report` takes the config and the :class:`~hvtfc.report.inputs.ReportInputs`
the pipeline's ``report`` stage loaded (any stage may be missing: its
sections then say "not run"), draws every figure into ``<artifacts>/figures``,
and writes ``<artifacts>/report/index.html`` and its twin ``index.md``. Both
come from one document model, so they always hold the same content.

The page is self-contained: inline CSS, no scripts, no network. Figures are
copied into ``report/figures/`` (a snapshot matching the page) and referenced
by relative path, so the folder opens from disk in any browser and can be
moved as a whole. Every file is written atomically; the HTML last.
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

from hvtfc.io import atomic_write
from hvtfc.report.catalogue import FigureSet
from hvtfc.report.document import Figure, NotRun, Section, Table, walk
from hvtfc.report.figures import extra_formats
from hvtfc.report.inputs import SOURCES, ReportInputs
from hvtfc.report.render_html import render_html
from hvtfc.report.render_markdown import render_markdown
from hvtfc.report.sections.aero import section_aero
from hvtfc.report.sections.benchmarks import section_bench
from hvtfc.report.sections.carleman import section_carleman
from hvtfc.report.sections.closed_loop import section_closed_loop
from hvtfc.report.sections.ocp import section_ocp
from hvtfc.report.sections.provenance import section_provenance
from hvtfc.report.sections.surrogates import section_surrogates
from hvtfc.report.sections.trajectories import section_trajectories
from hvtfc.report.sections.verification import section_verification

REPORT_DIR = "report"
TITLE = "hvtfc: reproduction of the thesis's tables and figures"


def _missing(data: ReportInputs) -> dict:
    """Why each source stage without data is missing (a default reason when none was given)."""
    missing = dict(data.missing)
    for name in SOURCES:
        if name not in data.inputs and name not in missing:
            missing[name] = f"stage `{name}` has no artifact; run `hvtfc {name}` (or `hvtfc run`)"
    return missing


def build_sections(cfg, data: ReportInputs, missing: dict, figs: FigureSet, progress,
                   t0: float) -> tuple[list[Section], dict]:
    """Every section of the page in order (drawing their figures into ``figs``), and the timings [s].

    Args:
        cfg: the loaded config.
        data: the :class:`~hvtfc.report.inputs.ReportInputs`.
        missing: ``{stage: why}`` of the inputs that are missing.
        figs: the :class:`~hvtfc.report.catalogue.FigureSet` of the page.
        progress: ``progress(description, fraction)`` callback.
        t0: start time [s] (``time.perf_counter()``) for the timings.
    """
    comp, sim, ocp, car, closed = (data.inputs.get(k) for k in SOURCES)
    progress("Tables 2.2, 2.3 and Figures 2.6–2.9", 0.05)
    t1 = time.perf_counter()
    aero = section_aero(cfg, figs)
    aero.items.append(section_verification(sim, data.trajectories, figs, missing, cfg.simulation.feedback_gain))
    timings = {"Tables 2.2, 2.3 and Figures 2.6–2.9": time.perf_counter() - t1}
    progress("surrogates, trajectories, OCPs", 0.5)
    sur = section_surrogates(comp, cfg, figs, missing)
    sur.items.append(section_trajectories(sim, data.trajectories, figs, missing))
    sections = [aero, sur, section_ocp(ocp, cfg, figs, missing), section_carleman(car, figs, missing),
                section_closed_loop(closed, cfg, figs, missing),
                section_bench(data.bench, data.bench_note, figs)]
    extra = figs.leftovers()
    if extra:
        sections.append(Section("other-figures", "Other figures", figs.many(extra)))
    progress("writing", 0.8)
    timings["everything before writing"] = time.perf_counter() - t0
    sections.append(section_provenance(cfg, data, missing, timings))
    return sections, timings


def _lead(cfg, data: ReportInputs, missing: dict) -> str:
    ran = [k for k in SOURCES if k in data.inputs]
    return (f"Config `{cfg.source}`, artifacts `{data.artifacts}`; stages read: "
            f"{', '.join(f'`{k}`' for k in ran) or 'none'}"
            + (f"; not run: {', '.join(f'`{k}`' for k in missing)}" if missing else "")
            + ". Each table puts our values beside the thesis's with their difference; each figure is "
            "regenerated from the artifacts.")


def _readable(path: Path) -> None:
    """Temporary files are created private (0600); the pages are for reading: 0644."""
    try:
        os.chmod(path, 0o644)
    except OSError:
        pass


def write_pages(out_dir: Path, figs: FigureSet, figures: list[Figure], md: str, page: str) -> None:
    """The page's figures (a snapshot: others removed), ``index.md``, then ``index.html``, atomically.

    Args:
        out_dir: the report folder.
        figs: the :class:`~hvtfc.report.catalogue.FigureSet` of the page.
        figures: the figures the page shows.
        md: the Markdown page.
        page: the HTML page.
    """
    fig_dir = out_dir / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    keep = set()
    for f in figures:
        for name in (f.file, *(str(Path(f.file).with_suffix(f".{e}")) for e in extra_formats())):
            src = figs.folder / name
            if name != f.file and not src.exists():
                continue
            _readable(atomic_write(fig_dir / name, lambda tmp, s=src: shutil.copyfile(s, tmp), mode="path"))
            keep.add(name)
    for old in (*fig_dir.glob("*.png"), *fig_dir.glob("*.svg"), *fig_dir.glob("*.pdf")):
        if old.name not in keep:
            old.unlink()
    _readable(atomic_write(out_dir / "index.md", lambda fh: fh.write(md)))
    _readable(atomic_write(out_dir / "index.html", lambda fh: fh.write(page)))


def build_report(cfg, data: ReportInputs, make_figures: bool = True, progress=None) -> dict:
    """Render ``<artifacts>/report/index.html`` and ``index.md`` and return what they contain.

    Args:
        cfg: the config (Tables 2.2, 2.3 and Figures 2.6–2.9 are computed from it).
        data: what the pipeline loaded (:class:`~hvtfc.report.inputs.ReportInputs`).
        make_figures: draw every figure into ``<artifacts>/figures`` (else use the files there).
        progress: optional ``progress(description, fraction)`` callback.

    Returns a dict: ``html``, ``markdown`` (paths relative to ``artifacts``), ``tables`` and
    ``figures`` (lists of {id, number, title/file, rows/bytes}), ``not_run``, ``stages``
    ({stage: key}), ``benchmarks``, ``timings`` and ``seconds``.
    """
    progress = progress or (lambda *a, **k: None)
    t0 = time.perf_counter()
    missing = _missing(data)
    figs = FigureSet(Path(data.artifacts) / "figures", drawing=make_figures)
    sections, timings = build_sections(cfg, data, missing, figs, progress, t0)
    items = list(walk(sections))
    tables = [it for it in items if isinstance(it, Table)]
    figures = [it for it in items if isinstance(it, Figure)]
    lead = _lead(cfg, data, missing)
    out_dir = Path(data.artifacts) / REPORT_DIR
    write_pages(out_dir, figs, figures, render_markdown(TITLE, lead, sections), render_html(TITLE, lead, sections))
    progress("done", 1.0)
    ran = [k for k in SOURCES if k in data.inputs]
    return {
        "html": f"{REPORT_DIR}/index.html",
        "markdown": f"{REPORT_DIR}/index.md",
        "tables": [{"id": t.id, "number": t.number, "title": t.title, "rows": len(t.rows)} for t in tables],
        "figures": [{"id": f.id, "number": f.number, "file": f"{REPORT_DIR}/figures/{f.file}",
                     "bytes": (out_dir / "figures" / f.file).stat().st_size,
                     **{e: f"{REPORT_DIR}/figures/{Path(f.file).with_suffix('.' + e)}" for e in extra_formats()}}
                    for f in figures],
        "not_run": [{"what": it.what, "reason": it.reason} for it in items if isinstance(it, NotRun)],
        "stages": {k: data.inputs[k].key for k in ran},
        "benchmarks": data.bench is not None,
        "timings": timings,
        "seconds": time.perf_counter() - t0,
    }
