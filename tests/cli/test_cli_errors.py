"""Bad arguments, files and configs across the commands (issue 6): one line, exit code 2.

Every user error is exactly one line on stderr, ``error: ...`` naming the
offending value, with exit code 2 and no traceback; ``--debug`` shows the
traceback instead. ``hvtfc aero``'s own argument checks are in
tests/cli/test_aero_cli.py and not repeated here.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hvtfc.errors import ConfigError, InputError

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "configs" / "smoke.toml"


def assert_one_line_error(code, err, *fragments):
    """Exit 2 and exactly one stderr line ``error: ...`` holding every fragment."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, f"expected one line, got:\n{err}"
    assert lines[0].startswith("error: "), lines[0]
    for f in fragments:
        assert f in lines[0], f"{f!r} not in {lines[0]!r}"


@pytest.fixture
def hv(run_cli, tmp_path):
    """``hvtfc`` on the smoke config with an empty artifacts folder."""
    art = tmp_path / "artifacts"

    def run(*args):
        return run_cli("--config", SMOKE, "--artifacts", art, *args)

    run.artifacts = art
    return run


# ------------------------------------------------------------ option values
@pytest.mark.parametrize(
    "args, fragments",
    [
        (["fit-xi", "--basis", "0"], ["--basis 0", "[1, 30]"]),
        (["fit-xi", "--basis", "31"], ["--basis 31", "[1, 30]"]),
        (["solve-ocp", "--problem", "7"], ["--problem '7'", "1, 2, 3 or all"]),
        (["solve-ocp", "--problem", "two"], ["--problem 'two'"]),
        (["solve-ocp", "--aero", "wrong"], ["--aero 'wrong'", "tfc, direct"]),
        (["solve-ocp", "--aero", "tfc,wrong"], ["--aero 'tfc,wrong'"]),
        (["solve-ocp", "--aero", ","], ["--aero ','"]),
        (["solve-ocp", "--hessian", "exact"], ["--hessian 'exact'", "full, gauss-newton"]),
        (["solve-ocp", "--output", "sol.txt"], ["sol.txt", "allowed: .csv, .h5, .hdf5, .json"]),  # CSV: issue 15.14
        (["solve-ocp", "--problem", "all", "--tf", "5"], ["needs one --problem"]),
        (["solve-ocp", "--problem", "1", "--target", "w=1"], ["target 'w'", "allowed: x, z, theta, alpha, v, q"]),
        (["solve-ocp", "--problem", "2", "--bound", "alpha=0.1"], ["--bound alpha='0.1'", "LO:HI"]),
        (["solve-ocp", "--problem", "1", "--set", "t_limit=400"], ["setting t_limit", "[ocp1]"]),
        (["solve-ocp", "--problem", "1", "--guess", "nofile.csv"], ["--guess nofile.csv does not exist"]),
        (["simulate", "--scenario", "bogus"], ["--scenario 'bogus'", "verification"]),
        (["simulate", "--samples", "0"], ["--samples 0", "at least 1"]),
        (["simulate", "--tf", "3"], ["--tf belongs to tool mode"]),
        (["simulate", "--control", "0.1"], ["--control belongs to tool mode"]),
        (["simulate", "--model", "bogus"], ["--model 'bogus'", "full-state, zero-moment"]),
        (["simulate", "--model", "full-state"], ["--control is required"]),
        (["simulate", "--model", "full-state", "--control", "0.1"], ["--tf", "required"]),
        (["simulate", "--model", "full-state", "--control", "0.1", "--tf", "-1"], ["--tf", "> 0"]),
        (["simulate", "--model", "full-state", "--control", "0.1", "--tf", "1"], ["--output FILE"]),
        (["simulate", "--model", "full-state", "--control", "0.1", "--tf", "1", "--json",
          "--integrator", "euler"], ["--integrator 'euler'", "rk4"]),
        (["simulate", "--model", "full-state", "--control", "0.1", "--tf", "1", "--json",
          "--start", "1,2"], ["--start needs 6 values", "got 2"]),
        (["simulate", "--model", "full-state", "--control", "0.1", "--tf", "1", "--json",
          "--start", "a,b"], ["--start must be comma-separated numbers", "'a,b'"]),
        (["simulate", "--model", "zero-moment", "--control", "0", "--tf", "1", "--json",
          "--start", "0,6e4,0,0,5000,0"], ["zero-moment model has 5 states"]),
        (["simulate", "--model", "zero-moment", "--aero", "tfc4", "--control", "0", "--tf", "1",
          "--json"], ["--aero tfc4", "no zero-moment"]),
        (["simulate", "--model", "full-state", "--control", "foo(t)", "--tf", "1", "--json"],
         ["'foo(t)'", "'foo' is not allowed"]),
        (["simulate", "--model", "full-state", "--control", "nofile.csv", "--tf", "1", "--json"],
         ["nofile.csv does not exist"]),
        (["simulate", "--model", "full-state", "--control", "0.1", "--tf", "1", "--json",
          "--vehicle", "wobbly"], ["--vehicle 'wobbly'", "stable, unstable"]),
        (["run", "--until", "nonsense"], ["--until 'nonsense' is not a stage", "build-mesh"]),
        (["trim-map", "--points", "1"], ["--points 1", "[2, 2000]"]),
        (["aero", "--method", "bogus", "--mach", "5", "--alpha", "0", "--elevon", "0"],
         ["--method 'bogus'", "tfc4"]),
        (["aero", "--input", "in.csv", "--mach", "5"], ["either with --input or on the command line"]),
    ],
)
def test_bad_option_values(hv, args, fragments):
    code, out, err = hv(*args)
    assert_one_line_error(code, err, *fragments)
    assert out == ""
    assert not hv.artifacts.exists() or not any(hv.artifacts.glob("*.h5"))  # nothing written


