"""The one compiler switch of the kernels: ``numba.njit(cache=True)``.

Every compiled kernel is decorated with :func:`njit`, so that compilation
happens once per machine (numba's on-disk cache, next to the sources or in
``NUMBA_CACHE_DIR``) and ``NUMBA_DISABLE_JIT=1`` runs them as plain Python
(slowly: the tests hold both to the array paths). Importing this module first
drops that cache if any kernel's source changed since it was written
(:func:`clear_stale_cache`). Compiled code cannot raise
:class:`~hvtfc.kernels.KernelFallback`: a kernel returns a status flag
(``ok``) beside its numbers and a thin Python wrapper raises.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba

_STAMP = "kernels-source.sha256"


def clear_stale_cache(folder: Path) -> bool:
    """Delete numba's cache of the kernels in ``folder`` when any of their sources changed since.

    Args:
        folder: the kernels' package folder (its ``*.py`` and its ``__pycache__``).

    numba checks a cached kernel against its own file only: a kernel whose callee in another
    module changed would run its old machine code. So the cache is trusted only while a
    fingerprint of every source in ``folder`` matches the one stored beside it; otherwise its
    ``*.nbi``/``*.nbc`` files are deleted (everything recompiles once) and the new fingerprint
    is stored. Returns whether it deleted. A folder it cannot write (a read-only install) is
    left alone.
    """
    digest = hashlib.sha256()
    for src in sorted(folder.glob("*.py")):
        digest.update(src.name.encode() + b"\0" + src.read_bytes())
    cache = folder / "__pycache__"
    stamp = cache / _STAMP
    try:
        if stamp.is_file() and stamp.read_text() == digest.hexdigest():
            return False
        stale = [p for pattern in ("*.nbi", "*.nbc") for p in cache.glob(pattern)]
        for p in stale:
            p.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        return False
    return bool(stale)


clear_stale_cache(Path(__file__).resolve().parent)

#: the decorator of every compiled kernel (no fastmath: the kernels keep the array paths' rounding;
#: numpy's error model: a division by zero gives inf/NaN, as in the array paths, not an exception)
njit = numba.njit(cache=True, nogil=True, error_model="numpy")

#: what the same kernels raise where compiled code gives inf or NaN, when they run as Python
#: (``NUMBA_DISABLE_JIT=1``): callers treat it as a fallback
FLOAT_ERRORS = (ArithmeticError, ValueError)

__all__ = ["FLOAT_ERRORS", "clear_stale_cache", "njit"]
