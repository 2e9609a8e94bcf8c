"""The artifact store: every pipeline HDF5 file is written and read here.

An artifact is one HDF5 file holding named datasets (paths with ``/`` make
groups), each with a ``units`` attribute, plus root attributes:

- ``hvtfc_artifact`` (format marker), ``stage``, ``stage_key``, ``created``
  (ISO 8601, UTC), ``hvtfc_version``, ``config_file``;
- ``meta``: JSON of small stage-specific values (tables, scalars);
- ``checksum``: SHA-256 over every dataset's name, dtype, shape, bytes and
  units, the root attributes above, ``meta`` and the provenance, so
  truncation or tampering anywhere is detected on read.

A ``provenance`` group carries the config section, the input artifacts' keys,
package versions and the git commit when there is one.

Writes go to a temporary file in the destination folder, are flushed and
fsynced, then moved over the destination with ``os.replace``: a process
killed mid-write leaves the previous artifact untouched. Its temporary file
(``.<name>.<random>.tmp``, never read by anything) is removed by the next
write of the same artifact from a later process (see :func:`remove_stale_temporaries`).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from hvtfc import __version__
from hvtfc.errors import ArtifactError
from hvtfc.io import _umask_mode

FORMAT = "hvtfc-artifact-1"

#: When this process loaded the store: temporary files last modified before it
#: cannot belong to a write of this process.
_LOADED = time.time()


@dataclass(frozen=True)
class Artifact:
    """An artifact read back from disk (or about to be written).

    Attributes:
        stage: the stage that made it.
        key: its stage key (SHA-256 hex).
        data: dataset path -> array.
        units: dataset path -> unit string.
        meta: small JSON-able values (tables, scalars).
        attrs: the root attributes as read (empty before writing).
        provenance: config section, input keys, versions, git commit.
    """

    stage: str
    key: str
    data: dict[str, np.ndarray]
    units: dict[str, str]
    meta: dict = field(default_factory=dict)
    attrs: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[name]
        except KeyError:
            raise ArtifactError(f"artifact of stage '{self.stage}' has no dataset '{name}'") from None

    def group(self, prefix: str) -> dict[str, np.ndarray]:
        """Datasets below ``prefix/`` with the prefix stripped."""
        p = prefix.rstrip("/") + "/"
        return {k[len(p):]: v for k, v in self.data.items() if k.startswith(p)}


_HEADER_KEYS = ("stage", "stage_key", "created", "hvtfc_version", "config_file")


def _signed_text(header: dict, meta_json: str, prov_json: dict) -> str:
    """The root attributes, meta and provenance as one canonical string for the checksum."""
    return json.dumps({"header": {k: str(header[k]) for k in _HEADER_KEYS}, "meta": meta_json,
                       "provenance": prov_json}, sort_keys=True)


def _checksum(data: dict[str, np.ndarray], units: dict[str, str], meta_json: str) -> str:
    h = hashlib.sha256()
    for name in sorted(data):
        arr = np.ascontiguousarray(data[name])
        h.update(name.encode())
        h.update(str(arr.dtype.str).encode())
        h.update(repr(arr.shape).encode())
        h.update(arr.tobytes())
        h.update(units.get(name, "").encode())
    h.update(meta_json.encode())
    return h.hexdigest()


def git_commit() -> str:
    """The source tree's git commit (with ``-dirty``), or ``unknown``."""
    root = Path(__file__).resolve().parents[2]
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "describe", "--always", "--dirty", "--abbrev=12"],
            capture_output=True, text=True, timeout=5, check=True,
        )
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def package_versions() -> dict[str, str]:
    """Versions of hvtfc and its numerical dependencies."""
    import platform

    import scipy

    return {
        "hvtfc": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "h5py": h5py.__version__,
    }


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _storable(value) -> np.ndarray:
    """An array h5py can store: unicode strings become UTF-8 bytes."""
    arr = np.asarray(value)
    if arr.dtype.kind == "U":
        arr = np.char.encode(arr, "utf-8")
    if arr.dtype.kind == "O":
        raise ValueError(f"cannot store an object array ({arr.dtype})")
    return arr


