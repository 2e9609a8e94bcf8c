"""One output convention for every command (issue 15, items 7, 9, 10 and 12).

- exit codes: 0 ok, 1 a result failed its check (an unconverged solve), 2 usage or
  input error, 130 interrupted; the table is in ``hvtfc --help``;
- ``--json``: one object with ``"schema": "hvtfc.COMMAND/1"``, a ``units`` object
  beside the values, the table's columns (thesis beside, re-flown checks);
- tables: numbers never cut (``0.2…``), full width when stdout is not a terminal;
- help: the problems of solve-ocp, the choices of fixed-choice options, examples,
  commands in pipeline order.

The commands over pipeline artifacts run on a copy of the smoke artifacts
(``HVTFC_SMOKE_ARTIFACTS``, as tests/test_report.py), where every stage is cached.
"""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from rich.console import Console

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "smoke.toml"


def _doc(out: str, command: str) -> dict:
    doc = json.loads(out)
    assert isinstance(doc, dict) and doc["schema"] == f"hvtfc.{command}/1"
    return doc


@pytest.fixture(scope="module")
def smoke_copy(smoke_artifacts, tmp_path_factory):
    """A private copy of the session's smoke artifacts (conftest builds them when missing)."""
    dst = tmp_path_factory.mktemp("smoke") / "artifacts"
    shutil.copytree(smoke_artifacts, dst)
    return dst


# ------------------------------------------------------------------ --json
def test_aero_json_is_one_object_with_schema_and_units(run_cli):
    code, out, err = run_cli("aero", "--mach", "5", "--alpha", "0.05", "--elevon", "0.1", "--json")
    assert code == 0, err
    doc = _doc(out, "aero")
    assert doc["units"]["lift"] == "lbf/ft" and doc["units"]["alpha"] == "rad"
    assert set(doc["units"]) == set(doc["rows"][0])  # every value's unit, beside it


def test_panels_json_has_schema_and_units(run_cli):
    code, out, _ = run_cli("panels", "--json")
    assert code == 0
    doc = _doc(out, "panels")
    assert doc["units"]["p_upper"] == "psf" and doc["units"]["t_max"] == "R"


def test_simulate_tool_json_names_its_columns(run_cli, tmp_path):
    code, out, err = run_cli("--config", SMOKE, "--artifacts", tmp_path, "simulate", "--model", "full-state",
                             "--control", "0.01", "--tf", "1", "--json")
    assert code == 0, err
    doc = _doc(out, "simulate")
    assert doc["state_names"] == ["x", "z", "theta", "alpha", "v", "q"] and doc["control_names"] == ["elevon"]
    assert doc["units"]["z"] == "ft" and doc["units"]["t"] == "s" and isinstance(doc["completed"], bool)
    assert set(doc["rows"][0]) <= set(doc["units"])


def test_compare_json_has_the_thesis_columns(run_cli, smoke_copy):
    code, out, err = run_cli("--config", SMOKE, "--artifacts", smoke_copy, "compare", "--json")
    assert code == 0, err
    doc = _doc(out, "compare")
    assert {"thesis_lift_mae", "thesis_time_s"} <= set(doc["table_3_3"][0])
    assert {"thesis_time_s", "thesis_lift_mae", "thesis_drag_mae", "thesis_moment_mae"} <= set(doc["table_3_4"][0])
    assert doc["units"]["lift_mae"] == "lbf/ft" and doc["units"]["time_s"] == "s"


def test_solve_ocp_json_has_the_reflown_checks_and_state_names(run_cli, smoke_copy):
    code, out, err = run_cli("--config", SMOKE, "--artifacts", smoke_copy, "solve-ocp", "--json")
    assert code == 0, err
    doc = _doc(out, "solve-ocp")
    p1, p2 = doc["problems"][0], doc["problems"][1]
    for key in ("refly_cost", "refly_violations", "refly_status", "thesis_cost", "thesis_iterations"):
        assert key in p1
    assert p1["state_names"] == ["x", "z", "theta", "alpha", "v", "q"] and p1["control_names"] == ["elevon"]
    assert p2["state_names"] == ["x", "z", "theta", "alpha", "v"] and p2["control_names"] == ["q"]
    assert len(p1["states"][0]) == len(p1["state_names"])
    assert doc["units"]["z"] == "ft" and doc["units"]["q"] == "rad/s"


