"""User problems: a thesis preset with the start, horizon, nodes, settings, targets, bounds and guess changed."""

from __future__ import annotations

import numpy as np
import pytest

from hvtfc.errors import InputError
from hvtfc.io import read_columns, write_table
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.thesis.problems import build_ocp
from hvtfc.thesis.spec import ProblemSpec, build_problem, read_guess, solve_problem, spec_table


@pytest.fixture(scope="module")
def tfc(cfg, default_artifacts):
    return load_aero("tfc", cfg, default_artifacts, outside="extrapolate")


def test_the_presets_are_the_thesis_problems(cfg, tfc):
    for number in (1, 2, 3):
        ocp, cfg2 = build_problem(ProblemSpec(number), cfg, tfc)
        ref = build_ocp(number, cfg, tfc)
        assert np.array_equal(ocp.times, ref.times) and np.array_equal(ocp.u0, ref.u0)
        assert np.array_equal(ocp.problem.x0, ref.problem.x0)
        assert ocp.problem.terminal_eq is None and cfg2 == cfg


def test_horizon_nodes_setting_and_bound(cfg, tfc):
    spec = ProblemSpec(1, tf=5.0, nodes=26, settings={"alpha_ref": 0.03}, bounds={"alpha": (None, 0.028)})
    sol = solve_problem(spec, cfg, tfc)
    assert sol.converged, sol.stop_reason
    assert sol.times.size == 26 and sol.times[-1] == pytest.approx(5.0)
    alpha = sol.result.X[:, 3]
    assert alpha.max() <= 0.028 + 1e-6  # the bound holds ...
    assert alpha.max() > 0.027  # ... and is active: the tracked 0.03 lies beyond it


def test_start_state_and_final_target(cfg, tfc):
    spec = ProblemSpec(2, start=(0.0, 61000.0, 0.0, 0.0, 5100.0), tf=60.0, nodes=61, targets={"z": 62500.0})
    sol = solve_problem(spec, cfg, tfc)
    assert sol.converged, sol.stop_reason
    X = sol.result.X
    assert X[0, 1] == 61000.0 and X[0, 4] == 5100.0
    assert X[-1, 1] == pytest.approx(62500.0, abs=0.01)
    assert sol.violations["target_z"] < 0.01


def test_initial_guess_from_a_file_is_resampled_at_the_nodes(tmp_path):
    times = np.linspace(0.0, 10.0, 11)
    f = tmp_path / "u.csv"
    f.write_text("t [s],elevon [rad]\n0,0.1\n4.5,0.2\n")
    u = read_guess(f, times, 1)
    assert u.shape == (10, 1)
    assert u[:5, 0].tolist() == [0.1] * 5 and u[5:, 0].tolist() == [0.2] * 5
    two = tmp_path / "two.csv"
    two.write_text("t,elevon,alpha\n0,0.1,0\n10,0.1,0\n")
    with pytest.raises(InputError, match="no control column; give one of q_control, q, control"):
        read_guess(two, times, 2)
    with pytest.raises(InputError, match="has 3 controls; the problem has 10"):
        read_guess(np.zeros(3), times, 1)


def test_a_solution_table_round_trips_as_an_initial_guess(cfg, tfc, tmp_path):
    spec = ProblemSpec(1, tf=5.0, nodes=26)
    sol = solve_problem(spec, cfg, tfc)
    rows, units = spec_table(spec, cfg, sol, tfc)
    assert units["alpha"] == "rad" and units["t_max"] == "R" and units["alpha_max"] == "rad"
    for ext in (".csv", ".h5"):
        path = write_table(rows, tmp_path / f"sol{ext}", units)
        cols = read_columns(path)
        assert {"t", "x", "z", "theta", "alpha", "v", "q", "elevon", "alpha_max", "elevon_min"} <= set(cols)
        again = solve_problem(ProblemSpec(1, tf=5.0, nodes=26, initial_guess=path), cfg, tfc)
        assert np.array_equal(build_problem(ProblemSpec(1, tf=5.0, nodes=26, initial_guess=path), cfg, tfc)[0].u0,
                              sol.result.U)
        assert again.converged


@pytest.mark.parametrize("kw, match", [
    ({"preset": 4}, "preset 4"),
    ({"targets": {"q": 0.0}, "preset": 2}, "target 'q' is not a state of OCP 2"),
    ({"bounds": {"alpha": (0.2, 0.1)}}, "lower 0.2 > upper 0.1"),
    ({"nodes": 2}, "nodes 2 must be an integer >= 3"),
    ({"start": (1.0, 2.0)}, "start has 2 entries"),
])
def test_invalid_specs(kw, match):
    with pytest.raises(InputError, match=match):
        ProblemSpec(**kw)
