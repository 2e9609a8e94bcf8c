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
The compiled loops call :func:`fit_eval`, the same arithmetic on a fit and
a work area given as offsets into flat arrays (no allocation; only those
arrays cross calls).
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS, njit, njit_inline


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


@njit_inline
def legendre_flat(z, n, order, out, base, stride):
    """``out[base + m·stride + k]`` = d^m P_k/dz^m at one z for k < n, m ≤ order (``order`` ≤ 2).

    Bonnet's recurrence and the two-term derivative recurrences of the array
    path, in its arithmetic; the last two terms of each stay in registers (a
    recurrence read back from memory waits on its own stores).
    """
    out[base] = 1.0
    for m in range(1, order + 1):
        out[base + m * stride] = 0.0
    if n == 1:
        return
    out[base + 1] = z
    if order >= 1:
        out[base + stride + 1] = 1.0
    if order >= 2:
        out[base + 2 * stride + 1] = 0.0
    p_prev, p_cur, d_prev, d_cur, s_prev, s_cur = 1.0, z, 0.0, 1.0, 0.0, 0.0
    for k in range(1, n - 1):
        p_next = (z * p_cur) * ((2 * k + 1) / (k + 1)) - p_prev * (k / (k + 1))
        out[base + k + 1] = p_next
        if order >= 1:
            d_next = p_cur * (2 * k + 1) + d_prev
            out[base + stride + k + 1] = d_next
            if order >= 2:
                s_next = d_cur * (2 * k + 1) + s_prev
                out[base + 2 * stride + k + 1] = s_next
                s_prev, s_cur = s_cur, s_next
            d_prev, d_cur = d_cur, d_next
        p_prev, p_cur = p_cur, p_next


@njit
def legendre_one(z, n, order, out):
    """Fill ``out[m, k]`` = d^m P_k/dz^m at one z for k < n, m ≤ order ≤ 2 (``out`` C-contiguous)."""
    legendre_flat(z, n, order, out.reshape(-1), 0, out.shape[1])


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


# -- the flat form: a fit and its work area as offsets into float arrays ---------------------------


def fit_work_size(basis, n_out: int) -> int:
    """Floats of :func:`fit_eval`'s work area for a fit of per-input basis sizes ``basis`` and ``n_out`` outputs.

    Args:
        basis: N per input ``(d,)``.
        n_out: the number of outputs.
    """
    basis = [int(b) for b in basis]
    d, nmax = len(basis), max(basis)
    kmax = 1 + d + d * (d + 1) // 2
    s = n_out * int(np.prod(basis[1:], dtype=np.int64))
    return d + n_out * (1 + d + d * d) + 3 * d * nmax + 4 * kmax + 2 * kmax * s


@njit_inline
def _ids_get(W, o_ids, kmax, c, a, k):
    return int(W[o_ids + (2 * c + a) * kmax + k])


@njit_inline
def _ids_set(W, o_ids, kmax, c, k, a, b):
    W[o_ids + 2 * c * kmax + k] = a
    W[o_ids + (2 * c + 1) * kmax + k] = b


@njit_inline
def _first_axis(xi, rows, buf, n0, size, nmax, order):
    """The first input's contraction: one pass over ξ for every order up to ``order``, into ``buf``.

    Each partial tensor is a view of ``buf`` indexed by the loop's own counter (which the
    compiler can vectorise; the same sums in the same order).
    """
    for t in range((order + 1) * size):
        buf[t] = 0.0
    b0, b1 = buf[0:size], buf[size:2 * size]
    for i in range(n0):
        base = i * size
        if order == 0:
            r0 = rows[i]
            for s in range(size):
                b0[s] += r0 * xi[base + s]
        elif order == 1:  # each ξ entry loaded once for the value and the first partial
            r0, r1 = rows[i], rows[nmax + i]
            for s in range(size):
                v = xi[base + s]
                b0[s] += r0 * v
                b1[s] += r1 * v
        else:
            for o in range(order + 1):
                r, bo = rows[o * nmax + i], buf[o * size:(o + 1) * size]
                for s in range(size):
                    bo[s] += r * xi[base + s]


