"""Tests of the DPIP interior-point DDP solver against independently known answers.

Reference solutions are computed here without the solver: a backward Riccati
recursion for the linear-quadratic problem, and scipy.optimize (BFGS, SLSQP)
on the same discrete problems with controls as decision variables, states by
rollout and exact gradients by forward sensitivities.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest
from scipy.optimize import minimize

from hvtfc.errors import DomainError, InputError
from hvtfc.ocp.dpip import (
    STATUS,
    Options,
    Problem,
    WarmStart,
    control_box_constraint,
    next_state_constraint,
    rollout,
    shift,
    solve,
    stack_constraints,
)
from hvtfc.ocp.problem import fd_stage_jacobian

# ---------------------------------------------------------------------------
# Double integrator (linear-quadratic)
# ---------------------------------------------------------------------------

DT = 0.1
A_DI = np.array([[1.0, DT], [0.0, 1.0]])
B_DI = np.array([[0.5 * DT**2], [DT]])


def di_dynamics(X, U, k):
    return X @ A_DI.T + U @ B_DI.T


def di_jac(X, U, k):
    R = X.shape[0]
    return np.broadcast_to(A_DI, (R, 2, 2)).copy(), np.broadcast_to(B_DI, (R, 2, 1)).copy()


def di_hess(X, U, k):
    R = X.shape[0]
    return np.zeros((R, 2, 2, 2)), np.zeros((R, 2, 2, 1)), np.zeros((R, 2, 1, 1))


def quadratic_stage(Qm, Rm):
    def cost(X, U, k):
        return 0.5 * np.einsum("ri,ij,rj->r", X, Qm, X) + 0.5 * np.einsum("ri,ij,rj->r", U, Rm, U)

    def grad(X, U, k):
        return X @ Qm, U @ Rm

    def hess(X, U, k):
        R = X.shape[0]
        n, m = Qm.shape[0], Rm.shape[0]
        return (np.broadcast_to(Qm, (R, n, n)).copy(), np.zeros((R, n, m)),
                np.broadcast_to(Rm, (R, m, m)).copy())

    return cost, grad, hess


def lqr_riccati(A, B, Qm, Rm, Pf, K):
    """Finite-horizon discrete LQR by the backward Riccati recursion."""
    P = Pf.copy()
    gains = [None] * K
    for k in range(K - 1, -1, -1):
        G = np.linalg.solve(Rm + B.T @ P @ B, B.T @ P @ A)
        P = Qm + A.T @ P @ A - A.T @ P @ B @ G
        P = 0.5 * (P + P.T)
        gains[k] = G
    return gains, P


def test_lqr_matches_riccati():
    N = 30
    Qm = np.diag([1.0, 0.1])
    Rm = np.array([[0.05]])
    Pf = np.diag([20.0, 5.0])
    x0 = np.array([1.0, -0.5])
    cost, grad, hess = quadratic_stage(Qm, Rm)
    pb = Problem(
        x0=x0, N=N, dynamics=di_dynamics, dynamics_jac=di_jac, dynamics_hess=di_hess,
        stage_cost=cost, stage_cost_grad=grad, stage_cost_hess=hess,
        terminal_cost=lambda x: 0.5 * x @ Pf @ x, terminal_cost_grad=lambda x: Pf @ x,
        terminal_cost_hess=lambda x: Pf,
    )
    gains, P0 = lqr_riccati(A_DI, B_DI, Qm, Rm, Pf, N - 1)
    x = x0.copy()
    U_ref = np.empty((N - 1, 1))
    for k in range(N - 1):
        U_ref[k] = -gains[k] @ x
        x = A_DI @ x + B_DI @ U_ref[k]
    J_ref = 0.5 * x0 @ P0 @ x0

    for hessian in ("full", "gauss-newton"):
        res = solve(pb, np.zeros((N - 1, 1)), Options(hessian=hessian))
        assert res.converged and res.stop_reason == "converged"
        assert res.hessian == hessian and res.variant == "unconstrained"
        np.testing.assert_allclose(res.U, U_ref, rtol=0, atol=1e-8)
        assert res.cost == pytest.approx(J_ref, rel=1e-10)
        np.testing.assert_allclose(res.X, rollout(pb, U_ref), atol=1e-8)
        # DDP is exact on an LQ problem: one Newton step, then the KKT test.
        assert res.iterations == 1 and res.stop_rule == "kkt"
        assert res.kkt_error <= 1e-8


def _lq_problem(x0, N=30):
    Qm, Rm, Pf = np.diag([1.0, 0.1]), np.array([[0.05]]), np.diag([20.0, 5.0])
    cost, grad, hess = quadratic_stage(Qm, Rm)
    pb = Problem(
        x0=np.asarray(x0, dtype=float), N=N, dynamics=di_dynamics, dynamics_jac=di_jac, dynamics_hess=di_hess,
        stage_cost=cost, stage_cost_grad=grad, stage_cost_hess=hess,
        terminal_cost=lambda x: 0.5 * x @ Pf @ x, terminal_cost_grad=lambda x: Pf @ x,
        terminal_cost_hess=lambda x: Pf,
    )
    return pb, lqr_riccati(A_DI, B_DI, Qm, Rm, Pf, N - 1)


def test_feedback_gains_are_the_riccati_gains_and_a_tracking_warm_start_is_optimal_at_once():
    """Result.feedback of an LQ problem is minus the Riccati gain; from another x0, U + K (x - X)
    is that start's own LQR solution, so the warm solve stops before its first step."""
    pb, ((gains, P0)) = _lq_problem([1.0, -0.5])
    res = solve(pb, np.zeros((pb.N - 1, 1)), Options())
    assert res.converged and res.feedback.shape == (pb.N - 1, 1, 2)
    np.testing.assert_allclose(res.feedback, -np.stack(gains), rtol=1e-12, atol=1e-14)  # measured 6e-16
    x1 = np.array([0.7, 0.4])
    pb1 = dataclasses.replace(pb, x0=x1)
    x, U_ref = x1.copy(), np.empty((pb.N - 1, 1))
    for k in range(pb.N - 1):
        U_ref[k] = -gains[k] @ x
        x = A_DI @ x + B_DI @ U_ref[k]
    tracked = solve(pb1, None, Options(), warm=WarmStart(U=res.U, X=res.X, K=res.feedback))
    assert tracked.converged and tracked.iterations == 0, tracked.message
    np.testing.assert_allclose(tracked.U, U_ref, rtol=0, atol=1e-13)  # measured 2e-15
    assert tracked.cost == pytest.approx(0.5 * x1 @ P0 @ x1, rel=1e-13)
    np.testing.assert_array_equal(tracked.feedback, res.feedback)  # no backward pass: the policy it started from
    open_loop = solve(pb1, None, Options(), warm=WarmStart(U=res.U))  # the controls alone are not
    assert open_loop.iterations == 1
    # controls of the caller's own are not corrected by a warm start's gains
    own = solve(pb1, res.U, Options(), warm=WarmStart(U=res.U, X=res.X, K=res.feedback))
    assert own.iterations == 1
    # shifted, the gains move with the controls and the padded node flies without feedback
    moved = shift(WarmStart(U=res.U, X=res.X, K=res.feedback), 2)
    np.testing.assert_array_equal(moved.K[:-2], res.feedback[2:])
    assert not moved.K[-2:].any() and moved.X.shape == res.X.shape
    with pytest.raises(InputError, match=r"warm.X and warm.K must have shapes \(30, 2\) and \(29, 1, 2\)"):
        solve(pb1, None, Options(), warm=WarmStart(U=res.U, X=res.X, K=res.feedback[:, :, :1]))


