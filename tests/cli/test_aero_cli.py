"""hvtfc aero / panels / trim-map from the command line."""

import json

import h5py
import pytest

KEYS = {
    "altitude_ft", "mach", "alpha", "elevon", "p_upper", "p_lower", "p_nacelle", "p_aft",
    "p_elevon_upper", "p_elevon_lower", "t_max", "lift", "drag", "moment",
}


def test_help_lists_commands(run_cli):
    code, out, _ = run_cli("--help")
    assert code == 0
    for cmd in ("aero", "panels", "trim-map"):
        assert cmd in out


def test_reference_json(run_cli):
    code, out, _ = run_cli("aero", "--mach", "5", "--alpha", "0.1", "--elevon", "0.1", "--json")
    assert code == 0
    rows = json.loads(out)["rows"]
    assert len(rows) == 1 and set(rows[0]) == KEYS
    r = rows[0]  # L, D, M: docs/model.md §5.5 (whole vehicle, M 5, α 0.1, δe 0.1, sea level)
    assert r["lift"] == pytest.approx(5.4465e5, rel=1e-4)
    assert r["drag"] == pytest.approx(1.2067e5, rel=1e-4)
    assert r["moment"] == pytest.approx(1.1123e5, rel=1e-4)


def test_grid_and_trim(run_cli):
    code, out, _ = run_cli(
        "aero", "--altitude", "60000", "--velocity", "5000", "--alpha", "0,0.05", "--trimmed", "--json"
    )
    assert code == 0
    rows = json.loads(out)["rows"]
    assert len(rows) == 2 and "trimmed_elevon" in rows[0]
    assert rows[0]["trimmed_elevon"] == pytest.approx(0.13105, abs=5e-6)  # docs/model.md §12
    assert abs(rows[0]["moment"]) < 1e-6 * rows[0]["lift"]


def test_grid_size(run_cli):
    code, out, _ = run_cli("aero", "--mach", "3,5,7", "--alpha", "0,0.1", "--elevon", "0,0.1", "--json")
    assert code == 0 and len(json.loads(out)["rows"]) == 12


@pytest.mark.parametrize("ext", ["csv", "h5", "json"])
def test_output_files(run_cli, tmp_path, ext):
    out_file = tmp_path / f"o.{ext}"
    code, _, _ = run_cli("aero", "--mach", "5", "--alpha", "0.1", "--elevon", "0.1", "--output", out_file)
    assert code == 0 and out_file.exists()
    if ext == "h5":
        with h5py.File(out_file) as f:
            assert f["lift"].attrs["units"] == "lbf/ft"
            assert f["lift"][0] == pytest.approx(5.4465e5, rel=1e-4)


def test_input_file(run_cli, tmp_path):
    f = tmp_path / "in.csv"
    # 5582.25 ft/s = Mach 5 at sea level (a_SL = 1116.45 ft/s, docs/model.md §1.2): §5.5's reference
    f.write_text("altitude_ft,velocity_fps,alpha,elevon\n0,5582.25,0.1,0.1\n60000,5000,0,0.13\n")
    code, out, _ = run_cli("aero", "--input", f, "--json")
    assert code == 0
    rows = json.loads(out)["rows"]
    assert rows[0]["mach"] == pytest.approx(5.0, rel=1e-6)
    assert rows[0]["lift"] == pytest.approx(5.4465e5, rel=1e-4)


@pytest.mark.parametrize(
    "args, message",
    [
        (["--mach", "0.8", "--alpha", "0", "--elevon", "0"], "mach = 0.8 at index 0 is not supersonic"),
        (["--mach", "5", "--alpha", "x", "--elevon", "0"], "--alpha must be comma-separated numbers"),
        (["--mach", "5", "--elevon", "0"], "--alpha is required"),
        (["--mach", "5", "--velocity", "5000", "--alpha", "0", "--elevon", "0"], "exactly one of --mach or --velocity"),
        (["--mach", "5", "--alpha", "0"], "give --elevon"),
        (["--mach", "1.2", "--alpha", "-0.3", "--elevon", "0"], "detached shock"),
        (["--altitude", "400000", "--velocity", "5000", "--alpha", "0", "--elevon", "0"], "outside the allowed range"),
        (["--mach", "5", "--alpha", "nan", "--elevon", "0"], "alpha must be finite"),
        (["--mach", "5", "--alpha", "0", "--elevon", "0", "--vehicle", "wobbly"], "--vehicle 'wobbly' is unknown"),
        (["--mach", "5", "--alpha", "0", "--elevon", "0", "--output", "x.txt"], "allowed: .csv, .h5, .hdf5, .json"),
    ],
)
def test_bad_arguments(run_cli, args, message):
    code, _, err = run_cli("aero", *args)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "content, message",
    [
        ("", "is empty"),
        ("altitude_ft,mach,alpha\n0,5,0.1\n", "lacks column(s) elevon"),
        ("mach,alpha,elevon\n5,abc,0\n", "line 2 column 'alpha': 'abc' is not a number"),
        ("mach,alpha,elevon\n", "has no rows"),
    ],
)
def test_bad_input_files(run_cli, tmp_path, content, message):
    f = tmp_path / "in.csv"
    f.write_text(content)
    code, _, err = run_cli("aero", "--input", f)
    assert code == 2 and message in err


def test_debug_shows_traceback(run_cli):
    with pytest.raises(Exception, match="not supersonic"):
        run_cli("--debug", "aero", "--mach", "0.8", "--alpha", "0", "--elevon", "0")


def test_bad_config(run_cli, tmp_path):
    c = tmp_path / "c.toml"
    c.write_text("[constants]\ngamma = 1.4\n")
    code, _, err = run_cli("--config", c, "aero", "--mach", "5", "--alpha", "0", "--elevon", "0")
    assert code == 2 and "missing key" in err


def test_panels_json(run_cli):
    code, out, _ = run_cli("panels", "--json")
    data = json.loads(out)
    assert code == 0 and len(data["table_2_2"]) == 21 and len(data["table_2_3"]) == 35


def test_trim_map_png(run_cli, tmp_path):
    out = tmp_path / "t.png"
    code, _, _ = run_cli("trim-map", "--output", out, "--points", "21")
    assert code == 0 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bare_command_prints_help(run_cli):
    code, out, err = run_cli()
    assert code == 0 and "Usage: hvtfc" in out and "aero" in out and err == ""