# ---------------------------------------------------- usage errors (click's own)
USAGE = [
    (["nosuchcmd"], "No such command 'nosuchcmd'"),
    (["aero", "--bogus", "1"], "No such option: --bogus"),
    (["fit-xi", "--basis", "abc"], "'--basis'"),
    (["simulate", "--samples", "many"], "'--samples'"),
    (["simulate", "--tf", "soon"], "'--tf'"),
    (["solve-ocp", "--problem"], "'--problem' requires an argument"),
]


@pytest.mark.parametrize("args, fragment", USAGE)
def test_usage_errors_exit_2_without_traceback(hv, args, fragment):
    code, out, err = hv(*args)
    assert code == 2 and "Traceback" not in err and out == ""
    assert fragment in err


@pytest.mark.parametrize("args, fragment", USAGE)
def test_usage_errors_are_one_line(hv, args, fragment):
    code, _, err = hv(*args)
    assert_one_line_error(code, err, fragment)


# --------------------------------------------------------- missing artifacts
@pytest.mark.parametrize(
    "args, maker",
    [
        (["compare"], "fit-xi"),
        (["fit-xi"], "build-mesh"),
        (["solve-ocp", "--problem", "1"], "fit-xi"),
        (["simulate", "--scenario", "verification"], "fit-xi"),
        (["simulate", "--model", "full-state", "--aero", "tfc", "--control", "0.1", "--tf", "1",
          "--json"], "fit-xi"),
        (["aero", "--method", "tfc", "--mach", "5", "--alpha", "0", "--elevon", "0"], "fit-xi"),
        (["aero", "--method", "lookup4", "--mach", "5", "--alpha", "0", "--elevon", "0"],
         "build-lookup"),
    ],
)
def test_missing_input_names_the_command_that_makes_it(hv, args, maker):
    code, _, err = hv(*args)
    assert_one_line_error(code, err, "is missing", f"run 'hvtfc {maker}' first")


def test_compare_names_the_second_missing_input(hv):
    assert hv("--quiet", "build-mesh")[0] == 0
    assert hv("--quiet", "fit-xi")[0] == 0
    code, _, err = hv("compare")
    assert_one_line_error(code, err, "lookup.h5 is missing", "run 'hvtfc build-lookup' first")