def test_lqr_finite_differences_match_riccati():
    """All derivatives by vectorised central differences (no derivative callables)."""
    N = 30
    Qm = np.diag([1.0, 0.1])
    Rm = np.array([[0.05]])
    Pf = np.diag([20.0, 5.0])
    x0 = np.array([1.0, -0.5])
    cost, _, _ = quadratic_stage(Qm, Rm)
    pb = Problem(x0=x0, N=N, dynamics=di_dynamics, stage_cost=cost,
                 terminal_cost=lambda x: 0.5 * x @ Pf @ x)
    gains, P0 = lqr_riccati(A_DI, B_DI, Qm, Rm, Pf, N - 1)
    x = x0.copy()
    U_ref = np.empty((N - 1, 1))
    for k in range(N - 1):
        U_ref[k] = -gains[k] @ x
        x = A_DI @ x + B_DI @ U_ref[k]
    res = solve(pb, np.zeros((N - 1, 1)), Options(kkt_tol=1e-9))
    assert res.converged
    np.testing.assert_allclose(res.U, U_ref, rtol=0, atol=1e-8)
    assert res.cost == pytest.approx(0.5 * x0 @ P0 @ x0, rel=1e-10)


def test_lqr_long_horizon_approaches_dare_gain():
    """On a long horizon the first-node feedback is the infinite-horizon DARE gain."""
    from scipy.linalg import solve_discrete_are

    N = 300
    Qm = np.diag([1.0, 0.1])
    Rm = np.array([[0.05]])
    P_inf = solve_discrete_are(A_DI, B_DI, Qm, Rm)
    cost, grad, hess = quadratic_stage(Qm, Rm)
    pb = Problem(x0=np.array([1.0, 0.0]), N=N, dynamics=di_dynamics, dynamics_jac=di_jac,
                 stage_cost=cost, stage_cost_grad=grad, stage_cost_hess=hess,
                 terminal_cost=lambda x: 0.5 * x @ P_inf @ x,
                 terminal_cost_grad=lambda x: P_inf @ x, terminal_cost_hess=lambda x: P_inf)
    res = solve(pb, np.zeros((N - 1, 1)), Options(hessian="gauss-newton"))
    assert res.converged
    G = np.linalg.solve(Rm + B_DI.T @ P_inf @ B_DI, B_DI.T @ P_inf @ A_DI)
    # with the DARE solution as terminal cost the optimal policy is stationary
    np.testing.assert_allclose(res.U[:, 0], -(res.X[:-1] @ G.T)[:, 0], atol=1e-8)
    assert res.cost == pytest.approx(0.5 * pb.x0 @ P_inf @ pb.x0, rel=1e-9)


