"""Shared command-line machinery: global options, console, errors, progress.

Every command reads the global options from :func:`state` and the config
through :func:`config`; user errors (:class:`hvtfc.errors.HvtfcError`) are
turned into one line on stderr and exit code 2 by :func:`hvtfc.cli.main`.
"""

from __future__ import annotations

import contextlib
import sys
from dataclasses import dataclass, field
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from hvtfc.config import Config, load_config
from hvtfc.errors import InputError


@dataclass
class State:
    config_path: Path | None = None
    artifacts: Path = Path("artifacts")
    force: bool = False
    quiet: bool = False
    debug: bool = False
    command: str = ""
    _config: Config | None = field(default=None, repr=False)


_STATE = State()
#: width of stdout when it is not a terminal: wide enough that no table is ever folded or cut (issue 15.10).
PIPE_WIDTH = 100_000
console = Console(stderr=False, highlight=False, width=None if sys.stdout.isatty() else PIPE_WIDTH)
err_console = Console(stderr=True, highlight=False)


def state() -> State:
    """The global options of this invocation (``--config``, ``--artifacts``, ``--force``, ...)."""
    return _STATE


def config() -> Config:
    """The loaded config (``--config``, else ``configs/default.toml`` here, else the packaged default)."""
    s = _STATE
    if s._config is None:
        path = s.config_path
        if path is None:
            local = Path("configs/default.toml")
            path = local if local.exists() else None
        s._config = load_config(path)
    return s._config


def info(msg: str) -> None:
    """A status line (suppressed by --quiet); goes to stderr so stdout stays parseable.

    Args:
        msg: the line, rich markup allowed.
    """
    if not _STATE.quiet:
        err_console.print(msg, soft_wrap=True)  # never folded: a path in it stays one word in a log


def warn(msg: str) -> None:
    """A warning line on stderr, printed even with --quiet (a result the user must not miss).

    Args:
        msg: the line, printed as is (no markup).
    """
    err_console.print(msg, markup=False, highlight=False, soft_wrap=True)


def json_document(obj, schema: str | None = None, units: dict[str, str] | None = None) -> dict:
    """The one ``--json`` convention (:func:`hvtfc.io.json_document`): ``{"schema": "hvtfc.COMMAND/1", "units": {...}, ...}``.

    ``schema`` defaults to the document's own ``schema`` key, else the running
    command's name (``hvtfc solve-ocp`` -> ``hvtfc.solve-ocp/1``); a list of
    rows becomes ``{"rows": [...]}``; keys are snake_case, and ``units`` maps
    each numeric key to its unit (``"1"`` for a dimensionless number) beside the values.

    Args:
        obj: the payload: a dict (its keys join the document) or a list of rows.
        schema: the schema name (``"solve-ocp"``) or a full ``"hvtfc.NAME/1"``.
        units: unit of each numeric key (``{"time_s": "s"}``).
    """
    from hvtfc.io import json_document as document

    if schema is None and isinstance(obj, dict) and "schema" in obj:
        schema = obj["schema"]  # a document that names its own schema keeps it
    return document(obj, schema or _STATE.command or "hvtfc", units)


def print_json(obj, schema: str | None = None, units: dict[str, str] | None = None) -> None:
    """Machine-readable output on stdout: one JSON object (:func:`json_document`); NaN is null.

    Args:
        obj: the payload, as for :func:`json_document`.
        schema: the schema name, as for :func:`json_document`.
        units: unit of each numeric key, as for :func:`json_document`.
    """
    from hvtfc.io import json_text

    sys.stdout.write(json_text(json_document(obj, schema, units)))


def write_json_output(path: Path, obj, schema: str | None = None, units: dict[str, str] | None = None) -> Path:
    """``--output FILE.json``: the very document ``--json`` prints (:func:`print_json`), written atomically.

    Args:
        path: the ``.json`` file.
        obj: the document's values (a dict, or a list of rows).
        schema: its schema name (default: the running command's).
        units: ``{key: unit}`` of its numeric values.
    """
    from hvtfc.io import write_json

    return write_json(path, json_document(obj, schema, units))


def parse_list(text: str | None, name: str) -> list[float] | None:
    """Comma-separated numbers, e.g. ``--alpha 0,0.05,0.1``.

    Args:
        text: the option's value (None: not given, returns None).
        name: the option's name without ``--``, for the error message.
    """
    if text is None:
        return None
    try:
        vals = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise InputError(f"--{name} must be comma-separated numbers, got {text!r}") from None
    if not vals:
        raise InputError(f"--{name} is empty")
    return vals


def unit_header(name: str, units: dict[str, str]) -> str:
    """A table header with its unit, the one convention of every table: ``lift [lbf/ft]``, ``mach [-]``.

    A name that ends in its unit (``altitude_ft``) drops that suffix for the
    bracket (``altitude [ft]``); a name without a unit in ``units`` is left alone.

    Args:
        name: the column name.
        units: unit of each column (``"1"`` for a dimensionless one).
    """
    unit = units.get(name)
    if unit is None:
        return name
    return f"{name.removesuffix('_' + unit)} [{'-' if unit == '1' else unit}]"


