"""``hvtfc aero``: no silent wrong answers (issue 15 items 1 and 3, issue 16 items 8, 10, 14).

Input files: unknown, missing and conflicting columns are one-line errors that
list the accepted names; the columns hvtfc itself writes are read back.
Inputs: outside every method's limits an error, outside the validated domain
the direct model extrapolates with a warning and an ``extrapolated`` flag, the
surrogates refuse; every method is evaluated through :class:`hvtfc.aero.AeroModel`.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from hvtfc.io import read_columns
from tests.cli.test_cli_errors import SMOKE, assert_one_line_error


def _csv(tmp_path: Path, text: str, name: str = "in.csv") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _aero_json(run_cli, *args, pre=()):
    code, out, err = run_cli(*pre, "aero", *args, "--json")
    assert code == 0, err
    return json.loads(out)["rows"], err


# ------------------------------------------------------------------ columns
def test_altitude_alias_is_read_not_sea_level(run_cli, tmp_path):
    """15.1: `altitude` used to be ignored (sea level); it is an alias of altitude_ft."""
    rows, _ = _aero_json(run_cli, "--input", _csv(tmp_path, "altitude,mach,alpha,elevon\n30000,5,0.1,0.1\n"))
    ref, _ = _aero_json(run_cli, "--altitude", "30000", "--mach", "5", "--alpha", "0.1", "--elevon", "0.1")
    assert rows[0]["altitude_ft"] == 30000.0
    assert rows[0]["lift"] == pytest.approx(ref[0]["lift"], rel=1e-12)


@pytest.mark.parametrize("header", ["height,mach,alpha,elevon", "altitude_ft,mach,alpha,elevon,Mach"])
def test_unknown_column_is_an_error_listing_the_accepted(run_cli, tmp_path, header):
    f = _csv(tmp_path, header + "\n" + ",".join(["1"] * len(header.split(","))) + "\n")
    code, out, err = run_cli("aero", "--input", f, "--json")
    bad = header.split(",")[0] if header.startswith("height") else "Mach"
    assert_one_line_error(code, err, f"unknown column(s) '{bad}'", "accepted: altitude_ft or altitude or z",
                          "velocity_fps or velocity or v", "elevon or trimmed_elevon")
    assert out == ""


def test_missing_column_lists_the_accepted(run_cli, tmp_path):
    code, _, err = run_cli("aero", "--input", _csv(tmp_path, "z,alpha,elevon\n0,0.1,0\n"))
    assert_one_line_error(code, err, "lacks column(s) mach or velocity_fps", "has z, alpha, elevon",
                          "accepted:")


@pytest.mark.parametrize(
    "text, names",
    [
        ("mach,velocity_fps,alpha,elevon\n5,5000,0.1,0.1\n", ("'mach'", "'velocity_fps'")),
        ("altitude_ft,mach,v,alpha,elevon\n0,5,5000,0.1,0.1\n", ("'mach'", "'v'")),
        ("altitude_ft,z,mach,alpha,elevon\n0,100,5,0.1,0.1\n", ("'altitude_ft'", "'z'")),
        ("mach,alpha,elevon,trimmed_elevon\n5,0.1,0.1,0.12\n", ("'elevon'", "'trimmed_elevon'")),
    ],
)
def test_conflicting_columns_are_an_error(run_cli, tmp_path, text, names):
    """15.1 / 16.14: both mach and velocity_fps used to silently take mach."""
    code, _, err = run_cli("aero", "--input", _csv(tmp_path, text))
    assert_one_line_error(code, err, "conflicting columns", *names)


def test_simulate_output_is_read_back(run_cli, tmp_path):
    """The zero-moment simulate CSV (t, x, z, theta, alpha, v, q, trimmed_elevon, t_max, mach) fed back."""
    traj = tmp_path / "zm.csv"
    code, _, err = run_cli("--config", SMOKE, "simulate", "--model", "zero-moment", "--control", "0",
                           "--tf", "2", "--output", traj)
    assert code == 0, err
    header = traj.read_text().splitlines()[0].split(",")
    # the one convention of every CSV hvtfc writes: "name [unit]", the unit as in the JSON units object
    assert header == ["t [s]", "x [ft]", "z [ft]", "theta [rad]", "alpha [rad]", "v [ft/s]", "q [rad/s]",
                      "trimmed_elevon [rad]", "t_max [R]", "mach [1]"]
    rows, _ = _aero_json(run_cli, "--input", traj, pre=("--config", SMOKE))
    data = read_columns(traj)
    assert [r["altitude_ft"] for r in rows] == pytest.approx(data["z"], rel=1e-12)
    assert [r["mach"] for r in rows] == pytest.approx(data["mach"], rel=1e-12)
    assert [r["elevon"] for r in rows] == pytest.approx(data["trimmed_elevon"], rel=1e-12)
    # the trajectory is trimmed: the moment at its δe_trim is (numerically) zero
    assert max(abs(r["moment"]) for r in rows) < 1e-6 * min(r["lift"] for r in rows)


@pytest.mark.parametrize("ext", ["csv", "h5"])
def test_aero_output_is_read_back(run_cli, tmp_path, ext):
    out = tmp_path / f"o.{ext}"
    code, _, err = run_cli("aero", "--altitude", "0,20000", "--mach", "4,6", "--alpha", "0.05", "--trimmed",
                           "--output", out)
    assert code == 0, err
    first, _ = _aero_json(run_cli, "--altitude", "0,20000", "--mach", "4,6", "--alpha", "0.05", "--trimmed")
    again, _ = _aero_json(run_cli, "--input", out)
    for a, b in zip(first, again):
        for k in ("altitude_ft", "mach", "alpha", "elevon", "lift", "drag"):
            assert b[k] == pytest.approx(a[k], rel=1e-12), k


def test_aero_csv_header_names_every_unit_and_reads_back(run_cli, tmp_path):
    """15.8: the aero CSV header carries units, in the convention of solve-ocp's CSV and the JSON units."""
    out = tmp_path / "o.csv"
    args = ("--mach", "5,6", "--alpha", "0.05", "--elevon", "0.1")
    code, _, err = run_cli("aero", *args, "--output", out)
    assert code == 0, err
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["altitude_ft [ft]", "mach [1]", "alpha [rad]", "elevon [rad]", "p_upper [psf]",
                      "p_lower [psf]", "p_nacelle [psf]", "p_aft [psf]", "p_elevon_upper [psf]",
                      "p_elevon_lower [psf]", "t_max [R]", "lift [lbf/ft]", "drag [lbf/ft]",
                      "moment [ft*lbf/ft]"]
    doc = _aero_json_doc(run_cli, *args)
    assert header == [f"{k} [{doc['units'][k]}]" for k in doc["rows"][0]]  # the JSON's keys and units
    again, _ = _aero_json(run_cli, "--input", out)
    assert again == doc["rows"]  # every column read back, every value identical