# ---------------------------------------------------------------------------
# Pendulum (nonlinear)
# ---------------------------------------------------------------------------

PA, PB, PDT = 9.81, 0.2, 0.05   # g/l, damping, time step
THETA_T = 1.0                   # target angle
W_T = 50.0                      # terminal weight
R_U = 0.1                       # control weight


def pend_dynamics(X, U, k):
    th, om = X[:, 0], X[:, 1]
    return np.stack([th + PDT * om, om + PDT * (-PA * np.sin(th) - PB * om + U[:, 0])], axis=1)


def pend_jac(X, U, k):
    R = X.shape[0]
    fx = np.zeros((R, 2, 2))
    fx[:, 0, 0] = 1.0
    fx[:, 0, 1] = PDT
    fx[:, 1, 0] = -PDT * PA * np.cos(X[:, 0])
    fx[:, 1, 1] = 1.0 - PDT * PB
    fu = np.zeros((R, 2, 1))
    fu[:, 1, 0] = PDT
    return fx, fu


def pend_hess(X, U, k):
    R = X.shape[0]
    fxx = np.zeros((R, 2, 2, 2))
    fxx[:, 1, 0, 0] = PDT * PA * np.sin(X[:, 0])
    return fxx, np.zeros((R, 2, 2, 1)), np.zeros((R, 2, 1, 1))


def pend_cost(X, U, k):
    return 0.5 * R_U * PDT * U[:, 0] ** 2 + 0.5 * PDT * 0.1 * X[:, 1] ** 2


def pend_cost_grad(X, U, k):
    lx = np.zeros_like(X)
    lx[:, 1] = PDT * 0.1 * X[:, 1]
    return lx, R_U * PDT * U


