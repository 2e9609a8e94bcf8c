"""The flyable OCP variants (issue 13): path constraints between the nodes, the elevon rate.

- the between-node constraints' exact Jacobians (RK4 stage states and
  sub-samples) against central differences of the constraints themselves;
- a small problem with a thin obstacle between two nodes: the node-only
  solution flies through it, the between-node one does not (checked on the
  exact flow, sampled densely);
- OCP 1 flyable: the rate bound holds at every interval and is active;
- the issue's targets that a TFC solve reaches in seconds (OCP 2's re-flown
  zone incursion, OCP 3's re-flown temperature excess, the thesis rows unchanged).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hvtfc.dynamics.rk4 import rk4_step
from hvtfc.ocp.dpip import Options, solve
from hvtfc.ocp.problem import (
    Problem,
    fd_stage_jacobian,
    next_state_constraint,
    rollout,
    stack_constraints,
)
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.thesis.flyable import (
    Sampler,
    between_constraint,
    elevon_rate_max,
    time_ordered,
    widened_masks,
)
from hvtfc.thesis.problems import build_ocp, solve_ocp
from hvtfc.thesis.refly import refly
from hvtfc.thesis.zones import Zone


@pytest.fixture(scope="module")
def tfc_aero(cfg, default_artifacts):
    return load_aero("tfc", cfg, default_artifacts, outside="extrapolate")


def _with_between(cfg, number: int, between: str, samples: int = 4):
    sec = f"ocp{number}"
    s = getattr(cfg, sec)
    s = dataclasses.replace(s, flyable=dataclasses.replace(s.flyable, between=between, samples=samples))
    return dataclasses.replace(cfg, **{sec: s})


@pytest.mark.parametrize(("number", "between"), [(3, "stages"), (3, "samples"), (2, "samples"), (2, "stages"), (1, "samples")])
def test_between_node_constraint_jacobians_match_finite_differences(cfg, tfc_aero, number, between):
    c = _with_between(cfg, number, between)
    ocp = build_ocp(number, c, tfc_aero, variant="flyable")
    pb = ocp.problem
    rng = np.random.default_rng(number)
    U = ocp.u0 + (0.02 if number == 1 else 2e-3) * rng.standard_normal(ocp.u0.shape)

    X = rollout(pb, U)
    k = np.arange(pb.N - 1)
    gx, gu = pb.ineq_jac(X[:-1], U, k)
    fx, fu = fd_stage_jacobian(pb.ineq, X[:-1], U, k)
    # the stacked rows include the node constraints; the between-node rows are the larger part
    assert gx.shape[1] > (8 if number == 1 else 6)
    scale = max(np.abs(gu).max(), 1.0)
    assert np.abs(gu - fu).max() <= 1e-5 * scale
    assert np.abs(gx - fx).max() <= 1e-5 * max(np.abs(gx).max(), 1.0)


# -- a thin obstacle between two nodes ---------------------------------------------------


class Glide:
    """ẋ = 1, ż = w, ẇ = u: a point flying at unit speed that steers its climb rate."""

    n, m = 3, 1

    def field(self, x, u, order=0):
        f = np.stack([np.ones(len(x)), x[:, 2], u[:, 0]], axis=1)
        if order == 0:
            return f
        fx = np.zeros((len(x), 3, 3))
        fx[:, 1, 2] = 1.0
        fu = np.zeros((len(x), 3, 1))
        fu[:, 2, 0] = 1.0
        return f, fx, fu

    def rk4_step(self, X, U, dt, jacobian=False):
        return rk4_step(self.field, X, U, dt, order=1 if jacobian else 0)


OBSTACLE = Zone(4.3, 4.6, 0.5, "floor")  # stay at or above z = 0.5 for x in [4.3, 4.6]; nodes at x = 0, 1, ..., 10


def _glide_problem(between: bool):
    dyn, dt, N = Glide(), 1.0, 11
    sampler = Sampler(dyn, dt, "samples" if between else "nodes", 10)

    def f(X, U, k):
        return dyn.rk4_step(X, U, dt)

    def f_jac(X, U, k):
        return dyn.rk4_step(X, U, dt, jacobian=True)[1:]

    X_ref = np.column_stack([np.arange(N, dtype=float), np.zeros(N), np.zeros(N)])
    Z_ref = sampler.states(X_ref[:-1], np.zeros((N - 1, 1))) if sampler.size else np.zeros((N - 1, 0, 3))
    nodes, inner = widened_masks((OBSTACLE,), time_ordered(X_ref, Z_ref)[:, 0], sampler.size)
    if not between:  # the thesis's rule: the nodes inside the band (none here)
        nodes = OBSTACLE.inside_x(X_ref[:, 0])[None]

    def c_node(X, j):
        return np.where(nodes[0, j], OBSTACLE.margin(X[:, 1]), -1.0)[:, None]

    def c_node_jac(X, j):
        out = np.zeros((len(X), 1, 3))
        out[:, 0, 1] = np.where(nodes[0, j], OBSTACLE.dmargin_dz, 0.0)
        return out

    pairs = [next_state_constraint(c_node, f, c_node_jac, f_jac)]
    if between:
        def c_in(Z, k, s):
            return np.where(inner[0, k, s], OBSTACLE.margin(Z[:, 1]), -1.0)[:, None]

        def c_in_jac(Z, k, s):
            out = np.zeros((len(Z), 1, 3))
            out[:, 0, 1] = np.where(inner[0, k, s], OBSTACLE.dmargin_dz, 0.0)
            return out

        pairs.append(between_constraint(c_in, c_in_jac, sampler))
    g, g_jac = stack_constraints(*pairs)
    return Problem(
        x0=np.zeros(3), N=N, dynamics=f, dynamics_jac=f_jac, ineq=g, ineq_jac=g_jac,
        stage_cost=lambda X, U, k: 0.5 * U[:, 0] ** 2,
        stage_cost_grad=lambda X, U, k: (np.zeros_like(X), U.copy()),
        stage_cost_hess=lambda X, U, k: (np.zeros((len(X), 3, 3)), np.zeros((len(X), 3, 1)), np.ones((len(X), 1, 1))),
        name="thin obstacle",
    )


def _exact_incursion(U, per_interval: int = 1000) -> float:
    """The exact flow (z = z_k + w_k t + u_k t²/2 with u held), sampled densely: the deepest incursion."""
    z = w = 0.0
    worst = 0.0
    t = np.linspace(0.0, 1.0, per_interval + 1)
    for k, u in enumerate(np.asarray(U)[:, 0]):
        zs = z + w * t + 0.5 * u * t**2
        worst = max(worst, float(OBSTACLE.depth(k + t, zs).max()))
        z, w = z + w + 0.5 * u, w + u
    return worst


def test_thin_obstacle_between_nodes_is_avoided_only_by_the_between_node_constraints():
    opts = Options(max_iter=200, kkt_tol=1e-8, stop_rule="kkt")
    node_only = solve(_glide_problem(between=False), np.zeros((10, 1)), opts)
    between = solve(_glide_problem(between=True), np.zeros((10, 1)), opts)
    assert node_only.converged and between.converged
    # the node-only solution never sees the obstacle: it flies straight through it
    assert _exact_incursion(node_only.U) == pytest.approx(0.5, abs=1e-9)
    # the between-node one passes over it (within the curvature between two of its ten samples)
    assert _exact_incursion(between.U) <= 1e-3
    assert between.cost > 1e-3


# -- OCP 1's elevon rate ----------------------------------------------------------------


@pytest.fixture(scope="module")
def flyable_ocp1(cfg, tfc_aero):
    return solve_ocp(1, cfg, tfc_aero, variant="flyable")


def test_elevon_rate_bound_holds_at_every_interval_and_is_active(cfg, tfc_aero, flyable_ocp1):
    sol = flyable_ocp1
    assert sol.converged, sol.stop_reason
    rate_max = cfg.ocp1.flyable.elevon_rate_max
    assert rate_max > 0
    x0 = sol.result.X[0]
    trimmed_elevon0 = float(tfc_aero.trimmed(x0[1], x0[4], x0[3])["elevon"])
    u = np.concatenate([[trimmed_elevon0], sol.result.U[:, 0]])
    rates = np.abs(np.diff(u)) / (sol.times[1] - sol.times[0])
    assert np.all(rates <= rate_max * (1 + 1e-6))
    assert rates.max() >= rate_max * (1 - 1e-3)  # active somewhere
    assert elevon_rate_max(sol.result.U, sol.times[1] - sol.times[0]) <= rate_max * (1 + 1e-6)
    assert sol.result.X.shape[1] == 6  # the carried previous elevon is not a state of the model


# -- the targets a TFC solve reaches ----------------------------------------------------


def test_ocp2_flyable_reflown_stays_out_of_the_zones(cfg, tfc_aero):
    thesis = refly(cfg, solve_ocp(2, cfg, tfc_aero))
    flyable = refly(cfg, solve_ocp(2, cfg, tfc_aero, variant="flyable"))
    assert thesis["checks"]["zone_incursion_ft"] > 100.0  # the thesis rows meet the zones at the nodes only
    assert not thesis["meets_constraints"]
    assert flyable["checks"]["zone_incursion_ft"] <= 10.0
    assert flyable["meets_constraints"]


def test_ocp3_flyable_reflown_within_the_temperature_limit(cfg, tfc_aero):
    sol = solve_ocp(3, cfg, tfc_aero, variant="flyable")
    check = refly(cfg, sol)
    assert check["checks"]["temperature_excess_R"] <= 0.5
    assert check["meets_constraints"]
    assert check["cost"] is None  # OCP 3's cost is the controls' alone: no re-flown cost check
    assert np.all(np.isfinite(check["terminal_error"]))


def test_dense_output_ends_on_the_step_and_stage_states_are_the_stage_arguments(cfg, tfc_aero):
    from hvtfc.dynamics import dynamics_from_config
    from hvtfc.dynamics.rk4 import dense_states, stage_states

    dyn = dynamics_from_config(cfg, "zero-moment", tfc_aero)
    x = np.asarray(cfg.simulation.start[:5], dtype=float)[None]
    u = np.array([[0.002]])
    end = dense_states(dyn.field, x, u, 1.0, [1.0])[:, 0]
    assert np.allclose(end, dyn.rk4_step(x, u, 1.0), rtol=1e-14, atol=1e-9)
    k1 = dyn.field(x, u)
    assert np.allclose(stage_states(dyn.field, x, u, 1.0)[:, 0], x + 0.5 * k1, rtol=1e-15)
