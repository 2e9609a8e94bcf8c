"""The backward pass of DPIP and its regularisation.

:func:`augment` forms the stage terms of the augmented cost (costs, dual and
augmented-Lagrangian terms) that do not involve the value function;
:func:`stationarity` runs the exact costate recursion for the KKT error;
:func:`backward` is the one sequential Riccati-like sweep that yields the
feedback gains of controls, duals and slacks (:class:`Gains`), and
:func:`regularised_backward` / :func:`next_regularisation` own the ``Q_uu``
regularisation ``rho`` (raised on a failed factorisation or a short or failed
step, lowered after a full step).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from hvtfc.kernels._jit import FLOAT_ERRORS
from hvtfc.kernels.riccati import stationarity_k, sweep_k
from hvtfc.ocp.dpip.evaluation import Derivatives
from hvtfc.ocp.dpip.iterate import Point
from hvtfc.ocp.dpip.options import Options

__all__ = ["CholeskyFailure", "Gains", "Quad", "augment", "backward", "backward_numpy", "next_regularisation",
           "regularised_backward", "stationarity"]

Array = NDArray[np.float64]


@dataclass
class Quad:
    """Stage terms of the (augmented) cost, before the constraint folding."""

    qx: Array  # l_x + c_x' s  (+ AL)
    qu: Array
    qxx: Array
    qxu: Array
    quu: Array
    Vx: Array  # terminal
    Vxx: Array


def augment(d: Derivatives, s: Array, lam_h: Array, lam_f: Array, rho: float, full: bool) -> Quad:
    """Cost partials plus ``c' s`` and the augmented-Lagrangian terms (Gauss-Newton curvature).

    Args:
        d: the derivative bundle at the current trajectory.
        s: inequality duals ``(N-1, p)``.
        lam_h: stage equality multipliers.
        lam_f: terminal equality multipliers.
        rho: augmented-Lagrangian penalty.
        full: keep the second-order dynamics terms (``hessian="full"``).
    """
    qx = d.lx + np.einsum("kpi,kp->ki", d.cx, s)
    qu = d.lu + np.einsum("kpi,kp->ki", d.cu, s)
    qxx, qxu, quu = d.lxx.copy(), d.lxu.copy(), d.luu.copy()
    if full and d.cxx is not None:
        qxx += np.einsum("kpij,kp->kij", d.cxx, s)
        qxu += np.einsum("kpij,kp->kij", d.cxu, s)
        quu += np.einsum("kpij,kp->kij", d.cuu, s)
    if d.h.shape[1]:
        w = lam_h + rho * d.h
        qx += np.einsum("kqi,kq->ki", d.hx, w)
        qu += np.einsum("kqi,kq->ki", d.hu, w)
        qxx += rho * np.einsum("kqi,kqj->kij", d.hx, d.hx)
        qxu += rho * np.einsum("kqi,kqj->kij", d.hx, d.hu)
        quu += rho * np.einsum("kqi,kqj->kij", d.hu, d.hu)
    Vx, Vxx = d.px.copy(), d.pxx.copy()
    if d.hf.size:
        Vx += d.hfx.T @ (lam_f + rho * d.hf)
        Vxx += rho * d.hfx.T @ d.hfx
    return Quad(qx, qu, qxx, qxu, quu, Vx, Vxx)


def stationarity(d: Derivatives, Q: Quad) -> float:
    """``max |dL/du|`` with the exact costate recursion ``lam_k = q_x + f_x' lam_{k+1}``
    (compiled: :func:`hvtfc.kernels.riccati.stationarity_k`).

    Args:
        d: the derivative bundle at the current trajectory.
        Q: the cost partials (:func:`augment`'s :class:`Quad`: ``qx (N-1, n)``, ``qu (N-1, m)``, ...).
    """
    c = np.ascontiguousarray
    return float(stationarity_k(c(d.fx), c(d.fu), c(Q.qx), c(Q.qu), c(Q.Vx, dtype=float)))


class CholeskyFailure(Exception):
    """``Q_uu + rho I`` is not positive definite at some stage (or the sweep is not finite)."""


@dataclass
class Gains:
    """Feed-forward ``k`` and feedback ``K`` gains of controls ``u``, duals ``s``, slacks ``y``."""

    ku: Array
    Ku: Array
    ks: Array
    Ks: Array
    ky: Array
    Ky: Array
    dV: float


@dataclass
class _StageTerms:
    """The ``V'``-independent terms of the sweep, vectorised over nodes in ``z = (x, u)`` blocks."""

    Qz: Array  # (K, nz)
    Qzz: Array  # (K, nz, nz)
    Fz: Array  # (K, n, nz)
    FzT: Array  # (K, nz, n)
    fzz: Array | None  # (K, n, nz * nz)
    sig: Array | None  # Sigma = s / y
    rhat: Array | None


def _stage_terms(d: Derivatives, Q: Quad, s: Array, y: Array, c: Array, mu: float,
                 full: bool) -> _StageTerms:
    Qz_f = np.concatenate([Q.qx, Q.qu], axis=1)  # (K, nz)
    Qzz_f = np.concatenate([np.concatenate([Q.qxx, Q.qxu], axis=2),
                            np.concatenate([np.swapaxes(Q.qxu, 1, 2), Q.quu], axis=2)], axis=1)
    sig = rhat = None
    if c.shape[1]:
        sig = s / y
        rhat = s * (c + y) - (s * y - mu)
        cz = np.concatenate([d.cx, d.cu], axis=2)  # (K, p, nz)
        Qz_f = Qz_f + np.einsum("kpi,kp->ki", cz, rhat / y)
        Qzz_f = Qzz_f + np.matmul(np.swapaxes(cz, 1, 2), cz * sig[:, :, None])  # Σ_p cz_pi σ_p cz_pj
    Fz = np.concatenate([d.fx, d.fu], axis=2)  # (K, n, nz)
    FzT = np.ascontiguousarray(np.swapaxes(Fz, 1, 2))
    return _StageTerms(Qz_f, Qzz_f, Fz, FzT, _second_dynamics(d, full), sig, rhat)


def _second_dynamics(d: Derivatives, full: bool) -> Array | None:
    """The dynamics' second partials in ``z = (x, u)`` blocks ``(K, n, nz · nz)`` (None: not used)."""
    if not (full and d.fxx is not None):
        return None
    K, n, m = d.fu.shape
    fzz = np.concatenate([np.concatenate([d.fxx, d.fxu], axis=3),
                          np.concatenate([np.swapaxes(d.fxu, 2, 3), d.fuu], axis=3)], axis=2)
    return np.ascontiguousarray(fzz.reshape(K, n, (n + m) ** 2), dtype=float)


def _sweep_numpy(t: _StageTerms, Vx: Array, Vxx: Array, reg: float) -> tuple[Array, Array, float]:
    """The numpy sweep (the reference of the compiled one)."""
    K, n, nz = t.Fz.shape
    m = nz - n
    ku = np.empty((K, m))
    Ku = np.empty((K, m, n))
    eye = reg * np.eye(m)
    dV = 0.0
    cholesky, solve = np.linalg.cholesky, np.linalg.solve
    for k in range(K - 1, -1, -1):
        Fk, FkT = t.Fz[k], t.FzT[k]
        Qz = t.Qz[k] + FkT @ Vx
        Qzz = t.Qzz[k] + FkT @ (Vxx @ Fk)
        if t.fzz is not None:
            Qzz = Qzz + (Vx @ t.fzz[k]).reshape(Qzz.shape)
        Qx, Qu = Qz[:n], Qz[n:]
        Qxx, Qxu, Quu = Qzz[:n, :n], Qzz[:n, n:], Qzz[n:, n:]
        H = Quu + eye
        try:
            cholesky(H)
        except np.linalg.LinAlgError as exc:
            raise CholeskyFailure from exc
        rhs = np.empty((m, n + 1))
        rhs[:, 0] = Qu
        rhs[:, 1:] = Qzz[n:, :n]  # Q_ux
        sol = -solve(H, rhs)
        kk, KK = sol[:, 0], sol[:, 1:]
        ku[k], Ku[k] = kk, KK
        Quk = Quu @ kk
        dV += float(kk @ Qu + 0.5 * kk @ Quk)
        Vx = Qx + KK.T @ (Qu + Quk) + Qxu @ kk
        QxuK = Qxu @ KK
        Vxx = Qxx + QxuK + QxuK.T + KK.T @ Quu @ KK
        Vxx = 0.5 * (Vxx + Vxx.T)
    if not (np.all(np.isfinite(ku)) and np.all(np.isfinite(Ku)) and np.all(np.isfinite(Vxx))):
        raise CholeskyFailure
    return ku, Ku, dV


def backward(d: Derivatives, Q: Quad, s: Array, y: Array, c: Array, mu: float, reg: float,
             full: bool) -> Gains:
    """One backward pass with regularisation ``reg``; raises :class:`CholeskyFailure`.

    One compiled sweep (:func:`hvtfc.kernels.riccati.sweep_k`) forms each node's stage terms,
    its gains and its duals' and slacks' gains; :func:`backward_numpy` is the reference it is
    tested against.

    Args:
        d: the derivative bundle at the current trajectory.
        Q: the cost partials (:func:`augment`'s :class:`Quad`: ``qx (N-1, n)``, ``qu (N-1, m)``, ...).
        s: inequality duals ``(N-1, p)``.
        y: slacks (infeasible variant) or ``-c``.
        c: inequality values ``(N-1, p)``.
        mu: barrier parameter.
        reg: regularisation added to Q_uu.
        full: keep the second-order dynamics terms (``hessian="full"``).
    """
    K, n, m = d.fu.shape
    p = c.shape[1]
    fzz = _second_dynamics(d, full)
    has_fzz = fzz is not None
    if fzz is None:
        fzz = np.zeros((1, n, (n + m) ** 2))
    ku, Ku = np.empty((K, m)), np.empty((K, m, n))
    ks, Ks, ky, Ky = np.empty((K, p)), np.empty((K, p, n)), np.empty((K, p)), np.empty((K, p, n))
    a = np.ascontiguousarray
    try:
        status, dV = sweep_k(a(Q.qx, dtype=float), a(Q.qu, dtype=float), a(Q.qxx, dtype=float),
                             a(Q.qxu, dtype=float), a(Q.quu, dtype=float), a(d.fx, dtype=float),
                             a(d.fu, dtype=float), fzz, has_fzz, a(d.cx, dtype=float), a(d.cu, dtype=float),
                             a(s, dtype=float), a(y, dtype=float), a(c, dtype=float), float(mu),
                             a(Q.Vx, dtype=float), a(Q.Vxx, dtype=float), float(reg), ku, Ku, ks, Ks, ky, Ky)
    except FLOAT_ERRORS as exc:  # only when the kernels run as Python (NUMBA_DISABLE_JIT)
        raise CholeskyFailure from exc
    if status != 0:
        raise CholeskyFailure
    return Gains(ku, Ku, ks, Ks, ky, Ky, float(dV))


def backward_numpy(d: Derivatives, Q: Quad, s: Array, y: Array, c: Array, mu: float, reg: float,
                   full: bool) -> Gains:
    """:func:`backward` in numpy: the stage terms vectorised over nodes, then the sweep node by node
    (the reference of the compiled pass); raises :class:`CholeskyFailure`.

    Args:
        d, Q, s, y, c, mu, reg, full: as :func:`backward` (shapes ``(N-1, p)`` for ``s``, ``y``, ``c``).
    """
    t = _stage_terms(d, Q, s, y, c, mu, full)
    ku, Ku, dV = _sweep_numpy(t, Q.Vx, Q.Vxx, reg)
    K, n = Ku.shape[0], Ku.shape[2]
    if c.shape[1]:
        cuk = np.einsum("kpi,ki->kp", d.cu, ku)
        cuK = np.einsum("kpi,kij->kpj", d.cu, Ku)  # (K, p, n)
        ks = (t.rhat + s * cuk) / y
        Ks = t.sig[:, :, None] * (d.cx + cuK)
        ky = -(c + y) - cuk
        Ky = -(d.cx + cuK)
    else:
        ks = ky = np.zeros((K, 0))
        Ks = Ky = np.zeros((K, 0, n))
    return Gains(ku, Ku, ks, Ks, ky, Ky, dV)


def regularised_backward(d: Derivatives, Q: Quad, pt: Point, mu: float, reg: float,
                         opts: Options) -> tuple[Gains | None, float]:
    """Backward pass, raising ``reg`` by ``reg_factor`` until ``Q_uu + reg I`` factorises.

    Returns the gains (``None`` once ``reg`` exceeds ``reg_max``) and the
    regularisation reached.

    Args:
        d: the derivative bundle at the current trajectory.
        Q: the cost partials (:func:`augment`'s :class:`Quad`: ``qx (N-1, n)``, ``qu (N-1, m)``, ...).
        pt: the current primal-dual point.
        mu: barrier parameter.
        reg: the starting regularisation.
        opts: the solver :class:`~hvtfc.ocp.dpip.options.Options`.
    """
    full = opts.hessian == "full"
    while True:
        try:
            return backward(d, Q, pt.s, pt.y, pt.c, mu, reg, full), reg
        except CholeskyFailure:
            reg = max(opts.reg_min, reg * opts.reg_factor)
            if reg > opts.reg_max:
                return None, reg


def next_regularisation(reg: float, alpha: float | None, opts: Options) -> float:
    """Regularisation after a line search: ``alpha`` the accepted step, ``None`` on failure.

    Raised by ``reg_factor`` after a failure or a step shorter than 1/8,
    lowered by it after a full step (to zero below ``reg_min``).

    Args:
        reg: the current regularisation.
        alpha: the accepted step length [-], in (0, 1] (None: the line search failed).
        opts: the solver :class:`~hvtfc.ocp.dpip.options.Options`.
    """
    if alpha is None:
        return max(opts.reg_min, reg * opts.reg_factor)
    if alpha == 1.0:
        reg = reg / opts.reg_factor
        if reg < opts.reg_min:
            reg = 0.0
    elif alpha < 0.125:
        reg = max(opts.reg_min, reg * opts.reg_factor)
    return reg