def _aero_json_doc(run_cli, *args):
    code, out, err = run_cli("aero", *args, "--json")
    assert code == 0, err
    return json.loads(out)


def test_a_surrogates_missing_pressures_read_back_as_nan(run_cli, tmp_path, default_artifacts):
    """A surrogate has no panel pressures: the CSV holds nan there (not an empty field) and reads back."""
    out = tmp_path / "o.csv"
    args = ("--artifacts", default_artifacts, "aero", "--method", "tfc", "--altitude", "30000", "--mach", "5",
            "--alpha", "0.05", "--elevon", "0.1")
    code, _, err = run_cli(*args, "--output", out)
    assert code == 0, err
    header, row = out.read_text().splitlines()
    assert dict(zip(header.split(","), row.split(",")))["p_upper [psf]"] == "nan"
    code, out_json, err = run_cli("--artifacts", default_artifacts, "aero", "--input", out, "--json")
    assert code == 0, err
    assert json.loads(out_json)["rows"][0]["altitude_ft"] == 30000.0


@pytest.mark.parametrize("header, fragment", [
    ("altitude [m],mach,alpha,elevon", "column 'altitude' is in 'm'; hvtfc reads it in 'ft'"),
    ("altitude_ft,mach,alpha [deg],elevon", "column 'alpha' is in 'deg'; hvtfc reads it in 'rad'"),
    ("z,velocity [m/s],alpha,elevon", "column 'velocity' is in 'm/s'; hvtfc reads it in 'ft/s'"),
])
def test_an_input_column_in_another_unit_is_an_error(run_cli, tmp_path, header, fragment):
    """A header that names a unit other than hvtfc's is refused, never read as if it were ft or rad."""
    code, out, err = run_cli("aero", "--input", _csv(tmp_path, header + "\n30000,5,0.1,0.1\n"), "--json")
    assert_one_line_error(code, err, fragment)
    assert out == ""


