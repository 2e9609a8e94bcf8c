"""TFC surrogate evaluation at one point (compiled), with gradient and Hessian.

The kernel of :meth:`hvtfc.surrogates.tfc.TFCSurrogate.evaluate` for one
point, any number of inputs and any per-input basis: the Legendre values
(and first and second derivatives) of each input by Bonnet's recurrence and
the two-term derivative recurrences of :mod:`hvtfc.surrogates.legendre`,
then ξ contracted one axis at a time, first input first. The derivatives
share the contractions: after axis j there is one partial tensor per
multi-index of derivative orders over axes 0..j (total order ≤ the order
asked for), so value + gradient costs two passes over ξ, not d + 1.

Inputs: ``axes`` of :func:`point_axes` (a ``(d, 5)`` float array: lower end,
2/width, lowest and highest accepted value, N), ``xi_t`` the ``(∏N,
n_outputs)`` matrix of ξ (first input slowest), the point as a float array.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS, njit


def point_axes(domains: np.ndarray, basis, slack: float) -> np.ndarray:
    """Per input (lower end, 2/width, lowest and highest accepted value, N) as the kernel takes them.

    Args:
        domains: the fit's interval per input ``(d, 2)``, in each input's unit.
        basis: the Legendre basis size N per input ``(d,)``.
        slack: the tolerance beyond each end, a fraction of its width [-].
    """
    out = []
    for (a, b), n in zip(domains, basis, strict=True):
        w = b - a
        out.append((float(a), float(2.0 / w), float(a - slack * w), float(b + slack * w), float(int(n))))
    return np.array(out, dtype=np.float64).reshape(-1, 5)


@njit
def legendre_one(z, n, order, out):
    """Fill ``out[m, k]`` = d^m P_k/dz^m at one z for k < n, m ≤ order (the array path's recurrences)."""
    out[0, 0] = 1.0
    for m in range(1, order + 1):
        out[m, 0] = 0.0
    if n == 1:
        return
    out[0, 1] = z
    for m in range(1, order + 1):
        out[m, 1] = 1.0 if m == 1 else 0.0
    for k in range(1, n - 1):
        out[0, k + 1] = (z * out[0, k]) * ((2 * k + 1) / (k + 1)) - out[0, k - 1] * (k / (k + 1))
        for m in range(1, order + 1):
            out[m, k + 1] = out[m - 1, k] * (2 * k + 1) + out[m, k - 1]


@njit
def _inputs_ok(axes, x, strict):
    d = axes.shape[0]
    if x.shape[0] != d:
        return False
    for j in range(d):
        v = x[j]
        if not (axes[j, 2] <= v <= axes[j, 3]) and (strict or not math.isfinite(v)):
            return False
    return True


@njit
def _rows(axes, x, order):
    """Legendre rows ``(d, order + 1, N_max)`` of the d inputs on [-1, 1]."""
    d = axes.shape[0]
    nmax = 1
    for j in range(d):
        nmax = max(nmax, int(axes[j, 4]))
    rows = np.zeros((d, order + 1, nmax))
    for j in range(d):
        legendre_one((x[j] - axes[j, 0]) * axes[j, 1] - 1.0, int(axes[j, 4]), order, rows[j])
    return rows


@njit
def values_k(axes, xi_t, x, strict):
    """(ok, values ``(n_outputs,)``) at one point in physical units; ok False: wrong count, outside
    (``strict``) or not finite."""
    n_out = xi_t.shape[1]
    if not _inputs_ok(axes, x, strict):
        return False, np.full(n_out, np.nan)
    rows = _rows(axes, x, 0)
    acc = xi_t.reshape(-1)
    size = acc.size
    for j in range(axes.shape[0]):
        n = int(axes[j, 4])
        size //= n
        nxt = np.zeros(size)
        for i in range(n):
            w = rows[j, 0, i]
            base = i * size
            for s in range(size):
                nxt[s] += w * acc[base + s]
        acc = nxt
    return True, acc


@njit
def workspace(axes, n_out, order):
    """(work ``(2, K·S)``, ids ``(2, 2, K)``, rows ``(d, 3, N_max)``) for :func:`derivatives_into`.

    K multi-indices of order ≤ ``order``, S = the largest partial tensor
    (∏ N over the inputs after the first, times the outputs).
    """
    d = axes.shape[0]
    kmax = 1 + (d if order >= 1 else 0) + (d * (d + 1) // 2 if order >= 2 else 0)
    size, nmax = n_out, 1
    for j in range(d):
        nmax = max(nmax, int(axes[j, 4]))
        if j > 0:
            size *= int(axes[j, 4])
    return np.zeros((2, kmax * size)), np.full((2, 2, kmax), -1), np.zeros((d, 3, nmax))


@njit
def derivatives_into(axes, xi_t, x, strict, order, work, ids, rows, val, grad, hess):
    """:func:`derivatives_k` into given arrays (no allocation: the trajectory loops' form).

    ``work``, ``ids``, ``rows`` from :func:`workspace` (for at least this
    ``order``); ``val`` ``(n_out,)``, ``grad`` ``(n_out, d)``, ``hess``
    ``(n_out, d, d)`` are filled up to ``order``. Returns ok.
    """
    d, n_out = axes.shape[0], xi_t.shape[1]
    if not _inputs_ok(axes, x, strict):
        return False
    for j in range(d):
        legendre_one((x[j] - axes[j, 0]) * axes[j, 1] - 1.0, int(axes[j, 4]), order, rows[j])
    src = xi_t.reshape(-1)
    n0 = int(axes[0, 4])
    size = src.size // n0
    # index loops, not slices: a view per block costs more than the block's arithmetic
    for t in range((order + 1) * size):
        work[0, t] = 0.0
    for i in range(n0):  # the first input: one pass over ξ for all orders
        base = i * size
        for o in range(order + 1):
            w, off = rows[0, o, i], o * size
            for s in range(size):
                work[0, off + s] += w * src[base + s]
    # one partial tensor per multi-index; ids[., 0/1, k] are its derivative axes (a ≤ b, -1: none)
    for o in range(order + 1):
        ids[0, 0, o] = -1 if o == 0 else 0
        ids[0, 1, o] = 0 if o == 2 else -1
    k_now, cur = order + 1, 0
    for j in range(1, d):
        n = int(axes[j, 4])
        size //= n
        nxt = 1 - cur
        k_new = 0
        for k in range(k_now):
            a0, b0 = ids[cur, 0, k], ids[cur, 1, k]
            used = (a0 >= 0) + (b0 >= 0)
            off_in = k * size * n
            for o in range(order - used + 1):
                off = k_new * size
                for s in range(size):
                    work[nxt, off + s] = 0.0
                for i in range(n):
                    w, base = rows[j, o, i], off_in + i * size
                    for s in range(size):
                        work[nxt, off + s] += w * work[cur, base + s]
                a, b = a0, b0
                if o >= 1:
                    if a < 0:
                        a = j
                    else:
                        b = j
                if o == 2:
                    b = j
                ids[nxt, 0, k_new], ids[nxt, 1, k_new] = a, b
                k_new += 1
        k_now, cur = k_new, nxt
    res = work[cur]
    for k in range(k_now):
        a, b = ids[cur, 0, k], ids[cur, 1, k]
        for o in range(n_out):
            r = res[k * n_out + o]
            if a < 0:
                val[o] = r
            elif b < 0:
                grad[o, a] = r * axes[a, 1]
            else:
                h = r * (axes[a, 1] * axes[b, 1])
                hess[o, a, b] = h
                hess[o, b, a] = h
    return True


@njit
def derivatives_k(axes, xi_t, x, strict, order):
    """(ok, values ``(n_out,)``, gradient ``(n_out, d)``, Hessian ``(n_out, d, d)``) at one point.

    ``order`` 0, 1 or 2 (the arrays of orders not asked for are zeros);
    derivatives are with respect to the physical inputs. Not ok (values NaN):
    a wrong number of inputs, outside (``strict``) or not finite.
    """
    d, n_out = axes.shape[0], xi_t.shape[1]
    val, grad, hess = np.zeros(n_out), np.zeros((n_out, d)), np.zeros((n_out, d, d))
    work, ids, rows = workspace(axes, n_out, order)
    ok = derivatives_into(axes, xi_t, x, strict, order, work, ids, rows, val, grad, hess)
    if not ok:
        val[:] = np.nan
    return ok, val, grad, hess


_PACK_HEADER = 12


def point_pack(axes: np.ndarray, xi_t: np.ndarray, strict: bool, order: int = 1) -> np.ndarray:
    """One flat float array for :func:`point_into_k`: the fit, its workspace, the input and the outputs.

    Args:
        axes: :func:`point_axes` ``(d, 5)``.
        xi_t: the fit's coefficients ``(∏N, n_outputs)``.
        strict: fail outside the accepted intervals instead of extrapolating.
        order: 0, 1 (also the gradient) or 2 (also the Hessian).

    Layout: a header (d, n_outputs, order, strict, then the offsets of axes, ξ, work, rows, x,
    values, gradient, Hessian), then those blocks. :func:`pack_views` gives the input and output
    blocks as arrays; one array crosses from Python into compiled code far faster than eleven.
    """
    axes = np.ascontiguousarray(axes, dtype=np.float64)
    xi_t = np.ascontiguousarray(xi_t, dtype=np.float64)
    d, n_out = axes.shape[0], xi_t.shape[1]
    work, _, rows = workspace(axes, n_out, order)
    sizes = (axes.size, xi_t.size, work.size, rows.size, d, n_out, n_out * d, n_out * d * d)
    offsets = _PACK_HEADER + np.concatenate([[0], np.cumsum(sizes)[:-1]])
    pack = np.zeros(_PACK_HEADER + sum(sizes))
    pack[:4] = d, n_out, order, float(bool(strict))
    pack[4:_PACK_HEADER] = offsets
    pack[int(offsets[0]):int(offsets[0]) + axes.size] = axes.reshape(-1)
    pack[int(offsets[1]):int(offsets[1]) + xi_t.size] = xi_t.reshape(-1)
    return pack


def pack_views(pack: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x ``(d,)``, values ``(n_out,)``, gradient ``(n_out, d)``, Hessian ``(n_out, d, d)``): views into ``pack``.

    Args:
        pack: :func:`point_pack`'s array. Write the point into ``x`` (the inputs' units), call
            :func:`point_into_k`, read the outputs (output units, per input unit).
    """
    d, n_out = int(pack[0]), int(pack[1])
    at = [int(o) for o in pack[4:_PACK_HEADER]]
    return (pack[at[4]:at[4] + d], pack[at[5]:at[5] + n_out],
            pack[at[6]:at[6] + n_out * d].reshape(n_out, d),
            pack[at[7]:at[7] + n_out * d * d].reshape(n_out, d, d))


@njit
def point_into_k(pack):
    """The fit of a :func:`point_pack` at the point in its ``x`` block; outputs into its blocks.

    Returns ok (False: outside (strict) or not finite; the values are then NaN). The whole
    call takes one array, allocates only a few indices, and returns one bool: the form for
    calling one point at a time from Python.
    """
    d, n_out, order, strict = int(pack[0]), int(pack[1]), int(pack[2]), pack[3] != 0.0
    o_ax, o_xi, o_work, o_rows, o_x, o_val, o_grad, o_hess = (
        int(pack[4]), int(pack[5]), int(pack[6]), int(pack[7]), int(pack[8]), int(pack[9]),
        int(pack[10]), int(pack[11]))
    axes = pack[o_ax:o_xi].reshape(d, 5)
    xi_t = pack[o_xi:o_work].reshape((o_work - o_xi) // n_out, n_out)
    work = pack[o_work:o_rows].reshape(2, (o_rows - o_work) // 2)
    rows = pack[o_rows:o_x].reshape(d, 3, (o_x - o_rows) // (3 * d))
    kmax = 1 + (d if order >= 1 else 0) + (d * (d + 1) // 2 if order >= 2 else 0)
    ids = np.full((2, 2, kmax), -1)
    val = pack[o_val:o_grad]
    grad = pack[o_grad:o_hess].reshape(n_out, d)
    hess = pack[o_hess:o_hess + n_out * d * d].reshape(n_out, d, d)
    ok = derivatives_into(axes, xi_t, pack[o_x:o_val], strict, order, work, ids, rows, val, grad, hess)
    if not ok:
        val[:] = np.nan
    return ok


def values_one(axes, xi_t: np.ndarray, values, strict: bool) -> np.ndarray:
    """Outputs ``(n_outputs,)`` at one point given as d floats in physical units.

    Args:
        axes: :func:`point_axes` ``(d, 5)``.
        xi_t: the fit's coefficients ``(∏N, n_outputs)``.
        values: the d inputs ``(d,)``, in the inputs' units.
        strict: fail (KernelFallback) outside the accepted intervals instead of extrapolating.

    Raises:
        KernelFallback: a wrong number of inputs, a non-finite value, or
            (strict) a value outside its interval.
    """
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    try:
        ok, out = values_k(axes, np.ascontiguousarray(xi_t), x, bool(strict))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return out


def derivatives_one(axes, xi_t: np.ndarray, values, strict: bool, order: int = 1):
    """(values, gradient, Hessian) of :func:`derivatives_k` at one point; KernelFallback where not ok.

    Args:
        axes: :func:`point_axes` ``(d, 5)``.
        xi_t: the fit's coefficients ``(∏N, n_outputs)``.
        values: the d inputs ``(d,)``, in the inputs' units.
        strict: fail (KernelFallback) outside the accepted intervals instead of extrapolating.
        order: 0, 1 (also the gradient) or 2 (also the Hessian).
    """
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    try:
        ok, val, grad, hess = derivatives_k(axes, np.ascontiguousarray(xi_t), x, bool(strict), int(order))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return val, grad, hess


__all__ = ["derivatives_into", "derivatives_k", "derivatives_one", "legendre_one", "pack_views", "point_axes",
           "point_into_k", "point_pack", "values_k", "values_one", "workspace"]
