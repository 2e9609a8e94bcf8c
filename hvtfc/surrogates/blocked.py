"""Blocked evaluation of a tensor-product Legendre surrogate at many points.

The points go in blocks through one workspace allocated per call.
Temporaries the size of all points would be fresh memory on every call, and
touching fresh memory (page faults) costs more than the arithmetic; blocks
too small pay numpy's per-call overhead instead, so the block size balances
the two (:data:`CHUNK_BYTES`).

Per block: the Legendre rows of all d inputs in one recurrence; per
combination t of derivative orders on the suffix axes basis[s:] a
Khatri–Rao product K_t of their rows; one BLAS product G = ξ · [K_1 … K_T]
for all of them; then the prefix axes summed out one at a time
(``einsum("rip,ip->rp")``) straight into the output. For values only there
is one combination and no derivative recurrence: that is the fast path.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hvtfc.surrogates.legendre import legendre_rows

#: Target size of one block's workspace [bytes].
CHUNK_BYTES = 16 << 20
#: Below this a workspace comes from the C heap and is reused from call to call ...
SMALL_BYTES = 128 << 10
#: ... above it, it is fresh memory, cheapest in huge pages: numpy requests them from 4 MiB.
HUGE_BYTES = 4 << 20


def unit(d: int, *axes: int) -> tuple[int, ...]:
    """Derivative-order tuple with one order per listed axis (repeats add up).

    Args:
        d: the number of axes.
        axes: the differentiated axes.
    """
    t = [0] * d
    for j in axes:
        t[j] += 1
    return tuple(t)


def orders(n_axes: int, budget: int):
    """All tuples of n_axes derivative orders with sum ≤ budget (in a fixed order).

    Args:
        n_axes: the number of axes.
        budget: the largest total order.
    """
    return [t for t in itertools.product(range(budget + 1), repeat=n_axes) if sum(t) <= budget]


def best_split(basis: tuple[int, ...], n_out: int) -> int:
    """Index s where the suffix axes basis[s:] go to the matmul, minimising the temporaries.

    Args:
        basis: polynomials per axis.
        n_out: number of outputs.
    """
    costs = [math.prod(basis[s:]) + n_out * math.prod(basis[:s]) for s in range(len(basis))]
    return int(np.argmin(costs))


def khatri_rao(mats: list[np.ndarray], bufs: Sequence[np.ndarray], c: int) -> np.ndarray:
    """Row-wise Kronecker product of (N_i, c) matrices, as (∏N_i, c), later factors fastest.

    ``bufs`` are two flat buffers of at least ∏N_i · c elements, used in turn;
    a single matrix is returned as it is.

    Args:
        mats: the ``(N_i, c)`` factor matrices.
        bufs: work buffers, one per partial product.
        c: the number of columns (points).
    """
    acc = mats[0]
    for i, m in enumerate(mats[1:]):
        size = acc.shape[0] * m.shape[0]
        dest = bufs[i % 2][: size * c].reshape(acc.shape[0], m.shape[0], c)
        np.multiply(acc[:, None, :], m[None, :, :], out=dest)
        acc = dest.reshape(size, c)
    return acc


def _outputs(n_out: int, d: int, n_pts: int, order: int):
    """The output arrays, and for every derivative-order tuple the array slice it fills."""
    values = np.empty((n_out, n_pts))
    outs: tuple[np.ndarray, ...] = (values,)
    targets = {(0,) * d: values}
    if order >= 1:
        grad = np.empty((n_out, d, n_pts))
        outs += (grad,)
        for j in range(d):
            targets[unit(d, j)] = grad[:, j]
    if order == 2:
        hess = np.empty((n_out, d, d, n_pts))
        outs += (hess,)
        for j in range(d):
            for k in range(j, d):
                targets[unit(d, j, k)] = hess[:, j, k]
    return outs, targets


@dataclass
class _Workspace:
    """Flat buffers carved from one allocation; a block of ``chunk`` points uses their first elements."""

    chunk: int
    z: np.ndarray
    rows: np.ndarray
    kr: np.ndarray
    heads: list[np.ndarray]
    g: np.ndarray
    parts: list[np.ndarray]


def _workspace(basis, s: int, n_rows: int, n_suffix: int, n_terms: int, order: int, n_pts: int) -> _Workspace:
    d, n_max, n_last = len(basis), max(basis), basis[-1]
    n_part = n_rows // basis[s - 1] if s else 0  # rows left after summing one prefix axis
    n_head = n_suffix // n_last if d - s >= 3 else 0  # Khatri–Rao of all but the last axis
    sizes = [
        d,  # reference coordinates z
        (order + 1) * n_max * d,  # Legendre rows of all inputs
        n_terms * n_suffix,  # Khatri–Rao products, one per combination of orders
        n_head,  # their partial products, ping-pong
        n_head,
        n_terms * n_rows,  # G = ξ · [K_1 … K_T]
        n_part if s >= 2 else 0,  # partial sums, ping-pong
        n_part if s >= 3 else 0,
    ]
    chunk = max(1, min(n_pts, CHUNK_BYTES // (8 * sum(sizes))))
    n_work = sum(sizes) * chunk
    if 8 * n_work > SMALL_BYTES:
        # numpy asks the kernel for transparent huge pages on arrays of at least
        # 4 MiB: a few page faults instead of one per 4 KiB. Untouched pages cost nothing.
        n_work = max(n_work, HUGE_BYTES // 8)
    work = np.empty(n_work)
    ends = list(itertools.accumulate(n * chunk for n in sizes))
    bufs = [work[e - n * chunk : e] for n, e in zip(sizes, ends, strict=True)]
    return _Workspace(chunk, bufs[0], bufs[1], bufs[2], bufs[3:5], bufs[5], bufs[6:])


def _block_rows(x, lower, scale, start, stop, order, n_max, ws: _Workspace):
    """Legendre rows (and their derivatives, chain rule applied) of the block's points."""
    d, c = len(x), stop - start
    z = ws.z[: d * c].reshape(d, c)
    for j in range(d):
        np.subtract(x[j][start:stop], lower[j], out=z[j])  # z = (x − a) c − 1, eq. 3.7
    z *= scale[:, None]
    z -= 1.0
    rows = legendre_rows(z, n_max, order, out=ws.rows[: (order + 1) * n_max * d * c].reshape(order + 1, n_max, d, c))
    for m in range(1, order + 1):
        rows[m] *= (scale**m)[:, None]  # chain rule, eq. 3.10
    return rows