def remove_stale_temporaries(path: str | Path) -> list[Path]:
    """Delete the temporary files left by killed writes of the artifact ``path``.

    Only files named like this artifact's temporaries (``.<name>.*.tmp`` beside it)
    and last modified before this process loaded the store are removed; one
    modified since (a write in progress, here or in another process) is never
    touched. Returns the files removed.
    """
    path = Path(path)
    prefix = f".{path.name}."
    removed = []
    for tmp in path.parent.iterdir():
        if not (tmp.name.startswith(prefix) and tmp.name.endswith(".tmp")):
            continue
        try:
            if tmp.stat().st_mtime < _LOADED:
                tmp.unlink()
                removed.append(tmp)
        except FileNotFoundError:  # removed meanwhile by another process
            pass
    return removed


def write_artifact(
    path: str | Path,
    artifact: Artifact,
    config_file: str = "",
    provenance: dict | None = None,
) -> Path:
    """Write ``artifact`` atomically to ``path``.

    Every dataset must have a unit in ``artifact.units`` (use ``"1"`` for
    dimensionless values). The file appears at ``path`` only once complete.
    Temporary files of earlier killed writes of ``path`` are removed first.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path)
    missing = [k for k in artifact.data if k not in artifact.units]
    if missing:
        raise ValueError(f"datasets without units: {', '.join(missing)}")
    data = {k: _storable(v) for k, v in artifact.data.items()}
    meta_json = json.dumps(artifact.meta, sort_keys=True, default=_json_default)
    p = dict(provenance or {})
    p.setdefault("versions", package_versions())
    p.setdefault("git_commit", git_commit())
    prov_json = {k: json.dumps(v, sort_keys=True, default=_json_default) for k, v in p.items()}
    header = {
        "stage": artifact.stage, "stage_key": artifact.key,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "hvtfc_version": __version__, "config_file": str(config_file),
    }
    checksum = _checksum(data, artifact.units, _signed_text(header, meta_json, prov_json))
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["hvtfc_artifact"] = FORMAT
            for k, v in header.items():
                f.attrs[k] = v
            f.attrs["meta"] = meta_json
            f.attrs["checksum"] = checksum
            for name, arr in data.items():
                ds = f.create_dataset(name, data=arr)
                ds.attrs["units"] = artifact.units[name]
            prov = f.create_group("provenance")
            for k, v in prov_json.items():
                prov.attrs[k] = v
            f.flush()
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, _umask_mode())  # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def read_artifact(path: str | Path, stage: str | None = None) -> Artifact:
    """Read and verify an artifact.

    Raises:
        ArtifactError: missing, unreadable (truncated or corrupt), not an hvtfc
            artifact, of another stage, or its checksum does not match.
    """
    path = Path(path)
    if not path.exists():
        raise ArtifactError(f"{path}: artifact is missing")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("hvtfc_artifact") != FORMAT:
                raise ArtifactError(f"{path}: not an hvtfc artifact (foreign file)")
            attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}
            data, units = {}, {}

            def visit(name, obj):
                if isinstance(obj, h5py.Dataset):
                    data[name] = obj[()]
                    units[name] = str(obj.attrs.get("units", ""))

            for top in f:
                if top == "provenance":
                    continue
                obj = f[top]
                if isinstance(obj, h5py.Dataset):
                    visit(top, obj)
                else:
                    obj.visititems(lambda n, o, t=top: visit(f"{t}/{n}", o))
            prov_json = {}
            if "provenance" in f:
                prov_json = {k: str(v) for k, v in f["provenance"].attrs.items()}
            prov = {k: json.loads(v) for k, v in prov_json.items()}
    except ArtifactError:
        raise
    except (OSError, KeyError, ValueError, RuntimeError) as exc:
        raise ArtifactError(f"{path}: unreadable or truncated HDF5 file ({exc})") from None
    if stage is not None and attrs.get("stage") != stage:
        raise ArtifactError(f"{path}: made by stage '{attrs.get('stage')}', expected '{stage}'")
    meta_json = str(attrs.get("meta", "{}"))
    header = {k: str(attrs.get(k, "")) for k in _HEADER_KEYS}
    if _checksum(data, units, _signed_text(header, meta_json, prov_json)) != attrs.get("checksum"):
        raise ArtifactError(f"{path}: content checksum does not match (tampered or corrupt)")
    return Artifact(
        stage=str(attrs["stage"]),
        key=str(attrs["stage_key"]),
        data=data,
        units=units,
        meta=json.loads(meta_json),
        attrs=attrs,
        provenance=prov,
    )


def peek_key(path: str | Path) -> str | None:
    """The stage key of a readable artifact, or None (cheap: verifies the checksum too)."""
    try:
        return read_artifact(path).key
    except ArtifactError:
        return None
