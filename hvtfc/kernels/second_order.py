"""Second partials of the zero-moment RK4 step with the Mach TFC model (compiled, analytic).

The full second-order backward pass needs, at every node, the second
partials of ``x⁺ = RK4(x, u, dt)`` over ``z = (x, u)``. Differencing the
exact Jacobians (:func:`hvtfc.kernels.ocp.rk4_hess_fd_batch_k`) costs twelve
Jacobian evaluations per node; here they are exact, at about the cost of
three:

- the rates of eq. 2.23 and their first and second partials over
  ``w = (x, z, θ, α, v, Q)`` at one state (:func:`zero_moment_second_w`),
  with lift and drag from
  :func:`~hvtfc.kernels.tfc_aero.trimmed_forces_second_w`;
- the chain through the four stages: with ``y_i = x + c_i dt k_(i−1)``,
  ``dk_i/dz = f_w(y_i) ∂w_i/∂z`` and
  ``d²k_i/dz² = (∂w_i/∂z)ᵀ f_ww(y_i) (∂w_i/∂z) + f_w(y_i) ∂²w_i/∂z²`` with
  ``∂²w_i/∂z² = c_i dt d²k_(i−1)/dz²``, and
  ``∂²x⁺/∂z² = dt/6 Σ_i b_i d²k_i/dz²`` (b = 1, 2, 2, 1).

States ``(5,)`` in the order (x, z [ft], θ, α [rad], v [ft/s]), the pitch
rate Q [rad/s] as the control; ``m`` [slug/ft], ``g`` [ft/s²], ``dt`` [s].
Only the zero-moment model: the full-state one keeps the differences.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels._jit import njit, njit_inline
from hvtfc.kernels.tfc_aero import trimmed_forces_second_w, work

# aero partials (z, v, α) as positions in w = (x, z, θ, α, v, Q), and the Hessian entries of
# trimmed_forces_second_w (zz, zv, zα, vv, vα, αα) as pairs of those positions
_AERO_W = (1, 4, 3)
_PAIRS = ((1, 1), (1, 4), (1, 3), (4, 4), (4, 3), (3, 3))


@njit_inline
def _less_force_hessian(M, A, row, m):
    """``M −= ∂²F/∂w² / m`` for force ``row`` of ``A`` (0 lift, 1 drag), its six (z, v, α) entries placed at w."""
    for k in range(6):
        a, b = _PAIRS[k]
        M[a, b] -= A[row, 4 + k] / m
        if a != b:
            M[b, a] -= A[row, 4 + k] / m


@njit_inline
def zero_moment_second_w(pack, W, A, da, dda, m, g, y, u, f, J, H):
    """The rates ``f`` ``(5,)``, their partials ``J`` ``(5, 6)`` and second partials ``H`` ``(5, 6, 6)``
    over ``w = (x, z, θ, α, v, Q)`` at state ``y`` and pitch rate ``u``; returns ok.

    ``W``: :func:`~hvtfc.kernels.tfc_aero.work` of ``pack``; ``A`` ``(2, 10)``: the forces' work
    area (:func:`~hvtfc.kernels.tfc_aero.trimmed_forces_second_w`); ``da`` ``(6,)``, ``dda``
    ``(6, 6)``: work arrays.
    """
    if not trimmed_forces_second_w(pack, W, y[1], y[4], y[3], A):
        return False
    J[:, :] = 0.0
    H[:, :, :] = 0.0
    v, gam = y[4], y[2] - y[3]
    c, s = math.cos(gam), math.sin(gam)
    lift, drag = A[0, 0], A[1, 0]
    acc = g * c - lift / m  # v (α̇ − Q)
    f[0], f[1], f[2] = v * c, v * s, u
    f[3] = acc / v + u
    f[4] = -drag / m - g * s
    # x' = v cos γ, z' = v sin γ, γ = θ − α
    J[0, 2], J[0, 3], J[0, 4] = -v * s, v * s, c
    J[1, 2], J[1, 3], J[1, 4] = v * c, -v * c, s
    for a, b, h0, h1 in ((2, 2, -v * c, -v * s), (3, 3, -v * c, -v * s), (2, 3, v * c, v * s),
                         (2, 4, -s, c), (3, 4, s, -c)):
        H[0, a, b], H[0, b, a] = h0, h0
        H[1, a, b], H[1, b, a] = h1, h1
    J[2, 5] = 1.0
    # α' = (g cos γ − L/m)/v + Q: its numerator's partials over w, then the quotient rule in v
    da[:] = 0.0
    dda[:, :] = 0.0
    da[2], da[3] = -g * s, g * s
    dda[2, 2], dda[3, 3], dda[2, 3], dda[3, 2] = -g * c, -g * c, g * c, g * c
    for k in range(3):
        da[_AERO_W[k]] -= A[0, 1 + k] / m
    _less_force_hessian(dda, A, 0, m)
    for a in range(6):
        J[3, a] = da[a] / v
        for b in range(6):
            h = dda[a, b] / v
            if a == 4:
                h -= da[b] / v**2
            if b == 4:
                h -= da[a] / v**2
            if a == 4 and b == 4:
                h += 2.0 * acc / v**3
            H[3, a, b] = h
    J[3, 4] -= acc / v**2
    J[3, 5] = 1.0
    # v' = −D/m − g sin γ
    J[4, 2], J[4, 3] = -g * c, g * c
    for k in range(3):
        J[4, _AERO_W[k]] -= A[1, 1 + k] / m
    H[4, 2, 2], H[4, 3, 3], H[4, 2, 3], H[4, 3, 2] = g * s, g * s, -g * s, -g * s
    _less_force_hessian(H[4], A, 1, m)
    return True


@njit
def zero_moment_rk4_second_batch_k(pack, m, g, dt, X, U, H):
    """``∂²x⁺/∂z²`` of the zero-moment RK4 step at every row, into ``H`` ``(R, 5, 6, 6)`` (z = (x, Q)); returns ok.

    ``X`` ``(R, 5)``, ``U`` ``(R, 1)``. Not ok (the rest unfinished) at the first row whose stages
    are outside the fits or the atmosphere, or not finite: the caller then differences.
    """
    R, n = X.shape
    nz = n + 1
    W, A, da, dda = work(pack), np.empty((2, 10)), np.empty(nz), np.empty((nz, nz))
    f, J, Hf = np.empty(n), np.empty((n, nz)), np.empty((n, nz, nz))
    dk, d2k = np.zeros((n, nz)), np.zeros((n, nz, nz))
    dw, d2y, y, T = np.zeros((nz, nz)), np.zeros((n, nz, nz)), np.empty(n), np.empty((n, nz))  # T: Hf[p] dw
    for r in range(R):
        u = U[r, 0]
        if not math.isfinite(u):
            return False
        H[r] = 0.0
        for st in range(4):
            cdt = (0.0 if st == 0 else (1.0 if st == 3 else 0.5)) * dt
            wgt = (1.0 if st == 0 or st == 3 else 2.0) * dt / 6.0
            for q in range(n):  # the stage's input from the previous stage (f, dk, d2k still hold it)
                y[q] = X[r, q] + cdt * f[q] if st > 0 else X[r, q]
                for a in range(nz):
                    dw[q, a] = (1.0 if q == a else 0.0) + (cdt * dk[q, a] if st > 0 else 0.0)
                    for b in range(nz):
                        d2y[q, a, b] = cdt * d2k[q, a, b] if st > 0 else 0.0
            for a in range(nz):
                dw[n, a] = 1.0 if a == n else 0.0
            if not zero_moment_second_w(pack, W, A, da, dda, m, g, y, u, f, J, Hf):
                return False
            # the rates do not depend on x (w index 0) and are linear in Q (index 5): f_w has no
            # column 0 and f_ww only the (z, θ, α, v) block, indices 1..4; θ' = Q (row 2) is linear
            for p in range(n):
                for a in range(nz):
                    acc = 0.0
                    for q in range(1, nz):
                        acc += J[p, q] * dw[q, a]
                    dk[p, a] = acc
                if p == 2:
                    for a in range(nz):
                        for b in range(nz):
                            d2k[p, a, b] = 0.0
                    continue
                for a in range(1, n):  # Hf[p] dw, rows 1..4
                    for b in range(nz):
                        acc = 0.0
                        for q in range(1, n):
                            acc += Hf[p, a, q] * dw[q, b]
                        T[a, b] = acc
                for a in range(nz):
                    for b in range(a, nz):  # symmetric: the upper triangle, mirrored
                        acc = 0.0
                        for q in range(1, n):
                            acc += dw[q, a] * T[q, b]
                        for q in range(1, n):
                            acc += J[p, q] * d2y[q, a, b]
                        d2k[p, a, b] = acc
                        d2k[p, b, a] = acc
                        H[r, p, a, b] += wgt * acc
                        if b != a:
                            H[r, p, b, a] += wgt * acc
        for p in range(n):
            for a in range(nz):
                for b in range(nz):
                    if not math.isfinite(H[r, p, a, b]):
                        return False
    return True


__all__ = ["zero_moment_rk4_second_batch_k", "zero_moment_second_w"]
