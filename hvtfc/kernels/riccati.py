"""The backward-pass recursion of DPIP (compiled): one Riccati-like sweep k = K-1 .. 0.

The kernel of :func:`hvtfc.ocp.dpip.backward.backward` on the matrices it is
given (any problem: the cost, dynamics and inequality partials come from the
problem's functions). Per node, in ``z = (x, u)`` blocks, with the
inequalities ``c ≤ 0`` (duals ``s``, slacks ``y``, barrier ``μ``) folded in::

    r̂ = s (c + y) − (s y − μ),   Σ = s / y
    q_z += c_zᵀ (r̂ / y),          q_zz += c_zᵀ Σ c_z
    Q_z  = q_z + F_zᵀ V_x,        Q_zz = q_zz + F_zᵀ V_xx F_z (+ V_x · f_zz, full Hessians)
    [k K] = -(Q_uu + reg I)⁻¹ [Q_u  Q_ux],   dV += kᵀQ_u + ½ kᵀQ_uu k
    V_x  = Q_x + Kᵀ(Q_u + Q_uu k) + Q_xu k,  V_xx = sym(Q_xx + Q_xu K + (Q_xu K)ᵀ + Kᵀ Q_uu K)

and the duals' and slacks' gains from the controls' (:func:`_dual_gains`).
:func:`hvtfc.ocp.dpip.backward.backward_numpy` is the numpy reference.
The factorisation test is a Cholesky of ``Q_uu + reg I`` (a pivot that is
not positive, or NaN, fails: LAPACK's rule, on the lower triangle as numpy's);
the solve is Gaussian elimination with partial pivoting on the whole matrix
(numpy's ``solve``), so a not quite symmetric ``Q_uu`` gives the same gains.
Small dense loops, no BLAS: the matrices are a few states by a few controls.
Returns a status: 0 done, 1 not positive definite at some node, 2 not finite.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels._jit import njit, njit_inline


@njit_inline
def _positive_definite(h, lfac):
    """Cholesky of the lower triangle of ``h`` into ``lfac``; False at a pivot not > 0 (or NaN)."""
    m = h.shape[0]
    for j in range(m):
        s = h[j, j]
        for p in range(j):
            s -= lfac[j, p] * lfac[j, p]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        lfac[j, j] = d
        for i in range(j + 1, m):
            s = h[i, j]
            for p in range(j):
                s -= lfac[i, p] * lfac[j, p]
            lfac[i, j] = s / d
    return True


@njit_inline
def _solve(h, rhs):
    """``h X = rhs`` in place of ``rhs`` (and ``h``) by Gaussian elimination with partial pivoting."""
    m, nc = rhs.shape
    for j in range(m):
        piv = j
        for i in range(j + 1, m):
            if abs(h[i, j]) > abs(h[piv, j]):
                piv = i
        if piv != j:
            for c in range(m):
                h[j, c], h[piv, c] = h[piv, c], h[j, c]
            for c in range(nc):
                rhs[j, c], rhs[piv, c] = rhs[piv, c], rhs[j, c]
        for i in range(j + 1, m):
            f = h[i, j] / h[j, j]
            for c in range(j, m):
                h[i, c] -= f * h[j, c]
            for c in range(nc):
                rhs[i, c] -= f * rhs[j, c]
    for i in range(m - 1, -1, -1):
        for c in range(nc):
            s = rhs[i, c]
            for p in range(i + 1, m):
                s -= h[i, p] * rhs[p, c]
            rhs[i, c] = s / h[i, i]


@njit_inline
def _q_terms(qz, qzz, fz, fzz, has_fzz, vx, vxx, tmp):
    """Q_z, Q_zz of one node into ``qz``, ``qzz`` (already holding q_z, q_zz); ``tmp`` (n, nz)."""
    n, nz = fz.shape
    for i in range(nz):
        s = 0.0
        for p in range(n):
            s += fz[p, i] * vx[p]
        qz[i] += s
    for p in range(n):  # tmp = V_xx F_z
        for j in range(nz):
            s = 0.0
            for r in range(n):
                s += vxx[p, r] * fz[r, j]
            tmp[p, j] = s
    for i in range(nz):
        for j in range(nz):
            s = 0.0
            for p in range(n):
                s += fz[p, i] * tmp[p, j]
            if has_fzz:
                for p in range(n):
                    s += vx[p] * fzz[p, i * nz + j]
            qzz[i, j] += s


@njit_inline
def _value_update(qz, qzz, kk, kmat, n, vx, vxx):
    """V_x, V_xx of the node before, from its Q terms and gains (the symmetrised V_xx)."""
    m = kk.size
    quk = np.zeros(m)
    for a in range(m):
        for b in range(m):
            quk[a] += qzz[n + a, n + b] * kk[b]
    dv = 0.0
    for a in range(m):
        dv += kk[a] * qz[n + a] + 0.5 * kk[a] * quk[a]
    for i in range(n):
        s = qz[i]
        for a in range(m):
            s += kmat[a, i] * (qz[n + a] + quk[a]) + qzz[i, n + a] * kk[a]
        vx[i] = s
    for i in range(n):
        for j in range(n):
            s = qzz[i, j]
            for a in range(m):
                s += qzz[i, n + a] * kmat[a, j] + qzz[j, n + a] * kmat[a, i]
                for b in range(m):
                    s += kmat[a, i] * qzz[n + a, n + b] * kmat[b, j]
            vxx[i, j] = s
    for i in range(n):
        for j in range(i + 1, n):
            v = 0.5 * (vxx[i, j] + vxx[j, i])
            vxx[i, j] = v
            vxx[j, i] = v
    return dv


@njit_inline
def _node_terms(k, qx, qu, qxx, qxu, quu, fx, fu, cx, cu, s, y, c, mu, qz, qzz, fz, cz, rh, w, sig):
    """Node ``k``'s stage terms in ``z = (x, u)`` blocks into ``qz``, ``qzz``, ``fz`` (and ``r̂``, ``r̂/y``, ``Σ``):
    the cost terms with the inequalities folded in, ``Q_z += c_zᵀ r̂/y``, ``Q_zz += c_zᵀ Σ c_z``."""
    n, m, p = qx.shape[1], qu.shape[1], s.shape[1]
    for i in range(n):
        qz[i] = qx[k, i]
        for j in range(n):
            qzz[i, j] = qxx[k, i, j]
            fz[i, j] = fx[k, i, j]
        for a in range(m):
            qzz[i, n + a] = qxu[k, i, a]
            qzz[n + a, i] = qxu[k, i, a]
            fz[i, n + a] = fu[k, i, a]
    for a in range(m):
        qz[n + a] = qu[k, a]
        for b in range(m):
            qzz[n + a, n + b] = quu[k, a, b]
    for q in range(p):  # r̂ = s (c + y) − (s y − μ), Σ = s / y
        sq, yq = s[k, q], y[k, q]
        rh[q] = sq * (c[k, q] + yq) - (sq * yq - mu)
        w[q] = rh[q] / yq
        sig[q] = sq / yq
        for i in range(n):
            cz[q, i] = cx[k, q, i]
        for a in range(m):
            cz[q, n + a] = cu[k, q, a]
    nz = n + m
    for i in range(nz):
        acc = 0.0
        for q in range(p):
            acc += cz[q, i] * w[q]
        qz[i] += acc
        for j in range(nz):
            acc = 0.0
            for q in range(p):
                acc += cz[q, i] * (cz[q, j] * sig[q])
            qzz[i, j] += acc


@njit_inline
def _dual_gains(k, ku, kmat, cx, cu, s, y, c, rh, sig, ks, Ks, ky, Ky):
    """Node ``k``'s dual and slack gains from its control gains: with ``c_u k`` and ``c_x + c_u K``,
    ``k_s = (r̂ + s c_u k)/y``, ``K_s = Σ (c_x + c_u K)``, ``k_y = −(c + y) − c_u k``, ``K_y = −(c_x + c_u K)``."""
    m, n, p = ku.shape[1], kmat.shape[2], s.shape[1]
    for q in range(p):
        cuk = 0.0
        for a in range(m):
            cuk += cu[k, q, a] * ku[k, a]
        yq = y[k, q]
        ks[k, q] = (rh[q] + s[k, q] * cuk) / yq
        ky[k, q] = -(c[k, q] + yq) - cuk
        for j in range(n):
            acc = cx[k, q, j]
            for a in range(m):
                acc += cu[k, q, a] * kmat[k, a, j]
            Ks[k, q, j] = sig[q] * acc
            Ky[k, q, j] = -acc


@njit
def sweep_k(qx, qu, qxx, qxu, quu, fx, fu, fzz_all, has_fzz, cx, cu, s, y, c, mu, vx0, vxx0, reg,
            ku, kmat_all, ks, Ks, ky, Ky):
    """(status, dV): the whole backward pass over K nodes, the inequalities folded in at each node.

    The stage terms (``qx`` ``(K, n)``, ``qu`` ``(K, m)``, ``qxx``, ``qxu``, ``quu``), the
    dynamics Jacobians (``fx``, ``fu``; ``fzz_all`` ``(K, n, nz²)`` when ``has_fzz``), the
    inequality Jacobians ``cx`` ``(K, p, n)``, ``cu`` ``(K, p, m)`` with duals ``s``, slacks
    ``y`` and values ``c`` ``(K, p)`` at barrier ``mu``; the terminal ``vx0``, ``vxx0``. Writes
    the control gains ``ku`` ``(K, m)``, ``kmat_all`` ``(K, m, n)`` and the dual and slack gains
    ``ks``, ``ky`` ``(K, p)``, ``Ks``, ``Ky`` ``(K, p, n)``.
    """
    nk, n = qx.shape
    m, p = qu.shape[1], s.shape[1]
    nz = n + m
    vx, vxx = vx0.copy(), vxx0.copy()
    qz, qzz, fz = np.empty(nz), np.empty((nz, nz)), np.empty((n, nz))
    cz, rh, w, sig = np.empty((p, nz)), np.empty(p), np.empty(p), np.empty(p)
    tmp, h, rhs, lfac = np.empty((n, nz)), np.empty((m, m)), np.empty((m, n + 1)), np.zeros((m, m))
    dv = 0.0
    for k in range(nk - 1, -1, -1):
        _node_terms(k, qx, qu, qxx, qxu, quu, fx, fu, cx, cu, s, y, c, mu, qz, qzz, fz, cz, rh, w, sig)
        _q_terms(qz, qzz, fz, fzz_all[k if has_fzz else 0], has_fzz, vx, vxx, tmp)
        for a in range(m):
            for b in range(m):
                h[a, b] = qzz[n + a, n + b] + (reg if a == b else 0.0)
            rhs[a, 0] = qz[n + a]
            for j in range(n):
                rhs[a, 1 + j] = qzz[n + a, j]
        if not _positive_definite(h, lfac):
            return 1, dv
        _solve(h, rhs)
        for a in range(m):
            ku[k, a] = -rhs[a, 0]
            for j in range(n):
                kmat_all[k, a, j] = -rhs[a, 1 + j]
        dv += _value_update(qz, qzz, ku[k], kmat_all[k], n, vx, vxx)
        _dual_gains(k, ku, kmat_all, cx, cu, s, y, c, rh, sig, ks, Ks, ky, Ky)
    for arr in (ku.ravel(), kmat_all.ravel(), vxx.ravel()):
        for v in arr:
            if not math.isfinite(v):
                return 2, dv
    return 0, dv


@njit
def stationarity_k(fx, fu, qx, qu, vx):
    """``max_k |q_u,k + f_u,kᵀ λ_(k+1)|`` with the costate ``λ_k = q_x,k + f_x,kᵀ λ_(k+1)``, ``λ_K = vx``.

    The compiled form of :func:`hvtfc.ocp.dpip.backward.stationarity` (the
    same sums, node by node from the last): ``fx`` ``(K, n, n)``, ``fu``
    ``(K, n, m)``, ``qx`` ``(K, n)``, ``qu`` ``(K, m)``, ``vx`` ``(n,)``.
    """
    K, n = qx.shape
    m = qu.shape[1]
    lam = vx.copy()
    nxt = np.empty(n)
    worst = 0.0
    for k in range(K - 1, -1, -1):
        for j in range(m):
            g = qu[k, j]
            for i in range(n):
                g += fu[k, i, j] * lam[i]
            worst = max(worst, abs(g))  # (a NaN never wins, as in Python's max)
        for j in range(n):
            acc = qx[k, j]
            for i in range(n):
                acc += fx[k, i, j] * lam[i]
            nxt[j] = acc
        for j in range(n):
            lam[j] = nxt[j]
    return worst


@njit
def linear_rollout_k(fx, fu, ku, Ku, dx, du):
    """The backward pass's step on the linearised dynamics, into ``dx`` ``(K + 1, n)``, ``du`` ``(K, m)``.

    ``du_k = k_k + K_k dx_k``, ``dx_(k+1) = f_x,k dx_k + f_u,k du_k`` from ``dx_0 = 0``:
    the first-order prediction of a full step's change of states and controls
    (``fx`` ``(K, n, n)``, ``fu`` ``(K, n, m)``, ``ku`` ``(K, m)``, ``Ku`` ``(K, m, n)``).
    Linear in the step: a step ``t`` changes them by ``t dx``, ``t du``.
    """
    K, n = fx.shape[0], fx.shape[1]
    m = fu.shape[2]
    for i in range(n):
        dx[0, i] = 0.0
    for k in range(K):
        for a in range(m):
            v = ku[k, a]
            for i in range(n):
                v += Ku[k, a, i] * dx[k, i]
            du[k, a] = v
        for i in range(n):
            v = 0.0
            for j in range(n):
                v += fx[k, i, j] * dx[k, j]
            for a in range(m):
                v += fu[k, i, a] * du[k, a]
            dx[k + 1, i] = v


__all__ = ["linear_rollout_k", "stationarity_k", "sweep_k"]