def table(title: str, columns: list[str], rows: list[list], fmt: str = "{:.5g}") -> Table:
    """A rich table of ``rows``, every column right-aligned and folded (never cut) when too wide.

    Args:
        title: the table's title.
        columns: the column headers (with their units, :func:`unit_header`).
        rows: one list of cells per row; floats are formatted with ``fmt``, None is a dash.
        fmt: the format of a float cell.
    """
    from rich.markup import escape

    # numbers are never cut ('0.2…'): a column too wide for the terminal folds its cells onto more lines
    t = Table(title=escape(title), show_lines=False)
    for c in columns:
        t.add_column(escape(c), justify="right", overflow="fold")
    for r in rows:
        t.add_row(*[escape(fmt.format(v)) if isinstance(v, float) else ("—" if v is None else escape(str(v)))
                    for v in r])
    return t


def show_table(title: str, columns: list[str], rows: list[list], fmt: str = "{:.5g}", keys: int = 1,
               out: Console | None = None) -> None:
    """Print a table that fits the terminal: whole when it does, else in parts of whole columns.

    Each part repeats the first ``keys`` columns (what identifies a row) and
    says ``(part k of n)``; numbers are never cut. Piped output is never split
    (its width is :data:`PIPE_WIDTH`).

    Args:
        title: the table's title.
        columns: the column headers.
        rows: one list of cells per row.
        fmt: the format of a float cell.
        keys: how many leading columns identify a row (repeated in every part).
        out: the console to print on (default: stdout's).
    """
    from rich.measure import Measurement

    out = out or console

    def width(cols: list[int]) -> int:
        t = table(title, [columns[i] for i in cols], [[r[i] for i in cols] for r in rows], fmt)
        return Measurement.get(out, out.options.update_width(PIPE_WIDTH), t).maximum  # its natural width

    every = list(range(len(columns)))
    if width(every) <= out.width or len(columns) <= keys + 1:
        out.print(table(title, columns, rows, fmt))
        return
    head, parts, cur = every[:keys], [], []
    for j in every[keys:]:
        if cur and width(head + cur + [j]) > out.width:
            parts.append(cur)
            cur = []
        cur.append(j)
    parts.append(cur)
    for k, part in enumerate(parts, 1):
        cols = head + part
        out.print(table(f"{title} (part {k} of {len(parts)})", [columns[i] for i in cols],
                        [[r[i] for i in cols] for r in rows], fmt))


@contextlib.contextmanager
def progress_bar(description: str, total: float = 1.0):
    """A rich progress bar; yields ``update(desc, fraction)``.

    The description names the phase (``solve 2 of 6: OCP 2 (tfc) re-solve 1,
    iteration 14``); beside it the bar and the elapsed time, no percentage
    (a stage's fraction is its finished parts, not a promise of time left).

    Silent with --quiet, and when stderr is not a terminal: there a bar is
    printed once at the end, so a failing stage would leave a half-done bar
    above its one-line error (the status line after a stage says what it did).

    Args:
        description: the bar's first label.
        total: the bar's length (``update``'s fraction is of this).
    """
    if _STATE.quiet or not err_console.is_terminal:
        yield lambda *a, **k: None
        return
    with Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), TimeElapsedColumn(),
        console=err_console, transient=False,
    ) as prog:
        task = prog.add_task(description, total=total)

        def update(desc: str | None = None, fraction: float | None = None):
            kw = {}
            if desc:
                kw["description"] = desc
            if fraction is not None:
                kw["completed"] = fraction * total
            prog.update(task, **kw)

        yield update
        prog.update(task, completed=total)


def run_stage_cli(name: str, options: dict | None = None):
    """Run one pipeline stage with a progress bar; prints whether it was cached or built.

    Args:
        name: the stage's name (``"solve-ocp"``).
        options: the stage's command-line options (part of its cache key).
    """
    import time

    from hvtfc.pipeline.stage import run_stage

    s = state()
    cfg = config()
    t0 = time.perf_counter()
    with progress_bar(name) as update:
        result = run_stage(name, cfg, s.artifacts, force=s.force, options=options, progress=update)
    dt = time.perf_counter() - t0
    if result.cached:
        info(f"{name}: cached ({result.path}, key {result.artifact.key[:12]})")
    else:
        why = f"; {result.note}" if result.note else ""
        info(f"{name}: built {result.path} in {dt:.2f} s{why}")
    return result


#: help of the executor options of the batch commands (simulate, build-mesh)
WORKERS_HELP = ("run the batch on an embedded Dask LocalCluster with this many worker processes, ≥ 1 "
                "(sets executor.workers; the results are the same to the bit) [default: in this process, "
                "or one worker per core when the batch is large].")
SCHEDULER_HELP = ("the tcp://HOST:PORT address of an existing Dask scheduler to run the batch on (sets executor.scheduler; "
                  "an unreachable one is an error within seconds).")


def use_executor(workers: int | None, scheduler: str | None) -> None:
    """Point the config's ``[executor]`` at ``--workers`` / ``--scheduler`` (not part of any stage key).

    Args:
        workers: worker processes of the embedded cluster (>= 1), or None.
        scheduler: ``tcp://HOST:PORT`` of an existing Dask scheduler, or None; checked here, so an
            unreachable one is one line within :data:`hvtfc._executor.CONNECT_TIMEOUT_S`.
    """
    import dataclasses

    if workers is None and not scheduler:
        return
    if workers is not None and workers < 1:
        raise InputError(f"--workers {workers} is invalid; expected an integer >= 1")
    if scheduler:
        from hvtfc._executor import probe

        probe(scheduler)
    cfg = config()
    e = cfg.executor
    e = dataclasses.replace(e, workers=e.workers if workers is None else int(workers),
                            scheduler=scheduler or e.scheduler)
    _STATE._config = dataclasses.replace(cfg, executor=e)