def pend_cost_hess(X, U, k):
    R = X.shape[0]
    lxx = np.zeros((R, 2, 2))
    lxx[:, 1, 1] = PDT * 0.1
    return lxx, np.zeros((R, 2, 1)), np.full((R, 1, 1), R_U * PDT)


def pend_terminal(x):
    return 0.5 * W_T * ((x[0] - THETA_T) ** 2 + x[1] ** 2)


def pend_problem(N=40, terminal=True, **kw):
    tc = {}
    if terminal:
        tc = {"terminal_cost": pend_terminal,
              "terminal_cost_grad": lambda x: W_T * np.array([x[0] - THETA_T, x[1]]),
              "terminal_cost_hess": lambda x: W_T * np.eye(2)}
    return Problem(x0=np.array([0.0, 0.0]), N=N, dynamics=pend_dynamics, dynamics_jac=pend_jac,
                   dynamics_hess=pend_hess, stage_cost=pend_cost, stage_cost_grad=pend_cost_grad,
                   stage_cost_hess=pend_cost_hess, **tc, **kw)


def pend_rollout_sens(U, N):
    """States and the sensitivity dX[k]/dU (forward, independent of the solver)."""
    u = np.asarray(U, dtype=float).reshape(N - 1)
    X = np.zeros((N, 2))
    S = np.zeros((N, 2, N - 1))
    for k in range(N - 1):
        fx, fu = pend_jac(X[k : k + 1], u[k : k + 1, None], None)
        X[k + 1] = pend_dynamics(X[k : k + 1], u[k : k + 1, None], None)[0]
        S[k + 1] = fx[0] @ S[k]
        S[k + 1][:, k] += fu[0][:, 0]
    return X, S


def pend_nlp_objective(u, N, terminal=True):
    X, S = pend_rollout_sens(u, N)
    J = np.sum(0.5 * R_U * PDT * u**2 + 0.5 * PDT * 0.1 * X[:-1, 1] ** 2)
    g = R_U * PDT * u + np.einsum("k,kj->j", PDT * 0.1 * X[:-1, 1], S[:-1, 1, :])
    if terminal:
        J += pend_terminal(X[-1])
        g += W_T * ((X[-1, 0] - THETA_T) * S[-1, 0] + X[-1, 1] * S[-1, 1])
    return J, g


@functools.cache
def pend_reference(N=40):
    res = minimize(pend_nlp_objective, np.zeros(N - 1), args=(N,), jac=True, method="BFGS",
                   options={"gtol": 1e-11, "maxiter": 10000})
    assert np.max(np.abs(res.jac)) < 1e-9
    return res.x, res.fun


def test_pendulum_both_hessians_agree_and_match_bfgs():
    N = 40
    pb = pend_problem(N)
    u_ref, J_ref = pend_reference(N)
    out = {}
    for hessian in ("full", "gauss-newton"):
        res = solve(pb, np.zeros((N - 1, 1)), Options(hessian=hessian, kkt_tol=1e-10))
        assert res.converged, res.message
        assert res.hessian == hessian
        assert res.kkt_error <= 1e-10
        out[hessian] = res
    np.testing.assert_allclose(out["full"].U, out["gauss-newton"].U, atol=1e-9)
    for res in out.values():
        np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-7)
        assert res.cost == pytest.approx(J_ref, rel=1e-10)
    # the problem is genuinely nonlinear: the full Hessian converges in fewer steps
    assert out["full"].iterations <= out["gauss-newton"].iterations
    assert out["full"].iterations > 1


def test_thesis_stopping_rule_with_step_scaling():
    """Thesis interface: u <- u + a du, stop on |du| <= tol_u (max-abs)."""
    N = 40
    pb = pend_problem(N)
    u_ref, J_ref = pend_reference(N)
    res = solve(pb, np.zeros((N - 1, 1)), Options(step_scale=0.5, stop_rule="thesis",
                                                   control_change_tol=1e-9, max_iter=200))
    assert res.converged and res.stop_rule == "thesis"
    assert res.history.du[-1] <= 1e-9
    # a = 0.5 halves every step: linear convergence, many iterations
    assert res.iterations > 15
    np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-7)
    assert res.cost == pytest.approx(J_ref, rel=1e-9)
    assert np.all(res.history.step <= 1.0) and np.all(np.diff(res.history.cost) <= 1e-12)


