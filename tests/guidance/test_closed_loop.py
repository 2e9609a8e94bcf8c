"""Receding-horizon guidance of OCP 2 against the panel-model truth: what closing the loop does."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hvtfc.dynamics import IALPHA, IQ, ITHETA, IV, IX, IZ
from hvtfc.errors import HvtfcError, InputError
from hvtfc.guidance import DispersionSpec, draw, run_case
from hvtfc.thesis.closed_loop import fly_case
from hvtfc.thesis.problems import ocp_cost

from .conftest import quiet_dispersions


def _with_cfg(payload, cfg, replan_s: float = 1.0):
    """The payload with ``cfg``, re-planning every ``replan_s`` (the default config's 1 s; smoke has 10 s)."""
    cfg = dataclasses.replace(cfg, closed_loop=dataclasses.replace(cfg.closed_loop, replan_s=replan_s))
    return dataclasses.replace(payload, cfg=cfg)


def test_no_dispersions_reproduces_the_open_loop_solution(ocp2_payload):
    """Without dispersions the re-plans keep the nominal plan: same trajectory within 1 ft, cost within 0.5 %."""
    p = _with_cfg(ocp2_payload, quiet_dispersions(ocp2_payload.cfg))
    r = fly_case(p, 0)
    assert r["error"] is None and r["success"], r["error"]
    assert all(r["replan_ok"]) and len(r["solve_times"]) == 120
    assert r["replan_failures"] == 0 and r["replan_fallbacks"] == 0
    nodes = r["closed"]["node_states"]
    nom = p.nominal.X
    dev = np.abs(nodes[:, [IX, IZ]] - nom[:, [IX, IZ]]).max()
    assert dev < 1.0, f"closed loop departs from the open-loop solution by {dev:.3f} ft"
    j_nom = ocp_cost(p.cfg, 2, np.linspace(0.0, 120.0, 121), nom, p.nominal.U)
    assert r["closed"]["cost"] == pytest.approx(j_nom, rel=5e-3)
    # the warm start does its job: a re-plan from the plan's own state takes a few iterations (cold: ~20)
    assert np.median(r["iterations"]) <= 3


def test_large_density_error_is_brought_to_the_targets(ocp2_payload):
    """A 20 % thinner atmosphere: the open-loop plan misses the terminal altitude and speed by far
    (about 3,000 ft and 180 ft/s), the closed loop arrives within the tolerances (500 ft, 50 ft/s)."""
    cfg = quiet_dispersions(ocp2_payload.cfg, density_scale=0.8)
    r = fly_case(_with_cfg(ocp2_payload, cfg), 0)
    c = cfg.closed_loop
    o, cl = r["open"]["terminal_errors"], r["closed"]["terminal_errors"]
    assert o is not None and cl is not None, (r["open"]["error"], r["closed"]["error"])
    assert abs(o["altitude_ft"]) > 4 * c.tol_altitude_ft and abs(o["velocity_fps"]) > 3 * c.tol_velocity_fps, o
    assert abs(cl["altitude_ft"]) <= c.tol_altitude_ft, cl
    assert abs(cl["velocity_fps"]) <= c.tol_velocity_fps, cl
    assert abs(cl["altitude_ft"]) * 10 < abs(o["altitude_ft"])
    assert abs(cl["velocity_fps"]) * 10 < abs(o["velocity_fps"])
    # with the measured force factors the plans fly the truth's force levels: the last re-plans
    # meet the targets as the surrogate's own solution would (measured 0.003 ft, 0.0002 ft/s)
    assert c.force_estimate_gain > 0.0
    assert abs(cl["altitude_ft"]) < 0.05 and abs(cl["velocity_fps"]) < 0.01, cl
    assert r["closed"]["zone_ft"] <= c.tol_zone_ft
    # every re-plan converged (so the case's success is not bought by flying stale plans)
    assert r["replan_failures"] == 0 and r["success"], r["error"]


def test_dispersions_depend_on_the_case_number_only():
    spec = DispersionSpec(density_sigma=0.05, altitude_sigma_ft=300.0, wind_sigma_fps=3.0)
    a = [draw(spec, 7, k) for k in (3, 1, 2)]
    b = [draw(spec, 7, k) for k in (1, 2, 3)]
    assert a[0] == b[2] and a[1] == b[0]
    assert draw(spec, 7, 1) != draw(spec, 7, 2)
    assert draw(spec, 8, 1) != draw(spec, 7, 1)


def test_a_negative_standard_deviation_is_the_case_s_error(ocp2_payload):
    with pytest.raises(InputError, match="drag_sigma"):
        draw(DispersionSpec(drag_sigma=-0.1), 1, 0)
    cfg = quiet_dispersions(ocp2_payload.cfg, drag_sigma=-0.1)
    r = run_case(fly_case, _with_cfg(ocp2_payload, cfg, replan_s=60.0), 4)
    assert r["case"] == 4 and "drag_sigma" in r["error"] and "standard deviation" in r["error"]


def test_a_density_that_drives_the_plant_out_of_its_domain_is_reported(ocp2_payload):
    """Ten times the density: the vehicle slows below Mach 3; the case says where, nothing raises."""
    cfg = quiet_dispersions(ocp2_payload.cfg, density_scale=10.0)
    r = run_case(fly_case, _with_cfg(ocp2_payload, cfg, replan_s=60.0), 0)
    assert r["success"] is False
    assert "left its domain" in r["error"], r["error"]
    assert r["closed"]["final_state"] is None and r["open"]["error"]


def test_the_plant_without_dispersions_is_the_zero_moment_model(ocp2_payload, smoke_cfg):
    """With no wind and no dispersions the truth plant's rates are those of hvtfc.dynamics."""
    from hvtfc.dynamics import dynamics_from_config
    from hvtfc.guidance import NOMINAL
    from hvtfc.thesis.closed_loop import plant_for

    plant = plant_for(ocp2_payload, NOMINAL)
    dyn = dynamics_from_config(smoke_cfg, "zero-moment", ocp2_payload.direct)
    x = np.array([1000.0, 61000.0, 0.01, 0.02, 4900.0])
    ours, _, _ = plant.rates(x, 0.003)
    np.testing.assert_allclose(ours, dyn.rhs(x, np.array([0.003])), rtol=1e-12, atol=1e-12)
    assert ours[IV] < 0.0


def _fly_both(plant, x, k, u, X):
    """The interval k -> k + 1 flown by the compiled kernel and by the Python steps: (states, times) or the error."""
    out = []
    for p in (plant, dataclasses.replace(plant, compiled=False)):
        try:
            out.append(p.fly_interval(x, float(k), k + 1.0, u, X[k, 3], X[k + 1, 3]))
        except HvtfcError as exc:
            out.append(str(exc))
    return out


def test_the_compiled_plant_flies_the_python_steps(ocp2_payload):
    """hvtfc.kernels.plant against the Python RK4 of Plant: the dispersed zero-moment and full-state
    plants in a wind agree to the last bits, and where the Python steps raise (leaving the domain, a
    non-positive dispersed temperature) the compiled path raises the same. The angles (θ, α [rad],
    Q [rad/s]) are compared relative to at least 0.01: α is the sum of rates ~1e-2 rad/s that nearly
    cancel, so an α of 1e-3 carries their rounding (measured 2.4e-18 rad; 2.4e-16 of 0.01, 1.2e-16
    relative elsewhere)."""
    from hvtfc.thesis.closed_loop import plant_for

    c = ocp2_payload.cfg.closed_loop
    X, U = ocp2_payload.nominal.X, ocp2_payload.nominal.U
    worst, errors, compared = 0.0, [], 0
    for case in range(3):
        d = dataclasses.replace(draw(DispersionSpec.from_config(c.dispersions), c.seed, case), wind_fps=8.0 * (case - 1))
        zero = plant_for(ocp2_payload, d)
        full = dataclasses.replace(zero, model="full-state", gain=0.5, dt=0.05)
        for k in (0, 40, 100):
            for plant, x, u in ((zero, X[k], U[k, 0]), (full, np.append(X[k], 1e-3), -0.01 * case)):
                a, b = _fly_both(plant, x, k, u, X)
                if isinstance(a, str) or isinstance(b, str):
                    assert a == b
                    errors.append(a)
                    continue
                np.testing.assert_array_equal(a[1], b[1])
                floor = np.zeros(b[0].shape[1])
                floor[[ITHETA, IALPHA, *([IQ] if b[0].shape[1] > IQ else [])]] = 0.01  # rad, rad/s
                worst = max(worst, float(np.max(np.abs(a[0] - b[0]) / np.maximum(np.abs(b[0]), floor))))
                compared += 1
    assert compared >= 9 and worst <= 1e-15, (compared, worst)
    assert any("left its domain" in e for e in errors)  # the full-state elevons above leave the alpha range
    cold = plant_for(ocp2_payload, dataclasses.replace(draw(DispersionSpec.from_config(c.dispersions), c.seed, 0),
                                                       temperature_offset_R=-1000.0))
    a, b = _fly_both(cold, X[0], 0, U[0, 0], X)
    assert a == b and "temperature non-positive" in a, a


def test_the_full_state_plant_follows_the_plan_with_the_alpha_feedback(ocp2_payload, smoke_cfg):
    """Eq. 2.26: the full-state plant flies the zero-moment plans with δe = δe_trim + K(α − α_plan).

    (The unstable vehicle needs surrogates fitted for it, a config with ``vehicle.variant = "unstable"``:
    the plan's δe_trim must be the flown vehicle's.)"""
    cfg = quiet_dispersions(smoke_cfg)
    cfg = dataclasses.replace(cfg, closed_loop=dataclasses.replace(cfg.closed_loop, plant="full-state"))
    p = _with_cfg(ocp2_payload, cfg, replan_s=20.0)
    r = fly_case(p, 0)
    assert r["closed"]["error"] is None, r["closed"]["error"]
    assert r["closed"]["states"].shape[1] == 6
    dev = np.abs(r["closed"]["node_states"][:, IZ] - p.nominal.X[:, IZ]).max()
    assert dev < 200.0, dev


def test_the_sensed_forces_scale_with_the_truth_s_density_and_factors(ocp2_payload):
    """At a fixed Mach the panel forces are linear in the pressure (and trim does not move):
    5 % more density, lift × 1.1 and drag × 0.95 give sensed forces of exactly those ratios."""
    from hvtfc.guidance import NOMINAL
    from hvtfc.thesis.closed_loop import plant_for

    d = dataclasses.replace(NOMINAL, density_scale=1.05, lift_factor=1.1, drag_factor=0.95)
    x = np.array([1000.0, 61000.0, 0.03, 0.02, 4900.0])
    lift0, drag0 = plant_for(ocp2_payload, NOMINAL).sensed(x, 0.0)
    lift, drag = plant_for(ocp2_payload, d).sensed(x, 0.0)
    assert lift == pytest.approx(1.05 * 1.1 * lift0, rel=1e-12)
    assert drag == pytest.approx(1.05 * 0.95 * drag0, rel=1e-12)
    # and they are the forces the plant's own rates fly with
    plant = plant_for(ocp2_payload, d)
    direct = plant.aero.point_trimmed(x[IZ], x[IV], x[3])
    assert (lift, drag) == (pytest.approx(direct[0], rel=1e-15), pytest.approx(direct[1], rel=1e-15))


def _planner(payload, gain: float):
    from hvtfc.thesis.closed_loop import OCPPlanner

    cl = dataclasses.replace(payload.cfg.closed_loop, force_estimate_gain=gain)
    return OCPPlanner(dataclasses.replace(payload, cfg=dataclasses.replace(payload.cfg, closed_loop=cl)),
                      "zero-moment")


def test_the_force_factors_follow_the_measured_ratio_through_the_filter(ocp2_payload):
    x = np.array([1000.0, 61000.0, 0.03, 0.02, 4900.0])
    lift, drag, *_ = ocp2_payload.aero.point_trimmed(x[IZ], x[IV], x[3])
    p = _planner(ocp2_payload, 1.0)
    p.observe(x, 0.0, 1.2 * lift, 0.9 * drag)
    assert p.force_factors == [pytest.approx(1.2, rel=1e-12), pytest.approx(0.9, rel=1e-12)]
    scaled = p.guidance_aero().point_trimmed(x[IZ], x[IV], x[3])
    assert scaled[0] == pytest.approx(1.2 * lift, rel=1e-12) and scaled[1] == pytest.approx(0.9 * drag, rel=1e-12)
    p = _planner(ocp2_payload, 0.25)
    for _ in range(2):
        p.observe(x, 0.0, 1.2 * lift, 0.9 * drag)
    assert p.force_factors[0] == pytest.approx(1.0 + 0.2 * (1 - 0.75**2), rel=1e-12)
    lo, hi = p.cfg.closed_loop.force_estimate_bounds
    p = _planner(ocp2_payload, 1.0)
    p.observe(x, 0.0, 100.0 * lift, 1e-3 * drag)  # clipped to the bounds
    assert p.force_factors == [hi, lo]
    p = _planner(ocp2_payload, 0.0)  # off: the surrogate as it is
    p.observe(x, 0.0, 1.2 * lift, 0.9 * drag)
    assert p.force_factors == [1.0, 1.0] and p.guidance_aero() is ocp2_payload.aero


def test_measured_force_factors_reach_a_speed_the_surrogate_alone_misses(ocp2_payload):
    """10 % denser air: re-planning with the surrogate as it is ends 59 ft/s slow (the plans keep
    expecting less drag than the truth has); with the factors measured in flight it ends within
    0.01 ft/s (measured 0.006 ft/s, 0.04 ft), every re-plan converged."""
    cfg = quiet_dispersions(ocp2_payload.cfg, density_scale=1.1)
    errors = {}
    for gain in (0.0, cfg.closed_loop.force_estimate_gain):
        c = dataclasses.replace(cfg, closed_loop=dataclasses.replace(cfg.closed_loop, force_estimate_gain=gain))
        r = fly_case(_with_cfg(ocp2_payload, c), 0)
        assert r["closed"]["terminal_errors"] is not None, r["closed"]["error"]
        errors[gain] = (r["closed"]["terminal_errors"], r)
    blind, (measured, r) = errors[0.0][0], errors[cfg.closed_loop.force_estimate_gain]
    assert blind["velocity_fps"] < -cfg.closed_loop.tol_velocity_fps, blind
    assert abs(measured["velocity_fps"]) < 0.05 and abs(measured["altitude_ft"]) < 0.5, measured
    assert r["replan_failures"] == 0 and r["success"], r["error"]


def test_a_flight_s_re_plans_start_full_once_enough_of_them_needed_the_fallback(ocp2_payload):
    """closed_loop.full_hessian_after: Gauss-Newton first until that many fallbacks, then the full Hessian."""
    p = _planner(ocp2_payload, 0.0)
    after = p.cfg.closed_loop.full_hessian_after
    assert after >= 1 and p.cfg.closed_loop.replan_hessian == "gauss-newton"
    nominal = ocp2_payload.nominal
    guess = nominal.shifted(1)
    x0 = nominal.X[1]
    hessians = []
    for _ in range(after + 1):
        _, opts = p.problem(x0, 1, guess)
        hessians.append(opts.hessian)
        assert p.fallback(opts)[0].hessian == "full"  # the attempt after the first
    assert hessians == ["gauss-newton"] * after + ["full"] and p.fallbacks == after + 1
    never = _planner(dataclasses.replace(ocp2_payload, cfg=dataclasses.replace(
        ocp2_payload.cfg, closed_loop=dataclasses.replace(ocp2_payload.cfg.closed_loop, full_hessian_after=0))), 0.0)
    for _ in range(after + 2):
        never.fallback(never.problem(x0, 1, guess)[1])
    assert never.problem(x0, 1, guess)[1].hessian == "gauss-newton"


def test_a_warm_start_follows_the_previous_plan_s_feedback_policy(ocp2_payload):
    """closed_loop.warm_feedback: from a state 300 ft below the plan's, U + K (x - X) brings the start's
    trajectory back towards the plan (the open-loop controls keep it ~200 ft off), and the re-plan from
    it converges in no more iterations (measured: RMS 131 against 206 ft; 5 against 6 iterations)."""
    from hvtfc.guidance.warm import warm_solve

    p = _planner(ocp2_payload, 0.0)
    assert p.warm_feedback and ocp2_payload.nominal.K is not None
    guess = ocp2_payload.nominal.shifted(1)
    x0 = guess.X[0] + np.array([0.0, -300.0, 0.0, 0.0, 0.0])
    problem, opts = p.problem(x0, 1, guess)
    starts = {track: warm_solve(problem, dataclasses.replace(opts, max_iter=0), guess, 0.0, track).X
              for track in (True, False)}
    rms = {track: float(np.sqrt(np.mean((X[:, IZ] - guess.X[:, IZ]) ** 2))) for track, X in starts.items()}
    assert rms[True] < 0.8 * rms[False], rms
    its = {track: warm_solve(problem, opts, guess, 0.0, track) for track in (True, False)}
    assert its[True].converged and its[False].converged
    assert its[True].iterations <= its[False].iterations, (its[True].iterations, its[False].iterations)


def test_no_cold_start_right_after_a_failed_re_plan(ocp2_payload):
    """closed_loop.cold_start_after_failure off: right after a re-plan that failed every attempt
    (``replanned(False)``) the next one gets no cold start; after a converged one it does, and so it
    does after a failure with the key on."""
    p = _planner(ocp2_payload, 0.0)
    assert p.cfg.closed_loop.cold_start and not p.cfg.closed_loop.cold_start_after_failure
    nominal = ocp2_payload.nominal
    p.problem(nominal.X[0], 0, nominal)
    assert p.cold_start() is not None  # the first re-plan
    p.replanned(False)
    p.problem(nominal.X[1], 1, nominal.shifted(1))
    assert p.cold_start() is None
    p.replanned(True)
    p.problem(nominal.X[2], 2, nominal.shifted(2))
    assert p.cold_start() is not None
    cl = dataclasses.replace(ocp2_payload.cfg.closed_loop, cold_start_after_failure=True)
    always = _planner(dataclasses.replace(ocp2_payload, cfg=dataclasses.replace(ocp2_payload.cfg, closed_loop=cl)), 0.0)
    always.replanned(False)
    always.problem(nominal.X[1], 1, nominal.shifted(1))
    assert always.cold_start() is not None

def test_after_consecutive_failed_re_plans_only_first_attempts_until_one_converges(ocp2_payload):
    """closed_loop.first_attempt_only_after = 2: after two re-plans in a row failed every attempt,
    the next get no fallback, cold start or zone re-solve; one converged re-plan restores them all,
    and with the key 0 a flight never gives them up. The zone re-solve is asked for the solve of
    a plan one node ahead of the vehicle (the case of the next test, which it re-solves)."""
    from hvtfc.ocp import dpip

    assert ocp2_payload.cfg.closed_loop.first_attempt_only_after == 2
    # cold starts also right after a failure, so that only first_attempt_only can withhold them
    cl = dataclasses.replace(ocp2_payload.cfg.closed_loop, cold_start_after_failure=True)
    payload = dataclasses.replace(ocp2_payload, cfg=dataclasses.replace(ocp2_payload.cfg, closed_loop=cl))
    p = _planner(payload, 0.0)
    cfg, nominal = payload.cfg, payload.nominal
    j = int(np.argmax(nominal.X[:, IX] >= cfg.ocp2.below_x[0])) - 30
    guess = nominal.shifted(j)
    ahead = dataclasses.replace(guess, X=guess.X + np.array([guess.X[31, IX] - guess.X[30, IX], 0, 0, 0, 0]))
    problem, opts = p.problem(nominal.X[j], j, ahead)
    first = dpip.solve(problem, guess.U, opts)

    def rescues():
        return p.fallback(opts) is not None, p.cold_start() is not None

    assert rescues() == (True, True)
    p.replanned(False)
    p.problem(nominal.X[j], j, ahead)
    assert not p.first_attempt_only() and rescues() == (True, True)  # one failure: the rescues stay
    p.replanned(False)
    p.problem(nominal.X[j], j, ahead)
    before = p.fallbacks
    assert p.first_attempt_only() and rescues() == (False, False) and p.rezoned(first) is None
    assert p.fallbacks == before  # a fallback not made is not counted
    p.replanned(True)
    p.problem(nominal.X[j], j, ahead)
    assert not p.first_attempt_only() and rescues() == (True, True) and p.rezoned(first) is not None
    cl = dataclasses.replace(cfg.closed_loop, first_attempt_only_after=0)
    never = _planner(dataclasses.replace(payload, cfg=dataclasses.replace(cfg, closed_loop=cl)), 0.0)
    never.problem(nominal.X[j], j, ahead)
    for _ in range(5):
        never.replanned(False)
    assert not never.first_attempt_only() and never.fallback(opts) is not None
    assert never.cold_start() is not None and never.rezoned(first) is not None


def test_a_re_plan_is_solved_again_with_its_own_trajectory_zones(ocp2_payload):
    """A re-plan takes OCP 2's zone nodes from the previous plan's downrange positions. With that plan
    one node ahead of the vehicle (a slower truth), the node before zone 2 is held below its ceiling;
    ``rezoned`` rebuilds the problem with the zones of the solve's own trajectory, whose solve is then
    settled (its zones are its own), and with ``zone_resolves = 0`` it rebuilds nothing."""
    from hvtfc.ocp import dpip
    from hvtfc.thesis.zones import zone_masks

    p = _planner(ocp2_payload, 0.0)
    cfg, nominal = ocp2_payload.cfg, ocp2_payload.nominal
    entry = int(np.argmax(nominal.X[:, IX] >= cfg.ocp2.below_x[0]))
    j = entry - 30
    guess = nominal.shifted(j)
    spacing = float(guess.X[entry - j, IX] - guess.X[entry - j - 1, IX])
    ahead = dataclasses.replace(guess, X=guess.X + np.array([spacing, 0.0, 0.0, 0.0, 0.0]))
    assert not np.array_equal(zone_masks(cfg, ahead.X[:, IX]), zone_masks(cfg, guess.X[:, IX]))
    problem, opts = p.problem(nominal.X[j], j, ahead)
    first = dpip.solve(problem, guess.U, opts)
    assert not np.array_equal(zone_masks(cfg, first.X[:, IX]), zone_masks(cfg, ahead.X[:, IX]))
    again = p.rezoned(first)
    assert again is not None
    fixed = dpip.solve(again[0], None, again[1], warm=dpip.WarmStart(U=first.U.copy(), mu=1e-5))
    assert fixed.converged, fixed.message
    assert p.rezoned(fixed) is None  # settled: its zones are its own trajectory's
    # the first solve holds the node before the zone at its ceiling (measured 49,999.997 ft, cost
    # 0.0173); free of that node, the re-solve passes it 600 ft higher at a third of the cost
    before, ceiling = entry - j - 1, cfg.ocp2.below_z
    assert first.converged and first.X[before, IZ] <= ceiling + 0.01
    assert fixed.X[before, IZ] > ceiling + 300.0
    assert fixed.cost < 0.5 * first.cost
    cl = dataclasses.replace(cfg.closed_loop, zone_resolves=0)
    never = _planner(dataclasses.replace(ocp2_payload, cfg=dataclasses.replace(cfg, closed_loop=cl)), 0.0)
    never.problem(nominal.X[j], j, ahead)
    assert never.rezoned(first) is None
