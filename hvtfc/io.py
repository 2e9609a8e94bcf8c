"""Reading condition files and writing result tables (CSV, HDF5, JSON).

Tables are lists of flat dicts (one per row). Output files are written
atomically (temporary file in the same folder, then ``os.replace``), and the
format follows the file's extension. One unit convention for all of them
(:func:`write_table`): every column has a unit; a CSV header cell is
``NAME [UNIT]`` with the unit as the JSON ``units`` object gives it (``"1"``
when dimensionless), an HDF5 column carries a ``units`` attribute, and a JSON
file is one :func:`json_document` (``{"schema": ..., "units": {...}, ...}``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

from hvtfc.errors import InputError

TABLE_EXTENSIONS = (".csv", ".h5", ".hdf5", ".json")

#: When this process loaded this module: temporary files last modified before it
#: cannot belong to a write of this process.
_LOADED = time.time()


def _umask_mode() -> int:
    """0o666 less the process umask: the mode a plain open() would give a new file."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def remove_stale_temporaries(path: str | Path) -> list[Path]:
    """Delete the temporary files left by killed writes of ``path`` (artifact, figure, page).

    Only files named like this file's temporaries (``.<name>.*.tmp`` beside it)
    and last modified before this process loaded this module are removed; one
    modified since (a write in progress, here or in another process) is never
    touched. Returns the files removed.
    """
    path = Path(path)
    prefix = f".{path.name}."
    removed = []
    try:
        entries = list(path.parent.iterdir())
    except OSError:
        return removed
    for tmp in entries:
        if not (tmp.name.startswith(prefix) and tmp.name.endswith(".tmp")):
            continue
        try:
            if tmp.stat().st_mtime < _LOADED:
                tmp.unlink()
                removed.append(tmp)
        except FileNotFoundError:  # removed meanwhile by another process
            pass
    return removed


def atomic_write(path: str | Path, write, mode: str = "w") -> Path:
    """Call ``write(file_object_or_path)`` on a temporary file, then move it to ``path``.

    Temporary files of earlier killed writes of ``path`` are removed first
    (:func:`remove_stale_temporaries`).

    Raises:
        OSError: the write failed (full disk, file size limit, ...): the
            temporary file is removed and the error names ``path`` (never the
            temporary file) in one line, "No space left on device while writing".

    Args:
        path: the file to write.
        write: ``write(file object)`` (or ``write(path)`` with ``mode="path"``).
        mode: the temporary file's open mode (``"w"``, ``"wb"``), or ``"path"``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        if mode == "path":
            os.close(fd)
            write(tmp)
        else:
            with os.fdopen(fd, mode, newline="" if "b" not in mode else None) as fh:
                write(fh)
        os.chmod(tmp, _umask_mode())  # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            reason = " ".join((exc.strerror or str(exc)).split())
            raise OSError(exc.errno, f"{reason} while writing", str(path)) from None
        raise
    return path


def _clean(v):
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return None if math.isnan(v) else v
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


#: version of every JSON document's layout (``"schema": "hvtfc.NAME/1"``); bump on a breaking change.
JSON_SCHEMA_VERSION = 1


def json_document(body, schema: str, units: dict[str, str] | None = None) -> dict:
    """The one JSON convention of hvtfc (``--json`` and every ``.json`` file it writes).

    A single object ``{"schema": "hvtfc.NAME/1", "units": {...}, ...}``: a
    dict ``body`` gives the keys after ``schema`` and ``units`` (its own
    ``schema`` is replaced), a list of rows becomes ``{"rows": [...]}``;
    ``units`` maps each numeric key to its unit (``"1"`` for a dimensionless
    number) beside the values.

    Args:
        body: the values (a dict, or a list of row dicts).
        schema: ``NAME`` (made ``hvtfc.NAME/1``) or a full ``hvtfc.NAME/V``.
        units: ``{key: unit}``.
    """
    doc = {"schema": f"hvtfc.{schema}/{JSON_SCHEMA_VERSION}" if "/" not in schema else schema}
    if units:
        doc["units"] = dict(units)
    if isinstance(body, dict):
        doc.update({k: v for k, v in body.items() if k != "schema"})
    else:
        doc["rows"] = body
    return doc


def _plain(o):
    """numpy scalars and arrays as plain Python (for json.dumps)."""
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def _finite_or_null(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _finite_or_null(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite_or_null(v) for v in o]
    return o


def json_text(doc: dict) -> str:
    """The text of a JSON document as hvtfc prints and writes it: indented, NaN and inf as null, one newline.

    Args:
        doc: the document (numpy values allowed).
    """
    plain = json.loads(json.dumps(doc, default=_plain))  # numpy to plain
    return json.dumps(_finite_or_null(plain), indent=2, allow_nan=False) + "\n"


def write_json(path: str | Path, doc: dict) -> Path:
    """Write the JSON document ``doc`` (:func:`json_document`) atomically as :func:`json_text`.

    Args:
        path: the ``.json`` file.
        doc: the document.
    """
    text = json_text(doc)
    return atomic_write(path, lambda fh: fh.write(text))


def check_table_path(path: str | Path) -> str:
    """The lower-case extension of a table output file; InputError unless .csv, .h5, .hdf5 or .json.

    Args:
        path: the output file.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in TABLE_EXTENSIONS:
        raise InputError(
            f"output file {path} has extension {ext or '(none)'!r}; allowed: {', '.join(TABLE_EXTENSIONS)}"
        )
    return ext