def test_iteration_limit_is_not_convergence():
    N = 40
    res = solve(pend_problem(N), np.zeros((N - 1, 1)), Options(max_iter=1))
    assert not res.converged
    assert res.stop_reason == "iteration limit"
    assert res.stop_rule is None
    assert res.iterations == 1 and res.history.cost.shape == (1,)
    assert res.kkt_error > 1e-3


def test_result_follows_scipy_optimize_result_conventions():
    """x, fun, success, status (int, 0 = converged), message, nit; a short repr."""
    N = 40
    done = solve(pend_problem(N), np.zeros((N - 1, 1)))
    assert done.x is done.U and done.fun == done.cost
    assert done.success is True and done.status == 0 and isinstance(done.status, int)
    assert done.nit == done.iterations and isinstance(done.message, str) and done.message
    cut = solve(pend_problem(N), np.zeros((N - 1, 1)), Options(max_iter=1))
    assert cut.success is False and cut.status == STATUS["iteration limit"] == 1
    stopped = solve(pend_problem(N), np.zeros((N - 1, 1)),
                    Options(callback=lambda info: info.iteration == 2))
    assert stopped.status == STATUS[stopped.stop_reason] == 5 and stopped.nit == 2
    assert sorted(STATUS.values()) == list(range(len(STATUS)))
    for res in (done, cut, stopped):
        text = repr(res)
        assert len(text.splitlines()) <= 3 and len(text) < 300
        assert f"status={res.status}" in text and "nit=" in text and "[" not in text


# ---------------------------------------------------------------------------
# Box on u + state constraint via the next-state helper
# ---------------------------------------------------------------------------

N_BX = 31
U_MAX = 0.5
V_MAX = 0.4
W_BX = 100.0


def bx_terminal(x):
    return 0.5 * W_BX * ((x[0] - 1.0) ** 2 + x[1] ** 2)


def velocity_cap(X, j):
    return (X[:, 1] - V_MAX)[:, None]


def velocity_cap_jac(X, j):
    J = np.zeros((X.shape[0], 1, 2))
    J[:, 0, 1] = 1.0
    return J


def bx_problem(analytic=True):
    cost, grad, hess = quadratic_stage(np.zeros((2, 2)), np.array([[DT]]))
    vcap = next_state_constraint(velocity_cap, di_dynamics,
                                 velocity_cap_jac if analytic else None,
                                 di_jac if analytic else None)
    g, gj = stack_constraints(control_box_constraint(-U_MAX, U_MAX, 1), vcap)
    return Problem(
        x0=np.zeros(2), N=N_BX, dynamics=di_dynamics, dynamics_jac=di_jac,
        dynamics_hess=di_hess, stage_cost=cost, stage_cost_grad=grad, stage_cost_hess=hess,
        terminal_cost=bx_terminal, terminal_cost_grad=lambda x: W_BX * (x - [1.0, 0.0]),
        terminal_cost_hess=lambda x: W_BX * np.eye(2), ineq=g, ineq_jac=gj if analytic else None,
    )


def di_linear_map(N):
    """X = Phi x0 + G u for the double integrator (built by unit impulses)."""
    G = np.zeros((N, 2, N - 1))
    for j in range(N - 1):
        x = np.zeros(2)
        for k in range(N - 1):
            x = A_DI @ x + B_DI[:, 0] * (1.0 if k == j else 0.0)
            G[k + 1, :, j] = x
    return G