@njit_inline
def _next_axis(rows, buf, W, o_ids, kmax, ks, j, n, size, nmax, order, k_now, cur):
    """Input ``j``'s contraction of the ``k_now`` partial tensors in buffer ``cur`` into the other; returns their new count."""
    nxt = 1 - cur
    src, dst = cur * ks, nxt * ks
    k_new = 0
    for k in range(k_now):
        a0, b0 = _ids_get(W, o_ids, kmax, cur, 0, k), _ids_get(W, o_ids, kmax, cur, 1, k)
        used = (a0 >= 0) + (b0 >= 0)
        off_in = src + k * size * n
        for o in range(order - used + 1):
            off = dst + k_new * size
            bd = buf[off:off + size]
            for s in range(size):
                bd[s] = 0.0
            for i in range(n):
                r, base = rows[(3 * j + o) * nmax + i], off_in + i * size
                bs = buf[base:base + size]
                for s in range(size):
                    bd[s] += r * bs[s]
            a, b = a0, b0
            if o >= 1:
                if a < 0:
                    a = j
                else:
                    b = j
            if o == 2:
                b = j
            _ids_set(W, o_ids, kmax, nxt, k_new, a, b)
            k_new += 1
    return k_new


@njit
def fit_eval(AX, o_ax, XI, o_xi, d, n_out, strict, order, W, w0):
    """One fit at one point, to ``order`` (0, 1 or 2), all in flat float arrays; returns ok.

    The fit: its :func:`point_axes` rows at ``AX[o_ax:]`` (``(d, 5)``, row-major) and its ξ
    matrix at ``XI[o_xi:]`` (``(∏N, n_out)``, first input slowest). The work area at
    ``W[w0:]`` (:func:`fit_work_size` floats) holds, in order: the point x ``(d,)`` (written
    by the caller, in the inputs' units), the values ``(n_out,)``, the gradient
    ``(n_out, d)`` and the Hessian ``(n_out, d, d)`` (per input unit; filled up to
    ``order``), then the Legendre rows, the multi-index bookkeeping and two partial-tensor
    buffers. Not ok: a value outside its accepted interval (``strict``) or not finite; the
    outputs are then left as they were.

    Legendre values and derivatives of each input by the array path's recurrences, then ξ
    contracted one axis at a time, first input first; after axis j there is one partial
    tensor per multi-index of derivative orders over axes 0..j (total order ≤ ``order``),
    so value + gradient costs two passes over ξ. A two-input fit (the trimmed and
    temperature fits, in every step of the zero-moment model) takes the second axis
    as one dot product per output and tensor (:func:`_second_axis_of_two`), the same
    sums in the same order as the general contraction (:func:`fit_eval_generic`),
    so the same numbers to the bit, at about 0.6 of its time. Only the arrays cross
    calls, as offsets: a call passing views costs more than a small fit's arithmetic.
    """
    return _fit_eval(AX, o_ax, XI, o_xi, d, n_out, strict, order, W, w0, d == 2)


@njit
def fit_eval_generic(AX, o_ax, XI, o_xi, d, n_out, strict, order, W, w0):
    """:func:`fit_eval` by the general contraction for every ``d``, two inputs included (the
    reference its two-input path is held to, bit for bit)."""
    return _fit_eval(AX, o_ax, XI, o_xi, d, n_out, strict, order, W, w0, False)


@njit_inline
def _fit_eval(AX, o_ax, XI, o_xi, d, n_out, strict, order, W, w0, two):
    nmax, size = 1, n_out
    for j in range(d):
        nj = int(AX[o_ax + 5 * j + 4])
        nmax = max(nmax, nj)
        if j > 0:
            size *= nj
    kmax = 1 + d + d * (d + 1) // 2
    o_val = w0 + d
    o_rows = o_val + n_out * (1 + d + d * d)
    o_ids = o_rows + 3 * d * nmax
    o_work = o_ids + 4 * kmax
    ks = kmax * size
    for j in range(d):
        v, a = W[w0 + j], o_ax + 5 * j
        if not (AX[a + 2] <= v <= AX[a + 3]) and (strict or not math.isfinite(v)):
            return False
    for j in range(d):
        a = o_ax + 5 * j
        legendre_flat((W[w0 + j] - AX[a]) * AX[a + 1] - 1.0, int(AX[a + 4]), order, W, o_rows + 3 * j * nmax, nmax)
    n0 = int(AX[o_ax + 4])
    # local views of ξ, the rows and the two buffers: the inner loops then index distinct arrays
    xi, rows = XI[o_xi:o_xi + n0 * size], W[o_rows:o_ids]
    buf = W[o_work:o_work + 2 * ks]
    _first_axis(xi, rows, buf, n0, size, nmax, order)
    if two:
        _second_axis_of_two(AX, o_ax, rows, buf, W, o_val, n_out, size, nmax, order)
        return True
    for o in range(order + 1):  # ids (a, b): the derivative axes of each partial tensor (a ≤ b, -1: none)
        _ids_set(W, o_ids, kmax, 0, o, -1 if o == 0 else 0, 0 if o == 2 else -1)
    k_now, cur = order + 1, 0
    for j in range(1, d):
        n = int(AX[o_ax + 5 * j + 4])
        size //= n
        k_now = _next_axis(rows, buf, W, o_ids, kmax, ks, j, n, size, nmax, order, k_now, cur)
        cur = 1 - cur
    _write_results(AX, o_ax, buf, W, o_ids, kmax, cur * ks, cur, k_now, d, n_out, o_val)
    return True