# ------------------------------------------------------- --output FILE.json
@pytest.mark.parametrize("command, args", [
    ("aero", ["aero", "--mach", "5,6", "--alpha", "0.05", "--trimmed"]),
    ("simulate", ["simulate", "--model", "full-state", "--control", "0.01", "--tf", "1"]),
    ("solve-ocp", ["solve-ocp", "--problem", "1", "--aero", "tfc", "--tf", "5", "--nodes", "26"]),
])
def test_output_json_is_the_json_document(run_cli, tmp_path, default_artifacts, command, args):
    """15.9: `--output x.json` wrote a bare list; it is the very object `--json` prints (schema, units, ...)."""
    out = tmp_path / "o.json"
    code, stdout, err = run_cli("--artifacts", default_artifacts, *args, "--output", out, "--json")
    assert code == 0, err
    written = out.read_text()
    assert written == stdout  # the same document, byte for byte
    doc = _doc(written, command)
    rows = doc.get("rows") or doc.get("nodes")
    assert rows and set(rows[0]) <= set(doc["units"])  # every value's unit beside it
    assert all(isinstance(u, str) and u for u in doc["units"].values())


def test_solve_ocp_output_json_is_one_document_per_solve(run_cli, smoke_copy, tmp_path):
    """The pipeline's solutions to .json: per solve, a hvtfc.solve-ocp/1 object as a user problem's --json."""
    out = tmp_path / "sol.json"
    code, _, err = run_cli("--quiet", "--config", SMOKE, "--artifacts", smoke_copy, "solve-ocp", "--output", out)
    assert code == 0, err
    files = sorted(tmp_path.glob("sol.*.json"))
    assert [p.name for p in files] == ["sol.ocp1-tfc.json", "sol.ocp2-tfc.json", "sol.ocp3-tfc.json"]
    csv_out = tmp_path / "sol.csv"
    code, _, err = run_cli("--quiet", "--config", SMOKE, "--artifacts", smoke_copy, "solve-ocp", "--output", csv_out)
    assert code == 0, err
    from hvtfc.io import read_columns_with_units

    for p, f in enumerate(files, 1):
        doc = _doc(f.read_text(), "solve-ocp")
        assert (doc["problem"], doc["aero"], doc["variant"]) == (p, "tfc", "thesis")
        cols, units = read_columns_with_units(tmp_path / f"sol.ocp{p}-tfc.csv")
        assert list(doc["units"]) == list(cols) and doc["units"] == units  # the CSV's columns and units
        for k, v in cols.items():
            got = np.array([np.nan if r[k] is None else r[k] for r in doc["nodes"]], dtype=float)
            assert np.array_equal(got, v, equal_nan=True), k


def test_carleman_json_schema_and_verdict_in_words(run_cli, smoke_copy):
    code, out, err = run_cli("--config", SMOKE, "--artifacts", smoke_copy, "carleman", "--json")
    assert code == 0, err
    _doc(out, "carleman")
    code, out, err = run_cli("--config", SMOKE, "--artifacts", smoke_copy, "carleman")
    assert code == 0, err
    assert "negative result" in out and "{" not in out.split("negative result")[1]


def test_carleman_verdict_names_the_approaches_that_break_it():
    from hvtfc.cli.carleman_cmd import verdict

    nr = {"reproduced": False, "slower": {"bilinear": True, "feedback": False},
          "less_accurate": {"bilinear": False, "feedback": True}}
    text = verdict(nr)
    assert text.startswith("NOT reproduced") and "3 gain k' not slower" in text and "1 bilinear not less accurate" in text
    assert "{" not in text and "True" not in text