def test_corrupt_input_says_how_to_rebuild(hv):
    assert hv("--quiet", "build-mesh")[0] == 0
    mesh = hv.artifacts / "mesh.h5"
    mesh.write_bytes(mesh.read_bytes()[:4096])
    code, _, err = hv("fit-xi")
    assert_one_line_error(code, err, "unreadable or truncated", "'hvtfc build-mesh --force'")


# -------------------------------------------------------------- bad configs
def _config(tmp_path, text: str | bytes) -> Path:
    p = tmp_path / "bad.toml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def _smoke(old: str, new: str) -> str:
    text = SMOKE.read_text()
    assert text.count(old) == 1, old
    return text.replace(old, new)


BAD_CONFIGS = {
    "missing file": (None, ["nope.toml", "config file not found"]),
    "not TOML": ("this is [not toml", ["not valid TOML", "line 1"]),
    "not UTF-8": (b"\xff\xfe[mesh]\n", ["not valid TOML", "not UTF-8"]),
    "unknown section": (SMOKE.read_text() + "\n[bogus]\nx = 1\n", ["unknown key 'bogus'"]),
    "unknown key": (_smoke("[lookup]\n", "[lookup]\nnodez = 3\n"), ["unknown key 'lookup.nodez'", "nodes"]),
    "missing key": (_smoke("gamma = 1.4 ", "# gamma = 1.4 "), ["missing key 'constants.gamma'"]),
    "wrong type": (_smoke("full_state = 12 ", 'full_state = "twelve" '),
                   ["'mesh.full_state' = 'twelve'", "an integer"]),
    "float for int": (_smoke("full_state = 12 ", "full_state = 12.5 "),
                      ["'mesh.full_state' = 12.5", "an integer"]),
    "bool for number": (_smoke("gamma = 1.4 ", "gamma = true "), ["'constants.gamma' = True", "a number"]),
    "out of range": (_smoke("full_state = 12 ", "full_state = 1 "),
                     ["'mesh.full_state' = 1", "[2, 200]"]),
    "negative mass": (_smoke("mass = 300.0 ", "mass = -5.0 "), ["'vehicle.mass' = -5.0", "[0, 1e+09]"]),
    "not finite": (_smoke("gamma = 1.4 ", "gamma = nan "), ["'constants.gamma' = nan"]),
    "bad choice": (_smoke('hessian = "gauss-newton"     # DPIP', 'hessian = "exact"     # DPIP'),
                   ["'ocp1.hessian' = 'exact'", "full, gauss-newton"]),
    "list length": (_smoke("mach = [3.0, 7.0]", "mach = [3.0]"), ["'domains.mach'", "a list of 2 values"]),
    "list element": (_smoke("basis = [6, 6, 6]", 'basis = [6, "six", 6]'), ["'tfc.basis[1]' = 'six'"]),
    "low above high": (_smoke("mach = [3.0, 7.0]", "mach = [7.0, 3.0]"), ["'domains.mach'", "low < high"]),
    "section not a table": ("lookup = 3\n" + _smoke("[lookup]\nnodes = 10 ", "[unused]\nnodes = 10 ")
                            .replace("[unused]\nnodes = 10 ", ""),
                            ["key 'lookup' = 3 is invalid", "a table"]),
}


@pytest.mark.parametrize("case", list(BAD_CONFIGS))
@pytest.mark.parametrize("command", [["status"], ["build-mesh"]])
def test_bad_config(run_cli, tmp_path, case, command):
    text, fragments = BAD_CONFIGS[case]
    path = tmp_path / "nope.toml" if text is None else _config(tmp_path, text)
    code, out, err = run_cli("--config", path, "--artifacts", tmp_path / "art", *command)
    assert_one_line_error(code, err, str(path), *fragments)
    assert out == "" and not (tmp_path / "art").exists()


def test_config_is_a_directory(run_cli, tmp_path):
    code, _, err = run_cli("--config", tmp_path, "status")
    assert_one_line_error(code, err, "cannot read config")


def test_debug_reraises_in_process(run_cli, tmp_path):
    bad = _config(tmp_path, _smoke("full_state = 12 ", "full_state = 1 "))
    with pytest.raises(ConfigError, match=r"'mesh\.full_state' = 1"):
        run_cli("--debug", "--config", bad, "status")
    with pytest.raises(InputError, match="--problem '7'"):
        run_cli("--debug", "--config", SMOKE, "solve-ocp", "--problem", "7")