@functools.cache
def bx_reference():
    N = N_BX
    G = di_linear_map(N)  # x0 = 0

    def obj(u):
        xN = G[-1] @ u
        e = xN - np.array([1.0, 0.0])
        return 0.5 * DT * u @ u + 0.5 * W_BX * e @ e, DT * u + W_BX * G[-1].T @ e

    cons = {"type": "ineq", "fun": lambda u: V_MAX - G[1:, 1, :] @ u,
            "jac": lambda u: -G[1:, 1, :]}
    res = minimize(obj, np.zeros(N - 1), jac=True, method="SLSQP",
                   bounds=[(-U_MAX, U_MAX)] * (N - 1), constraints=[cons],
                   options={"ftol": 1e-15, "maxiter": 1000})
    assert res.success
    return res.x, res.fun


def test_box_and_state_constraints_match_slsqp():
    u_ref, J_ref = bx_reference()
    for analytic in (True, False):
        pb = bx_problem(analytic)
        res = solve(pb, np.zeros((N_BX - 1, 1)), Options(kkt_tol=1e-8))
        assert res.converged, res.message
        assert res.variant == "feasible"
        assert res.cost == pytest.approx(J_ref, rel=1e-6)
        np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-4)
        # feasibility and activity of both constraint kinds
        assert np.max(np.abs(res.U)) <= U_MAX
        assert np.max(res.X[:, 1]) <= V_MAX
        assert np.sum(res.U[:, 0] > U_MAX - 1e-6) >= 2
        assert np.sum(res.X[:, 1] > V_MAX - 1e-6) >= 2
        # the active constraints carry the duals
        assert np.max(res.s[:, 2]) > 1e-3 and np.max(res.s[:, 0]) > 1e-3
    # the same reference satisfies the box and the cap actively
    assert np.isclose(np.max(u_ref), U_MAX) and np.isclose(
        np.max(di_linear_map(N_BX)[1:, 1, :] @ u_ref), V_MAX)


def test_infeasible_start_converges_to_feasible_optimum():
    u_ref, J_ref = bx_reference()
    pb = bx_problem()
    U0 = np.full((N_BX - 1, 1), 0.45)          # velocity exceeds the cap early on
    assert np.max(rollout(pb, U0)[:, 1]) > V_MAX
    with pytest.raises(InputError):
        solve(pb, U0, Options(infeasible=False))
    res = solve(pb, U0, Options())             # automatic: infeasible variant
    assert res.variant == "infeasible"
    assert res.converged and res.stop_reason == "converged", res.message
    assert np.max(res.X[:, 1]) <= V_MAX + 1e-9
    assert np.max(np.abs(res.U)) <= U_MAX + 1e-9
    assert np.all(res.s > 0) and np.all(res.y > 0)
    assert res.cost == pytest.approx(J_ref, rel=1e-6)
    np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-4)


# ---------------------------------------------------------------------------
# Terminal equality
# ---------------------------------------------------------------------------


def test_terminal_equality_met_and_matches_slsqp():
    N = 40
    target = np.array([THETA_T, 0.0])
    pb = pend_problem(N, terminal=False, terminal_eq=lambda x: x - target,
                      terminal_eq_jac=lambda x: np.eye(2))

    def obj(u):
        return pend_nlp_objective(u, N, terminal=False)

    def heq(u):
        return pend_rollout_sens(u, N)[0][-1] - target

    def heq_jac(u):
        return pend_rollout_sens(u, N)[1][-1]

    ref = minimize(obj, np.zeros(N - 1), jac=True, method="SLSQP",
                   constraints=[{"type": "eq", "fun": heq, "jac": heq_jac}],
                   options={"ftol": 1e-15, "maxiter": 1000})
    assert ref.success and np.max(np.abs(heq(ref.x))) < 1e-9

    res = solve(pb, np.zeros((N - 1, 1)), Options(kkt_tol=1e-9, equality_tol=1e-9))
    assert res.converged, res.message
    assert np.max(np.abs(res.X[-1] - target)) <= 1e-8
    assert res.eq_violation <= 1e-8
    assert res.cost == pytest.approx(ref.fun, rel=1e-6)
    np.testing.assert_allclose(res.U[:, 0], ref.x, atol=1e-5)
    # the terminal multiplier estimate is the costate jump: nonzero here
    assert np.all(np.abs(res.terminal_multipliers) > 1e-3)


