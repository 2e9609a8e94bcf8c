"""solve-ocp --output as CSV tables with unit-labelled columns; plot of the solve-ocp artifact (issue 15.14)."""

from __future__ import annotations

from hvtfc.io import read_columns

SMOKE = "configs/smoke.toml"


def test_solve_ocp_output_csv_one_table_per_solve(run_cli, tmp_path, smoke_artifacts):
    out = tmp_path / "sol.csv"
    code, _, err = run_cli("--quiet", "--config", SMOKE, "--artifacts", smoke_artifacts, "solve-ocp", "--output", out)
    assert code == 0, err
    files = sorted(p.name for p in tmp_path.glob("sol.*.csv"))
    assert files == ["sol.ocp1-tfc.csv", "sol.ocp2-tfc.csv", "sol.ocp3-tfc.csv"]
    header = (tmp_path / "sol.ocp2-tfc.csv").read_text().splitlines()[0].split(",")
    assert header[:8] == ["problem [1]", "t [s]", "x [ft]", "z [ft]", "theta [rad]", "alpha [rad]", "v [ft/s]",
                          "q_control [rad/s]"]
    assert {"z_min [ft]", "z_max [ft]", "trimmed_elevon [rad]", "t_max [R]", "mach [1]"} <= set(header)
    cols = read_columns(tmp_path / "sol.ocp3-tfc.csv")
    assert cols["t_max_max"][1] == 490.0 or cols["t_max_max"][1] > 0


def test_plot_a_solve_ocp_artifact(run_cli, tmp_path, smoke_artifacts):
    out = tmp_path / "ocp2.svg"
    code, _, err = run_cli("--config", SMOKE, "plot", smoke_artifacts / "ocp.h5", "--solve", "ocp2/tfc", "-o", out)
    assert code == 0, err
    assert b"<svg" in out.read_bytes()[:400]
    code, _, err = run_cli("--config", SMOKE, "plot", smoke_artifacts / "ocp.h5", "--solve", "ocp9/x", "-o", out)
    assert code == 2 and "--solve 'ocp9/x' is not in the file" in err