def unit_label(column: str, unit: str | None) -> str:
    """A CSV header cell that carries its unit: ``"z [ft]"`` (just the name without a unit).

    Args:
        column: the column name.
        unit: its unit (None or empty: none).
    """
    return f"{column} [{unit}]" if unit else column


def split_unit(header: str) -> tuple[str, str | None]:
    """(column name, unit or None) of a header cell written by :func:`unit_label` (``"z [ft]"`` -> ``("z", "ft")``).

    Args:
        header: the header cell.
    """
    header = header.strip()
    if header.endswith("]") and " [" in header:
        i = header.rindex(" [")
        return header[:i].strip(), header[i + 2:-1].strip()
    return header, None


def strip_unit(header: str) -> str:
    """The column name of a header cell written by :func:`unit_label` (``"z [ft]"`` -> ``"z"``).

    Args:
        header: the header cell.
    """
    return split_unit(header)[0]


#: the schema of a table written by :func:`write_table` without one (``hvtfc.table/1``)
TABLE_SCHEMA = "table"


def write_table(rows: list[dict], path: str | Path, units: dict[str, str],
                schema: str = TABLE_SCHEMA) -> Path:
    """Write rows to CSV, HDF5 (one dataset per column, with units) or JSON by extension.

    The one convention of every table hvtfc writes: every column has a unit
    (``"1"`` when dimensionless); a CSV header names each column with its
    unit, ``z [ft]`` (:func:`unit_label`, read back by :func:`read_columns` as
    ``z``), and a missing value is ``nan``; an HDF5 dataset carries it in its
    ``units`` attribute; a JSON file is one :func:`json_document`
    (``{"schema": ..., "units": {...}, "rows": [...]}``).

    Raises:
        ValueError: a column without a unit in ``units``.

    Args:
        rows: the table, ``{column: value}`` per row.
        path: the output file.
        units: ``{column: unit}``, one for every column.
        schema: the JSON document's schema name (``hvtfc.<schema>/1``).
    """
    path = Path(path)
    ext = check_table_path(path)
    columns = list(rows[0]) if rows else []
    missing = [c for c in columns if not units.get(c)]
    if missing:
        raise ValueError(f"write_table: columns without a unit: {', '.join(missing)}")
    if ext == ".csv":
        def w(fh):
            writer = csv.writer(fh)
            writer.writerow([unit_label(c, units[c]) for c in columns])
            for r in rows:
                writer.writerow(["nan" if _clean(r[c]) is None else _clean(r[c]) for c in columns])
        return atomic_write(path, w)
    if ext == ".json":
        return write_json(path, json_document(rows, schema, {c: units[c] for c in columns}))

    # built in memory, written with plain file I/O: a full disk is then an OSError, not an HDF5 crash
    buffer = io.BytesIO()
    with h5py.File(buffer, "w") as f:
        for c in columns:
            vals = [r[c] for r in rows]
            arr = np.array([np.nan if v is None else v for v in vals], dtype=float)
            ds = f.create_dataset(c, data=arr)
            ds.attrs["units"] = units[c]
    return atomic_write(path, lambda fh: fh.write(buffer.getvalue()), mode="wb")


def _resolve(f: h5py.File, name: str, path: Path):
    """The object behind member ``name``; a soft or external link that does not resolve is an InputError."""
    link = f.get(name, getlink=True)
    if isinstance(link, (h5py.SoftLink, h5py.ExternalLink)):
        target = link.path if isinstance(link, h5py.SoftLink) else f"{link.filename}:{link.path}"
        kind = "a soft" if isinstance(link, h5py.SoftLink) else "an external"
        try:
            obj = f.get(name)
        except (KeyError, OSError, ValueError):
            obj = None
        if obj is None:
            raise InputError(
                f"input file {path} column '{name}' is {kind} link to {target!r} that does not resolve"
            )
        return obj
    return f[name]


