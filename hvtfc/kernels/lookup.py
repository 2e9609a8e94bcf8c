"""Multilinear lookup-table interpolation at one point (compiled).

The kernel of :meth:`hvtfc.surrogates.lookup.LookupTable.evaluate` for one
point, any number of inputs: per axis the cell position ``t = (x − a)(n −
1)/(b − a)`` snapped to a node within ``NODE_SNAP``, the cell index clipped
to the grid and the weight ``t − i``; the 2^d corners gathered with axis 0
the most significant bit and blended ``(1 − w) f0 + w f1`` one axis at a
time, first axis first (the array path's order, so nodes come back exactly).

``axes`` is :func:`point_axes`: per input (a, b, lowest and highest
accepted value, n); ``values`` the ``(n_outputs, ∏n)`` table.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS, njit


def point_axes(domains: np.ndarray, nodes, slack: float) -> np.ndarray:
    """Per input (a, b, lowest and highest accepted value, n) as :func:`interpolate_k` takes them.

    Args:
        domains: the table's interval per input ``(d, 2)``, in each input's unit.
        nodes: the node count per input ``(d,)``.
        slack: the tolerance beyond each end, a fraction of its width [-].
    """
    out = []
    for (a, b), n in zip(domains, nodes, strict=True):
        w = b - a
        out.append((float(a), float(b), float(a - slack * w), float(b + slack * w), float(int(n))))
    return np.array(out, dtype=np.float64).reshape(-1, 5)


@njit
def interpolate_k(axes, values, x, strict, snap):
    """(ok, values ``(n_outputs,)``) at one point; ok False: a wrong count, a non-finite input, or
    (``strict``) an input outside its accepted interval."""
    d, n_out = axes.shape[0], values.shape[0]
    out = np.full(n_out, np.nan)
    if x.shape[0] != d:
        return False, out
    base, stride = 0, 1
    w = np.empty(d)
    strides = np.empty(d, dtype=np.int64)
    for j in range(d - 1, -1, -1):
        strides[j] = stride
        stride *= int(axes[j, 4])
    for j in range(d):
        v = x[j]
        if not math.isfinite(v) or (strict and not (axes[j, 2] <= v <= axes[j, 3])):
            return False, out
        a, b, n = axes[j, 0], axes[j, 1], int(axes[j, 4])
        t = (v - a) * ((n - 1) / (b - a))
        r = np.rint(t)
        if abs(t - r) <= snap:
            t = r
        i = int(min(max(math.floor(t), 0.0), n - 2.0))
        w[j] = t - i
        base += i * strides[j]
    nc = 1 << d
    g = np.empty(nc)
    for o in range(n_out):
        for c in range(nc):
            off = 0
            for j in range(d):
                if (c >> (d - 1 - j)) & 1:
                    off += strides[j]
            g[c] = values[o, base + off]
        half = nc
        for j in range(d):
            half //= 2
            for r in range(half):
                g[r] = g[r] * (1.0 - w[j]) + g[r + half] * w[j]
        out[o] = g[0]
    return True, out


def interpolate_one(axes, values: np.ndarray, point, strict: bool, snap: float) -> np.ndarray:
    """Outputs ``(n_outputs,)`` of :func:`interpolate_k`; raises KernelFallback where it is not ok.

    Args:
        axes: :func:`point_axes` ``(d, 5)``.
        values: the table ``(n_outputs, ∏n)``.
        point: the d inputs ``(d,)``, in the inputs' units.
        strict: fail (KernelFallback) outside the accepted intervals instead of extrapolating.
        snap: the distance from a node, in cells [-], within which a position is the node.
    """
    x = np.asarray(point, dtype=np.float64).reshape(-1)
    try:
        ok, out = interpolate_k(axes, values, x, bool(strict), float(snap))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return out


__all__ = ["interpolate_k", "interpolate_one", "point_axes"]
