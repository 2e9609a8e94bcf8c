"""The RK4 step of a model with the Mach TFC aerodynamics, in compiled code, for the solver.

:class:`CompiledStep` gives the discrete dynamics ``x⁺ = RK4(x, u, dt)`` of a
:class:`~hvtfc.dynamics.FullState` or :class:`~hvtfc.dynamics.ZeroMoment`
model whose aero model is :class:`~hvtfc.aero.surrogate.MachTFCAero` in the
forms an optimal-control problem asks for (:mod:`hvtfc.ocp.problem`): the
step of a batch of nodes, its exact Jacobians, central differences of those
Jacobians (the second partials of the full backward pass) and the forward
rollout of a line-search trial (:mod:`hvtfc.kernels.ocp`).

The array path (:meth:`Dynamics.rk4_step <hvtfc.dynamics.Dynamics.rk4_step>`
and its finite differences) stays the reference: a batch the kernels cannot
finish (a strict fit's domain, the atmosphere's range, a value that is not
finite) is evaluated by it whole, so errors and edge cases are its own; a
rollout stops where the kernel stops and the solver's node-by-node loop goes
on from there. ``tests/ocp/test_compiled.py`` holds each form to the
array path.
"""

from __future__ import annotations

import numpy as np

from hvtfc.aero.surrogate import MachTFCAero
from hvtfc.dynamics.models import Dynamics, FullState, ZeroMoment
from hvtfc.kernels._jit import FLOAT_ERRORS
from hvtfc.kernels.atmosphere import atmosphere_params
from hvtfc.kernels.ocp import BY_MODEL, inside_limits_k, rk4_hess_fd_batch_k
from hvtfc.kernels.second_order import zero_moment_rk4_second_batch_k
from hvtfc.kernels.tfc_aero import trimmed_t_max_batch_k
from hvtfc.kernels.trajectory import limits_array
from hvtfc.ocp.dpip.evaluation import fd_hessian_of_jacobian

__all__ = ["CompiledStep", "trimmed_t_max"]


