"""Integrators, controls and domain stops (hvtfc.simulate); the verification scenario is in
tests/thesis/test_scenarios.py."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hvtfc.aero import DirectAero
from hvtfc.dynamics import Limits, dynamics_from_config
from hvtfc.errors import DomainError, InputError
from hvtfc.simulate import (
    AlphaFeedback,
    NodeControl,
    TimeControl,
    control_from_columns,
    integrate_rk4,
    parse_expression,
    simulate,
    time_grid,
)
from hvtfc.thesis.scenarios import (
    position_error,
    run_model,
    start_state,
)
from tests.test_dynamics import G, ZeroAero, ballistic


def fast(cfg, full_dt=0.2, zero_dt=1.0):
    """The config with the coarse steps these tests can afford (accuracy checked separately)."""
    s = cfg.simulation
    kw = {"rk4_dt": full_dt, "max_step": zero_dt}
    if hasattr(s, "zero_moment_dt"):
        kw["zero_moment_dt"] = zero_dt
    return dataclasses.replace(cfg, simulation=dataclasses.replace(s, **kw))


@pytest.fixture(scope="module")
def fcfg(cfg):
    return fast(cfg)


@pytest.fixture(scope="module")
def direct(vehicle, atmosphere):
    return DirectAero(vehicle, atmosphere)


# -- integrators -------------------------------------------------------------------------


@pytest.mark.parametrize("integrator", ["rk4", "RK45"])
def test_ballistic_trajectory_matches_the_closed_form(cfg, vehicle, atmosphere, integrator):
    dyn = dynamics_from_config(cfg, "full-state", ZeroAero(vehicle, atmosphere), limits=False)
    x0 = [0.0, 60000.0, 0.05, 0.0, 5000.0, 0.0]
    run = simulate(dyn, x0, 0.0, 20.0, 0.5, integrator, rtol=1e-10, atol=1e-8)
    assert run.completed and run.t[-1] == 20.0 and run.t.size == 41
    xc, zc, vc, gc = ballistic(run.t, 60000.0, 5000.0, 0.05)
    np.testing.assert_allclose(run.states[:, 0], xc, rtol=1e-8, atol=1e-6)
    np.testing.assert_allclose(run.states[:, 1], zc, rtol=1e-9)
    np.testing.assert_allclose(run.states[:, 4], vc, rtol=1e-8)
    np.testing.assert_allclose(0.05 - run.states[:, 3], gc, atol=1e-8)
    assert np.all(run.t_max == 400.0)


def test_batch_rk4_equals_single_runs(fcfg, direct):
    dyn = dynamics_from_config(fcfg, "zero-moment", direct)
    x0 = start_state(fcfg, "zero-moment")
    starts = x0 + np.array([[0, 0, 0, 0, 0], [0, 800, 0.002, -0.002, 30], [0, -600, -0.003, 0.001, -20]])
    ctrl = TimeControl(lambda t: 0.01 * np.cos(np.pi * t / 30))
    grid = time_grid(20.0, 1.0)
    batch = integrate_rk4(dyn, starts, ctrl, grid)
    assert batch.states.shape == (3, 21, 5) and batch.completed.all()
    for i in range(3):
        one = integrate_rk4(dyn, starts[i], ctrl, grid)
        np.testing.assert_allclose(batch.states[i], one.states, rtol=1e-12)
        np.testing.assert_allclose(batch.elevon[i], one.elevon, rtol=1e-10)
        np.testing.assert_allclose(batch.t_max[i], one.t_max, rtol=1e-12)


def test_held_node_history_is_one_rk4_step_per_interval(fcfg, direct):
    """The OCP convention: N nodes, N − 1 interval values, one RK4 step each."""
    dyn = dynamics_from_config(fcfg, "full-state", direct)
    t = np.linspace(0.0, 2.0, 11)
    u = 0.13 + 0.01 * np.sin(t[:-1])
    run = integrate_rk4(dyn, start_state(fcfg, "full-state"), NodeControl(t, u, "hold"), t)
    x = start_state(fcfg, "full-state")
    for k in range(10):
        x = dyn.step_one(x, u[k], t[k + 1] - t[k])
        np.testing.assert_allclose(run.states[k + 1], x, rtol=1e-13)
    np.testing.assert_allclose(run.controls[:-1, 0], u)
    assert run.controls[-1, 0] == u[-1]
    # the adaptive integrator restarts at the nodes and agrees closely
    ad = simulate(dyn, start_state(fcfg, "full-state"), NodeControl(t, u, "hold"), 2.0, 0.2,
                  "RK45", rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(ad.states[:, 1], run.states[:, 1], rtol=1e-7)


def test_rk4_step_size_is_accurate_enough(cfg, direct):
    """The zero-moment step of 1 s and the full-state step of 0.2 s keep the error ≪ 1 ft."""
    ctrl = TimeControl(lambda t: 0.01 * np.cos(np.pi * t / 30))
    coarse = run_model(fast(cfg), "zero-moment", direct, ctrl, 30.0)
    fine = run_model(fast(cfg, zero_dt=0.25), "zero-moment", direct, ctrl, 30.0)
    _, e = position_error(coarse, fine)
    assert e.max() < 0.05


# -- domain stops --------------------------------------------------------------------


class FloorAero(ZeroAero):
    """Ballistic, but raises DomainError below an altitude floor (like a surrogate's range)."""

    name = "floor"
    floor = 59000.0

    def _full(self, z, v, alpha, elevon, derivatives):
        low = z < self.floor
        if np.any(low):
            raise DomainError(f"altitude_ft = {np.asarray(z)[low].flat[0]:g} ft below the floor")
        return super()._full(z, v, alpha, elevon, derivatives)


def test_leaving_the_domain_stops_that_run_and_keeps_the_rest(cfg, vehicle, atmosphere):
    dyn = dynamics_from_config(cfg, "full-state", FloorAero(vehicle, atmosphere), limits=False)
    starts = np.array([[0.0, 60000.0, 0.0, 0.0, 5000.0, 0.0],  # falls 1000 ft in ~7.9 s
                       [0.0, 70000.0, 0.0, 0.0, 5000.0, 0.0]])
    batch = integrate_rk4(dyn, starts, TimeControl(lambda t: 0.0), time_grid(10.0, 0.5))
    assert batch.status.tolist() == ["stopped", "completed"]
    assert "below the floor" in batch.messages[0] and "kept" in batch.messages[0]
    one = batch.trajectory(0)
    t_floor = np.sqrt(2 * 1000.0 / G)
    assert t_floor - 0.5 <= one.t_final < t_floor
    assert np.all(np.isfinite(one.states)) and np.all(one.states[:, 1] >= 59000.0)
    assert np.all(np.isnan(batch.states[0, one.t.size :]))
    assert batch.trajectory(1).t_final == 10.0
    # the same with the adaptive integrator: it ends at its last accepted step
    ad = simulate(dyn, starts[0], 0.0, 10.0, 0.5, "RK45", rtol=1e-8, atol=1e-8, max_step=0.5)
    assert ad.status == "stopped" and "below the floor" in ad.message
    assert t_floor - 0.5 <= ad.t_final < t_floor and ad.states[-1, 1] >= 59000.0


def test_alpha_limit_stops_rk4_and_is_an_event_for_the_adaptive_integrator(cfg, direct):
    """An elevon well below δe_trim (0.131 rad) pitches the nose up past 0.21 rad in about 1 s."""
    c = fast(cfg)
    rk = run_model(c, "full-state", direct, 0.05, 10.0)
    assert rk.status == "stopped" and "alpha" in rk.message and "kept" in rk.message
    assert np.all(rk.states[:, 3] <= 0.21) and rk.states[-1, 3] > 0.15
    ad = run_model(dataclasses.replace(c, simulation=dataclasses.replace(
        c.simulation, rtol=1e-7, atol=1e-7)), "full-state", direct, 0.05, 10.0, integrator="RK45")
    assert ad.status == "stopped" and "alpha reached its limit 0.21 rad" in ad.message
    assert ad.states[-1, 3] == pytest.approx(0.21, abs=1e-9)
    # RK4 keeps the node before the step that crosses; the event lies inside that step
    assert rk.t_final < ad.t_final <= rk.t_final + c.simulation.rk4_dt


def test_limits_are_checked_before_the_aero_model(cfg, direct):
    lim = Limits(alpha=(-0.21, 0.21), altitude=(0.0, 1e5), mach=(3.0, 5.1))
    dyn = dataclasses.replace(dynamics_from_config(cfg, "zero-moment", direct), limits=lim)
    # Mach 5.16 at the start: the run stops at once, keeping nothing
    run = integrate_rk4(dyn, start_state(cfg, "zero-moment"), TimeControl(lambda t: 0.0),
                        time_grid(2.0, 1.0))
    assert run.status == "stopped" and "Mach" in run.message and run.t.size == 0


# -- controls --------------------------------------------------------------------------


def test_one_state_controls_equal_the_array_laws():
    """Control.one (the single-trajectory path) gives the value the array call gives."""
    t = np.linspace(0.0, 2.0, 5)
    x = np.array([0.0, 60000.0, 0.02, 0.05, 5000.0, 0.0])
    laws = [
        TimeControl(lambda s: 0.1 + 0.01 * np.cos(s)),
        NodeControl(t, 0.01 * np.arange(4), "hold"),
        NodeControl(t, 0.01 * np.arange(5), "linear"),
        AlphaFeedback(t, 0.13 + 0.01 * t, 0.02 + 0.0 * t, gain=2.0, limit=0.3),
        AlphaFeedback(t, 0.13 + 0.01 * t, 0.02 + 0.0 * t, gain=20.0, limit=0.3),  # saturated
    ]
    for law in laws:
        for when, hold in ((0.0, 0.25), (0.7, 0.75), (2.0, 1.75), (1.0, None), (-1.0, None), (3.0, 2.5)):
            assert law.one(when, x.tolist(), hold) == law(when, x[None], hold)[0, 0]
    assert laws[-1].one(0.0, x.tolist()) == 0.3
    # a law with two values is no single control: the caller takes the array path
    assert TimeControl(lambda s: [1.0, 2.0]).one(0.0, x.tolist()) is None


def test_user_control_with_keyword_only_hold_time(fcfg, direct):
    """A Control subclass taking t_hold by keyword flies single runs and batches alike."""
    from hvtfc.simulate import Control

    class Ramp(Control):
        label = "ramp"

        def __call__(self, t, x, *, t_hold=None):
            return np.full((np.shape(x)[0], 1), 1e-3 * t)

    dyn = dynamics_from_config(fcfg, "zero-moment", direct)
    x0 = start_state(fcfg, "zero-moment")
    grid = time_grid(4.0, 1.0)
    one = integrate_rk4(dyn, x0, Ramp(), grid)
    both = integrate_rk4(dyn, np.stack([x0, x0]), Ramp(), grid)
    assert one.completed
    np.testing.assert_allclose(one.states, both.states[0], rtol=1e-12)
    np.testing.assert_allclose(one.controls[:, 0], 1e-3 * grid)


def test_feedback_law(direct):
    fb = AlphaFeedback(np.array([0.0, 10.0]), np.array([0.1, 0.2]), np.array([0.0, 0.1]), 2.0, 0.21)
    x = np.zeros((2, 6))
    x[:, 3] = [0.05, 0.2]
    u = fb(5.0, x)
    np.testing.assert_allclose(u[:, 0], [0.15 + 2.0 * 0.0, 0.21])  # second saturates


def test_node_control_checks():
    with pytest.raises(InputError, match="needs 3 values"):
        NodeControl([0, 1, 2, 3], [1, 2], "hold")
    with pytest.raises(InputError, match="increasing"):
        NodeControl([0, 2, 1], [1, 2, 3], "linear")
    c = NodeControl([0, 1, 2], [0.0, 1.0, 4.0], "linear")
    assert c(0.5, np.zeros((1, 5)))[0, 0] == 0.5
    h = NodeControl([0, 1, 2], [5.0, 6.0], "hold")
    assert h(1.0, np.zeros((1, 5)))[0, 0] == 6.0
    assert h(1.0, np.zeros((1, 5)), t_hold=0.5)[0, 0] == 5.0
    cols = {"t": np.array([0.0, 1.0, 2.0]), "q": np.array([0.1, 0.2, 0.3])}
    assert control_from_columns(cols, "hold").values[:, 0].tolist() == [0.1, 0.2]
    with pytest.raises(InputError, match="no column 't'"):
        control_from_columns({"time": np.zeros(2), "q": np.zeros(2)})


def test_expression_parser_evaluates_safe_expressions():
    f = parse_expression("0.01*cos(pi*t/30)")
    assert f(0.0) == pytest.approx(0.01)
    assert f(30.0) == pytest.approx(-0.01)
    np.testing.assert_allclose(f(np.array([0.0, 15.0])), [0.01, 0.0], atol=1e-15)
    assert parse_expression("0.15 + 0.03*np.cos(pi*t/5)")(0.0) == pytest.approx(0.18)
    assert parse_expression("-t**2 + sqrt(4) * exp(0) - tanh(0) + sin(0)")(3.0) == pytest.approx(-7.0)
    assert parse_expression("0.13")(7.0) == 0.13


@pytest.mark.parametrize(
    "text",
    [
        "__import__('os').system('true')",
        "open('/etc/passwd')",
        "t.__class__",
        "().__class__.__bases__",
        "lambda: 1",
        "[1, 2]",
        "t if t else 1",
        "sin(t, 1)",
        "sin(x=t)",
        "'abc'",
        "True",
        "x + 1",
        "os.sin(t)",
        "t // 2",
        "t % 2",
        "1 < t",
        "sin",
        "exec('1')",
        "1/0",
        "",
        "t; t",
        "(t := 3)",
        "9" * 600,
    ],
)
def test_expression_parser_rejects_unsafe_input(text):
    with pytest.raises(InputError):
        parse_expression(text)


# -- command line (tool mode) -------------------------------------------------------------


def test_cli_tool_mode(run_cli, tmp_path):
    out = tmp_path / "run.csv"
    code, _, err = run_cli(
        "-a", tmp_path, "simulate", "--model", "zero-moment", "--control", "0.01*cos(pi*t/30)",
        "--tf", "4", "--output", out,
    )
    assert code == 0, err
    from hvtfc.io import read_columns

    cols = read_columns(out)
    assert {"t", "x", "z", "theta", "alpha", "v", "q", "trimmed_elevon", "t_max", "mach"} <= set(cols)
    assert cols["t"][-1] == 4.0 and cols["q"][0] == pytest.approx(0.01)
    assert cols["trimmed_elevon"][0] == pytest.approx(0.13105, abs=5e-6)  # docs/model.md §12
    csv = tmp_path / "de.csv"
    csv.write_text("t,elevon\n0,-0.2\n10,-0.2\n")
    code, _, err = run_cli(
        "-a", tmp_path, "simulate", "--model", "full-state", "--control", csv, "--tf", "10",
        "--start", "0,60000,0,0,5000", "--output", tmp_path / "fs.json",
    )
    assert code == 0 and "warning" in err and "alpha" in err


@pytest.mark.parametrize(
    "args, match",
    [
        (["--model", "full-state", "--control", "__import__('os')", "--tf", "1", "--json"], "not allowed"),
        (["--model", "half-state", "--control", "0", "--tf", "1", "--json"], "unknown"),
        (["--model", "zero-moment", "--aero", "tfc4", "--control", "0", "--tf", "1", "--json"],
         "no zero-moment"),
        (["--model", "zero-moment", "--control", "0", "--json"], "--tf"),
        (["--model", "zero-moment", "--control", "0", "--tf", "1", "--start", "1,2", "--json"],
         "5 values"),
        (["--tf", "3"], "tool mode"),
        (["--scenario", "everything"], "unknown"),
    ],
)
def test_cli_errors_are_one_line(run_cli, tmp_path, args, match):
    code, _, err = run_cli("-a", tmp_path, "simulate", *args)
    assert code == 2
    assert match in err and err.startswith("error:")