@pytest.mark.parametrize(
    "args, message",
    [
        (["--config", "{bad}", "status"],
         "ConfigError: {bad}: key 'mesh.full_state' = 1 is invalid; expected a value in [2, 200]"),
        (["--config", str(SMOKE), "fit-xi", "--basis", "0"], "InputError: --basis 0 must lie in [1, 30]"),
    ],
)
def test_debug_shows_the_traceback(tmp_path, args, message):
    """The real console script: ``--debug`` prints Python's traceback instead of the one line."""
    bad = _config(tmp_path, _smoke("full_state = 12 ", "full_state = 1 "))
    args = [a.format(bad=bad) for a in args]
    message = message.format(bad=bad)
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}

    def hvtfc(*extra):
        cmd = [sys.executable, "-m", "hvtfc", *extra, "--artifacts", str(tmp_path / "a"), *args]
        return subprocess.run(cmd, check=False, capture_output=True, text=True, env=env,
                              timeout=120, cwd=tmp_path)

    quiet = hvtfc()
    assert quiet.returncode == 2 and quiet.stderr == "error: " + message.split(": ", 1)[1] + "\n"
    loud = hvtfc("--debug")
    assert loud.returncode == 1
    assert loud.stderr.startswith("Traceback (most recent call last):")
    assert loud.stderr.rstrip().endswith(message)


# ----------------------------------------------------------- bad input files
def _h5(path: Path, **columns) -> Path:
    with h5py.File(path, "w") as f:
        for name, value in columns.items():
            if isinstance(value, list) and value and isinstance(value[0], str):
                f.create_dataset(name, data=value, dtype=h5py.string_dtype())
            else:
                f[name] = value
    return path


GOOD = {"mach": np.array([5.0, 6.0]), "alpha": np.array([0.1, 0.0]), "elevon": np.array([0.0, 0.1])}


@pytest.mark.parametrize(
    "make, fragments",
    [
        (lambda p: _h5(p / "in.h5", mach=GOOD["mach"], alpha=GOOD["alpha"]),
         ["lacks column(s) elevon", "has alpha, mach"]),
        (lambda p: _h5(p / "in.h5", alpha=GOOD["alpha"], elevon=GOOD["elevon"]),
         ["lacks column(s) mach or velocity_fps"]),
        (lambda p: _h5(p / "in.h5", **{**GOOD, "mach": ["five", "six"]}),
         ["column 'mach' holds text values"]),
        (lambda p: _h5(p / "in.h5", **{**GOOD, "mach": np.array([b"five", b"six"])}),
         ["column 'mach' holds text values"]),
        (lambda p: _h5(p / "in.h5", **{**GOOD, "alpha": np.array([0.1 + 1j, 0.0])}),
         ["column 'alpha' holds complex128 values"]),
        (lambda p: _h5(p / "in.h5", **{**GOOD, "alpha": np.array([0.1])}),
         ["columns of different lengths", "alpha 1", "mach 2"]),
        (lambda p: _h5(p / "in.h5", **{**GOOD, "elevon": np.zeros((2, 2))}),
         ["column 'elevon' has shape (2, 2)", "1-D"]),
        (lambda p: _h5(p / "in.h5", **{**GOOD, "alpha": np.array([np.nan, 0.0])}),
         ["alpha must be finite", "index 0"]),
        (lambda p: _h5(p / "in.h5"), ["has no rows"]),
        (lambda p: (p / "in.h5").write_bytes(b"this is not HDF5") and p / "in.h5",
         ["not a readable HDF5 table"]),
        (lambda p: (p / "in.csv").write_text("mach,alpha,elevon\n5,0.1,0\n6,0.1\n") and p / "in.csv",
         ["line 3 has 2 fields, header has 3"]),
        (lambda p: (p / "in.csv").write_text("mach,alpha,elevon\n5,0.1,0,9\n") and p / "in.csv",
         ["line 2 has 4 fields, header has 3"]),
        (lambda p: (p / "in.csv").write_text("mach,mach,alpha,elevon\n5,6,0.1,0\n") and p / "in.csv",
         ["'mach' more than once"]),
        (lambda p: (p / "in.csv").write_bytes(b"mach,alpha,elevon\n5,0.1,\xe9\n") and p / "in.csv",
         ["not UTF-8 text"]),
        (lambda p: (p / "in.csv").write_text("mach,alpha,elevon\n5,,0\n") and p / "in.csv",
         ["line 2 column 'alpha': '' is not a number"]),
        (lambda p: (p / "in.txt").write_text("mach,alpha,elevon\n5,0,0\n") and p / "in.txt",
         ["must be .csv, .h5 or .hdf5", "'.txt'"]),
        (lambda p: p / "absent.csv", ["absent.csv does not exist"]),
    ],
)
def test_bad_input_files(hv, tmp_path, make, fragments):
    path = make(tmp_path)
    code, out, err = hv("aero", "--input", path, "--json")
    assert_one_line_error(code, err, *fragments)
    assert out == ""


