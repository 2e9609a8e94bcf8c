"""DPIP's end-game, barrier rule, stop semantics and warm starts, on problems whose
answers are known independently (the pendulum against BFGS, the box problem
against SLSQP, both in :mod:`tests.ocp.test_dpip`).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from hvtfc.errors import InputError
from hvtfc.ocp.dpip import (
    STATUS,
    Options,
    Problem,
    WarmStart,
    control_box_constraint,
    rollout,
    shift,
    solve,
)
from tests.ocp.test_dpip import (
    N_BX,
    THETA_T,
    bx_problem,
    bx_reference,
    di_dynamics,
    di_hess,
    di_jac,
    pend_problem,
    pend_reference,
    quadratic_stage,
)

# ---------------------------------------------------------------------------
# "converged" means a KKT point
# ---------------------------------------------------------------------------


def test_du_rule_alone_is_not_convergence():
    """A stop by the thesis's |du| rule far from the KKT tolerance says so (status 6)."""
    N = 40
    opts = Options(step_scale=0.5, stop_rule="thesis", control_change_tol=1e-3, max_iter=200)
    res = solve(pend_problem(N), np.zeros((N - 1, 1)), opts)
    assert res.stop_rule == "thesis"
    assert res.kkt_error > 10 * opts.kkt_tol
    assert not res.converged and not res.success
    assert res.stop_reason == "stopped by the |du| rule" and res.status == STATUS[res.stop_reason] == 6
    assert "|du|" in res.message and "KKT error" in res.message
    assert res.history.du[-1] <= 1e-3
    # the same rule with the KKT test met at the returned point is convergence
    done = solve(pend_problem(N), np.zeros((N - 1, 1)),
                 dataclasses.replace(opts, control_change_tol=1e-10, kkt_tol=1e-6))
    assert done.converged and done.stop_rule == "thesis" and done.kkt_error <= 1e-6


def test_default_stop_rule_is_kkt():
    assert Options().stop_rule == "kkt"
    N = 40
    res = solve(pend_problem(N), np.zeros((N - 1, 1)), Options(control_change_tol=1.0))
    # a huge tol_u would stop the thesis rule at once; the default never asks it
    assert res.converged and res.stop_rule == "kkt" and res.kkt_error <= 1e-8


# ---------------------------------------------------------------------------
# End-game and barrier update
# ---------------------------------------------------------------------------


def test_endgame_full_steps_restore_fast_convergence():
    """a = 0.5 throughout converges linearly; the end-game's full steps need far fewer iterations."""
    N = 40
    u_ref, J_ref = pend_reference(N)
    thesis = solve(pend_problem(N), np.zeros((N - 1, 1)), Options(step_scale=0.5, max_iter=200))
    fast = solve(pend_problem(N), np.zeros((N - 1, 1)),
                 Options(step_scale=0.5, full_step_barrier=1.0, full_step_kkt=1e-1, max_iter=200))
    for res in (thesis, fast):
        assert res.converged and res.kkt_error <= 1e-8, res.message
        np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-7)
        assert res.cost == pytest.approx(J_ref, rel=1e-9)
    assert thesis.iterations >= 25  # the error halves per iteration: 1e-1 -> 1e-8 alone is 24
    assert fast.iterations <= thesis.iterations // 2
    # the end-game took full steps: the applied du is never halved by a once it started
    assert np.all(fast.history.step[-3:] == 1.0)


def _barrier_sequence_ok(mu, tol, kappa, theta, max_drops):
    """Every change of mu is 1..max_drops applications of max(tol/10, min(kappa mu, mu^theta))."""
    for a, b in itertools.pairwise(mu):
        if b == a:
            continue
        m, ok = a, False
        for _ in range(max_drops):
            m = max(tol / 10, min(kappa * m, m ** theta))
            ok = ok or np.isclose(m, b, rtol=1e-12)
        if not ok:
            return False
    return True


def test_superlinear_barrier_update_follows_its_rule_and_saves_iterations():
    u_ref, J_ref = bx_reference()
    U0 = np.zeros((N_BX - 1, 1))
    ref_rule = solve(bx_problem(), U0, Options(kkt_tol=1e-8))
    fast_opts = Options(kkt_tol=1e-8, barrier_factor=0.2, barrier_power=1.5,
                        subproblem_tol_factor=100.0, infeasibility_tol_factor=10.0,
                        max_barrier_updates=3, dual_step=True)
    fast = solve(bx_problem(), U0, fast_opts)
    for res in (ref_rule, fast):
        assert res.converged and res.kkt_error <= 1e-8, res.message
        assert res.cost == pytest.approx(J_ref, rel=1e-6)
        np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-4)
    assert _barrier_sequence_ok(ref_rule.history.mu, 1e-8, 0.2, 1.2, 1)
    assert _barrier_sequence_ok(fast.history.mu, 1e-8, 0.2, 1.5, 3)
    assert not _barrier_sequence_ok(fast.history.mu, 1e-8, 0.2, 1.2, 1)  # it did use theta
    assert fast.iterations < ref_rule.iterations