@njit_inline
def _write_results(AX, o_ax, buf, W, o_ids, kmax, res, cur, k_now, d, n_out, o_val):
    """The general contraction's last tensors into the values, gradient and Hessian (per input unit)."""
    o_grad = o_val + n_out
    o_hess = o_grad + n_out * d
    for k in range(k_now):
        a, b = _ids_get(W, o_ids, kmax, cur, 0, k), _ids_get(W, o_ids, kmax, cur, 1, k)
        for o in range(n_out):
            r = buf[res + k * n_out + o]
            if a < 0:
                W[o_val + o] = r
            elif b < 0:
                W[o_grad + o * d + a] = r * AX[o_ax + 5 * a + 1]
            else:
                h = r * (AX[o_ax + 5 * a + 1] * AX[o_ax + 5 * b + 1])
                W[o_hess + (o * d + a) * d + b] = h
                W[o_hess + (o * d + b) * d + a] = h


@njit_inline
def _dot_rows(rows, r0, buf, t0, n, n_out):
    """``Σ_i rows[r0 + i] · buf[t0 + i · n_out]`` for i < n, summed from 0 in the order of i."""
    acc = 0.0
    for i in range(n):
        acc += rows[r0 + i] * buf[t0 + i * n_out]
    return acc


@njit_inline
def _second_axis_of_two(AX, o_ax, rows, buf, W, o_val, n_out, size, nmax, order):
    """A two-input fit's second axis: each output's value, gradient and Hessian as dot products of
    input 1's Legendre rows with the first axis's tensors ``buf[o · size:]`` (o: the order along input 0)."""
    d, r1 = 2, 3 * nmax  # input 1's rows of order m start at rows[r1 + m · nmax]
    o_grad = o_val + n_out
    o_hess = o_grad + n_out * d
    s0, s1 = AX[o_ax + 1], AX[o_ax + 6]
    n = int(AX[o_ax + 9])
    for o in range(n_out):
        W[o_val + o] = _dot_rows(rows, r1, buf, o, n, n_out)
        if order >= 1:
            W[o_grad + o * d] = _dot_rows(rows, r1, buf, size + o, n, n_out) * s0
            W[o_grad + o * d + 1] = _dot_rows(rows, r1 + nmax, buf, o, n, n_out) * s1
        if order >= 2:
            h = _dot_rows(rows, r1 + nmax, buf, size + o, n, n_out) * (s0 * s1)
            W[o_hess + o * d * d] = _dot_rows(rows, r1, buf, 2 * size + o, n, n_out) * (s0 * s0)
            W[o_hess + o * d * d + 1] = h
            W[o_hess + o * d * d + 2] = h
            W[o_hess + o * d * d + 3] = _dot_rows(rows, r1 + 2 * nmax, buf, o, n, n_out) * (s1 * s1)