def test_dangling_hdf5_links_are_one_line_errors(run_cli, tmp_path):
    """16.10: a soft or external link that does not resolve was a KeyError traceback."""
    for kind, link in (("soft", h5py.SoftLink("/nowhere")),
                       ("external", h5py.ExternalLink(str(tmp_path / "absent.h5"), "/x"))):
        p = tmp_path / f"{kind}.h5"
        with h5py.File(p, "w") as f:
            f["mach"], f["alpha"] = np.array([5.0]), np.array([0.1])
            f["elevon"] = link
        code, _, err = run_cli("aero", "--input", p)
        assert_one_line_error(code, err, str(p), f"column 'elevon' is a{'n' if kind == 'external' else ''} "
                              f"{kind} link", "does not resolve")


# --------------------------------------------------------------- the domain
def test_elevon_beyond_its_limit_warns_and_flags(run_cli):
    """15.3: --elevon 0.3 (limit 0.21 rad) was evaluated silently."""
    rows, err = _aero_json(run_cli, "--mach", "5", "--alpha", "0.05", "--elevon", "0.1,0.3")
    assert [r["extrapolated"] for r in rows] == [0, 1]
    assert err.startswith("warning: ") and "elevon = 0.3 rad" in err and "[-0.21, 0.21]" in err


def test_flag_in_csv_output(run_cli, tmp_path):
    out = tmp_path / "o.csv"
    code, _, err = run_cli("--quiet", "aero", "--mach", "8", "--alpha", "0", "--elevon", "0", "--output", out)
    assert code == 0 and "warning:" in err and "mach = 8" in err  # printed even with --quiet
    header, row = out.read_text().splitlines()
    assert dict(zip(header.split(","), row.split(",")))["extrapolated [1]"] == "1"


def test_inside_the_domain_no_flag_no_warning(run_cli):
    rows, err = _aero_json(run_cli, "--mach", "3,7", "--alpha", "-0.21,0.21", "--elevon", "0.21")
    assert err == "" and "extrapolated" not in rows[0]


@pytest.mark.filterwarnings("error::RuntimeWarning")  # no overflow warnings before the error
@pytest.mark.parametrize(
    "args, fragments",
    [
        (["--mach", "5", "--alpha", "5", "--elevon", "0"], ["alpha = 5 rad", "angles are radians"]),
        (["--mach", "5", "--alpha", "0", "--elevon", "12"], ["elevon = 12 rad", "angles are radians"]),
        (["--mach", "5", "--alpha", "0", "--elevon", "1.5707963267948966"], ["elevon = 1.5708 rad"]),
        (["--mach", "1e200", "--alpha", "0", "--elevon", "0"], ["mach = 1e+200", "1 < M ≤ 50"]),
        (["--mach", "1e200,5", "--alpha", "0", "--elevon", "0"], ["mach = 1e+200", "1 < M ≤ 50"]),
        (["--velocity", "1e9", "--alpha", "0", "--elevon", "0"], ["from velocity_fps", "1 < M ≤ 50"]),
        (["--velocity", "-5000", "--alpha", "0", "--elevon", "0"], ["velocity_fps = -5000", "positive"]),
    ],
)
def test_outside_every_methods_limits_is_an_error(run_cli, args, fragments):
    """16.8: --mach 1e200 was a ZeroDivisionError traceback (and ten RuntimeWarnings with a 5 beside it)."""
    code, _, err = run_cli("aero", *args)
    assert_one_line_error(code, err, *fragments)