# ---------------------------------------------------------------------------
# Model domain
# ---------------------------------------------------------------------------


def test_domain_check_blocks_leaving_the_domain():
    """Scalar x+ = x + u heading for x = -1, model defined for x >= 0.2 only."""
    N = 11
    checked = {"rejected": 0}

    def in_domain(X, U):
        ok = X[:, 0] >= 0.2
        checked["rejected"] += int(not np.all(ok))
        return ok

    seen = []
    pb = Problem(
        x0=np.array([1.0]), N=N, dynamics=lambda X, U, k: X + U,
        stage_cost=lambda X, U, k: 0.5 * U[:, 0] ** 2,
        terminal_cost=lambda x: 5.0 * (x[0] + 1.0) ** 2, in_domain=in_domain,
    )
    res = solve(pb, np.zeros((N - 1, 1)),
                Options(max_iter=60, callback=lambda info: seen.append(info.X.copy())))
    assert not res.converged
    assert res.stop_reason in ("left model domain", "iteration limit")
    assert checked["rejected"] > 0
    assert np.all(res.X[:, 0] >= 0.2)
    assert all(np.all(X[:, 0] >= 0.2) for X in seen)


def test_domain_error_in_dynamics_is_a_rejected_step():
    """Dynamics that raise DomainError (and give NaN) outside; optimum inside."""
    N = 40
    free = solve(pend_problem(N), np.zeros((N - 1, 1)), Options(kkt_tol=1e-10))
    om_max = np.max(free.X[:, 1])
    calls = {"raised": 0}

    def guarded(X, U, k):
        if np.any(X[:, 1] > 1.02 * om_max):
            calls["raised"] += 1
            raise DomainError("omega beyond the model's range")
        return pend_dynamics(X, U, k)

    seen = []
    pb = dataclasses.replace(pend_problem(N), dynamics=guarded)
    res = solve(pb, np.zeros((N - 1, 1)),
                Options(kkt_tol=1e-10, callback=lambda info: seen.append(info.X.copy())))
    assert calls["raised"] > 0               # the first full step overshoots
    assert res.converged, res.message
    np.testing.assert_allclose(res.U, free.U, atol=1e-9)
    assert all(np.max(X[:, 1]) <= 1.02 * om_max for X in seen)


def test_initial_trajectory_outside_domain_raises():
    pb = Problem(x0=np.array([1.0]), N=5, dynamics=lambda X, U, k: X + U,
                 stage_cost=lambda X, U, k: U[:, 0] ** 2,
                 in_domain=lambda X, U: X[:, 0] > 0.0)
    with pytest.raises(DomainError):
        solve(pb, np.full((4, 1), -1.0))


def test_bad_options_and_shapes_raise():
    with pytest.raises(InputError):
        Options(step_scale=0.0)
    with pytest.raises(InputError):
        Options(hessian="newton")
    with pytest.raises(InputError):
        solve(pend_problem(10), np.zeros((5, 1)))


