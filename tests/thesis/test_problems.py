"""The thesis's OCPs with TFC aerodynamics: convergence, re-flown checks, an independent NLP.

The surrogates come from the default config's meshes, built once per session
in a temporary folder (a few seconds).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import minimize

from hvtfc.dynamics import IALPHA, IX, IZ
from hvtfc.errors import DomainError
from hvtfc.ocp.dpip import WarmStart, flyable_nodes, shift, solve, solve_growing
from hvtfc.ocp.problem import check_problem
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.thesis.problems import build_ocp, ocp_cost, solve_ocp
from hvtfc.thesis.refly import refly
from hvtfc.thesis.zones import zone_masks
from tests.thesis.nlp_reference import slsqp_reference

#: Costs DPIP stopped at before the end-game and the KKT-only stop (commit a140454, TFC,
#: default config): the ‖Δu‖ rule ended them with KKT errors of 1.3e-2, 1.8e-5, 1.1e-4.
COST_BEFORE = {1: 44.63858827, 2: 0.1327524393, 3: 0.004723442933}


@pytest.fixture(scope="session")
def tfc_aero(cfg, default_artifacts):
    return load_aero("tfc", cfg, default_artifacts, outside="extrapolate")


@pytest.fixture(scope="session")
def solutions(cfg, tfc_aero):
    return {n: solve_ocp(n, cfg, tfc_aero) for n in (1, 2, 3)}


@pytest.mark.parametrize("number", [1, 2, 3])
def test_converges_and_reports_honestly(cfg, solutions, number):
    sol = solutions[number]
    assert sol.converged, sol.stop_reason
    assert sol.stop_reason == "converged"
    r = sol.result
    assert r.U.shape == (sol.times.size - 1, 1)
    assert np.all(np.isfinite(r.X))
    # the reported cost is the problem's quadrature of the returned trajectory
    assert r.cost == pytest.approx(ocp_cost(cfg, number, sol.times, r.X, r.U), rel=1e-12)
    assert max(sol.violations.values()) <= 1e-6
    # converged means a KKT point: the KKT rule stopped it, at the config's tolerance
    tol = getattr(cfg, f"ocp{number}").kkt_tol
    assert r.stop_rule == sol.stop_rule == "kkt"
    assert r.kkt_error <= tol and sol.kkt_error == r.kkt_error
    # the end-game: at most 20 iterations (each of OCP 2's zone solves), at or below the old cost
    assert r.iterations <= 20
    assert sol.history["cost"].size <= 20 * sol.outer_iterations
    assert r.cost <= COST_BEFORE[number]


def test_ocp1_tracks_alpha(cfg, solutions):
    sol = solutions[1]
    a = sol.result.X[:, IALPHA]
    # after the initial transient alpha sits at the reference
    assert abs(a[-10:].mean() - cfg.ocp1.alpha_ref) < 2e-3
    un = sol.uncontrolled[:, IALPHA]
    assert sol.result.cost < 0.5 * ocp_cost(cfg, 1, sol.times, sol.uncontrolled, np.full((50, 1), 0.131))
    assert np.abs(un - cfg.ocp1.alpha_ref).max() > np.abs(a[5:] - cfg.ocp1.alpha_ref).max()


def test_ocp2_avoids_both_zones(cfg, solutions):
    sol = solutions[2]
    X = sol.result.X
    zones = zone_masks(cfg, X[:, IX])
    assert zones[0].any() and zones[1].any()
    assert np.all(X[zones[0], IZ] >= cfg.ocp2.above_z - 1e-3)
    assert np.all(X[zones[1], IZ] <= cfg.ocp2.below_z + 1e-3)
    # the uncontrolled flight goes through both
    un = sol.uncontrolled
    uz = zone_masks(cfg, un[:, IX])
    assert np.any(un[uz[0], IZ] < cfg.ocp2.above_z) and np.any(un[uz[1], IZ] > cfg.ocp2.below_z)


def test_ocp3_respects_temperature(cfg, solutions):
    sol = solutions[3]
    assert np.max(sol.t_max[1:]) <= cfg.ocp3.t_limit + 1e-6
    assert np.max(sol.t_max[1:]) > cfg.ocp3.t_limit - 0.5  # the limit is active


@pytest.mark.parametrize("number", [1, 2, 3])
def test_reflown_through_panel_model(cfg, solutions, number):
    """The TFC solutions flown through the direct model: ≤ 10 ft into a zone, ≤ 0.5 R over the limit."""
    check = refly(cfg, solutions[number])
    assert check["status"] == "completed", check["message"]
    v = check["violations"]
    if number == 2:
        assert v["no_fly_ft"] <= 10.0
    if number == 3:
        assert v["temperature_R"] <= 0.5
    assert v["alpha_rad"] <= 1e-3
    if number == 1:
        assert check["cost"] == pytest.approx(solutions[number].result.cost, rel=0.02)
    else:  # the cost is the controls' alone (issue 18.4): the re-flight's terminal state is the check
        assert check["cost"] is None
        err = np.abs(check["terminal_error"])  # x, z [ft], theta, alpha [rad], v [ft/s]
        assert err[0] <= 1.0 and err[1] <= 1.0 and err[2:4].max() <= 1e-5 and err[4] <= 0.05, err


def test_ocp2_matches_independent_nlp(cfg, solutions, tfc_aero):
    """DPIP's cost is within 1 % of SLSQP on the same discrete problem (same zone nodes)."""
    sol = solutions[2]
    zones = zone_masks(cfg, sol.result.X[:, IX])
    ocp = build_ocp(2, cfg, tfc_aero, zones=zones)
    dyn, dt, n_nodes = ocp.dynamics, ocp.dt, ocp.times.size
    x0 = ocp.problem.x0
    w = cfg.ocp2.weight
    o = cfg.ocp2

    def roll(u):
        X = np.empty((n_nodes, 5))
        X[0] = x0
        fx = np.empty((n_nodes - 1, 5, 5))
        fu = np.empty((n_nodes - 1, 5, 1))
        for k in range(n_nodes - 1):
            X[k + 1], fx[k], fu[k] = dyn.rk4_step(X[k], u[k : k + 1], dt, jacobian=True)
        return X, fx, fu

    def sens(fx, fu):
        S = np.zeros((n_nodes, 5, n_nodes - 1))
        for k in range(n_nodes - 1):
            S[k + 1] = fx[k] @ S[k]
            S[k + 1, :, k] += fu[k, :, 0]
        return S

    cache = {}

    def state(u):
        key = u.tobytes()
        if key not in cache:
            X, fx, fu = roll(u)
            cache.clear()
            cache[key] = (X, sens(fx, fu))
        return cache[key]

    idx1 = np.flatnonzero(zones[0][1:]) + 1
    idx2 = np.flatnonzero(zones[1][1:]) + 1

    def cons(u):
        X, _ = state(u)
        return np.concatenate([X[idx1, IZ] - o.above_z, o.below_z - X[idx2, IZ]]) / 1e4

    def cons_jac(u):
        _, S = state(u)
        return np.vstack([S[idx1, IZ], -S[idx2, IZ]]) / 1e4

    res = minimize(
        lambda u: 0.5 * w * dt * np.sum(u**2), np.zeros(n_nodes - 1), jac=lambda u: w * dt * u,
        constraints=[{"type": "ineq", "fun": cons, "jac": cons_jac}], method="SLSQP",
        options={"maxiter": 300, "ftol": 1e-12},
    )
    assert res.success, res.message
    # measured: cost 1.5e-6 relative, controls 6e-6 of their largest value
    assert sol.result.cost == pytest.approx(res.fun, rel=1e-4)
    np.testing.assert_allclose(sol.result.U[:, 0], res.x, atol=1e-4 * np.abs(res.x).max())