# ------------------------------------------------------------- exit codes
def test_unconverged_solve_exits_1(run_cli, monkeypatch, tmp_path):
    """A solve that stops at the iteration limit still prints its table, then exits 1."""
    from hvtfc.cli import ocp_cmd

    row = {"problem": 1, "aero": "tfc", "converged": False, "stop_reason": "iteration limit", "iterations": 200,
           "thesis_iterations": 17, "time_s": 1.0, "thesis_time_s": 2.0, "cost": 1.0, "thesis_cost": 1.0,
           "violations": {}, "refly_cost": 1.0, "refly_violations": {}, "refly_status": "completed"}
    data = {"ocp1/tfc/times": np.zeros(2), "ocp1/tfc/states": np.zeros((2, 6)), "ocp1/tfc/controls": np.zeros(2)}
    artifact = type("Artifact", (), {"meta": {"table_4_2": [row]}, "__getitem__": lambda self, k: data[k]})()
    fake = SimpleNamespace(artifact=artifact, path=tmp_path / "ocp.h5")
    monkeypatch.setattr(ocp_cmd, "run_stage_cli", lambda name, options: fake)
    monkeypatch.setattr("hvtfc.report.figures_ocp.ocp_figures", lambda *a, **k: None)
    code, out, err = run_cli("--artifacts", tmp_path, "solve-ocp", "--problem", "1")
    assert code == 1 and "NO" in out and "not converged: OCP 1 (tfc): iteration limit" in err
    code, out, err = run_cli("--artifacts", tmp_path, "solve-ocp", "--problem", "1", "--json")
    assert code == 1 and json.loads(out)["problems"][0]["converged"] is False


def test_exit_code_table_in_help(run_cli):
    code, out, _ = run_cli("--help")
    assert code == 0
    for line in ("0  success", "1  ran, but a result failed its check", "2  usage or input error", "130  interrupted"):
        assert line in out


# ---------------------------------------------------------------- tables
def test_piped_tables_are_never_cut(run_cli):
    code, out, _ = run_cli("panels")
    assert code == 0 and "…" not in out
    assert max(map(len, out.splitlines())) > 150  # full width, not 150 columns


def test_narrow_terminal_folds_numbers_instead_of_cutting(run_cli):
    from hvtfc.cli.common import table

    cols = [f"column {i}" for i in range(12)]
    t = table("wide", cols, [[123456.789 * (i + 1) for i in range(12)]])
    buf = io.StringIO()
    Console(file=buf, width=60).print(t)
    text = buf.getvalue()
    assert "…" not in text
    values = [f"{123456.789 * (i + 1):.5g}" for i in range(12)]
    wanted = sum(ch.isdigit() for ch in "".join(values + cols))
    assert sum(ch.isdigit() for ch in text) == wanted  # every digit is printed (folded onto more lines)


# ------------------------------------------------------------------ help
def test_commands_are_listed_in_pipeline_order(run_cli):
    from hvtfc.pipeline.stage import ORDER, get_stage

    get_stage("build-mesh")  # registers every stage
    code, out, _ = run_cli("--help")
    assert code == 0
    listed = [line.split()[0] for line in out.split("Commands:")[1].splitlines() if line.startswith("  ")
              and not line.startswith("   ") and line.split()[0] != "Exit"]
    stages = [c for c in listed if c in ORDER]
    assert stages == list(ORDER)
    assert listed.index("report") < listed.index("run") < listed.index("aero")


def test_solve_ocp_help_says_what_the_problems_are(run_cli):
    code, out, _ = run_cli("solve-ocp", "--help")
    assert code == 0
    assert "full-state model" in out and "no-fly zone" in out and "T_max" in out
    assert "1|2|3|all" in out and "full|gauss-newton" in out and "Examples:" in out


@pytest.mark.parametrize("command, choices", [
    ("simulate", ["verification|method-error|dispersion|all", "zero-moment|full-state", "rk4|RK45|DOP853|RK23",
                  "stable|unstable"]),
    ("aero", ["stable|unstable", "direct|"]),
    ("trim-map", ["stable|unstable"]),
])
def test_fixed_choices_are_shown(run_cli, command, choices):
    code, out, _ = run_cli(command, "--help")
    assert code == 0
    for c in choices:
        assert c in out


def test_simulate_help_separates_the_modes(run_cli):
    code, out, _ = run_cli("simulate", "--help")
    assert code == 0
    assert "Scenario mode" in out and "Tool mode" in out and "Examples:" in out