def test_node_dependent_state_constraint_with_finite_differences():
    """A velocity cap that exists only on nodes 15..N-1 (inactive nodes give -1)."""
    N = N_BX
    first = 15

    def cap(X, j):
        return np.where(j >= first, X[:, 1] - V_MAX, -1.0)[:, None]

    cost, _, _ = quadratic_stage(np.zeros((2, 2)), np.array([[DT]]))
    g, _ = stack_constraints(control_box_constraint(-U_MAX, U_MAX, 1),
                             next_state_constraint(cap, di_dynamics))
    pb = Problem(x0=np.zeros(2), N=N, dynamics=di_dynamics, stage_cost=cost,
                 terminal_cost=bx_terminal, ineq=g)   # every derivative by differences
    res = solve(pb, np.zeros((N - 1, 1)), Options(kkt_tol=1e-8))
    assert res.converged, res.message

    G = di_linear_map(N)

    def obj(u):
        e = G[-1] @ u - np.array([1.0, 0.0])
        return 0.5 * DT * u @ u + 0.5 * W_BX * e @ e, DT * u + W_BX * G[-1].T @ e

    rows = G[first:, 1, :]
    ref = minimize(obj, np.zeros(N - 1), jac=True, method="SLSQP",
                   bounds=[(-U_MAX, U_MAX)] * (N - 1),
                   constraints=[{"type": "ineq", "fun": lambda u: V_MAX - rows @ u,
                                 "jac": lambda u: -rows}],
                   options={"ftol": 1e-15, "maxiter": 1000})
    assert ref.success
    assert res.cost == pytest.approx(ref.fun, rel=1e-6)
    np.testing.assert_allclose(res.U[:, 0], ref.x, atol=1e-4)
    # the cap binds late and is exceeded where it does not exist
    assert np.max(res.X[first:, 1]) <= V_MAX
    assert np.max(res.X[first:, 1]) > V_MAX - 1e-6
    assert np.max(res.X[:first, 1]) > V_MAX + 1e-2


def test_stage_equality_via_point_matches_slsqp():
    """Path equality h = 0 (augmented Lagrangian): theta at node 20 equals 0.5."""
    N = 40
    node = 20

    def h(X, U, k):
        return np.where(k == node, X[:, 0] - 0.5, 0.0)[:, None]

    def h_jac(X, U, k):
        hx = np.zeros((X.shape[0], 1, 2))
        hx[:, 0, 0] = (k == node)
        return hx, np.zeros((X.shape[0], 1, 1))

    pb = pend_problem(N, eq=h, eq_jac=h_jac)
    res = solve(pb, np.zeros((N - 1, 1)), Options(kkt_tol=1e-9, equality_tol=1e-9))
    assert res.converged, res.message
    assert abs(res.X[node, 0] - 0.5) <= 1e-9
    ref = minimize(pend_nlp_objective, np.zeros(N - 1), args=(N,), jac=True, method="SLSQP",
                   constraints=[{"type": "eq",
                                 "fun": lambda u: pend_rollout_sens(u, N)[0][node, :1] - 0.5,
                                 "jac": lambda u: pend_rollout_sens(u, N)[1][node, :1]}],
                   options={"ftol": 1e-15, "maxiter": 1000})
    assert ref.success
    assert res.cost == pytest.approx(ref.fun, rel=1e-6)
    np.testing.assert_allclose(res.U[:, 0], ref.x, atol=1e-5)
    assert abs(res.eq_multipliers[node, 0]) > 1e-3
    assert np.all(res.eq_multipliers[np.arange(N - 1) != node] == 0.0)


def test_finite_difference_jacobians_and_next_state_chain_rule():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(7, 2))
    U = rng.normal(size=(7, 1))
    k = np.arange(7)
    fx, fu = fd_stage_jacobian(pend_dynamics, X, U, k)
    ax, au = pend_jac(X, U, k)
    np.testing.assert_allclose(fx, ax, atol=1e-9)
    np.testing.assert_allclose(fu, au, atol=1e-9)

    def c(Y, j):   # a nonlinear, node-dependent state constraint
        return np.stack([Y[:, 0] ** 2 + Y[:, 1] ** 2 - 1.0, j * Y[:, 1]], axis=1)

    g, g_jac = next_state_constraint(c, pend_dynamics, dynamics_jac=pend_jac)
    Xn = pend_dynamics(X, U, k)
    np.testing.assert_allclose(g(X, U, k), c(Xn, k + 1))
    gx, gu = g_jac(X, U, k)
    # chain rule by hand: dc/dx(next) = [[2 th, 2 om], [0, j]]
    cx = np.zeros((7, 2, 2))
    cx[:, 0, 0], cx[:, 0, 1], cx[:, 1, 1] = 2 * Xn[:, 0], 2 * Xn[:, 1], k + 1
    np.testing.assert_allclose(gx, cx @ ax, atol=1e-8)
    np.testing.assert_allclose(gu, cx @ au, atol=1e-8)
