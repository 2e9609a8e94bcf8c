"""One unit encoding (issue 11 item 8): every dataset one named quantity with one single unit.

Read from the smoke pipeline's artifacts (conftest builds them, or
``HVTFC_SMOKE_ARTIFACTS``). ``ocp.h5`` keeps its constraints apart: one
dataset per inequality row for the multipliers and for the violation history,
each in its constraint's own unit, never one max over ft, rad, Mach and R.
"""

from __future__ import annotations

import dataclasses
import io
import re

import h5py
import numpy as np
import pytest

from hvtfc.dynamics import IALPHA, IV, IX, IZ
from hvtfc.physics import atmosphere_from_config
from hvtfc.pipeline.store import _verified_body, read_artifact
from hvtfc.thesis.zones import zones_from_config

#: the unit symbols hvtfc writes (English units, radians; "1" dimensionless, "%" and "byte" in tables of sizes)
SYMBOL = r"(?:ft|s|rad|R|lbf|psf|slug|byte|%)(?:\^-?\d+)?"
#: one unit: "1", a symbol, or a product/quotient of symbols ("ft*lbf/ft", "1/ft", "s/rad")
ONE_UNIT = re.compile(rf"^(?:1|{SYMBOL}|1/{SYMBOL})(?:[*/]{SYMBOL})*$")