class CompiledStep:
    """The compiled RK4 step of ``dyn`` over ``dt`` [s] (use :meth:`for_model`, which checks eligibility).

    Args:
        dyn: a :class:`~hvtfc.dynamics.FullState` or :class:`~hvtfc.dynamics.ZeroMoment`
            model (exactly those classes) with the Mach TFC aero model.
        dt: the step [s].
        exact_second: :meth:`hessians` of the zero-moment model exact
            (:mod:`hvtfc.kernels.second_order`) instead of differenced.

    Attributes:
        exact_second: whether :meth:`hessians` is exact (False for the full-state model,
            whatever was asked).
    """

    def __init__(self, dyn: Dynamics, dt: float, exact_second: bool = True) -> None:
        self.dyn = dyn
        self.dt = float(dt)
        self.full = type(dyn) is FullState
        self.exact_second = bool(exact_second) and not self.full
        self._args = (dyn.aero.forces_pack(), self.full, float(dyn.mass),
                      float(dyn.iyy) if self.full else 0.0, float(dyn.g), self.dt)
        self._kernels = BY_MODEL[self.full]  # the model's own entry points take the rest of _args
        self._model_args = self._args[:1] + self._args[2:]
        self._atm = atmosphere_params(dyn.aero.atmosphere)
        self._lims = limits_array(dyn.limits, self.full)

    @classmethod
    def for_model(cls, dyn: Dynamics, dt: float, exact_second: bool = True) -> CompiledStep | None:
        """A :class:`CompiledStep` for ``dyn`` when the kernels cover it, else None.

        Args:
            dyn: the equations of motion with their aero model.
            dt: the step [s].
            exact_second: exact second partials where the kernels have them (the zero-moment model).
        """
        if type(dyn) not in (FullState, ZeroMoment) or type(dyn.aero) is not MachTFCAero:
            return None
        return cls(dyn, dt, exact_second)

    def step(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """``x⁺`` ``(R, n)`` at rows ``X`` ``(R, n)`` [state units], ``U`` ``(R, 1)`` [control unit]."""
        X, U = _rows(X, U)
        Xn = np.empty_like(X)
        if _run(self._kernels.step, *self._model_args, X, U, Xn):
            return Xn
        return self.dyn.rk4_step(X, U, self.dt)

    def jacobians(self, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(Fx (R, n, n), Fu (R, n, 1))``: the exact partials of :meth:`step` at rows ``X``, ``U``."""
        X, U = _rows(X, U)
        R, n = X.shape
        Xn, Fx, Fu = np.empty_like(X), np.empty((R, n, n)), np.empty((R, n, 1))
        if _run(self._kernels.jacobians, *self._model_args, X, U, Xn, Fx, Fu):
            return Fx, Fu
        return self.dyn.rk4_step(X, U, self.dt, jacobian=True)[1:]

    def hessians(self, X: np.ndarray, U: np.ndarray, rel: float):
        """``(Fxx, Fxu, Fuu)``: exact (:attr:`exact_second`) or by central differences of :meth:`jacobians`.

        The differences (relative step ``rel``, symmetrised) are the arithmetic of the solver's
        own fallback (:func:`hvtfc.ocp.problem.fd_stage_jacobian` of the Jacobian), also where
        the exact kernel cannot finish a batch; shapes ``(R, n, n, n)``, ``(R, n, n, 1)``,
        ``(R, n, 1, 1)``.

        Args:
            X: states ``(R, n)``.
            U: controls ``(R, 1)``.
            rel: relative step of the differences (step of component j: ``rel · max(1, |z_j|)``).
        """
        X, U = _rows(X, U)
        R, n = X.shape
        H = np.empty((R, n, n + 1, n + 1))
        pack, _, m, _, g, dt = self._args
        if self.exact_second and _run(zero_moment_rk4_second_batch_k, pack, m, g, dt, X, U, H):
            return H[..., :n, :n], H[..., :n, n:], H[..., n:, n:]
        if not _run(rk4_hess_fd_batch_k, *self._args, X, U, float(rel), H):
            H = fd_hessian_of_jacobian(lambda A, B, _k: self.jacobians(A, B), X, U, np.arange(X.shape[0]), rel)
        return H[..., :n, :n], H[..., :n, n:], H[..., n:, n:]

    def point(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``x⁺`` ``(n,)`` of one state ``x`` ``(n,)`` and control ``u`` ``(1,)``."""
        return self.step(np.asarray(x, dtype=float)[None], np.asarray(u, dtype=float).reshape(1, 1))[0]

    def rollout(self, X, U, ku, Ku, step: float, Xn, Un, Fx=None, Fu=None) -> int:
        """The compiled forward pass of a trial (:func:`hvtfc.kernels.ocp.feedback_rollout_k`).

        Fills ``Xn`` ``(K + 1, n)`` and ``Un`` ``(K, 1)`` for the nodes it
        completes and returns their count (0 when the kernels run as Python
        and meet a float error: the caller's loop then does every node).
        The nodes of a completed rollout are :meth:`step`'s own numbers
        (the same kernel arithmetic): ``step(Xn[:-1], Un) == Xn[1:]`` to the bit.
        With ``Fx``, ``Fu`` it also writes each completed node's
        :meth:`jacobians` (:func:`~hvtfc.kernels.ocp.feedback_rollout_jac_k`),
        the same numbers to the bit, from the same stage evaluations.

        Args:
            X: current states ``(K + 1, n)``.
            U: current controls ``(K, 1)``.
            ku: feedforward gains ``(K, 1)``.
            Ku: feedback gains ``(K, 1, n)``.
            step: effective step length.
            Xn: trial states ``(K + 1, n)``, written.
            Un: trial controls ``(K, 1)``, written.
            Fx: the Jacobians ``(K, n, n)`` w.r.t. the state, written (None: not computed).
            Fu: the Jacobians ``(K, n, 1)`` w.r.t. the control, written with ``Fx``.
        """
        try:
            if Fx is not None:
                return int(self._kernels.rollout_jac(*self._model_args, X, U, ku, Ku, float(step), Xn, Un, Fx, Fu))
            return int(self._kernels.rollout(*self._model_args, X, U, ku, Ku, float(step), Xn, Un))
        except FLOAT_ERRORS:
            return 0

    def inside(self, X: np.ndarray, U: np.ndarray) -> bool | None:
        """Whether every node of ``X`` ``(K + 1, n)`` with ``U`` ``(K, 1)`` is inside the model's limits.

        The compiled twin of :meth:`Dynamics.violations <hvtfc.dynamics.Dynamics.violations>`
        over the nodes (the last state with the last control), by
        :meth:`~hvtfc.dynamics.Dynamics.inside_one`'s arithmetic at each; None (the caller
        asks the array path) only when the kernels run as Python and meet a float error.
        """
        X = np.ascontiguousarray(X[:, : self.dyn.n], dtype=np.float64)
        U = np.ascontiguousarray(U, dtype=np.float64).reshape(-1, 1)
        try:
            return bool(inside_limits_k(self._lims, self._atm, self.full, X, U))
        except FLOAT_ERRORS:
            return None


def trimmed_t_max(aero, z, v, alpha) -> tuple[np.ndarray, np.ndarray] | None:
    """T_max [R] of ``aero``'s trimmed fit and its partials ``(R, 3)`` over (z, v, α), compiled; None where the
    kernel cannot finish the batch (or ``aero`` is not the Mach TFC model), for the array path.

    Args:
        aero: the aero model (compiled only for :class:`~hvtfc.aero.surrogate.MachTFCAero`).
        z: altitudes ``(R,)`` [ft].
        v: airspeeds ``(R,)`` [ft/s].
        alpha: angles of attack ``(R,)`` [rad].
    """
    if type(aero) is not MachTFCAero:
        return None
    z, v, alpha = (np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in (z, v, alpha))
    t, jac = np.empty(z.size), np.empty((z.size, 3))
    return (t, jac) if _run(trimmed_t_max_batch_k, aero.temperature_pack(), z, v, alpha, t, jac) else None


def _rows(X, U):
    """C-contiguous, writable float rows: a read-only array (the problem's frozen x0) would make
    numba compile a second copy of every kernel it reaches, about 2 s of a new user's first solve."""
    X = np.ascontiguousarray(X, dtype=np.float64)
    U = np.ascontiguousarray(U, dtype=np.float64).reshape(X.shape[0], 1)
    return (X if X.flags.writeable else X.copy()), (U if U.flags.writeable else U.copy())


def _run(kernel, *args) -> bool:
    try:
        return bool(kernel(*args))
    except FLOAT_ERRORS:  # only when the kernels run as Python (NUMBA_DISABLE_JIT)
        return False
