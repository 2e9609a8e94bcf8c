"""Discrete-time optimal control problems for the DPIP solver.

A problem has ``N`` nodes: states ``X[k]`` for ``k = 0 .. N-1`` (array
``(N, n)``) and controls ``U[k]`` for the ``K = N - 1`` stages ``k = 0 .. N-2``
(array ``(K, m)``), linked by ``X[k+1] = f(X[k], U[k], k)`` from a fixed
initial state ``X[0] = x0``.  It minimises

    J = sum_{k=0}^{N-2} l(X[k], U[k], k) + lf(X[N-1])

subject to stage inequalities ``g(X[k], U[k], k) <= 0`` (``p`` per stage),
stage equalities ``h(X[k], U[k], k) = 0`` (``q`` per stage) and terminal
equalities ``hf(X[N-1]) = 0`` (``r`` of them).

Calling convention
------------------
Every *stage* callable is vectorised over nodes: it receives ``X`` of shape
``(R, n)``, ``U`` of shape ``(R, m)`` and ``k`` of shape ``(R,)`` (integer node
indices, row ``i`` belongs to node ``k[i]``) and returns arrays whose leading
axis has length ``R``.  ``R`` is *not* always ``N - 1``: the forward rollout
calls the dynamics one node at a time (``R = 1``) and the finite-difference
fallbacks call them on stacked perturbed copies (``R = 2 (n+m) (N-1)``), so a
callable must use ``k`` (never the row position) for node-dependent behaviour.

Shapes returned (``R`` rows):

===================  ==========================================================
``dynamics``         ``(R, n)``
``dynamics_jac``     ``(fx (R, n, n), fu (R, n, m))``
``dynamics_hess``    ``(fxx (R, n, n, n), fxu (R, n, n, m), fuu (R, n, m, m))``,
                     ``fxx[r, i, a, b] = d2 f_i / dx_a dx_b``
``stage_cost``       ``(R,)``
``stage_cost_grad``  ``(lx (R, n), lu (R, m))``
``stage_cost_hess``  ``(lxx (R, n, n), lxu (R, n, m), luu (R, m, m))``
``ineq``             ``(R, p)`` (``g <= 0``)
``ineq_jac``         ``(gx (R, p, n), gu (R, p, m))``
``ineq_hess``        ``(gxx (R, p, n, n), gxu (R, p, n, m), guu (R, p, m, m))``
``eq``               ``(R, q)``
``eq_jac``           ``(hx (R, q, n), hu (R, q, m))``
===================  ==========================================================

Terminal callables take one state ``x`` of shape ``(n,)``:
``terminal_cost(x) -> float``, ``terminal_cost_grad(x) -> (n,)``,
``terminal_cost_hess(x) -> (n, n)``, ``terminal_eq(x) -> (r,)``,
``terminal_eq_jac(x) -> (r, n)``.

Any derivative left ``None`` is obtained by central finite differences,
vectorised across nodes (one stacked call per derivative), unless the solver
option ``finite_differences`` is off.

Node-dependent constraints
--------------------------
The number of inequality constraints ``p`` is the same at every stage.  A
constraint that is inactive at a node (e.g. a zone that only exists over an
interval) should return a fixed negative value there (``-1.0`` is a good
choice) with zero Jacobian; its dual then goes to zero and it has no effect.
Switching a constraint on and off by the *state* (rather than by ``k``) makes
the problem discontinuous; smooth the switch or freeze it per iteration in the
caller.

State constraints
-----------------
A constraint ``c(x) <= 0`` on a state alone has no ``u``-Jacobian at its own
node, so it cannot shape that node's control.  :func:`next_state_constraint`
imposes it on ``X[k+1]`` through ``X[k+1] = f(X[k], U[k], k)`` as the stage
constraint ``c(f(X[k], U[k], k), k+1) <= 0`` with chain-rule Jacobians; this
covers nodes ``1 .. N-1`` (node 0 is fixed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hvtfc.errors import InputError

__all__ = [
    "LastBatchMemo",
    "Problem",
    "StageFn",
    "check_problem",
    "control_box_constraint",
    "fd_stage_jacobian",
    "fd_vector_jacobian",
    "infeasibility",
    "next_state_constraint",
    "rollout",
    "stack_constraints",
]

Array = NDArray[np.float64]
StageFn = Callable[[Array, Array, NDArray[np.int_]], Any]
"""A stage callable ``F(X (R, n), U (R, m), k (R,)) -> array(s) with leading axis R``."""

_EPS = np.finfo(float).eps
FD_REL_STEP_JAC = _EPS ** (1.0 / 3.0)
"""Default relative step of a first central difference (about 6e-6)."""
FD_REL_STEP_HESS = _EPS ** (1.0 / 4.0)
"""Default relative step when differencing a finite-difference Jacobian (about 1.2e-4)."""

_OPTIONAL_CALLABLES = (
    "dynamics_point", "terminal_cost", "dynamics_jac", "dynamics_hess", "stage_cost_grad",
    "stage_cost_hess", "terminal_cost_grad", "terminal_cost_hess", "ineq", "ineq_jac", "ineq_hess",
    "eq", "eq_jac", "terminal_eq", "terminal_eq_jac", "in_domain", "feedback_rollout",
)


@dataclass(frozen=True, eq=False)
class Problem:
    """A discrete-time optimal control problem (see the module docstring).

    Parameters
    ----------
    x0:
        Initial state, shape ``(n,)``; fixed.
    N:
        Number of nodes (``N >= 2``); there are ``N - 1`` controls.
    dynamics:
        ``f(X, U, k) -> X_next``, vectorised over nodes.
    dynamics_point:
        Optional ``f(x (n,), u (m,), k: int) -> x_next (n,)`` for one state,
        the same numbers as ``dynamics`` (typically a single-point float
        kernel); the rollouts call it instead of ``dynamics`` with ``R = 1``.
    stage_cost:
        ``l(X, U, k) -> (R,)``.
    terminal_cost:
        ``lf(x) -> float`` on the last state; ``None`` means zero.
    dynamics_jac, dynamics_hess:
        Partials of ``f``; ``None`` means finite differences.  The second
        partials are used only with ``hessian="full"``.
    stage_cost_grad, stage_cost_hess, terminal_cost_grad, terminal_cost_hess:
        Partials of the costs; ``None`` means finite differences.
    ineq, ineq_jac, ineq_hess:
        Stage inequalities ``g <= 0`` and partials.  ``ineq_hess`` is
        optional and, when given, used only with ``hessian="full"``;
        otherwise the constraint curvature is dropped (Gauss-Newton in the
        constraints), which changes the convergence rate, not the solution.
    eq, eq_jac:
        Stage equalities ``h = 0`` and Jacobians (augmented Lagrangian).
    terminal_eq, terminal_eq_jac:
        Terminal equalities ``hf(x_{N-1}) = 0`` and Jacobian (augmented
        Lagrangian).
    in_domain:
        Optional domain check ``in_domain(X (N, n), U (N-1, m))`` on a whole
        trajectory, returning a bool or a bool array (all must be true) or
        raising :class:`~hvtfc.errors.DomainError`.  The solver never accepts
        a trajectory that fails it.
    name:
        Label used in messages.
    feedback_rollout:
        Optional fast (compiled) forward pass of a line-search trial,
        ``(X, U, ku, Ku, step, Xn, Un) -> j``: fills ``Xn[:j+1]``, ``Un[:j]`` with
        ``Un[k] = U[k] + step ku[k] + Ku[k] (Xn[k] - X[k])``, ``Xn[k+1] = f(Xn[k], Un[k], k)``
        and returns ``j``; the solver steps nodes ``j ..`` itself, so it may stop anywhere.
    ineq_names, eq_names, terminal_eq_names:
        Optional labels of the rows of ``ineq``, ``eq`` and ``terminal_eq``
        (used in messages, e.g. "infeasible: constraint ``name`` stays
        violated by ..."); rows without a label are called ``ineq[i]`` etc.
    """

    x0: Array
    N: int
    dynamics: StageFn
    stage_cost: StageFn
    terminal_cost: Callable[[Array], float] | None = None
    dynamics_jac: StageFn | None = None
    dynamics_hess: StageFn | None = None
    stage_cost_grad: StageFn | None = None
    stage_cost_hess: StageFn | None = None
    terminal_cost_grad: Callable[[Array], Array] | None = None
    terminal_cost_hess: Callable[[Array], Array] | None = None
    ineq: StageFn | None = None
    ineq_jac: StageFn | None = None
    ineq_hess: StageFn | None = None
    eq: StageFn | None = None
    eq_jac: StageFn | None = None
    terminal_eq: Callable[[Array], Array] | None = None
    terminal_eq_jac: Callable[[Array], Array] | None = None
    in_domain: Callable[[Array, Array], Any] | None = None
    name: str = "ocp"
    dynamics_point: Callable[[Array, Array, int], Array] | None = None
    ineq_names: Sequence[str] | None = None
    eq_names: Sequence[str] | None = None
    terminal_eq_names: Sequence[str] | None = None
    feedback_rollout: Callable[..., int] | None = None

    def __post_init__(self) -> None:
        x0 = np.array(self.x0, dtype=float)
        if x0.ndim != 1 or x0.size == 0:
            raise InputError(f"{self.name}: x0 must be a non-empty 1-D array, got shape {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise InputError(f"{self.name}: x0 has non-finite entries")
        x0.setflags(write=False)
        object.__setattr__(self, "x0", x0)
        if isinstance(self.N, bool) or not isinstance(self.N, (int, np.integer)) or self.N < 2:
            raise InputError(f"{self.name}: N must be an integer >= 2, got {self.N!r}")
        object.__setattr__(self, "N", int(self.N))
        for attr in ("dynamics", "stage_cost"):
            if not callable(getattr(self, attr)):
                raise InputError(f"{self.name}: {attr} must be callable")
        for attr in _OPTIONAL_CALLABLES:
            val = getattr(self, attr)
            if val is not None and not callable(val):
                raise InputError(f"{self.name}: {attr} must be callable or None")
        if self.ineq is None and (self.ineq_jac is not None or self.ineq_hess is not None):
            raise InputError(f"{self.name}: ineq_jac/ineq_hess given without ineq")
        if self.eq is None and self.eq_jac is not None:
            raise InputError(f"{self.name}: eq_jac given without eq")
        if self.terminal_eq is None and self.terminal_eq_jac is not None:
            raise InputError(f"{self.name}: terminal_eq_jac given without terminal_eq")

    @property
    def n(self) -> int:
        """State dimension."""
        return int(self.x0.size)

    @property
    def nodes(self) -> NDArray[np.int_]:
        """Stage node indices ``0 .. N-2``."""
        return np.arange(self.N - 1)


# ---------------------------------------------------------------------------
# Checking a problem's functions at the boundary of the solver
# ---------------------------------------------------------------------------


def _shape_text(shape: tuple) -> str:
    return "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"


def _expect(problem: Problem, what: str, got: Any, shapes: tuple, names: str) -> Any:
    """Compare ``got`` (an array or a tuple of arrays) against ``shapes`` (None = any size on that axis)."""
    parts = got if len(shapes) > 1 else (got,)
    if len(shapes) > 1 and (not isinstance(got, (tuple, list)) or len(got) != len(shapes)):
        raise InputError(f"{problem.name}: {what} must return a tuple of {len(shapes)} arrays {names}, "
                         f"got {type(got).__name__}")
    sizes = []
    for part, want in zip(parts, shapes):
        try:
            arr = np.asarray(part, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{problem.name}: {what} must return numbers {names}, got {type(part).__name__}") from None
        if want == () and arr.size == 1:
            sizes.append(())
            continue
        if want == (None,) and arr.ndim == 0:
            arr = arr.reshape(1)
        if arr.ndim != len(want) or any(w is not None and a != w for a, w in zip(arr.shape, want)):
            want_text = _shape_text(tuple("p" if w is None else w for w in want))
            raise InputError(f"{problem.name}: {what} must return {names} of shape {want_text}, "
                             f"got {_shape_text(arr.shape)}")
        sizes.append(arr.shape)
    return sizes


def check_problem(problem: Problem, U: ArrayLike) -> None:
    """Call each of ``problem``'s functions once at ``x0`` and check what it returns.

    The stage functions get two rows (nodes 0 and 1, both at ``x0`` with the
    first controls ``U`` ``(N - 1, m)``), the terminal ones ``x0``. A function that returns the
    wrong shape (or the wrong number of arrays) raises a one-line
    :class:`~hvtfc.errors.InputError` naming it and what it must return, before
    the solver reshapes anything. Exceptions the functions raise themselves
    pass through.
    """
    U = np.asarray(U, dtype=float)
    n, m = problem.n, U.shape[1]
    K = problem.N - 1
    k = np.array([0, min(1, K - 1)])
    X = np.repeat(problem.x0[None], 2, axis=0)
    Us = np.repeat(U[:1], 2, axis=0)
    pb = problem
    sig = "(X (R, n), U (R, m), k (R,))"
    _expect(pb, f"dynamics{sig}", pb.dynamics(X, Us, k), ((2, n),), "the next states X (R, n)")
    if pb.dynamics_point is not None:
        _expect(pb, "dynamics_point(x (n,), u (m,), k)", pb.dynamics_point(problem.x0, U[0], 0), ((n,),),
                "the next state x (n,)")
    _expect(pb, f"stage_cost{sig}", pb.stage_cost(X, Us, k), ((2,),), "one cost per row (R,)")
    checks = [
        ("dynamics_jac", ((2, n, n), (2, n, m)), "(fx (R, n, n), fu (R, n, m))"),
        ("dynamics_hess", ((2, n, n, n), (2, n, n, m), (2, n, m, m)),
         "(fxx (R, n, n, n), fxu (R, n, n, m), fuu (R, n, m, m))"),
        ("stage_cost_grad", ((2, n), (2, m)), "(lx (R, n), lu (R, m))"),
        ("stage_cost_hess", ((2, n, n), (2, n, m), (2, m, m)), "(lxx (R, n, n), lxu (R, n, m), luu (R, m, m))"),
    ]
    for attr, shapes, names in checks:
        fn = getattr(pb, attr)
        if fn is not None:
            _expect(pb, f"{attr}{sig}", fn(X, Us, k), shapes, names)
    for attr, jac, letter in (("ineq", "ineq_jac", "g"), ("eq", "eq_jac", "h")):
        fn = getattr(pb, attr)
        if fn is None:
            continue
        (shape,) = _expect(pb, f"{attr}{sig}", fn(X, Us, k), ((2, None),), f"{letter} (R, {'p' if letter == 'g' else 'q'})")
        p = shape[1]
        if getattr(pb, jac) is not None:
            _expect(pb, f"{jac}{sig}", getattr(pb, jac)(X, Us, k), ((2, p, n), (2, p, m)),
                    f"({letter}x (R, {p}, n), {letter}u (R, {p}, m))")
    x = problem.x0
    if pb.terminal_cost is not None:
        _expect(pb, "terminal_cost(x (n,))", pb.terminal_cost(x), ((),), "a scalar")
    if pb.terminal_cost_grad is not None:
        _expect(pb, "terminal_cost_grad(x (n,))", pb.terminal_cost_grad(x), ((n,),), "the gradient (n,)")
    if pb.terminal_cost_hess is not None:
        _expect(pb, "terminal_cost_hess(x (n,))", pb.terminal_cost_hess(x), ((n, n),), "the Hessian (n, n)")
    if pb.terminal_eq is not None:
        (shape,) = _expect(pb, "terminal_eq(x (n,))", pb.terminal_eq(x), ((None,),), "hf (r,)")
        if pb.terminal_eq_jac is not None:
            _expect(pb, "terminal_eq_jac(x (n,))", pb.terminal_eq_jac(x), ((shape[0], n),), f"(r, n) = ({shape[0]}, {n})")


def _row_name(names: Sequence[str] | None, kind: str, i: int) -> str:
    return str(names[i]) if names is not None and i < len(names) else f"{kind}[{i}]"


def infeasibility(problem: Problem, c: ArrayLike, h: ArrayLike, hf: ArrayLike,
                  ineq_tol: float = 0.0, eq_tol: float = 1e-8) -> str | None:
    """``"infeasible: constraint X stays violated by Y at node k"`` for the worst violation, or None.

    ``c (K, p)``, ``h (K, q)`` and ``hf (r,)`` are the inequality, stage-equality and
    terminal-equality values at the returned point; an inequality counts as
    violated above ``ineq_tol``, an equality when ``|h|`` is above ``eq_tol`` (both in the
    constraint's own, possibly scaled, unit); ``problem``'s names label X, Y is in that unit.
    """
    worst: tuple[float, str] | None = None
    c, h, hf = (np.asarray(a, dtype=float) for a in (c, h, hf))
    if c.size and float(np.max(c)) > ineq_tol:
        k, i = np.unravel_index(int(np.argmax(c)), c.shape)
        worst = (float(c[k, i]), f"{_row_name(problem.ineq_names, 'ineq', int(i))} (g <= 0) at stage {int(k)}")
    if h.size and float(np.max(np.abs(h))) > eq_tol:
        k, i = np.unravel_index(int(np.argmax(np.abs(h))), h.shape)
        if worst is None or abs(h[k, i]) > worst[0]:
            worst = (float(abs(h[k, i])), f"{_row_name(problem.eq_names, 'eq', int(i))} (h = 0) at stage {int(k)}")
    if hf.size and float(np.max(np.abs(hf))) > eq_tol:
        i = int(np.argmax(np.abs(hf)))
        if worst is None or abs(hf[i]) > worst[0]:
            label = _row_name(problem.terminal_eq_names, "terminal_eq", i)
            worst = (float(abs(hf[i])), f"{label} (= 0) at the last node")
    if worst is None:
        return None
    return f"infeasible: constraint {worst[1]} stays violated by {worst[0]:.3g}"


# ---------------------------------------------------------------------------
# Finite differences
# ---------------------------------------------------------------------------


def _steps(Z: Array, rel: float) -> Array:
    return rel * np.maximum(1.0, np.abs(Z))


def fd_stage_jacobian(
    F: StageFn, X: ArrayLike, U: ArrayLike, k: ArrayLike, rel_step: float | None = None
) -> tuple[Array, Array]:
    """Central-difference Jacobians of a stage function, vectorised across nodes.

    ``F`` at ``X``, ``U``, ``k`` returns an array of shape ``(R, ...)``; the result is
    ``(Fx (R, ..., n), Fu (R, ..., m))``.  All ``2 (n + m)`` perturbed copies
    are stacked along the node axis and evaluated in ONE call of ``F``; the
    step of component ``j`` at row ``i`` is ``rel_step * max(1, |z_ij|)``.
    """
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float)
    k = np.asarray(k)
    rel = FD_REL_STEP_JAC if rel_step is None else float(rel_step)
    R, n = X.shape
    m = U.shape[1]
    nz = n + m
    Z = np.concatenate([X, U], axis=1)  # (R, nz)
    H = _steps(Z, rel)  # (R, nz)
    # stack: (2, nz, R, nz) -> rows
    P = np.broadcast_to(Z, (2, nz, R, nz)).copy()
    idx = np.arange(nz)
    P[0, idx, :, idx] += H.T
    P[1, idx, :, idx] -= H.T
    P = P.reshape(2 * nz * R, nz)
    kk = np.tile(k, 2 * nz)
    out = np.asarray(F(P[:, :n], P[:, n:], kk), dtype=float)
    out = out.reshape((2, nz, R) + out.shape[1:])
    D = (out[0] - out[1]) / (2.0 * H.T.reshape((nz, R) + (1,) * (out.ndim - 3)))
    # D: (nz, R, ...) -> (R, ..., nz)
    D = np.moveaxis(D, 0, -1)
    return np.ascontiguousarray(D[..., :n]), np.ascontiguousarray(D[..., n:])


def fd_vector_jacobian(
    F: Callable[[Array], Any], x: ArrayLike, rel_step: float | None = None
) -> Array:
    """Central-difference Jacobian of ``F(x)`` (scalar or array) w.r.t. ``x (n,)``.

    Returns an array of shape ``F(x).shape + (n,)``; steps ``rel_step * max(1, |x_j|)``.
    """
    x = np.asarray(x, dtype=float)
    rel = FD_REL_STEP_JAC if rel_step is None else float(rel_step)
    h = _steps(x, rel)
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h[j]
        cols.append((np.asarray(F(x + e), float) - np.asarray(F(x - e), float)) / (2.0 * h[j]))
    return np.stack(cols, axis=-1)


# ---------------------------------------------------------------------------
# Rollout
# ---------------------------------------------------------------------------


def rollout(problem: Problem, U: ArrayLike) -> Array:
    """Simulate ``X[k+1] = f(X[k], U[k], k)`` from ``problem.x0`` under ``U``; returns ``X (N, n)``.

    Raises whatever the dynamics raise (e.g. :class:`~hvtfc.errors.DomainError`).
    """
    U = np.asarray(U, dtype=float)
    if U.ndim != 2 or U.shape[0] != problem.N - 1:
        raise InputError(f"U must have shape (N-1, m) = ({problem.N - 1}, m), got {U.shape}")
    X = np.empty((problem.N, problem.n))
    X[0] = problem.x0
    start = 0
    if problem.feedback_rollout is not None:  # the fast forward pass with zero gains: u = U
        K, m = U.shape
        ref = np.zeros((K + 1, problem.n))
        ref[0] = problem.x0  # (the rollout starts from the reference's first state)
        start = int(problem.feedback_rollout(ref, U, np.zeros((K, m)), np.zeros((K, m, problem.n)), 0.0,
                                             X, np.empty_like(U)))
    point = problem.dynamics_point
    for k in range(start, problem.N - 1):
        if point is not None:
            X[k + 1] = point(X[k], U[k], k)
        else:
            X[k + 1] = np.asarray(problem.dynamics(X[k : k + 1], U[k : k + 1], np.array([k])))[0]
    return X


# ---------------------------------------------------------------------------
# Constraint builders
# ---------------------------------------------------------------------------


def next_state_constraint(
    c: Callable[[Array, NDArray[np.int_]], Any] | Sequence[tuple[Callable, Callable | None]],
    dynamics: StageFn,
    c_jac: Callable[[Array, NDArray[np.int_]], Any] | None = None,
    dynamics_jac: StageFn | None = None,
    rel_step: float | None = None,
) -> tuple[StageFn, StageFn]:
    """Turn a state constraint on the next node into a stage constraint.

    Given ``c(X, j) -> (R, p)`` with ``c <= 0`` required at state ``X`` of node
    ``j`` (and optionally ``c_jac(X, j) -> (R, p, n)``), return the stage pair
    ``(g, g_jac)`` with

        g(X, U, k)     = c(f(X, U, k), k + 1)
        g_jac(X, U, k) = (c_x(f) @ f_x,  c_x(f) @ f_u)

    so, with ``dynamics`` as f, the constraint on ``X[k+1]`` has a ``u``-Jacobian at stage ``k``.
    Missing Jacobians (``c_jac``, ``dynamics_jac``) are central differences (``rel_step``); the
    second partials are not formed (the solver treats them as Gauss-Newton). ``c`` may also be a
    list of ``(c, c_jac)`` pairs: their rows stacked (as :func:`stack_constraints` would), with
    one evaluation of the step and its Jacobians and one chain product for all of them.
    """
    pairs = list(c) if isinstance(c, (list, tuple)) else [(c, c_jac)]

    def g(X: Array, U: Array, k: NDArray[np.int_]) -> Array:
        Xn, j = np.asarray(dynamics(X, U, k), dtype=float), np.asarray(k) + 1
        return np.concatenate([np.asarray(ci(Xn, j), dtype=float) for ci, _ in pairs], axis=1)

    def state_jac(ci: Callable, ci_jac: Callable | None, Xn: Array, j: NDArray[np.int_]) -> Array:
        if ci_jac is not None:
            return np.asarray(ci_jac(Xn, j), dtype=float)
        return fd_stage_jacobian(lambda Y, _V, jj: ci(Y, jj), Xn, np.zeros((Xn.shape[0], 0)), j, rel_step)[0]

    def g_jac(X: Array, U: Array, k: NDArray[np.int_]) -> tuple[Array, Array]:
        X, U, k = np.asarray(X, dtype=float), np.asarray(U, dtype=float), np.asarray(k)
        if dynamics_jac is None:
            fx, fu = fd_stage_jacobian(dynamics, X, U, k, rel_step)
        else:
            fx, fu = (np.asarray(a, dtype=float) for a in dynamics_jac(X, U, k))
        Xn = np.asarray(dynamics(X, U, k), dtype=float)
        cx = np.concatenate([state_jac(ci, ci_jac, Xn, k + 1) for ci, ci_jac in pairs], axis=1)
        return np.matmul(cx, fx), np.matmul(cx, fu)

    return g, g_jac


def control_box_constraint(
    lower: ArrayLike | None, upper: ArrayLike | None, m: int
) -> tuple[StageFn, StageFn]:
    """Box ``lower <= u <= upper`` as a stage pair ``(g, g_jac)``.

    ``lower``/``upper`` are ``None`` or arrays broadcastable to ``(m,)``;
    non-finite entries mean "no bound" and are left out, so
    ``g = [u_i - upper_i (finite upper), lower_i - u_i (finite lower)]``; ``m`` controls.
    """
    lo = np.full(m, -np.inf) if lower is None else np.broadcast_to(np.asarray(lower, float), (m,))
    hi = np.full(m, np.inf) if upper is None else np.broadcast_to(np.asarray(upper, float), (m,))
    if np.any(lo > hi):
        raise InputError("control_box_constraint: lower > upper")
    iu = np.flatnonzero(np.isfinite(hi))
    il = np.flatnonzero(np.isfinite(lo))
    if iu.size + il.size == 0:
        raise InputError("control_box_constraint: no finite bound")
    hi_f, lo_f = hi[iu].copy(), lo[il].copy()
    p = iu.size + il.size
    J = np.zeros((p, m))
    J[np.arange(iu.size), iu] = 1.0
    J[iu.size + np.arange(il.size), il] = -1.0

    def g(X: Array, U: Array, k: NDArray[np.int_]) -> Array:
        U = np.asarray(U, dtype=float)
        return np.concatenate([U[:, iu] - hi_f, lo_f - U[:, il]], axis=1)

    def g_jac(X: Array, U: Array, k: NDArray[np.int_]) -> tuple[Array, Array]:
        R = np.asarray(U).shape[0]
        n = np.asarray(X).shape[1]
        return np.zeros((R, p, n)), np.broadcast_to(J, (R, p, m)).copy()

    return g, g_jac


def stack_constraints(
    *pairs: tuple[StageFn, StageFn | None],
) -> tuple[StageFn, StageFn | None]:
    """Concatenate stage constraint pairs ``(g_i, g_jac_i)`` along the constraint axis.

    If any ``g_jac_i`` is ``None`` the stacked Jacobian is ``None`` (the
    solver then differences the whole stack).
    """
    if not pairs:
        raise InputError("stack_constraints: nothing to stack")
    gs: Sequence[StageFn] = [p[0] for p in pairs]
    js = [p[1] for p in pairs]

    def g(X: Array, U: Array, k: NDArray[np.int_]) -> Array:
        return np.concatenate([np.asarray(gi(X, U, k), dtype=float) for gi in gs], axis=1)

    if any(j is None for j in js):
        return g, None

    def g_jac(X: Array, U: Array, k: NDArray[np.int_]) -> tuple[Array, Array]:
        parts = [j(X, U, k) for j in js]  # type: ignore[misc]
        gx = np.concatenate([np.asarray(a[0], dtype=float) for a in parts], axis=1)
        gu = np.concatenate([np.asarray(a[1], dtype=float) for a in parts], axis=1)
        return gx, gu

    return g, g_jac


# ---------------------------------------------------------------------------
# Remembering the last batch of an expensive stage function
# ---------------------------------------------------------------------------


class LastBatchMemo:
    """Remembers the last batched call of one stage function ``fn(X, U)`` and answers it again.

    One DPIP iteration asks for the discrete dynamics (or their Jacobians) at the
    same nodes several times: once for the dynamics, once more for every constraint
    on the next state; the memo computes each batch once (or is told it,
    :meth:`remember`). It keys on the inputs' values (copied, compared byte for
    byte: a NaN matches itself), keeps only the last batch, leaves single-row calls alone
    and returns copies (a caller writing into a result cannot change the next answer).

    Attributes:
        fn: the wrapped function ``fn(X, U) -> array or tuple of arrays``.
        hits, misses: how many calls were answered from memory, and computed.
    """

    def __init__(self, fn: Callable[[Array, Array], Any]) -> None:
        self.fn = fn
        self.hits = self.misses = 0
        self._last: tuple[Array, Array, Any] | None = None

    def __call__(self, X: ArrayLike, U: ArrayLike) -> Any:
        X, U = np.asarray(X, dtype=float), np.asarray(U, dtype=float)
        if X.ndim != 2 or X.shape[0] == 1:
            return self.fn(X, U)
        last = self._last
        if last is None or not (last[0].shape == X.shape and last[1].shape == U.shape  # (faster than array_equal)
                                and last[0].tobytes() == X.tobytes() and last[1].tobytes() == U.tobytes()):
            self.misses += 1
            last = self._last = (X.copy(), U.copy(), self.fn(X, U))
        else:
            self.hits += 1
        out = last[2]
        return tuple(a.copy() for a in out) if isinstance(out, tuple) else out.copy()

    def remember(self, X: ArrayLike, U: ArrayLike, out: Array | tuple[Array, ...]) -> None:
        """Take ``out`` (``fn``'s own numbers, computed elsewhere) as the answer at ``X`` ``(R, n)``, ``U`` ``(R, m)``."""
        kept = tuple(np.array(a, dtype=float) for a in out) if isinstance(out, tuple) else np.array(out, dtype=float)
        self._last = (np.array(X, dtype=float), np.array(U, dtype=float), kept)

    def clear(self) -> None:
        """Forget the remembered batch."""
        self._last = None