def test_good_input_files_still_read(hv, tmp_path):
    """The checks above reject only bad files: HDF5 and a spreadsheet CSV with a byte-order mark."""
    import json

    code, out, err = hv("aero", "--input", _h5(tmp_path / "in.h5", **GOOD), "--json")
    assert code == 0, err
    assert len(json.loads(out)["rows"]) == 2
    csv = tmp_path / "in.csv"
    csv.write_bytes(b"\xef\xbb\xbfmach,alpha,elevon\r\n5,0.1,0\r\n6,0,0.1\r\n")
    code, out2, err = hv("aero", "--input", csv, "--json")
    assert code == 0, err
    assert json.loads(out2) == json.loads(out)


def test_bad_control_file_for_simulate(hv, tmp_path):
    f = _h5(tmp_path / "u.h5", t=np.array([0.0, 1.0]), elevon=np.array(["a", "b"], dtype="S"))
    code, _, err = hv("simulate", "--model", "full-state", "--control", f, "--tf", "1", "--json")
    assert_one_line_error(code, err, "column 'elevon' holds text values")


# ---------------------------------------------------------- unwritable places
def test_artifacts_folder_is_a_file(run_cli, tmp_path):
    blocker = tmp_path / "artifacts"
    blocker.write_text("a file where the folder should be")
    code, _, err = run_cli("--config", SMOKE, "--artifacts", blocker, "build-mesh")
    assert_one_line_error(code, err, str(blocker))


def test_output_below_a_file(run_cli, tmp_path):
    blocker = tmp_path / "f"
    blocker.write_text("")
    code, _, err = run_cli("aero", "--mach", "5", "--alpha", "0", "--elevon", "0",
                           "--output", blocker / "o.csv")
    assert_one_line_error(code, err, str(blocker))


# ------------------------------------------------------------ user problems (issue 15.13, 15.14)
def test_solve_ocp_user_problem_writes_a_unit_labelled_table(run_cli, tmp_path, default_artifacts):
    out = tmp_path / "sol.csv"
    code, stdout, err = run_cli("--artifacts", default_artifacts, "solve-ocp", "--problem", "1", "--aero", "tfc",
                                "--tf", "5", "--nodes", "26", "--bound", "alpha=:0.028", "--output", out)
    assert code == 0, err
    header, *rows = out.read_text().splitlines()
    assert header.split(",")[:8] == ["problem [1]", "t [s]", "x [ft]", "z [ft]", "theta [rad]", "alpha [rad]",
                                     "v [ft/s]", "q [rad/s]"]
    assert "alpha_max [rad]" in header and len(rows) == 26
    assert "User problem (OCP 1 preset)" in stdout and "yes" in stdout
    assert not (default_artifacts / "ocp.h5").exists()  # a user problem leaves the pipeline's artifact alone
    code, stdout, err = run_cli("--artifacts", default_artifacts, "solve-ocp", "--problem", "1", "--tf", "5",
                                "--nodes", "26", "--guess", out, "--json")
    assert code == 0, err
    import json

    doc = json.loads(stdout)
    assert doc["converged"] and doc["units"]["alpha"] == "rad" and len(doc["nodes"]) == 26