def _block_products(xi_mat, rows, plan, basis, s, n_suffix, c, ws: _Workspace):
    """G = ξ · [K_1 … K_T]: all Khatri–Rao products side by side, so that one BLAS call serves them."""
    n_terms, n_last, n_rows = len(plan), basis[-1], xi_mat.shape[0]
    kr = ws.kr[: n_terms * n_suffix * c].reshape(n_suffix // n_last, n_last, n_terms, c)
    for ti, (t, _) in enumerate(plan):
        mats = [rows[m, : basis[s + i], s + i] for i, m in enumerate(t)]
        last = mats.pop()
        if not mats:
            kr[0, :, ti] = last
            continue
        head = khatri_rao(mats, ws.heads, c)
        np.multiply(head[:, None, :], last[None, :, :], out=kr[:, :, ti])
    return np.matmul(
        xi_mat, kr.reshape(n_suffix, n_terms * c),
        out=ws.g[: n_rows * n_terms * c].reshape(n_rows, n_terms * c),
    ).reshape(n_rows, n_terms, c)


def _sum_prefixes(acc, rows, prefix, basis, s, c, dest, ws: _Workspace) -> None:
    """Sum the prefix axes basis[:s] out of ``acc`` one at a time; the last sum lands in ``dest``."""
    if s == 0:
        dest[...] = acc
        return
    for j in range(s - 1, -1, -1):
        n_left = acc.shape[0] // basis[j]
        buf = ws.parts[(s - 1 - j) % 2]  # alternate between the partial buffers
        into = dest if j == 0 else buf[: n_left * c].reshape(n_left, c)
        np.einsum("rip,ip->rp", acc.reshape(n_left, basis[j], c), rows[prefix[j], : basis[j], j], out=into)
        acc = into


def evaluate_blocked(xi: np.ndarray, basis: tuple[int, ...], lower: np.ndarray, scale: np.ndarray,
                     x: list[np.ndarray], order: int) -> tuple[np.ndarray, ...]:
    """Values (and derivatives up to ``order``) at d flat arrays of physical inputs.

    Args:
        xi: weights ``(n_out, N_1, …, N_d)``.
        basis: N_j per input.
        lower, scale: each input's domain start and 2 / width (z = (x − a)·scale − 1).
        x: d flat arrays of one length ``(P,)``, in each input's unit.
        order: 0, 1 or 2.

    Returns ``(values,)``, ``(values, gradient)`` or ``(values, gradient, Hessian)``
    with the points on the last axis.
    """
    n_out, d = xi.shape[0], len(basis)
    n_pts, n_max = x[0].size, max(basis)
    s = best_split(basis, n_out)
    n_suffix = math.prod(basis[s:])
    n_rows = n_out * math.prod(basis[:s])  # rows of ξ as a matrix, n_out · N_1⋯N_s
    xi_mat = xi.reshape(n_rows, n_suffix)
    outs, targets = _outputs(n_out, d, n_pts, order)
    plan = [(t, orders(s, order - sum(t))) for t in orders(d - s, order)]
    ws = _workspace(basis, s, n_rows, n_suffix, len(plan), order, n_pts)
    for start in range(0, n_pts, ws.chunk):
        stop = min(start + ws.chunk, n_pts)
        c = stop - start
        rows = _block_rows(x, lower, scale, start, stop, order, n_max, ws)
        g = _block_products(xi_mat, rows, plan, basis, s, n_suffix, c, ws)
        for ti, (t, prefixes) in enumerate(plan):
            for prefix in prefixes:
                _sum_prefixes(g[:, ti], rows, prefix, basis, s, c, targets[prefix + t][..., start:stop], ws)
    if order == 2:
        hess = outs[2]
        for j in range(d):
            for k in range(j + 1, d):
                hess[:, k, j] = hess[:, j, k]
    return outs