@pytest.mark.parametrize("number, scale", [(1, 1e3), (3, 0.1)])
def test_ocp_matches_slsqp_on_the_same_discrete_problem(cfg, solutions, tfc_aero, number, scale):
    """OCP 1 and 3: DPIP's optimum within 1e-4 of SLSQP's (exact sensitivities, cold start).

    OCP 3's cost (0.0047) is divided by 0.1: unscaled, SLSQP reached the same point but, on some
    machines (single-threaded BLAS), ended with "positive directional derivative" (no descent left
    at its precision) instead of its own convergence test.

    Measured: OCP 1 2.2e-7, OCP 3 1.9e-5 (DPIP above: its barrier floor is kkt_tol / 10).
    SLSQP runs on the array path (``compiled=False``), DPIP on the compiled one.
    """
    sol = solutions[number]
    ocp = build_ocp(number, cfg, tfc_aero, compiled=False)
    ref = slsqp_reference(ocp.problem, ocp.u0, scale=scale)
    assert ref.status == 0, ref.message
    assert ref.max_violation <= 1e-9
    assert sol.result.cost == pytest.approx(ref.cost, rel=1e-4)
    assert sol.result.cost >= ref.cost * (1.0 - 1e-6)  # SLSQP finds no lower point either
    np.testing.assert_allclose(sol.result.U, ref.U, atol=1e-3 * np.abs(ref.U).max())