def _read_hdf5(path: Path) -> tuple[dict, dict]:
    """(columns, units) of an HDF5 table (:func:`read_columns_with_units`)."""
    try:
        with h5py.File(path, "r") as f:
            cols, units = {}, {}
            for k in f:
                ds = _resolve(f, k, path)
                if not isinstance(ds, h5py.Dataset):
                    continue
                if ds.dtype.kind not in "iuf":  # strings, complex, compound: not a number column
                    what = "text" if ds.dtype.kind in "SUO" else f"{ds.dtype}"
                    raise InputError(
                        f"input file {path} column '{k}' holds {what} values, not real numbers"
                    )
                if ds.ndim > 1:
                    raise InputError(
                        f"input file {path} column '{k}' has shape {ds.shape}; columns must be 1-D"
                    )
                cols[k] = np.asarray(ds[()], dtype=float).ravel()
                unit = ds.attrs.get("units")
                units[k] = (unit.decode("utf-8", "replace") if isinstance(unit, bytes)
                            else str(unit)) if unit is not None and len(str(unit)) else None
    except InputError:
        raise
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(f"input file {path} is not a readable HDF5 table ({exc})") from None
    lengths = {k: len(v) for k, v in cols.items()}
    if len(set(lengths.values())) > 1:
        raise InputError(
            f"input file {path} has columns of different lengths: "
            + ", ".join(f"{k} {n}" for k, n in lengths.items())
        )
    return cols, units


def _read_csv(path: Path) -> tuple[dict, dict]:
    """(columns, units) of a CSV table (:func:`read_columns_with_units`)."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(f"input file {path} is not UTF-8 text (byte {exc.start})") from None
    with io.StringIO(text, newline="") as fh:
        reader = csv.reader(fh)
        try:
            cells = [split_unit(h) for h in next(reader)]  # "z [ft]" is column z in ft
        except StopIteration:
            raise InputError(f"input file {path} is empty") from None
        header = [name for name, _ in cells]
        units = dict(cells)
        repeated = sorted({h for h in header if header.count(h) > 1})
        if repeated:
            raise InputError(
                f"input file {path} header names column(s) {', '.join(map(repr, repeated))} "
                "more than once"
            )
        data = {h: [] for h in header}
        for lineno, row in enumerate(reader, start=2):
            if not any(c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise InputError(
                    f"input file {path} line {lineno} has {len(row)} fields, header has {len(header)}"
                )
            for h, c in zip(header, row):
                try:
                    data[h].append(float(c))
                except ValueError:
                    raise InputError(
                        f"input file {path} line {lineno} column '{h}': {c!r} is not a number"
                    ) from None
    cols = {h: np.array(v, dtype=float) for h, v in data.items()}
    return cols, units


def read_columns(path: str | Path) -> dict[str, np.ndarray]:
    """Numeric columns of the CSV file ``path`` (header row; a unit in brackets, ``z [ft]``, is dropped) or an HDF5 file (1-D datasets).

    The units are :func:`read_columns_with_units`'s.

    Raises:
        InputError: as :func:`read_columns_with_units`.

    Args:
        path: the CSV or HDF5 file.
    """
    return read_columns_with_units(path)[0]


def read_columns_with_units(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, str | None]]:
    """(columns, units) of a CSV or HDF5 table: :func:`read_columns`'s columns and each one's unit.

    A unit is the CSV header's bracket (``z [ft]``) or the HDF5 dataset's
    ``units`` attribute; None where the file gives none.

    Args:
        path: the CSV or HDF5 file.

    Raises:
        InputError: missing, empty or unreadable file, a non-numeric value or
            column (naming the column and row), a repeated column name, or
            HDF5 columns that are not 1-D or not all of one length, or a soft or
            external link that does not resolve.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"input file {path} does not exist")
    ext = path.suffix.lower()
    if ext in (".h5", ".hdf5"):
        cols, units = _read_hdf5(path)
    elif ext == ".csv":
        cols, units = _read_csv(path)
    else:
        raise InputError(f"input file {path} must be .csv, .h5 or .hdf5, not {ext or '(none)'!r}")
    if not cols or all(len(v) == 0 for v in cols.values()):
        raise InputError(f"input file {path} has no rows")
    return cols, {k: units.get(k) for k in cols}