# ----------------------------------------------------------------- units
def test_every_numeric_option_names_its_unit_or_domain():
    """Each int/float option's help has a unit or a range: '[s]', 'in [1, 30]', '≥ 1', ..."""
    import re

    import typer

    from hvtfc.cli import app

    group = typer.main.get_command(app)
    missing, seen = [], 0
    for name, cmd in group.commands.items():
        ctx = cmd.make_context(name, [], resilient_parsing=True)
        for p in cmd.params:
            record = p.get_help_record(ctx)
            if record and ("<int>" in record[0] or "<float>" in record[0]):
                seen += 1
                if not re.search(r"in \[|in \(|≥|\[(s|ft|rad|rad/s|ft/s|R)\]", record[1]):
                    missing.append(f"{name} {record}")
    assert seen >= 5
    assert missing == []


def test_table_headers_carry_units(run_cli):
    code, out, _ = run_cli("aero", "--mach", "5", "--alpha", "0.05", "--elevon", "0.1")
    assert code == 0
    for head in ("altitude [ft]", "mach [-]", "alpha [rad]", "t_max [R]", "lift [lbf/ft]", "moment [ft*lbf/ft]"):
        assert head in out
    code, out, _ = run_cli("panels")
    assert "alpha [rad]" in out and "p_upper [psf]" in out


def test_compare_headers_carry_units(run_cli, smoke_copy):
    code, out, err = run_cli("--config", SMOKE, "--artifacts", smoke_copy, "compare")
    assert code == 0, err
    assert "lift MAE [lbf/ft]" in out and "moment MAE [ft*lbf/ft]" in out and "bytes [B]" in out


def test_simulate_scenario_json_has_units(run_cli, smoke_copy):
    code, out, err = run_cli("--config", SMOKE, "--artifacts", smoke_copy, "simulate", "--json")
    assert code == 0, err
    doc = _doc(out, "simulate")
    assert doc["units"]["max_position_error_ft"] == "ft" and doc["units"]["time_s"] == "s"


def test_status_exits_nonzero_only_with_check(run_cli, tmp_path):
    """Every artifact missing: a report (exit 0); with --check exit 1 (the exit-code table's 'failed its check')."""
    code, out, err = run_cli("--config", SMOKE, "--artifacts", tmp_path, "status")
    assert code == 0, err
    code, out, err = run_cli("--config", SMOKE, "--artifacts", tmp_path, "status", "--check")
    assert code == 1
    code, out, err = run_cli("--config", SMOKE, "--artifacts", tmp_path, "status", "--json")
    assert code == 0 and _doc(out, "status")["all_current"] is False


def test_run_exits_1_when_a_solve_is_unconverged(run_cli, monkeypatch, tmp_path):
    from hvtfc.cli import pipeline_cmd

    def fake(name, options=None):
        rows = [{"problem": 2, "aero": "tfc", "converged": name != "solve-ocp", "stop_reason": "iteration limit"}]
        return SimpleNamespace(artifact=SimpleNamespace(meta={"table_4_2": rows}))

    monkeypatch.setattr(pipeline_cmd, "run_stage_cli", fake)
    code, _, err = run_cli("--artifacts", tmp_path, "run")
    assert code == 1 and "not converged: OCP 2 (tfc): iteration limit" in err
    code, _, err = run_cli("--artifacts", tmp_path, "run", "--until", "compare")
    assert code == 0, err


def test_wide_table_on_a_narrow_terminal_comes_in_parts_with_whole_numbers():
    """Table 4.2 at 100 columns: parts of whole columns, each repeating OCP and aero; nothing cut."""
    from hvtfc.cli.common import show_table

    cols = ["OCP", "aero"] + [f"quantity {i} [unit]" for i in range(10)]
    rows = [[p, "tfc"] + [123456.789 * (i + 1) * p for i in range(10)] for p in (1, 2, 3)]
    buf = io.StringIO()
    show_table("Table 4.2", cols, rows, "{:.6g}", keys=2, out=Console(file=buf, width=100))
    text = buf.getvalue()
    assert "(part 1 of " in text and "…" not in text
    assert max(map(len, text.splitlines())) <= 100
    for r in rows:
        for v in r[2:]:
            assert f"{v:.6g}" in text  # every number whole, on one line
    assert text.count("┃ OCP ┃ aero ┃") == text.count("(part ")