def test_ocp1_from_zero_elevon_reaches_the_same_optimum(cfg, solutions, tfc_aero):
    """The thesis's DPIP needed the trimmed start.  δe ≡ 0 flown open loop leaves α's range after
    five nodes, so no single-shooting iterate exists there; over growing horizons (each stage
    started from the last one's controls, the last held) DPIP reaches the same optimum."""
    ocp = build_ocp(1, cfg, tfc_aero)
    zero = np.zeros_like(ocp.u0)
    assert np.abs(ocp.u0).min() > 0.1  # the trimmed start is far from zero
    assert flyable_nodes(ocp.problem, zero) == 5
    with pytest.raises(DomainError):
        solve(ocp.problem, zero, ocp.options)
    res, total = solve_growing(ocp.problem, zero, ocp.options)
    assert res.converged and res.stop_rule == "kkt", res.message
    assert res.U.shape == ocp.u0.shape and res.kkt_error <= cfg.ocp1.kkt_tol
    assert res.cost == pytest.approx(solutions[1].result.cost, rel=1e-4)
    np.testing.assert_allclose(res.U, solutions[1].result.U, atol=1e-3)
    assert total <= 120  # measured 91 (stages of 5, 8, 16 and 51 nodes) against 19 from trim


def test_ocp1_warm_starts(cfg, solutions, tfc_aero):
    """From its own solution DPIP stops at once; shifted one node it re-solves in ≤ 2 iterations
    to the cold solution of the shifted problem (the receding-horizon call)."""
    ocp = build_ocp(1, cfg, tfc_aero)
    first = solutions[1].result
    again = solve(ocp.problem, None, ocp.options, warm=WarmStart.from_result(first))
    assert again.converged and again.iterations <= 2
    assert again.cost == pytest.approx(first.cost, rel=1e-12)
    shifted = dataclasses.replace(ocp.problem, x0=first.X[1].copy())
    cold = solve(shifted, ocp.u0, ocp.options)
    warm = solve(shifted, None, ocp.options, warm=shift(first, 1))
    assert cold.converged and warm.converged, (cold.message, warm.message)
    assert warm.iterations <= 2 < cold.iterations
    assert warm.cost == pytest.approx(cold.cost, rel=1e-5)
    np.testing.assert_allclose(warm.U, cold.U, atol=1e-3)


@pytest.fixture(scope="session")
def direct_ocp1(cfg, default_artifacts):
    return solve_ocp(1, cfg, load_aero("direct", cfg, default_artifacts))


def test_direct_model_solves_ocp1_and_agrees_with_tfc(cfg, solutions, direct_ocp1):
    """The panel model (numerical partials, vectorised over the nodes) converges to the TFC's cost
    within 1e-4 (measured 3.7e-5: the surrogate's own error)."""
    assert direct_ocp1.converged, direct_ocp1.stop_reason
    assert direct_ocp1.result.kkt_error <= cfg.ocp1.kkt_tol and direct_ocp1.stop_rule == "kkt"
    assert direct_ocp1.result.hessian == "gauss-newton"
    assert direct_ocp1.result.cost == pytest.approx(solutions[1].result.cost, rel=1e-4)
    np.testing.assert_allclose(direct_ocp1.result.U, solutions[1].result.U, atol=5e-3)