def test_dual_step_keeps_infeasible_start_converging_to_the_optimum():
    u_ref, J_ref = bx_reference()
    U0 = np.full((N_BX - 1, 1), 0.45)
    res = solve(bx_problem(), U0, Options(dual_step=True, kkt_tol=1e-8))
    assert res.variant == "infeasible" and res.converged, res.message
    assert np.all(res.s > 0) and np.all(res.y > 0)
    assert res.cost == pytest.approx(J_ref, rel=1e-6)
    np.testing.assert_allclose(res.U[:, 0], u_ref, atol=1e-4)


def test_new_options_are_validated():
    for bad in ({"barrier_factor": 1.0}, {"barrier_factor": 0.0}, {"barrier_power": 0.9},
                {"max_barrier_updates": 0}, {"full_step_barrier": -1.0},
                {"full_step_kkt": float("nan")}, {"infeasibility_tol_factor": -1.0}):
        with pytest.raises(InputError):
            Options(**bad)


# ---------------------------------------------------------------------------
# Warm start
# ---------------------------------------------------------------------------


def _pend_terminal_eq_problem(N):
    target = np.array([THETA_T, 0.0])
    return pend_problem(N, terminal=False, terminal_eq=lambda x: x - target,
                        terminal_eq_jac=lambda x: np.eye(2))


@pytest.mark.parametrize("case", ["box", "box-infeasible-start", "terminal-equality"])
def test_warm_start_from_the_solution_stops_at_once(case):
    """Duals, slacks, multipliers and barrier of a converged run: at most 2 more iterations."""
    if case == "terminal-equality":
        N = 40
        pb, U0 = _pend_terminal_eq_problem(N), np.zeros((N - 1, 1))
        opts = Options(kkt_tol=1e-9, equality_tol=1e-9)
    else:
        pb = bx_problem()
        U0 = np.full((N_BX - 1, 1), 0.45 if case.endswith("start") else 0.0)
        opts = Options(kkt_tol=1e-8)
    cold = solve(pb, U0, opts)
    assert cold.converged and cold.iterations > 5, cold.message
    warm = solve(pb, None, opts, warm=WarmStart.from_result(cold))
    assert warm.converged and warm.iterations <= 2, warm.message
    assert warm.kkt_error <= opts.kkt_tol
    assert warm.cost == pytest.approx(cold.cost, rel=1e-10)
    np.testing.assert_allclose(warm.U, cold.U, atol=1e-8)
    # a Result is accepted directly; controls alone (cold duals, cold barrier) take longer
    assert solve(pb, None, opts, warm=cold).iterations == warm.iterations
    controls_only = solve(pb, cold.U, opts)
    assert controls_only.iterations > warm.iterations


def test_shift_moves_the_solution_along_the_horizon():
    cold = solve(bx_problem(), np.zeros((N_BX - 1, 1)), Options(kkt_tol=1e-8))
    ws = shift(cold, 3)
    K = N_BX - 1
    np.testing.assert_array_equal(ws.U[:K - 3], cold.U[3:])
    np.testing.assert_array_equal(ws.U[K - 3:], np.repeat(cold.U[-1:], 3, axis=0))
    np.testing.assert_array_equal(ws.s[:K - 3], cold.s[3:])
    np.testing.assert_array_equal(ws.s[K - 3:], np.repeat(cold.s[-1:], 3, axis=0))
    np.testing.assert_array_equal(ws.y[K - 3:], np.repeat(cold.y[-1:], 3, axis=0))
    assert ws.mu == cold.mu and shift(cold, 3, keep_barrier=False).mu is None
    padded = shift(cold, 2, pad=[0.0])
    assert np.all(padded.U[K - 2:] == 0.0) and np.array_equal(padded.U[:K - 2], cold.U[2:])
    assert np.array_equal(shift(cold, 0).U, cold.U)
    for k in (-1, K, 1.5):
        with pytest.raises(InputError):
            shift(cold, k)
    with pytest.raises(InputError):
        shift(cold, 1, pad=[0.0, 1.0])


def _regulator(x0, N=40):
    """Double integrator to the origin, |u| <= 1 (active over the first half from x0 = (2, 0))."""
    cost, grad, hess = quadratic_stage(np.diag([1.0, 0.1]), np.array([[0.05]]))
    g, gj = control_box_constraint(-1.0, 1.0, 1)
    return Problem(x0=np.asarray(x0, dtype=float), N=N, dynamics=di_dynamics, dynamics_jac=di_jac,
                   dynamics_hess=di_hess, stage_cost=cost, stage_cost_grad=grad,
                   stage_cost_hess=hess, ineq=g, ineq_jac=gj)