@njit
def derivatives_k(axes, xi_t, x, strict, order):
    """(ok, values ``(n_out,)``, gradient ``(n_out, d)``, Hessian ``(n_out, d, d)``) at one point.

    ``order`` 0, 1 or 2 (the arrays of orders not asked for are zeros);
    derivatives are with respect to the physical inputs. Not ok (values NaN):
    a wrong number of inputs, outside (``strict``) or not finite.
    """
    d, n_out = axes.shape[0], xi_t.shape[1]
    val, grad, hess = np.full(n_out, np.nan), np.zeros((n_out, d)), np.zeros((n_out, d, d))
    if x.shape[0] != d:
        return False, val, grad, hess
    nmax, size = 1, n_out
    for j in range(d):
        nmax = max(nmax, int(axes[j, 4]))
        if j > 0:
            size *= int(axes[j, 4])
    kmax = 1 + d + d * (d + 1) // 2
    W = np.zeros(d + n_out * (1 + d + d * d) + 3 * d * nmax + 4 * kmax + 2 * kmax * size)
    W[:d] = x
    ok = fit_eval(np.ascontiguousarray(axes).reshape(-1), 0, np.ascontiguousarray(xi_t).reshape(-1), 0,
                  d, n_out, strict, order, W, 0)
    if ok:
        val[:] = W[d:d + n_out]
        grad[:, :] = W[d + n_out:d + n_out * (1 + d)].reshape(n_out, d)
        hess[:, :, :] = W[d + n_out * (1 + d):d + n_out * (1 + d + d * d)].reshape(n_out, d, d)
    return ok, val, grad, hess


_PACK_HEADER = 7


def point_pack(axes: np.ndarray, xi_t: np.ndarray, strict: bool, order: int = 1) -> np.ndarray:
    """One flat float array for :func:`point_into_k`: the fit, the input, the outputs and the work area.

    Args:
        axes: :func:`point_axes` ``(d, 5)``.
        xi_t: the fit's coefficients ``(∏N, n_outputs)``.
        strict: fail outside the accepted intervals instead of extrapolating.
        order: 0, 1 (also the gradient) or 2 (also the Hessian).

    Layout: a header (d, n_outputs, order, strict, then the offsets of axes, ξ and the work
    area of :func:`fit_eval`), then those blocks. Raises ValueError for an order other than 0, 1, 2. :func:`pack_views` gives the input and output
    blocks as arrays; one array crosses from Python into compiled code far faster than eleven.
    """
    if order not in (0, 1, 2):
        raise ValueError(f"order must be 0, 1 or 2, got {order!r}")
    axes = np.ascontiguousarray(axes, dtype=np.float64)
    xi_t = np.ascontiguousarray(xi_t, dtype=np.float64)
    d, n_out = axes.shape[0], xi_t.shape[1]
    o_ax = _PACK_HEADER
    o_xi = o_ax + axes.size
    w0 = o_xi + xi_t.size
    pack = np.zeros(w0 + fit_work_size(axes[:, 4], n_out))
    pack[:_PACK_HEADER] = d, n_out, order, float(bool(strict)), o_ax, o_xi, w0
    pack[o_ax:o_xi] = axes.reshape(-1)
    pack[o_xi:w0] = xi_t.reshape(-1)
    return pack


def pack_views(pack: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(x ``(d,)``, values ``(n_out,)``, gradient ``(n_out, d)``, Hessian ``(n_out, d, d)``): views into ``pack``.

    Args:
        pack: :func:`point_pack`'s array. Write the point into ``x`` (the inputs' units), call
            :func:`point_into_k`, read the outputs (output units, per input unit).
    """
    d, n_out, w0 = int(pack[0]), int(pack[1]), int(pack[6])
    o_val = w0 + d
    o_grad = o_val + n_out
    o_hess = o_grad + n_out * d
    return (pack[w0:o_val], pack[o_val:o_grad], pack[o_grad:o_hess].reshape(n_out, d),
            pack[o_hess:o_hess + n_out * d * d].reshape(n_out, d, d))


@njit
def point_into_k(pack):
    """The fit of a :func:`point_pack` at the point in its ``x`` block; outputs into its blocks.

    Returns ok (False: outside (strict) or not finite; the values are then NaN). The whole
    call takes one array, allocates nothing and returns one bool: the form for calling one
    point at a time from Python.
    """
    d, n_out, w0 = int(pack[0]), int(pack[1]), int(pack[6])
    ok = fit_eval(pack, int(pack[4]), pack, int(pack[5]), d, n_out, pack[3] != 0.0, int(pack[2]), pack, w0)
    if not ok:
        for o in range(n_out):
            pack[w0 + d + o] = np.nan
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


__all__ = ["derivatives_k", "derivatives_one", "fit_eval", "fit_eval_generic", "fit_work_size", "legendre_flat", "legendre_one",
           "pack_views", "point_axes", "point_into_k", "point_pack", "values_k", "values_one"]