@pytest.mark.parametrize("variant", ["thesis", "flyable"])
@pytest.mark.parametrize("build", [{}, {"compiled": False}, {"exact_second": False}, {"hessian": "full"}])
def test_built_in_problems_return_the_shapes_the_solver_checks(cfg, tfc_aero, variant, build):
    """The built-in OCPs skip DPIP's shape check at solve time; this is that check, done here once
    for every way of building them (the direct model's in the next test)."""
    for number in (1, 2, 3):
        ocp = build_ocp(number, cfg, tfc_aero, variant=variant, **build)
        assert ocp.options.check_problem is False
        check_problem(ocp.problem, ocp.u0)  # raises InputError naming a function of the wrong shape


def test_direct_model_problems_return_the_shapes_the_solver_checks(cfg, direct_aero):
    for number in (1, 2, 3):
        ocp = build_ocp(number, cfg, direct_aero)
        assert ocp.options.check_problem is False
        check_problem(ocp.problem, ocp.u0)


def test_remembered_rk4_batches_are_fresh_copies_of_the_same_numbers(cfg, tfc_aero):
    """The discrete dynamics answer a repeated batch from memory, never a stale or shared array
    (on the array path, so each answer is bit-identical to the model's own step)."""
    ocp = build_ocp(2, cfg, tfc_aero, compiled=False)
    pb, dyn, dt = ocp.problem, ocp.dynamics, ocp.times[1] - ocp.times[0]
    X = np.tile(ocp.problem.x0, (4, 1)) + np.array([0.0, 100.0, 0.0, 0.01, 10.0]) * np.arange(4)[:, None]
    U = np.full((4, 1), 0.002)
    k = np.arange(4)
    fx, fu = pb.dynamics_jac(X, U, k)
    _, fx_ref, fu_ref = dyn.rk4_step(X, U, dt, jacobian=True)
    np.testing.assert_array_equal(fx, fx_ref)
    np.testing.assert_array_equal(fu, fu_ref)
    fx[:] = 0.0  # a caller writing into the result ...
    again, _ = pb.dynamics_jac(X, U, k)
    np.testing.assert_array_equal(again, fx_ref)  # ... does not change what comes back
    X2 = X.copy()
    X2[0, 1] += 1.0
    np.testing.assert_array_equal(pb.dynamics_jac(X2, U, k)[0], dyn.rk4_step(X2, U, dt, jacobian=True)[1])
    nxt = pb.dynamics(X, U, k)
    nxt[:] = 0.0
    np.testing.assert_array_equal(pb.dynamics(X, U, k), dyn.rk4_step(X, U, dt))


@pytest.fixture(scope="session")
def direct_aero(cfg, default_artifacts):
    return load_aero("direct", cfg, default_artifacts)


@pytest.mark.parametrize("number, scale", [(1, 1e3), (3, 1.0)])
def test_direct_model_matches_slsqp(cfg, direct_ocp1, direct_aero, number, scale):
    """The panel model's OCPs 1 and 3 at KKT tolerance, within 1e-4 of SLSQP on the same problem
    (measured 2.0e-7 and 1.9e-5; OCP 2's SLSQP takes ~40 s with the panel model, not run here).

    The TFC problems are checked against SLSQP from a cold start; with the panel model that
    costs minutes, so here SLSQP starts from DPIP's solution and must find nothing better:
    a point that is not the optimum (as DPIP's OCP 3 once stopped 0.3 % above it) fails."""
    sol = direct_ocp1 if number == 1 else solve_ocp(3, cfg, direct_aero)
    r = sol.result
    assert sol.converged and r.stop_rule == "kkt", sol.stop_reason
    assert r.kkt_error <= getattr(cfg, f"ocp{number}").kkt_tol and r.iterations <= 20
    ocp = build_ocp(number, cfg, direct_aero)
    ref = slsqp_reference(ocp.problem, r.U, scale=scale)
    assert ref.status in (0, 8), ref.message  # 8: no descent left at SLSQP's precision
    assert ref.max_violation <= 1e-9
    assert r.cost == pytest.approx(ref.cost, rel=1e-4)
