"""The Carleman embeddings of eq. A.2 and their vector fields (the thesis's appendix).

The truncated Carleman matrices (:func:`carleman_matrices`), the three lifted
systems of the appendix (:func:`lifted_system`), their fields with exact
first and second partials (:func:`lifted_field`, :func:`original_field`) and
the form the package's one RK4 step takes them in (:func:`rk4_field`). The
study itself (the OCPs, DPIP, the table) is :mod:`hvtfc.thesis.carleman`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hvtfc.errors import InputError

Array = NDArray[np.float64]


# ---------------------------------------------------------------------------
# Carleman matrices
# ---------------------------------------------------------------------------


def _ro(a: Array) -> Array:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class CarlemanMatrices:
    """The truncated Carleman matrices of eq. A.2 for one ``order``.

    ``D = diag(1..order)``, ``S[j, j+1] = j`` and ``L[j, j-1] = j`` (1-based),
    ``A = D + epsilon S`` and ``e1`` the first unit vector (all read-only).
    The truncated lifted field is ``A y + (e1 + L y) u``.
    """

    order: int
    epsilon: float
    A: Array
    D: Array
    S: Array
    L: Array
    e1: Array


def carleman_matrices(order: int, epsilon: float) -> CarlemanMatrices:
    """Build :class:`CarlemanMatrices` for the truncation ``order`` (>= 1).

    Args:
        order: truncation order (>= 1).
        epsilon: the nonlinearity ε of eq. A.2.
    """
    if int(order) != order or order < 1:
        raise InputError(f"order must be an integer >= 1, got {order!r}")
    order = int(order)
    j = np.arange(1, order + 1, dtype=float)
    D = np.diag(j)
    S = np.diag(j[:-1], 1)  # row j (1-based) has j at column j + 1
    L = np.diag(j[1:], -1)  # row j (1-based) has j at column j - 1
    e1 = np.zeros(order)
    e1[0] = 1.0
    eps = float(epsilon)
    return CarlemanMatrices(order, eps, _ro(D + eps * S), _ro(D), _ro(S), _ro(L), _ro(e1))


@dataclass(frozen=True, eq=False)
class LiftedSystem:
    """A control-affine, at most bilinear, lifted system

        y' = M0 y + B v + sum_c v_c M[c] y

    with state ``y (n,)`` and controls ``v (m,)``; ``M0 (n, n)``, ``B (n, m)``,
    ``M (m, n, n)``.  ``approach`` names the form (:data:`APPROACHES`).
    """

    approach: str
    M0: Array
    B: Array
    M: Array

    @property
    def n(self) -> int:
        return int(self.M0.shape[0])

    @property
    def m(self) -> int:
        return int(self.B.shape[1])


def lifted_system(approach: str, mats: CarlemanMatrices) -> LiftedSystem:
    """The lifted system of ``approach`` (``"bilinear"``: A.3,
    ``"lifted_controls"``: A.4, ``"feedback"``/``"feedback_literal"``: A.6).

    Args:
        approach: ``bilinear`` or ``lifted_controls``.
        mats: the :class:`CarlemanMatrices`.
    """
    n = mats.order
    if approach == "bilinear":  # y' = A y + (e1 + L y) u
        return LiftedSystem(approach, mats.A, _ro(mats.e1[:, None]), _ro(mats.L[None]))
    if approach == "lifted_controls":  # y' = A y + D u_vec
        return LiftedSystem(approach, mats.A, mats.D, _ro(np.zeros((n, n, n))))
    if approach in ("feedback", "feedback_literal"):  # y' = (k' D + eps S) y
        return LiftedSystem(approach, _ro(mats.epsilon * mats.S), _ro(np.zeros((n, 1))),
                            _ro(mats.D[None]))
    raise InputError(f"no lifted system for approach {approach!r}")


def lifted_field(system: LiftedSystem, Y: ArrayLike, V: ArrayLike, level: int = 0):
    """The lifted vector field at rows ``Y (R, n)``, ``V (R, m)``.

    ``level`` 0 returns ``f (R, n)``; 1 also the Jacobian ``J (R, n, n+m)``
    with respect to ``w = (y, v)``; 2 also the Hessian ``H (R, n, n+m, n+m)``.

    Args:
        system: the :class:`LiftedSystem`.
        Y: lifted states ``(R, n)``.
        V: lifted controls ``(R, m)``.
        level: derivative order returned (0: values).
    """
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    V = np.atleast_2d(np.asarray(V, dtype=float))
    n, m = system.n, system.m
    bil = system.M.any()
    f = Y @ system.M0.T + V @ system.B.T
    if bil:
        f = f + np.einsum("rc,cij,rj->ri", V, system.M, Y)
    if level == 0:
        return f
    R = Y.shape[0]
    J = np.empty((R, n, n + m))
    J[:, :, :n] = system.M0
    J[:, :, n:] = system.B
    if bil:
        J[:, :, :n] += np.einsum("rc,cij->rij", V, system.M)
        J[:, :, n:] += np.einsum("cij,rj->ric", system.M, Y)
    if level == 1:
        return f, J
    H = np.zeros((R, n, n + m, n + m))
    if bil:
        Mt = np.transpose(system.M, (1, 2, 0))  # (n, n, m): [i, a, c] = M[c, i, a]
        H[:, :, :n, n:] = Mt
        H[:, :, n:, :n] = np.transpose(Mt, (0, 2, 1))
    return f, J, H


def original_field(epsilon: float):
    """The field of eq. A.2, ``f(x, u) = x + eps x^2 + u``, in the form of :func:`lifted_field`.

    Args:
        epsilon: the nonlinearity ε.
    """
    eps = float(epsilon)

    def field_(X: Array, U: Array, level: int = 0):
        x = X[:, 0]
        f = (x + eps * x * x + U[:, 0])[:, None]
        if level == 0:
            return f
        R = X.shape[0]
        J = np.empty((R, 1, 2))
        J[:, 0, 0] = 1.0 + 2.0 * eps * x
        J[:, 0, 1] = 1.0
        if level == 1:
            return f, J
        H = np.zeros((R, 1, 2, 2))
        H[:, 0, 0, 0] = 2.0 * eps
        return f, J, H

    return field_


def exact_lifted_derivative(x: ArrayLike, u: ArrayLike, order: int, epsilon: float) -> Array:
    """``d(x^j)/dt = j x^(j-1) (x + eps x^2 + u)`` for ``j = 1..order``; shape ``(R, order)``.

    Args:
        x: states ``(R,)`` [-] (the scalar test system is unitless).
        u: controls ``(R,)`` [-].
        order: truncation order.
        epsilon: the nonlinearity ε.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))[:, None]
    u = np.atleast_1d(np.asarray(u, dtype=float))[:, None]
    j = np.arange(1, order + 1, dtype=float)[None, :]
    return j * x ** (j - 1) * (x + epsilon * x * x + u)


# ---------------------------------------------------------------------------
# RK4 with exact derivatives
# ---------------------------------------------------------------------------


def rk4_field(field_fn):
    """A field of this module in the form of :func:`hvtfc.dynamics.rk4.rk4_step`.

    ``field_fn(Z, U, level)`` (:func:`lifted_field`, :func:`original_field`)
    gives its partials over ``w = (z, u)``; the RK4 step takes them split
    into the state and control blocks, ``(f, fx, fu[, fxx, fxu, fuu])``.
    """

    def field(Z: Array, U: Array, order: int):
        out = field_fn(Z, U, order)
        if order == 0:
            return out
        n = Z.shape[1]
        f, J = out[0], out[1]
        if order == 1:
            return f, J[:, :, :n], J[:, :, n:]
        H = out[2]
        return f, J[:, :, :n], J[:, :, n:], H[:, :, :n, :n], H[:, :, :n, n:], H[:, :, n:, n:]

    return field


__all__ = [
    "CarlemanMatrices",
    "LiftedSystem",
    "carleman_matrices",
    "exact_lifted_derivative",
    "lifted_field",
    "lifted_system",
    "original_field",
    "rk4_field",
]