def _datasets(path):
    """{dataset path: its attributes} of an artifact (the HDF5 bytes its digest covers)."""
    body, problem = _verified_body(path.read_bytes())
    assert body is not None, f"{path}: {problem}"
    out = {}
    with h5py.File(io.BytesIO(body), "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and not name.startswith("provenance"):
                out[name] = dict(obj.attrs)
        f.visititems(visit)
    return out


def test_the_unit_pattern_accepts_units_and_refuses_prose_lists():
    for unit in ("1", "ft", "ft/s", "rad/s", "lbf/ft", "ft*lbf/ft", "1/ft", "s/rad", "R", "byte"):
        assert ONE_UNIT.match(unit), unit
    for prose in ("ft, ft, rad, rad, ft/s", "lbf/ft, lbf/ft, ft*lbf/ft (sea level)", "", "scaled", "1e4 ft"):
        assert not ONE_UNIT.match(prose), prose


def test_every_dataset_of_every_artifact_has_one_single_unit(smoke_artifacts):
    files = sorted(smoke_artifacts.glob("*.h5"))
    assert {p.name for p in files} >= {"ocp.h5", "closed_loop.h5", "trajectories.h5", "xi.h5"}
    bad = []
    for path in files:
        for name, attrs in _datasets(path).items():
            unit = attrs.get("units")
            if isinstance(unit, bytes):
                unit = unit.decode()
            if not isinstance(unit, str) or not ONE_UNIT.match(unit):
                bad.append(f"{path.name}:{name} units={unit!r}")
    assert bad == []


@pytest.fixture(scope="module")
def ocp(smoke_artifacts):
    return read_artifact(smoke_artifacts / "ocp.h5", stage="solve-ocp")


ROWS = {
    1: (["elevon_max", "elevon_min", "alpha_max", "alpha_min"], ["rad"] * 4),
    2: (["no_fly_zone1_z_min", "no_fly_zone2_z_max", "alpha_max", "alpha_min", "mach_max", "mach_min"],
        ["ft", "ft", "rad", "rad", "1", "1"]),
    3: (["t_max_max", "alpha_max", "alpha_min", "mach_max", "mach_min"], ["R", "rad", "rad", "1", "1"]),
}
PER = {"ft": "1/ft", "rad": "1/rad", "R": "1/R", "1": "1", "rad/s": "s/rad"}


@pytest.mark.parametrize("p", [1, 2, 3])
def test_ocp_constraints_are_one_dataset_per_row_in_their_own_units(ocp, p):
    names, units = ROWS[p]
    prefix = f"ocp{p}/tfc"
    assert list(ocp.columns(f"{prefix}/history/violation")) == names
    assert list(ocp.column_units(f"{prefix}/history/violation")) == units
    assert list(ocp.columns(f"{prefix}/multipliers")) == names
    assert list(ocp.column_units(f"{prefix}/multipliers")) == [PER[u] for u in units]  # dual: cost J per unit
    n_nodes = ocp[f"{prefix}/times"].size
    assert ocp[f"{prefix}/multipliers"].shape == (n_nodes - 1, len(names))
    assert np.all(ocp[f"{prefix}/multipliers"] > 0)  # interior-point duals stay positive
    hist = ocp[f"{prefix}/history/violation"]
    assert hist.shape == (ocp[f"{prefix}/history/cost"].size, len(names)) and np.all(hist >= 0)


def _excess(value, lo=None, hi=None) -> float:
    """Worst excess of ``value`` over [lo, hi] (0 when inside)."""
    out = 0.0
    if hi is not None:
        out = max(out, float(np.max(value - hi)))
    if lo is not None:
        out = max(out, float(np.max(lo - value)))
    return out


@pytest.mark.parametrize("p", [1, 2])
def test_the_last_violation_row_is_the_solution_s_own_excess_per_constraint(ocp, smoke_cfg, p):
    """The last history entry, recomputed from the stored solution in ft, rad and Mach (nodes 1..N-1)."""
    prefix = f"ocp{p}/tfc"
    X, U = ocp[f"{prefix}/states"][1:], ocp[f"{prefix}/controls"]
    last = dict(zip(ocp.columns(f"{prefix}/history/violation"), ocp[f"{prefix}/history/violation"][-1]))
    a = X[:, IALPHA]
    if p == 1:
        lo, hi = smoke_cfg.domains.elevon
        want = {"elevon_max": _excess(U, hi=hi), "elevon_min": _excess(U, lo=lo)}
        lo, hi = smoke_cfg.domains.alpha
    else:
        mach = atmosphere_from_config(smoke_cfg).freestream(X[:, IZ], X[:, IV]).mach
        m_lo, m_hi = smoke_cfg.domains.mach
        want = {"mach_max": _excess(mach, hi=m_hi), "mach_min": _excess(mach, lo=m_lo)}
        for i, zone in enumerate(zones_from_config(smoke_cfg)):  # the zones the solution flies through
            inside = zone.inside_x(X[:, IX])
            margin = zone.margin(X[inside, IZ]) if inside.any() else np.zeros(1)
            want[f"no_fly_zone{i + 1}_z_{'min' if zone.side == 'floor' else 'max'}"] = max(0.0, float(margin.max()))
        lo, hi = smoke_cfg.domains.trimmed_alpha
    want |= {"alpha_max": _excess(a, hi=hi), "alpha_min": _excess(a, lo=lo)}
    assert set(last) == set(want)
    for name, value in want.items():
        assert last[name] == pytest.approx(value, abs=1e-9), name


def test_flyable_rows_name_their_between_node_points(ocp, smoke_cfg):
    fly = smoke_cfg.ocp2.flyable
    points = fly.samples - 1 if fly.between == "samples" else (3 if fly.between == "stages" else 0)
    names = ocp.columns("flyable/ocp2/tfc/multipliers")
    node = ROWS[2][0]
    assert list(names) == node + [f"{n}_between{j}" for j in range(1, points + 1) for n in node[:2]] + [
        f"{n}_between{j}" for j in range(1, points + 1) for n in node[2:]]
    assert ocp.column_units("flyable/ocp2/tfc/history/violation")[-1] == "1"  # mach_min at the last point


def test_a_changed_layout_changes_the_stage_key(smoke_cfg):
    """ocp.h5 and closed_loop.h5 changed layout: their keys change, so an old-layout file is rebuilt."""
    from hvtfc.pipeline.stage import get_stage, stage_key

    stage = get_stage("solve-ocp")
    assert stage.layout == 2 and get_stage("closed-loop").layout == 2
    keys = {n: stage_key(dataclasses.replace(stage, layout=n), smoke_cfg, {"fit-xi": "k"}) for n in (1, 2, 3)}
    assert len(set(keys.values())) == 3


def test_per_row_violation_is_each_constraint_s_own_excess(smoke_artifacts, smoke_cfg):
    """OCP 2 after two iterations still flies through both zones: each zone row holds its own excess in ft.

    The solver's one number (``history["violation"]``) is the max over the scaled rows
    (ft by 10⁴): it says 0.41 where zone 1 is 4,080 ft deep and zone 2 1,893 ft.
    """
    from hvtfc.pipeline.aero_loading import load_aero
    from hvtfc.pipeline.stages_ocp import constraint_data
    from hvtfc.thesis.problems import solve_ocp
    from hvtfc.thesis.zones import zone_masks

    aero = load_aero("tfc", smoke_cfg, smoke_artifacts, outside="extrapolate")
    sol = solve_ocp(2, smoke_cfg, aero, max_iter=2)
    d = constraint_data(sol)
    viol = dict(zip(d["history/violation"].names, d["history/violation"].values[-1]))
    X = sol.result.X
    masks = zone_masks(smoke_cfg, sol.uncontrolled[:, IX])  # the node sets of the (only) solve
    for i, zone in enumerate(zones_from_config(smoke_cfg)):
        k = np.flatnonzero(masks[i][1:]) + 1  # nodes after the first inside the zone
        want = max(0.0, float(zone.margin(X[k, IZ]).max()))
        name = f"no_fly_zone{i + 1}_z_{'min' if zone.side == 'floor' else 'max'}"
        assert want > 100.0 and viol[name] == pytest.approx(want, rel=1e-9), name
    mach = atmosphere_from_config(smoke_cfg).freestream(X[1:, IZ], X[1:, IV]).mach
    (a_lo, a_hi), (m_lo, m_hi) = smoke_cfg.domains.trimmed_alpha, smoke_cfg.domains.mach
    assert viol["alpha_max"] == pytest.approx(_excess(X[1:, IALPHA], hi=a_hi), abs=1e-12)
    assert viol["alpha_min"] == pytest.approx(_excess(X[1:, IALPHA], lo=a_lo), abs=1e-12)
    assert viol["mach_max"] == pytest.approx(_excess(mach, hi=m_hi), abs=1e-12)
    assert viol["mach_min"] == pytest.approx(_excess(mach, lo=m_lo), abs=1e-12)
    scale = np.array([r.scale for r in sol.ineq_rows])
    assert sol.history["violation"][-1] == pytest.approx(max(v / s for v, s in zip(viol.values(), scale)))
    assert np.allclose(d["multipliers"].values * scale, sol.result.s, rtol=1e-15, atol=0)
