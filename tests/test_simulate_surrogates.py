"""Method error (Table 3.6) with the surrogates, and the ``simulate`` stage and command.

The surrogate artifacts are built in a temporary folder from the smoke config
(small TFC meshes) with the lookup tables at the default 30 nodes per input,
so the lookup accuracy is the thesis's.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from hvtfc.config import load_config
from hvtfc.pipeline.aero_loading import aero_model
from hvtfc.pipeline.stage import run_stage
from hvtfc.pipeline.store import read_artifact
from hvtfc.thesis.reference import TABLE_3_6
from hvtfc.thesis.scenarios import max_position_error, q_profile, run_model
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    """(config path, artifacts folder) with the surrogate stages built."""
    tmp = tmp_path_factory.mktemp("simsur")
    text = (ROOT / "configs" / "smoke.toml").read_text()
    text = re.sub(r"(\[lookup\]\s*\nnodes\s*=\s*)\d+", r"\g<1>30", text)
    text = re.sub(r"(\nmax_step\s*=\s*)[0-9.e+-]+", r"\g<1>1.0", text)  # zero-moment RK4 step
    path = tmp / "sim.toml"
    path.write_text(text)
    cfg = load_config(path)
    assert cfg.lookup.nodes == 30
    art = tmp / "artifacts"
    for name in ("build-mesh", "fit-xi", "build-lookup"):
        run_stage(name, cfg, art)
    return path, art


@pytest.fixture(scope="module")
def method_run(setup):
    """``hvtfc simulate --scenario method-error --json`` once (the stage runs)."""
    import subprocess
    import sys

    path, art = setup
    proc = subprocess.run(
        [sys.executable, "-m", "hvtfc", "-q", "--config", str(path), "--artifacts", str(art),
         "simulate", "--scenario", "method-error", "--json"],
        check=False, capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    # a sub-selection goes to its own artifact, never over trajectories.h5 (issue 15 item 2)
    return json.loads(proc.stdout)["method_error"], read_artifact(art / "trajectories.scenario-method-error.h5",
                                                                  stage="simulate")


def _err(rows, model, method):
    return next(r for r in rows if r["model"] == model and r["method"] == method)


def test_json_rows(method_run):
    rows, _ = method_run
    assert {(r["model"], r["method"]) for r in rows} == {
        ("full-state", m) for m in ("direct", "lookup4", "lookup-mach", "tfc", "tfc4")
    } | {("zero-moment", m) for m in ("direct", "lookup-mach", "tfc")}
    for r in rows:
        assert set(r) == {"model", "method", "max_position_error_ft", "time_s",  # issue 15.9: and the
                          "status", "thesis_max_position_error_ft", "thesis_time_s"}  # table's columns
        assert r["time_s"] > 0
        assert (r["max_position_error_ft"] is None) == (r["method"] == "direct")


def test_tfc_and_lookup_errors_within_the_thesis(method_run):
    rows, _ = method_run
    assert _err(rows, "zero-moment", "tfc")["max_position_error_ft"] <= 0.6
    assert _err(rows, "zero-moment", "lookup-mach")["max_position_error_ft"] <= 143.2
    assert _err(rows, "full-state", "tfc")["max_position_error_ft"] <= 13.2
    assert _err(rows, "full-state", "lookup-mach")["max_position_error_ft"] <= 12.5
    assert _err(rows, "full-state", "lookup4")["max_position_error_ft"] <= 35.4
    for (model, method), (thesis_err, _) in TABLE_3_6.items():
        if thesis_err is not None and method != "tfc4":
            assert _err(rows, model, method)["max_position_error_ft"] > 0


def test_artifact_has_units_runs_and_figures(method_run, setup):
    _, art = method_run
    _, folder = setup
    assert art.meta["scenario"] == "method-error"
    assert set(art.provenance["inputs"]) == {"fit-xi", "build-lookup"}
    for name, unit in art.units.items():
        assert unit, name
    assert art.units["method_error/zero-moment/tfc/t"] == "s"
    # one unit per dataset, one dataset per state (issue 11 item 8)
    assert art.column_units("method_error/zero-moment/tfc/states") == ("ft", "ft", "rad", "rad", "ft/s")
    assert art.units["method_error/zero-moment/tfc/states/v"] == "ft/s"
    assert art.units["method_error/full-state/direct/t_max"] == "R"
    st = art["method_error/zero-moment/direct/states"]
    assert st.shape[1] == 5 and st[-1, 0] > 5e5
    for f in ("fig_3_8_method_paths.png", "fig_3_9_method_error.png"):
        assert (folder / "figures" / f).stat().st_size > 10_000


def test_stage_results_round_trip_and_cache(method_run, setup):
    from hvtfc.pipeline.stages_simulate import load_results

    path, folder = setup
    _, art = method_run
    res = load_results(art)
    tfc = res.method_runs["zero-moment/tfc"]
    ref = res.method_runs["zero-moment/direct"]
    row = next(r for r in res.method_rows if r["method"] == "tfc" and r["model"] == "zero-moment")
    assert max_position_error(tfc, ref) == pytest.approx(row["max_position_error_ft"])
    again = run_stage("simulate", load_config(path), folder, options={"scenario": "method-error"})
    assert again.cached


def test_tfc_trimmed_flight_matches_the_panel_method_directly(setup):
    """The library route: load_aero through aero_model, same start, same control."""
    path, folder = setup
    cfg = load_config(path)
    tfc = aero_model(cfg, "tfc", None, folder)
    direct = aero_model(cfg, "direct")
    a = run_model(cfg, "zero-moment", tfc, q_profile(cfg), 30.0)
    b = run_model(cfg, "zero-moment", direct, q_profile(cfg), 30.0)
    assert a.completed and b.completed
    assert max_position_error(a, b) < 0.6
    np.testing.assert_allclose(a.elevon, b.elevon, atol=2e-3)


def test_tfc_point_kernels_equal_the_array_path(setup):
    """point_full / point_trimmed of the TFC model (floats) equal full / trimmed (arrays)."""
    path, folder = setup
    cfg = load_config(path)
    tfc = aero_model(cfg, "tfc", None, folder)
    rng = np.random.default_rng(21)
    z, v = rng.uniform(40000, 80000, 30), rng.uniform(4000, 6500, 30)
    a, e = rng.uniform(-0.1, 0.2, 30), rng.uniform(-0.1, 0.2, 30)
    full, trimmed = tfc.full(z, v, a, e), tfc.trimmed(z, v, a)
    for i in range(30):
        pf = tfc.point_full(z[i], v[i], a[i], e[i])
        pt = tfc.point_trimmed(z[i], v[i], a[i])
        np.testing.assert_allclose(pf, [full[k][i] for k in ("lift", "drag", "moment", "t_max")]
                                   + [full.mach[i]], rtol=1e-13)
        np.testing.assert_allclose(pt, [trimmed[k][i] for k in ("lift", "drag", "elevon", "t_max")]
                                   + [trimmed.mach[i]], rtol=1e-13, atol=1e-15)
    # outside the Mach fit: the same error as the array path
    from hvtfc.errors import DomainError

    with pytest.raises(DomainError, match="'mach'"):
        tfc.point_trimmed(60000.0, 2000.0, 0.05)
    # not finite: the array path's message, naming the caller's input
    from hvtfc.errors import InputError

    with pytest.raises(InputError, match="velocity_fps"):
        tfc.point_full(60000.0, float("nan"), 0.05, 0.1)
    with pytest.raises(InputError, match="alpha"):
        tfc.point_trimmed(60000.0, 5000.0, float("inf"))


def test_single_run_at_zero_speed_stops_like_the_array_loop(setup):
    """No limits, extrapolating fits, v = 0: float arithmetic would divide by zero."""
    from hvtfc.dynamics import dynamics_from_config
    from hvtfc.pipeline.aero_loading import load_aero
    from hvtfc.simulate import integrate_rk4, time_grid

    path, folder = setup
    cfg = load_config(path)
    dyn = dynamics_from_config(cfg, "zero-moment", load_aero("tfc", cfg, folder, outside="extrapolate"),
                               limits=False)
    x0 = np.array([0.0, 60000.0, 0.0, 0.0, 0.0])
    with np.errstate(all="ignore"):
        one = integrate_rk4(dyn, x0, q_profile(cfg), time_grid(1.0, 0.5))
        batch = integrate_rk4(dyn, np.stack([x0, x0]), q_profile(cfg), time_grid(1.0, 0.5))
    assert one.status == "stopped" and one.message == batch.messages[0]
    assert "not finite" in one.message


@pytest.mark.parametrize("model", ["zero-moment", "full-state"])
def test_single_trajectory_kernel_equals_the_batch_loop(setup, model):
    """A single TFC run (scalar kernel) equals the same run inside a batch (array loop),
    including where and why a run that leaves the Mach fit stops."""
    from hvtfc.dynamics import dynamics_from_config
    from hvtfc.simulate import integrate_rk4, time_grid
    from hvtfc.thesis.scenarios import elevon_profile, start_state

    path, folder = setup
    cfg = load_config(path)
    dyn = dynamics_from_config(cfg, model, aero_model(cfg, "tfc", None, folder))
    ctrl = q_profile(cfg) if model == "zero-moment" else elevon_profile(cfg)
    x0 = start_state(cfg, model)
    slow = x0.copy()
    # Mach ~3.16 (zero moment) or ~3.01 (full state) at 60,000 ft: decelerates out of the fit's range
    slow[4] = 3060.0 if model == "zero-moment" else 2912.0
    grid = time_grid(40.0 if model == "zero-moment" else 4.0, 1.0 if model == "zero-moment" else 0.05)
    batch = integrate_rk4(dyn, np.stack([x0, slow]), ctrl, grid)
    for i, start in enumerate((x0, slow)):
        one = integrate_rk4(dyn, start, ctrl, grid)
        row = batch.trajectory(i)
        assert one.status == row.status and one.message == row.message
        assert one.t.size == row.t.size
        np.testing.assert_allclose(one.states, row.states, rtol=1e-12, atol=1e-9)
        for key in ("elevon", "t_max", "mach"):
            np.testing.assert_allclose(getattr(one, key), getattr(row, key), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(one.controls, row.controls, rtol=1e-15)
    assert batch.status.tolist() == ["completed", "stopped"]
    assert "Mach" in batch.messages[1] and "RK4 stage" in batch.messages[1]


def test_surrogate_domain_stop(setup):
    """Flying the Mach surrogates out of Mach [3, 7] stops the run with a message."""
    path, folder = setup
    cfg = load_config(path)
    tfc = aero_model(cfg, "tfc", None, folder)
    # start at Mach ~3.1 and decelerate: Mach falls below 3
    run = run_model(cfg, "zero-moment", tfc, 0.0, 120.0, x0=[0.0, 60000.0, 0.0, 0.05, 3000.0])
    assert run.status == "stopped" and "Mach" in run.message
    assert run.t.size > 1 and np.all(run.mach >= 3.0)


def test_dispersion_scenario_from_the_command_line(setup, run_cli):
    path, folder = setup
    code, out, err = run_cli("-q", "--config", path, "--artifacts", folder, "simulate",
                             "--scenario", "dispersion", "--samples", "8", "--json")
    assert code == 0, err
    d = json.loads(out)["dispersion"]
    assert d["samples"] == 8 and d["completed"] + d["stopped"] == 8
    art = read_artifact(folder / "trajectories.samples-8.scenario-dispersion.h5", stage="simulate")
    assert art["dispersion/states"].shape[0] == 8 and art.units["dispersion/t"] == "s"
    assert (folder / "figures" / "fig_dispersion.png").exists()
