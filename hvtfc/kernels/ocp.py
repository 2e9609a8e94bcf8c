"""The DPIP inner loops for the built-in problems with the Mach TFC model (compiled).

The solver's forward pass rolls a candidate step out node by node,

    u_k = ū_k + step · k_k + K_k (x_k − x̄_k),   x_(k+1) = RK4(x_k, u_k),

and its derivative evaluation needs the RK4 step and its Jacobians at every
node of a trajectory. For the two equations of motion with the ``tfc`` aero
model (:mod:`hvtfc.kernels.tfc_aero`) these loops run here, in compiled
code, with the arithmetic of :func:`hvtfc.kernels.trajectory.tfc_rates_k`
(the rates) and :func:`hvtfc.kernels.dynamics.tfc_rk4_into` (the step with its
first derivatives), the same numbers as the array path
(:func:`hvtfc.dynamics.rk4.rk4_step`) to rounding.

Every kernel reports how far it got instead of deciding an unusual case: a
rollout returns the number of nodes it completed (the solver's node-by-node
loop redoes the rest and raises or rejects as it always does), a batch
returns False when any row is not plainly computable (a fit's strict domain,
the atmosphere's range, a non-finite value), and its caller then evaluates
the whole batch with the array path.

Arguments shared by all: ``pack`` (:func:`~hvtfc.kernels.tfc_aero.make_pack`),
``full_state`` (eq. 2.1 with the elevon as control, else eq. 2.23 with the
pitch rate), ``m`` [slug/ft], ``iyy`` [slug·ft²/ft], ``g`` [ft/s²], ``dt`` [s].
States ``(n,)`` in the order (x, z [ft], θ, α [rad], v [ft/s][, Q [rad/s]]),
one control per node.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from hvtfc.kernels._jit import njit, njit_inline
from hvtfc.kernels.dynamics import combine_k, rk4_work, tfc_rk4_into
from hvtfc.kernels.tfc_aero import work
from hvtfc.kernels.trajectory import inside_k, tfc_rates_w


@njit_inline
def rk4_values_into(pack, W, full_state, m, iyy, g, x, u, dt, xn, k1, k2, k3, k4, xs):
    """One RK4 step of ``dt`` from ``x`` with ``u`` held, into ``xn``; work arrays ``k1..k4``, ``xs`` ``(n,)``.

    ``W``: the pack's work area (:func:`~hvtfc.kernels.tfc_aero.work`).

    Returns ok (False: some stage's aero is not computable, or a rate not finite).
    """
    n = x.size
    half = 0.5 * dt
    if not tfc_rates_w(pack, W, full_state, m, iyy, g, x, u, k1)[0]:
        return False
    for i in range(n):
        xs[i] = x[i] + half * k1[i]
    if not tfc_rates_w(pack, W, full_state, m, iyy, g, xs, u, k2)[0]:
        return False
    for i in range(n):
        xs[i] = x[i] + half * k2[i]
    if not tfc_rates_w(pack, W, full_state, m, iyy, g, xs, u, k3)[0]:
        return False
    for i in range(n):
        xs[i] = x[i] + dt * k3[i]
    if not tfc_rates_w(pack, W, full_state, m, iyy, g, xs, u, k4)[0]:
        return False
    combine_k(x, k1, k2, k3, k4, dt, xn)
    return True


@njit_inline
def _feedback_control(X, U, ku, Ku, step, Xn, Un, k):
    """Node ``k``'s trial control ``U_k + step k_k + K_k (Xn_k − X_k)``, also written into ``Un[k, 0]``."""
    du = 0.0
    for i in range(X.shape[1]):
        du += Ku[k, 0, i] * (Xn[k, i] - X[k, i])
    un = U[k, 0] + step * ku[k, 0] + du
    Un[k, 0] = un
    return un


@njit_inline
def _finite_row(A, r):
    """Whether every entry of row ``r`` of ``A`` is finite."""
    for i in range(A.shape[1]):
        if not math.isfinite(A[r, i]):
            return False
    return True


@njit_inline
def feedback_rollout_k(pack, full_state, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un):
    """The forward pass of one line-search trial; returns the nodes completed (``K`` for all).

    ``X`` ``(K + 1, n)``, ``U`` ``(K, 1)``: the current trajectory; ``ku``
    ``(K, 1)``, ``Ku`` ``(K, 1, n)``: the backward pass's gains; ``step``: the
    effective step length. Fills ``Xn[0 .. j]`` and ``Un[0 .. j − 1]`` for the
    ``j`` nodes it completes; it stops at the first node whose control or
    next state is not finite, or whose step is not computable.
    """
    K, n = U.shape[0], X.shape[1]
    W = work(pack)
    k1, k2, k3, k4, xs = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        Xn[0, i] = X[0, i]
    for k in range(K):
        un = _feedback_control(X, U, ku, Ku, step, Xn, Un, k)
        if not math.isfinite(un):
            return k
        if not rk4_values_into(pack, W, full_state, m, iyy, g, Xn[k], un, dt, Xn[k + 1], k1, k2, k3, k4, xs):
            return k
        if not _finite_row(Xn, k + 1):
            return k
    return K


@njit_inline
def feedback_rollout_jac_k(pack, full_state, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un, Fx, Fu):
    """:func:`feedback_rollout_k` that also writes each completed node's RK4 Jacobians ``Fx[k]``, ``Fu[k]``.

    ``Fx`` ``(K, n, n)``, ``Fu`` ``(K, n, 1)``: the derivatives the solver
    needs next at an accepted trial, from the same stage evaluations as the
    step itself (:func:`~hvtfc.kernels.dynamics.tfc_rk4_into`, whose ``x⁺``
    is :func:`rk4_values_into`'s to the bit); returns the nodes completed.
    """
    K, n = U.shape[0], X.shape[1]
    W = work(pack)
    wk = rk4_work(n)
    for i in range(n):
        Xn[0, i] = X[0, i]
    for k in range(K):
        un = _feedback_control(X, U, ku, Ku, step, Xn, Un, k)
        if not math.isfinite(un):
            return k
        if not tfc_rk4_into(pack, W, wk, full_state, m, iyy, g, Xn[k], un, dt, Xn[k + 1], Fx[k], Fu[k]):
            return k
        if not _finite_row(Xn, k + 1):
            return k
    return K


@njit_inline
def rk4_batch_k(pack, full_state, m, iyy, g, dt, X, U, Xn):
    """The RK4 step at every row of ``X`` ``(R, n)`` with ``U`` ``(R, 1)``, into ``Xn``; returns ok (all rows)."""
    R, n = X.shape
    W = work(pack)
    k1, k2, k3, k4, xs = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for r in range(R):
        if not math.isfinite(U[r, 0]):
            return False
        if not rk4_values_into(pack, W, full_state, m, iyy, g, X[r], U[r, 0], dt, Xn[r], k1, k2, k3, k4, xs):
            return False
    return True


@njit_inline
def rk4_jac_batch_k(pack, full_state, m, iyy, g, dt, X, U, Xn, Fx, Fu):
    """The RK4 step and its Jacobians ``Fx`` ``(R, n, n)``, ``Fu`` ``(R, n, 1)`` at every row; returns ok."""
    R = X.shape[0]
    W = work(pack)
    wk = rk4_work(X.shape[1])
    for r in range(R):
        if not math.isfinite(U[r, 0]):
            return False
        if not tfc_rk4_into(pack, W, wk, full_state, m, iyy, g, X[r], U[r, 0], dt, Xn[r], Fx[r], Fu[r]):
            return False
    return True


@njit
def rk4_hess_fd_batch_k(pack, full_state, m, iyy, g, dt, X, U, rel, H):
    """Central differences of the exact RK4 Jacobians, symmetrised, into ``H`` ``(R, n, n + 1, n + 1)``.

    The arithmetic of the solver's array fallback (``fd_stage_jacobian`` of
    the Jacobian ``[Fx, Fu]`` over ``z = (x, u)``): the step of component j is
    ``rel · max(1, |z_j|)``, ``H[r, i, a, b] = ½ (D[i, a, b] + D[i, b, a])``
    with ``D[i, a, j]`` the difference of ``∂x⁺_i/∂z_a`` along ``z_j``.
    Returns ok (every perturbed Jacobian computable).
    """
    R, n = X.shape
    W = work(pack)
    wk = rk4_work(n)
    nz = n + 1
    D = np.empty((n, nz, nz))
    z = np.empty(nz)
    xp, xm, xn = np.empty(n), np.empty(n), np.empty(n)
    fxp, fup, fxm, fum = np.empty((n, n)), np.empty((n, 1)), np.empty((n, n)), np.empty((n, 1))
    for r in range(R):
        for j in range(nz):
            z[j] = X[r, j] if j < n else U[r, 0]
        for j in range(nz):
            h = rel * max(1.0, abs(z[j]))
            zp = z[j] + h
            zm = z[j] - h
            for i in range(n):  # element by element (no array assignment: see tfc_rk4_into)
                xp[i], xm[i] = X[r, i], X[r, i]
            up, um = U[r, 0], U[r, 0]
            if j < n:
                xp[j], xm[j] = zp, zm
            else:
                up, um = zp, zm
            if not (tfc_rk4_into(pack, W, wk, full_state, m, iyy, g, xp, up, dt, xn, fxp, fup)
                    and tfc_rk4_into(pack, W, wk, full_state, m, iyy, g, xm, um, dt, xn, fxm, fum)):
                return False
            den = 2.0 * h
            for i in range(n):
                for a in range(n):
                    D[i, a, j] = (fxp[i, a] - fxm[i, a]) / den
                D[i, n, j] = (fup[i, 0] - fum[i, 0]) / den
        for i in range(n):
            for a in range(nz):
                for b in range(nz):
                    H[r, i, a, b] = 0.5 * (D[i, a, b] + D[i, b, a])
    return True


# One entry point per model, called from Python: each hands its model down as a literal, so
# the first solve of a zero-moment problem compiles no full-state fit, and the other way round
# (:func:`hvtfc.kernels._jit.model_switch`). Arguments: those above without ``full_state``.
@njit
def feedback_rollout_zero_moment_k(pack, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un):
    """:func:`feedback_rollout_k` of the zero-moment model."""
    return feedback_rollout_k(pack, False, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un)


@njit
def feedback_rollout_full_k(pack, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un):
    """:func:`feedback_rollout_k` of the full-state model."""
    return feedback_rollout_k(pack, True, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un)


@njit
def feedback_rollout_jac_zero_moment_k(pack, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un, Fx, Fu):
    """:func:`feedback_rollout_jac_k` of the zero-moment model."""
    return feedback_rollout_jac_k(pack, False, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un, Fx, Fu)


@njit
def feedback_rollout_jac_full_k(pack, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un, Fx, Fu):
    """:func:`feedback_rollout_jac_k` of the full-state model."""
    return feedback_rollout_jac_k(pack, True, m, iyy, g, dt, X, U, ku, Ku, step, Xn, Un, Fx, Fu)


@njit
def rk4_batch_zero_moment_k(pack, m, iyy, g, dt, X, U, Xn):
    """:func:`rk4_batch_k` of the zero-moment model."""
    return rk4_batch_k(pack, False, m, iyy, g, dt, X, U, Xn)


@njit
def rk4_batch_full_k(pack, m, iyy, g, dt, X, U, Xn):
    """:func:`rk4_batch_k` of the full-state model."""
    return rk4_batch_k(pack, True, m, iyy, g, dt, X, U, Xn)


@njit
def rk4_jac_batch_zero_moment_k(pack, m, iyy, g, dt, X, U, Xn, Fx, Fu):
    """:func:`rk4_jac_batch_k` of the zero-moment model."""
    return rk4_jac_batch_k(pack, False, m, iyy, g, dt, X, U, Xn, Fx, Fu)


@njit
def rk4_jac_batch_full_k(pack, m, iyy, g, dt, X, U, Xn, Fx, Fu):
    """:func:`rk4_jac_batch_k` of the full-state model."""
    return rk4_jac_batch_k(pack, True, m, iyy, g, dt, X, U, Xn, Fx, Fu)


class ModelKernels(NamedTuple):
    """The per-model entry points of one equation of motion: (rollout, step, jacobians, rollout_jac)."""

    rollout: Callable
    step: Callable
    jacobians: Callable
    rollout_jac: Callable


#: the entry points by ``full_state``
BY_MODEL = {
    False: ModelKernels(feedback_rollout_zero_moment_k, rk4_batch_zero_moment_k, rk4_jac_batch_zero_moment_k,
                        feedback_rollout_jac_zero_moment_k),
    True: ModelKernels(feedback_rollout_full_k, rk4_batch_full_k, rk4_jac_batch_full_k, feedback_rollout_jac_full_k),
}


@njit
def inside_limits_k(lim, atm, full_state, X, U):
    """Whether every node of ``X`` ``(K + 1, n)`` is inside the limits ``lim``, node ``r`` with control
    ``U[min(r, K − 1), 0]`` (the last state with the last control): :func:`~hvtfc.kernels.trajectory.inside_k`
    at each node (``lim`` of :func:`~hvtfc.kernels.trajectory.limits_array`, ``atm`` of
    :func:`~hvtfc.kernels.atmosphere.atmosphere_params`)."""
    K = U.shape[0]
    for r in range(X.shape[0]):
        if not inside_k(lim, atm, X[r], U[min(r, K - 1), 0], full_state):
            return False
    return True


__all__ = [
    "BY_MODEL",
    "ModelKernels",
    "feedback_rollout_full_k",
    "feedback_rollout_jac_full_k",
    "feedback_rollout_jac_k",
    "feedback_rollout_jac_zero_moment_k",
    "feedback_rollout_k",
    "feedback_rollout_zero_moment_k",
    "inside_limits_k",
    "rk4_batch_full_k",
    "rk4_batch_k",
    "rk4_batch_zero_moment_k",
    "rk4_hess_fd_batch_k",
    "rk4_jac_batch_full_k",
    "rk4_jac_batch_k",
    "rk4_jac_batch_zero_moment_k",
    "rk4_values_into",
]
