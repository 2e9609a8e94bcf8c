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
from numba import types
from numba.extending import overload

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

#: :data:`njit` for a thin link of a call chain: its body is typed into each caller (numba IR
#: inlining) instead of compiled on its own. numba optimises a kernel's whole call tree again at
#: every compiled level above it, so each thin level removed from a deep chain (rollout → step →
#: rates → aero → fit) saves a re-optimisation of the fits below it at a user's first call.
njit_inline = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")


def model_switch(stub, full, zero_moment) -> None:
    """Compile ``stub(full_state, pack, W, x, u)`` as ``full(pack, W, x, u)`` or ``zero_moment(...)``.

    ``stub`` is the plain-Python form (it runs as written under ``NUMBA_DISABLE_JIT``).
    In compiled code a literal ``full_state`` (a kernel's own ``True``/``False``, passed
    down as an argument) selects one function while typing, so a kernel for one model
    compiles that model's fits only; a run-time flag compiles both and branches. The
    selection is typed into its caller (no compiled level of its own).

    Args:
        stub: the function to register: (model flag, aero pack, its work area, state, control).
        full, zero_moment: the compiled functions of the full-state and zero-moment models.
    """
    @overload(stub, prefer_literal=True, inline="always", jit_options={"error_model": "numpy"})
    def _typed(full_state, pack, W, x, u):
        if isinstance(full_state, types.BooleanLiteral):
            one = full if full_state.literal_value else zero_moment
            return lambda full_state, pack, W, x, u: one(pack, W, x, u)
        return lambda full_state, pack, W, x, u: (full(pack, W, x, u) if full_state
                                                  else zero_moment(pack, W, x, u))


#: what the same kernels raise where compiled code gives inf or NaN, when they run as Python
#: (``NUMBA_DISABLE_JIT=1``): callers treat it as a fallback
FLOAT_ERRORS = (ArithmeticError, ValueError)

__all__ = ["FLOAT_ERRORS", "clear_stale_cache", "model_switch", "njit", "njit_inline"]
