"""Evaluation of the problem's functions for DPIP: :class:`Evaluator` (values
with shape checks, the domain test, and every first and second partial the
backward pass needs, by the problem's callables or central finite differences)
and :class:`Derivatives`, the bundle of those partials at one trajectory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from hvtfc.errors import DomainError, InputError
from hvtfc.ocp.dpip.options import Options
from hvtfc.ocp.problem import (
    FD_REL_STEP_HESS,
    FD_REL_STEP_JAC,
    Problem,
    fd_stage_jacobian,
    fd_vector_jacobian,
)

__all__ = ["Derivatives", "Evaluator", "Reject", "fd_hessian_of_jacobian"]

Array = NDArray[np.float64]


class Reject(Exception):
    """A trial point (or a derivative bundle) is unusable; ``reason`` says why.

    Reasons: ``"domain"`` (left the model's domain), ``"numerical"``
    (non-finite values), ``"boundary"`` (fraction-to-boundary rule),
    ``"filter"`` (dominated by the filter; set by the line search).
    ``detail`` is the message shown with it.
    """

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(detail or reason)
        self.reason = reason


@dataclass
class Derivatives:
    """Partials at one trajectory, stacked over the ``K`` stages.

    Dynamics ``f`` (second partials ``None`` with ``hessian="gauss-newton"``),
    stage cost ``l``, inequalities ``c`` (second partials only if supplied and
    ``hessian="full"``), stage equalities ``h`` (value and Jacobians), terminal
    cost ``p`` and terminal equalities ``hf`` (value and Jacobian).
    """

    fx: Array
    fu: Array
    fxx: Array | None
    fxu: Array | None
    fuu: Array | None
    lx: Array
    lu: Array
    lxx: Array
    lxu: Array
    luu: Array
    cx: Array
    cu: Array
    cxx: Array | None
    cxu: Array | None
    cuu: Array | None
    h: Array
    hx: Array
    hu: Array
    px: Array
    pxx: Array
    hf: Array
    hfx: Array


def _finite(a: Array, what: str) -> Array:
    if not np.isfinite(a).all():  # (the method: this runs on every array of every iteration)
        raise Reject("numerical", f"non-finite values in {what}")
    return a


def _floats(arrays: Any) -> tuple[Array, ...]:
    return tuple(np.asarray(a, dtype=float) for a in arrays)


def fd_hessian_of_jacobian(J: Any, X: Array, U: Array, k: Array, rel: float) -> Array:
    """Central differences of a stage Jacobian ``J(X, U, k) -> (Fx (R, ..., n), Fu (R, ..., m))``.

    Returns ``H (R, ..., n + m, n + m)`` over ``z = (x, u)``, symmetrised
    (``½ (H + Hᵀ)``); the step of component j is ``rel · max(1, |z_j|)``
    (:func:`~hvtfc.ocp.problem.fd_stage_jacobian`).

    Args:
        J: the stage Jacobian function.
        X: states ``(R, n)``.
        U: controls ``(R, m)``.
        k: node indices ``(R,)``.
        rel: relative step [-].
    """
    def Jz(Xs: Array, Us: Array, ks: Array) -> Array:
        a, b = J(Xs, Us, ks)
        return np.concatenate([np.asarray(a, float), np.asarray(b, float)], axis=-1)

    Hx, Hu = fd_stage_jacobian(Jz, X, U, k, rel)  # (R, ..., nz, n), (R, ..., nz, m)
    H = np.concatenate([Hx, Hu], axis=-1)  # (R, ..., nz, nz)
    return 0.5 * (H + np.swapaxes(H, -1, -2))


class Evaluator:
    """The problem's functions at stacked nodes, checked, with finite-difference fallbacks.

    ``K`` stages, ``n`` states, ``m`` controls; the constraint counts ``p``
    (inequalities), ``q`` (stage equalities) and ``r`` (terminal equalities)
    are read off the functions by :meth:`set_sizes` at the initial trajectory.
    ``pb`` is the :class:`~hvtfc.ocp.problem.Problem`, ``opts`` the solver
    :class:`~hvtfc.ocp.dpip.options.Options`, ``m`` the number of controls.
    """

    def __init__(self, pb: Problem, opts: Options, m: int) -> None:
        self.pb = pb
        self.opts = opts
        self.n = pb.n
        self.m = m
        self.K = pb.N - 1
        self.k = np.arange(self.K)
        self.full = opts.hessian == "full"
        if not opts.finite_differences:
            self._require_derivatives()
        self.rel = FD_REL_STEP_JAC if opts.fd_rel_step is None else opts.fd_rel_step
        self.p = self.q = self.r = 0

    def _require_derivatives(self) -> None:
        pb = self.pb
        missing = [
            name
            for name, need in (
                ("dynamics_jac", True),
                ("dynamics_hess", self.full),
                ("stage_cost_grad", True),
                ("stage_cost_hess", True),
                ("terminal_cost_grad", pb.terminal_cost is not None),
                ("terminal_cost_hess", pb.terminal_cost is not None),
                ("ineq_jac", pb.ineq is not None),
                ("eq_jac", pb.eq is not None),
                ("terminal_eq_jac", pb.terminal_eq is not None),
            )
            if need and getattr(pb, name) is None
        ]
        if missing:
            raise InputError(
                "finite_differences=False but these derivatives are missing: " + ", ".join(missing)
            )

    def set_sizes(self, X: Array, U: Array) -> None:
        """Read the constraint counts off the functions at the initial trajectory.

        Args:
            X: initial states ``(N, n)``.
            U: initial controls ``(N-1, m)``.
        """
        pb = self.pb
        Xs = X[:-1]

        def width(F: Any, name: str) -> int:
            v = np.asarray(F(Xs, U, self.k), dtype=float)
            if v.ndim != 2 or v.shape[0] != self.K:
                raise InputError(f"{name} returned shape {v.shape}, expected ({self.K}, ·)")
            return int(v.shape[1])

        self.p = 0 if pb.ineq is None else width(pb.ineq, "ineq")
        self.q = 0 if pb.eq is None else width(pb.eq, "eq")
        self.r = 0 if pb.terminal_eq is None else int(np.atleast_1d(pb.terminal_eq(X[-1])).size)

    # -- values ---------------------------------------------------------------
    def step(self, x: Array, u: Array, k: int) -> Array:
        """The next state from ``x`` under ``u`` at node ``k`` (checked).

        Args:
            x: state ``(n,)``.
            u: control ``(m,)``.
            k: node index.
        """
        if self.pb.dynamics_point is not None:  # the problem's single-state step (a float kernel)
            return np.asarray(self.pb.dynamics_point(x, u, k), dtype=float)
        out = np.asarray(self.pb.dynamics(x[None, :], u[None, :], np.array([k])), dtype=float)
        if out.shape != (1, self.n):
            raise InputError(f"dynamics returned shape {out.shape}, expected (1, {self.n})")
        return out[0]

    def stage_cost(self, X: Array, U: Array) -> Array:
        """The stage costs ``(N-1,)`` (checked).

        Args:
            X: states of the stage nodes ``(N-1, n)``.
            U: controls ``(N-1, m)``.
        """
        v = np.asarray(self.pb.stage_cost(X, U, self.k), dtype=float)
        if v.shape != (self.K,):
            raise InputError(f"stage_cost returned shape {v.shape}, expected ({self.K},)")
        return v

    def terminal_cost(self, x: Array) -> float:
        """The terminal cost at the last state ``x`` ``(n,)`` (0 without one)."""
        return 0.0 if self.pb.terminal_cost is None else float(self.pb.terminal_cost(x))

    def ineq(self, X: Array, U: Array) -> Array:
        """The stage inequalities ``(N-1, p)`` (checked).

        Args:
            X: states of the stage nodes ``(N-1, n)``.
            U: controls ``(N-1, m)``.
        """
        if self.p == 0:
            return np.zeros((self.K, 0))
        v = np.asarray(self.pb.ineq(X, U, self.k), dtype=float)
        if v.shape != (self.K, self.p):
            raise InputError(f"ineq returned shape {v.shape}, expected ({self.K}, {self.p})")
        return v

    def eq(self, X: Array, U: Array) -> Array:
        """The stage equalities ``(N-1, q)`` (checked).

        Args:
            X: states of the stage nodes ``(N-1, n)``.
            U: controls ``(N-1, m)``.
        """
        if self.q == 0:
            return np.zeros((self.K, 0))
        v = np.asarray(self.pb.eq(X, U, self.k), dtype=float)
        if v.shape != (self.K, self.q):
            raise InputError(f"eq returned shape {v.shape}, expected ({self.K}, {self.q})")
        return v

    def terminal_eq(self, x: Array) -> Array:
        """The terminal equalities ``(r,)`` at the last state ``x`` ``(n,)`` (empty without them)."""
        if self.r == 0:
            return np.zeros(0)
        return np.atleast_1d(np.asarray(self.pb.terminal_eq(x), dtype=float))

    def trial_step(self, x: Array, u: Array, k: int) -> Array:
        """:meth:`step` for a line-search trial: a model refusing a value it computed itself
        from finite ``x``, ``u`` (an overflow inside the RK4 stages) is a :class:`Reject`.

        Args:
            x: state ``(n,)``.
            u: control ``(m,)``.
            k: node index.
        """
        try:
            return self.step(x, u, k)
        except InputError as exc:
            if "returned shape" in str(exc) or not (np.all(np.isfinite(x))
                                                    and np.all(np.isfinite(u))):
                raise
            raise Reject("numerical", f"the dynamics refused a finite step: {exc}") from exc

    def in_domain(self, X: Array, U: Array) -> bool:
        """Whether the trajectory passes the problem's domain check.

        Args:
            X: states ``(N, n)``.
            U: controls ``(N-1, m)``.
        """
        if self.pb.in_domain is None:
            return True
        try:
            return bool(np.all(self.pb.in_domain(X, U)))
        except DomainError:
            return False

    # -- derivatives ----------------------------------------------------------
    def _jac(self, F: Any, J: Any, X: Array, U: Array) -> tuple[Array, Array]:
        if J is not None:
            a, b = J(X, U, self.k)
            return np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        return fd_stage_jacobian(F, X, U, self.k, self.rel)

    def _hess_from_jac(self, J: Any, analytic: bool, X: Array, U: Array) -> Array:
        """Differences of a stage Jacobian ``J -> (Fx (R, ..., n), Fu (R, ..., m))``."""
        rel = self.opts.fd_rel_step_hess
        if rel is None:
            rel = FD_REL_STEP_JAC if analytic else FD_REL_STEP_HESS
        return fd_hessian_of_jacobian(J, X, U, self.k, rel)

    def _dynamics_terms(self, Xs: Array, U: Array) -> tuple[Array, ...]:
        pb, n = self.pb, self.n
        fx, fu = self._jac(pb.dynamics, pb.dynamics_jac, Xs, U)
        fxx = fxu = fuu = None
        if self.full:
            if pb.dynamics_hess is not None:
                fxx, fxu, fuu = _floats(pb.dynamics_hess(Xs, U, self.k))
            else:
                if pb.dynamics_jac is not None:
                    J, analytic = pb.dynamics_jac, True
                else:
                    def J(A: Array, B: Array, kk: Array) -> tuple[Array, Array]:
                        return fd_stage_jacobian(pb.dynamics, A, B, kk, self.rel)
                    analytic = False
                H = self._hess_from_jac(J, analytic, Xs, U)  # (K, n, nz, nz)
                fxx, fxu, fuu = H[..., :n, :n], H[..., :n, n:], H[..., n:, n:]
        return fx, fu, fxx, fxu, fuu

    def _stage_cost_terms(self, Xs: Array, U: Array) -> tuple[Array, ...]:
        pb, n = self.pb, self.n
        if pb.stage_cost_grad is not None:
            lx, lu = _floats(pb.stage_cost_grad(Xs, U, self.k))
            grad = pb.stage_cost_grad
            g_analytic = True
        else:
            def grad(A: Array, B: Array, kk: Array) -> tuple[Array, Array]:
                return fd_stage_jacobian(pb.stage_cost, A, B, kk, self.rel)
            lx, lu = grad(Xs, U, self.k)
            g_analytic = False
        if pb.stage_cost_hess is not None:
            lxx, lxu, luu = _floats(pb.stage_cost_hess(Xs, U, self.k))
        else:
            H = self._hess_from_jac(grad, g_analytic, Xs, U)
            lxx, lxu, luu = H[:, :n, :n], H[:, :n, n:], H[:, n:, n:]
        return lx, lu, lxx, lxu, luu

    def _ineq_terms(self, Xs: Array, U: Array) -> tuple[Any, ...]:
        pb = self.pb
        cxx = cxu = cuu = None
        if self.p:
            cx, cu = self._jac(pb.ineq, pb.ineq_jac, Xs, U)
            if self.full and pb.ineq_hess is not None:
                cxx, cxu, cuu = _floats(pb.ineq_hess(Xs, U, self.k))
        else:
            cx, cu = np.zeros((self.K, 0, self.n)), np.zeros((self.K, 0, self.m))
        return cx, cu, cxx, cxu, cuu

    def _eq_terms(self, Xs: Array, U: Array) -> tuple[Array, ...]:
        h = self.eq(Xs, U)
        if self.q:
            hx, hu = self._jac(self.pb.eq, self.pb.eq_jac, Xs, U)
        else:
            hx, hu = np.zeros((self.K, 0, self.n)), np.zeros((self.K, 0, self.m))
        return h, hx, hu

    def _terminal_cost_terms(self, xN: Array) -> tuple[Array, Array]:
        pb, n = self.pb, self.n
        if pb.terminal_cost is None:
            return np.zeros(n), np.zeros((n, n))
        if pb.terminal_cost_grad is not None:
            px = np.asarray(pb.terminal_cost_grad(xN), dtype=float).reshape(n)
            tg = pb.terminal_cost_grad
            rel_h = FD_REL_STEP_JAC
        else:
            def tg(x: Array) -> Array:
                return fd_vector_jacobian(pb.terminal_cost, x, self.rel)
            px = tg(xN)
            rel_h = FD_REL_STEP_HESS
        if pb.terminal_cost_hess is not None:
            pxx = np.asarray(pb.terminal_cost_hess(xN), dtype=float).reshape(n, n)
        else:
            rel_h = rel_h if self.opts.fd_rel_step_hess is None else self.opts.fd_rel_step_hess
            pxx = fd_vector_jacobian(tg, xN, rel_h)
            pxx = 0.5 * (pxx + pxx.T)
        return px, pxx

    def _terminal_eq_terms(self, xN: Array) -> tuple[Array, Array]:
        n = self.n
        hf = self.terminal_eq(xN)
        if not self.r:
            return hf, np.zeros((0, n))
        if self.pb.terminal_eq_jac is not None:
            hfx = np.asarray(self.pb.terminal_eq_jac(xN), dtype=float).reshape(self.r, n)
        else:
            hfx = fd_vector_jacobian(self.terminal_eq, xN, self.rel).reshape(self.r, n)
        return hf, hfx

    def derivatives(self, X: Array, U: Array) -> Derivatives:
        """Every partial at the trajectory ``(X, U)``, shape- and finiteness-checked.

        Raises :class:`Reject` (``"numerical"``) on non-finite partials and
        :class:`~hvtfc.errors.DomainError` if an evaluation leaves the domain.

        Args:
            X: states ``(N, n)``.
            U: controls ``(N-1, m)``.
        """
        Xs, xN = X[:-1], X[-1]
        d = Derivatives(*self._dynamics_terms(Xs, U), *self._stage_cost_terms(Xs, U),
                        *self._ineq_terms(Xs, U), *self._eq_terms(Xs, U),
                        *self._terminal_cost_terms(xN), *self._terminal_eq_terms(xN))
        self._check(d)
        return d

    def _check(self, d: Derivatives) -> None:
        K, n, m, p = self.K, self.n, self.m, self.p
        expected = {
            "fx": (K, n, n), "fu": (K, n, m), "lx": (K, n), "lu": (K, m),
            "lxx": (K, n, n), "lxu": (K, n, m), "luu": (K, m, m),
            "cx": (K, p, n), "cu": (K, p, m),
        }
        if d.fxx is not None:
            expected.update(fxx=(K, n, n, n), fxu=(K, n, n, m), fuu=(K, n, m, m))
        if d.cxx is not None:
            expected.update(cxx=(K, p, n, n), cxu=(K, p, n, m), cuu=(K, p, m, m))
        for name, shape in expected.items():
            arr = getattr(d, name)
            if arr.shape != shape:
                raise InputError(f"derivative {name} has shape {arr.shape}, expected {shape}")
            _finite(arr, name)
        for name in ("hx", "hu", "px", "pxx", "hfx"):
            _finite(getattr(d, name), name)
