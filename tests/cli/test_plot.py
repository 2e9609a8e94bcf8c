"""``hvtfc plot FILE``: one trajectory or solution table to PNG or SVG, constraints shaded (issue 15.14)."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import PolyCollection

from hvtfc.io import write_table
from hvtfc.report import plot as plot_mod
from tests.cli.test_cli_errors import assert_one_line_error


def _solution_table(tmp_path, ext=".csv"):
    t = np.linspace(0.0, 10.0, 11)
    rows = []
    for i, ti in enumerate(t):
        rows.append({"t": ti, "x": 5000.0 * ti, "z": 60000.0 + 50 * ti, "theta": 0.01 * ti, "alpha": 0.02,
                     "v": 5000.0 - ti, "q_control": None if i == 10 else 0.001, "t_max": 480.0 + ti,
                     "alpha_max": None if i == 0 else 0.025, "t_max_max": None if i == 0 else 485.0,
                     "z_target": 60600.0 if i == 10 else None})
    units = {"t": "s", "x": "ft", "z": "ft", "theta": "rad", "alpha": "rad", "v": "ft/s", "q_control": "rad/s",
             "t_max": "R", "alpha_max": "rad", "t_max_max": "R", "z_target": "ft"}
    return write_table(rows, tmp_path / f"sol{ext}", units)


@pytest.mark.parametrize("ext, magic", [(".png", b"\x89PNG"), (".svg", b"<?xml")])
def test_plot_writes_png_or_svg(run_cli, tmp_path, ext, magic):
    table = _solution_table(tmp_path, ".h5" if ext == ".svg" else ".csv")
    out = tmp_path / f"fig{ext}"
    code, _, err = run_cli("plot", table, "--output", out)
    assert code == 0, err
    assert out.read_bytes()[:5].startswith(magic[:4])


def test_default_output_is_the_file_as_png(run_cli, tmp_path):
    table = _solution_table(tmp_path)
    code, _, err = run_cli("plot", table)
    assert code == 0, err
    assert table.with_suffix(".png").read_bytes()[:4] == b"\x89PNG"


def test_constraints_are_shaded(monkeypatch, tmp_path):
    from hvtfc.io import read_columns

    drawn = []
    monkeypatch.setattr(plot_mod, "save", lambda fig, path: drawn.append(fig) or path)
    plot_mod.plot_table(read_columns(_solution_table(tmp_path)), tmp_path / "x.png")
    (fig,) = drawn
    by_label = {ax.get_ylabel(): ax for ax in fig.axes if ax.get_visible()}
    shaded = {label for label, ax in by_label.items() if any(isinstance(c, PolyCollection) for c in ax.collections)}
    assert shaded == {"angle of attack α [rad]", "leading-surface T_max [R]"}
    assert by_label["angle of attack α [rad]"].get_ylim()[1] >= 0.025  # the limit is in view


def test_plot_errors(run_cli, tmp_path):
    table = _solution_table(tmp_path)
    code, _, err = run_cli("plot", table, "--output", tmp_path / "fig.jpg")
    assert_one_line_error(code, err, "fig.jpg", "allowed: .png, .svg, .pdf")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    code, _, err = run_cli("plot", bad)
    assert_one_line_error(code, err, "no t column")
