"""The surrogates' meshes in chunks of their condition grid, on the package's executor.

A mesh larger than one process should hold (its panel evaluation's working
memory, estimated by :func:`working_bytes`, above ``executor.mesh_chunk_bytes``),
or any mesh when Dask is asked for, is cut along its first input into
chunks: the full-state mesh by Mach number, the four-input mesh by
altitude (the slabs it is already built in); the trimmed mesh (2-D,
at most 400² points) stays one chunk. Each chunk is one task of
:func:`hvtfc._executor.map_chunks`; the values are joined in chunk order in
the calling process. The panel method is evaluated point by point (no
iteration shared between points), so the joined values equal those of
:func:`hvtfc.surrogates.meshes.build_all` to the bit.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc import _executor
from hvtfc.physics import vehicle_from_config
from hvtfc.surrogates import meshes

#: working memory of the panel evaluation per mesh point [B] (tracemalloc on the default
#: config's meshes, rounded up): the full-state mesh's arrays; the four-input mesh's
#: four outputs, plus one constant-altitude slab's working arrays per slab point; the trimmed mesh.
BYTES_PER_POINT = {"full": 240.0, "four": 32.0, "trimmed": 360.0}
SLAB_BYTES_PER_POINT = 1400.0
#: the meshes that may be cut, and the functions of their values
CUT = ("full", "four")
_VALUES = {"full": meshes.full_state_values, "trimmed": meshes.trimmed_values, "four": meshes.four_input_values}


def working_bytes(kind: str, shape: tuple[int, ...]) -> float:
    """Estimated peak memory [B] of building mesh ``kind`` with ``shape`` nodes (or one chunk of it).

    Args:
        kind: ``full``, ``trimmed`` or ``four``.
        shape: nodes per input.
    """
    points = float(math.prod(shape))
    extra = SLAB_BYTES_PER_POINT * points / shape[0] if kind == "four" else 0.0
    return BYTES_PER_POINT[kind] * points + extra


def output_bytes(shapes: dict[str, tuple[int, ...]]) -> float:
    """Memory [B] of the joined values of every mesh in the writer (six or four float64 per point, x2 for the join).

    Args:
        shapes: ``{kind: nodes per input}``.
    """
    per = {"full": 3, "trimmed": 6, "four": 4}
    return 2.0 * sum(8.0 * per[k] * math.prod(s) for k, s in shapes.items())


def plan(shapes: dict[str, tuple[int, ...]], chunk_bytes: float, min_chunks: int = 1) -> list[tuple[str, int, int]]:
    """Chunks ``(kind, lo, hi)``: first-input nodes ``lo:hi`` of mesh ``kind``, each within ``chunk_bytes``.

    Args:
        shapes: ``{kind: nodes per input}``.
        chunk_bytes: the most working memory of one chunk [B] (a one-node chunk may exceed it).
        min_chunks: cut every mesh of :data:`CUT` into at least this many chunks (to share it out).
    """
    out = []
    for kind, shape in shapes.items():
        n0 = shape[0]
        k = 1
        if kind in CUT:
            fits = [m for m in range(1, n0 + 1) if working_bytes(kind, (m, *shape[1:])) <= chunk_bytes]
            k = max(min_chunks, math.ceil(n0 / max(fits, default=1)))
        out += [(kind, lo, hi) for lo, hi in _executor.split(n0, math.ceil(n0 / min(k, n0)))]
    return out


def chunk_values(payload, chunk) -> dict[str, np.ndarray]:
    """The values of one chunk (an executor task).

    Args:
        payload: ``(cfg, axes)``: the loaded config and ``{kind: node arrays}``.
        chunk: ``(kind, lo, hi)`` from :func:`plan`.
    """
    cfg, axes = payload
    kind, lo, hi = chunk
    ax = axes[kind]
    return _VALUES[kind](cfg, vehicle_from_config(cfg), [ax[0][lo:hi], *ax[1:]])


def build(cfg, axes: dict[str, list[np.ndarray]], executor, chunk_bytes: float, min_chunks: int = 1,
          progress=None) -> dict[str, dict]:
    """Every mesh's values in chunks on ``executor``; the same layout as :func:`meshes.build_all`.

    Args:
        cfg: the loaded config.
        axes: ``{kind: node arrays}`` (:func:`meshes.cgl_axes`).
        executor: an :class:`hvtfc._executor.Executor`.
        chunk_bytes: the most working memory of one chunk [B].
        min_chunks: at least this many chunks per cut mesh.
        progress: optional ``progress(description, fraction)`` callback.
    """
    chunks = plan({k: tuple(len(a) for a in ax) for k, ax in axes.items()}, chunk_bytes, min_chunks)
    report = progress or (lambda *a, **k: None)
    report(f"meshes: {len(chunks)} chunks, {executor.describe()}", 0.0)
    parts = _executor.map_chunks(
        chunk_values, (cfg, axes), chunks, executor,
        progress=lambda done, total: report(f"meshes: {done}/{total} chunks", done / total),
        label="mesh-chunk",
        describe=lambda i, c: f"mesh chunk {i + 1} of {len(chunks)} ({c[0]} mesh, first-input nodes {c[1]} to {c[2] - 1})")
    names = {"full": meshes.FULL_AXES, "trimmed": meshes.TRIMMED_AXES, "four": meshes.FOUR_AXES}
    out = {}
    for kind, ax in axes.items():
        mine = [p for c, p in zip(chunks, parts) if c[0] == kind]
        values = {}
        for name in mine[0]:
            # the (M, alpha) temperature planes of the full mesh are cut by Mach as well
            values[name] = np.concatenate([p[name] for p in mine], axis=0)
        out[kind] = {"axes": dict(zip(names[kind], ax)), "values": values}
    return out


__all__ = ["BYTES_PER_POINT", "CUT", "build", "chunk_values", "output_bytes", "plan", "working_bytes"]