@pytest.mark.parametrize("keep_barrier", [True, False])
@pytest.mark.parametrize("k", [1, 5])
def test_shifted_warm_start_matches_a_cold_solve_of_the_shifted_problem(k, keep_barrier):
    """Receding horizon: the problem restarted at x_k, warm from the shifted solution."""
    opts = Options(kkt_tol=1e-8)
    first = solve(_regulator([2.0, 0.0]), np.zeros((39, 1)), opts)
    assert first.converged and np.sum(np.abs(first.U) > 1.0 - 1e-6) >= 10  # the box is active
    pb = _regulator(first.X[k])
    cold = solve(pb, np.zeros((39, 1)), opts)
    warm = solve(pb, None, opts, warm=shift(first, k, keep_barrier=keep_barrier))
    assert cold.converged and warm.converged, (cold.message, warm.message)
    assert warm.kkt_error <= 1e-8
    assert warm.cost == pytest.approx(cold.cost, rel=1e-8)
    np.testing.assert_allclose(warm.U, cold.U, atol=1e-5)
    np.testing.assert_allclose(warm.X, rollout(pb, warm.U), atol=1e-12)
    if keep_barrier:  # nearly optimal already: one or two iterations against ~20 cold
        assert warm.iterations <= 2 < cold.iterations


def test_warm_start_shapes_are_checked():
    cold = solve(bx_problem(), np.zeros((N_BX - 1, 1)), Options(kkt_tol=1e-8))
    ws = WarmStart.from_result(cold)
    with pytest.raises(InputError):
        solve(bx_problem(), None, Options())  # neither controls nor a warm start
    with pytest.raises(InputError):
        solve(bx_problem(), None, Options(), warm=dataclasses.replace(ws, s=ws.s[:-1]))
    with pytest.raises(InputError):
        solve(bx_problem(), None, Options(), warm=dataclasses.replace(ws, s=-ws.s))


# ---------------------------------------------------------------------------
# the line search's prediction of the fraction-to-boundary rule
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("start, dual_step, variant", [(-0.3, False, "feasible"), (0.2, True, "infeasible"),
                                                      (0.45, False, "infeasible")])
def test_the_predicted_boundary_skips_only_trials_the_rule_rejects(monkeypatch, start, dual_step, variant):
    """On the box problem (linear dynamics, linear constraints: the linearised step is the rollout),
    every trial the prediction skips is one the boundary rule rejects, every trial inside it passes
    the rule, and the run takes the same iterates with fewer rollouts: feasible starts (duals
    bounded) and infeasible ones (slacks bounded, with and without the duals)."""
    import hvtfc.ocp.dpip.linesearch as ls

    checked = {"skipped": 0, "inside": 0}
    real_search = ls.line_search

    def audit(ev, pt, gains, filt, **kw):
        pred = kw.get("predicted")
        if pred is not None and pt.c.shape[1]:
            tau = max(0.99, 1.0 - kw["mu"])
            bound = ls.predicted_step_bound(pred, pt, gains, tau, kw["infeasible"], kw["dual_step"])
            for j in range(kw["max_backtracks"]):
                step = kw["step_scale"] * 0.5 ** j
                if abs(step - bound) <= 1e-9 * bound:
                    continue  # at the bound itself rounding decides
                try:
                    ls.trial(ev, pt, gains, step, tau, kw["infeasible"], kw["lam_h"], kw["lam_f"],
                             kw["rho"], kw["dual_step"])
                    rejected = False
                except ls.Reject as exc:
                    rejected = exc.reason == "boundary"
                assert rejected == (step > bound), (step, bound)
                checked["skipped" if step > bound else "inside"] += 1
        return real_search(ev, pt, gains, filt, **kw)

    trials = []
    real_trial = ls.trial
    monkeypatch.setattr(ls, "trial", lambda *a, **k: trials.append(1) or real_trial(*a, **k))
    U0 = np.full((N_BX - 1, 1), start)
    plain = solve(bx_problem(), U0, Options(dual_step=dual_step, kkt_tol=1e-8))
    n_plain = len(trials)
    trials.clear()
    import hvtfc.ocp.dpip.driver as drv
    monkeypatch.setattr(drv, "line_search", audit)
    pred = solve(bx_problem(), U0, Options(dual_step=dual_step, kkt_tol=1e-8, predicted_boundary=True))
    assert plain.converged and pred.converged and pred.variant == variant
    assert pred.iterations == plain.iterations
    np.testing.assert_array_equal(pred.history.step, plain.history.step)
    np.testing.assert_allclose(pred.U, plain.U, rtol=0.0, atol=1e-12)
    assert checked["skipped"] > 0 and checked["inside"] > 0
    n_audit = checked["skipped"] + checked["inside"]  # the audit's own trials are counted too
    assert len(trials) - n_audit < n_plain