def test_degree_like_angle_inside_the_limits_gets_the_hint(run_cli):
    """|δe| = 1.2 passes the limits but detaches the shock: the error says angles are radians."""
    code, _, err = run_cli("aero", "--mach", "5", "--alpha", "0", "--elevon", "0,1.2")
    assert_one_line_error(code, err, "detached shock", "angles are radians")


def test_surrogate_refuses_outside_its_domain(run_cli, default_artifacts):
    code, _, err = run_cli("--artifacts", default_artifacts, "aero", "--method", "tfc", "--mach", "5",
                           "--alpha", "0", "--elevon", "0.3")
    assert_one_line_error(code, err, "0.3", "outside")


# ------------------------------------------------------- one AeroModel path
def test_every_method_goes_through_the_aero_model(run_cli, monkeypatch, default_artifacts):
    """issue 11: the direct method had its own path past AeroModel; now all five call model.full."""
    from hvtfc.aero import METHODS, AeroModel

    calls = []
    real = AeroModel.full

    def spy(self, *a, **k):
        calls.append(self.name)
        return real(self, *a, **k)

    monkeypatch.setattr(AeroModel, "full", spy)
    lifts = []
    for method in METHODS:
        calls.clear()
        rows, _ = _aero_json(run_cli, "--method", method, "--altitude", "30000", "--mach", "5",
                             "--alpha", "0.1", "--elevon", "0.1", pre=("--artifacts", default_artifacts))
        lifts.append(rows[0]["lift"])
        assert calls[:1] == [method]  # (tfc4 then asks the Mach TFC for T_max)
    assert lifts == pytest.approx([lifts[0]] * len(METHODS), rel=0.02)  # surrogates near the direct model


# ---------------------------------------------------------------- trim-map
@pytest.mark.parametrize("ext, magic", [("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF"),
                                        ("PDF", b"%PDF")])
def test_trim_map_honours_the_extension(run_cli, tmp_path, ext, magic):
    """16.12: --output x.svg (or .pdf) held PNG bytes."""
    out = tmp_path / f"t.{ext}"
    code, _, err = run_cli("trim-map", "--output", out, "--points", "5")
    assert code == 0, err
    assert out.read_bytes().startswith(magic)


@pytest.mark.parametrize("name", ["t.txt", "t"])
def test_trim_map_refuses_other_extensions(run_cli, tmp_path, name):
    code, _, err = run_cli("trim-map", "--output", tmp_path / name, "--points", "5")
    assert_one_line_error(code, err, "--output", "allowed: .png, .svg, .pdf")
    assert not (tmp_path / name).exists()


@pytest.mark.parametrize("method", ["tfc", "lookup-mach"])
def test_trimmed_surrogates_through_the_aero_model(run_cli, default_artifacts, method):
    """--trimmed with a surrogate: δe_trim from model.trimmed, the moment its full model's residual there."""
    args = ["--altitude", "60000", "--velocity", "5000", "--alpha", "0,0.05", "--trimmed"]
    direct, _ = _aero_json(run_cli, *args)
    rows, _ = _aero_json(run_cli, "--method", method, *args, pre=("--artifacts", default_artifacts))
    for d, r in zip(direct, rows):
        assert r["trimmed_elevon"] == pytest.approx(d["trimmed_elevon"], abs=2e-3)
        assert r["lift"] == pytest.approx(d["lift"], rel=0.02)
        assert abs(r["moment"]) < 0.05 * r["lift"] * 1.0  # a residual: under 5 % of lift × 1 ft
        assert r["p_upper"] is None  # surrogates do not model the panel pressures
