"""The surrogate stages on the default config: accuracy against the thesis's Table 3.4.

The bars to beat are the thesis's own numbers (mean absolute errors on the
10,000-condition test set, lbf/ft and ft·lbf/ft).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hvtfc.aero import DirectAero
from hvtfc.physics.panel import panel_method
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.pipeline.stage import load_input, run_stage
from hvtfc.pipeline.store import read_artifact
from hvtfc.surrogates import meshes
from hvtfc.surrogates.lookup import LookupTable
from hvtfc.surrogates.tfc import TFCSurrogate


@pytest.fixture(scope="module")
def comparison(cfg, default_artifacts):
    return run_stage("compare", cfg, default_artifacts).artifact.meta


def _row(meta, method):
    return next(r for r in meta["table_3_4"] if r["method"] == method)


@pytest.mark.parametrize(
    "method, lift, drag, moment",
    [("tfc", 8.8, 9.0, 271.0), ("lookup-mach", 35.7, 65.5, 675.0), ("lookup4", 225.5, 115.0, 2480.0)],
)
def test_beats_the_thesis_table_3_4(comparison, method, lift, drag, moment):
    r = _row(comparison, method)
    assert r["lift_mae"] <= lift
    assert r["drag_mae"] <= drag
    assert r["moment_mae"] <= moment


def test_table_3_3_errors_fall_with_basis(comparison):
    errs = [r["lift_mae"] for r in comparison["table_3_3"]]
    assert len(errs) == 10
    assert all(b < a for a, b in itertools.pairwise(errs))
    assert [r["manifolds"] for r in comparison["table_3_3"]] == [n**3 for n in range(1, 11)]
    assert [r["bytes"] for r in comparison["table_3_3"]] == [8 * n**3 for n in range(1, 11)]


def test_separate_forward_panel_fits_keep_the_kink(comparison):
    t = comparison["temperature"]
    assert t["kink_separate_max_R"] < 0.1 < t["kink_smooth_max_R"]
    assert t["separate_mae_R"] < t["smooth_mae_R"]


def test_lookup_reproduces_panel_at_nodes(cfg, default_artifacts, vehicle):
    lk = load_input(default_artifacts, "build-lookup")
    table = LookupTable.from_arrays(lk.group("mach"))
    m, a, e = (ax[[0, 7, 29]] for ax in table.axes)
    mm, aa, ee = np.meshgrid(m, a, e, indexing="ij")
    ref = panel_method(vehicle, mm, aa, ee, cfg.constants.p_sl, cfg.constants.t_sl)
    got = table.evaluate(mm, aa, ee)
    np.testing.assert_allclose(got[0], ref.lift, rtol=1e-12)
    np.testing.assert_allclose(got[2], ref.moment, rtol=1e-12, atol=1e-6)


def test_trim_surrogate_zeroes_the_direct_moment(cfg, default_artifacts, vehicle):
    xi = load_input(default_artifacts, "fit-xi")
    trimmed_tfc = TFCSurrogate.from_arrays(xi.group("trimmed"))
    rng = np.random.default_rng(5)
    m = rng.uniform(*cfg.domains.mach, 400)
    a = rng.uniform(*cfg.domains.trimmed_alpha, 400)
    de = trimmed_tfc.evaluate(m, a)[trimmed_tfc.output_names.index("trimmed_elevon")]
    r = panel_method(vehicle, m, a, de, cfg.constants.p_sl, cfg.constants.t_sl)
    # the moment left is the moment slope times the fit's own elevon error
    h = 1e-6
    slope = (panel_method(vehicle, m, a, de + h, cfg.constants.p_sl, cfg.constants.t_sl).moment - r.moment) / h
    resid = xi.meta["trimmed"]["residual_max"]["trimmed_elevon"]
    assert np.all(np.abs(r.moment) <= 3 * np.abs(slope) * max(resid, 1e-9) + 1e-3)


def test_analytic_jacobian_of_the_tfc_model_matches_differences(cfg, default_artifacts):
    tfc = load_aero("tfc", cfg, default_artifacts)
    z, v, a = np.array([40000.0, 70000.0]), np.array([4500.0, 6000.0]), np.array([0.02, 0.1])
    r = tfc.trimmed(z, v, a, derivatives=True)
    steps = (1.0, 0.01, 1e-6)
    for j, h in enumerate(steps):
        up, dn = [z.copy(), v.copy(), a.copy()], [z.copy(), v.copy(), a.copy()]
        up[j] += h
        dn[j] -= h
        for name in ("lift", "drag", "elevon"):
            fd = (tfc.trimmed(*up)[name] - tfc.trimmed(*dn)[name]) / (2 * h)
            np.testing.assert_allclose(r.jac[name][j], fd, rtol=1e-5, atol=1e-9)


# relative lift error at (50,000 ft, 5,000 ft/s, α 0.05, δe 0.1) on the default config, measured:
# tfc 7.1e-5, tfc4 2.1e-3, lookup4 3.7e-3, lookup-mach 2.6e-4; each bound is about twice that
POINT_REL = {"tfc": 1.5e-4, "tfc4": 4e-3, "lookup4": 7.5e-3, "lookup-mach": 5e-4}
# largest |error| over 200 random in-domain conditions, relative to the largest |value| (lift, drag,
# moment), measured: tfc 2.2e-4, 5.2e-4, 6.6e-4; tfc4 2.0e-3, 1.9e-3, 3.2e-3; lookup4 2.0e-3, 4.0e-3,
# 1.9e-3; lookup-mach 4.6e-4, 2.4e-3, 1.0e-3; each bound is about twice that
SAMPLE_REL = {"tfc": (5e-4, 1e-3, 1.5e-3), "tfc4": (4e-3, 4e-3, 6.5e-3), "lookup4": (4e-3, 8e-3, 4e-3),
              "lookup-mach": (1e-3, 5e-3, 2e-3)}


@pytest.mark.parametrize("method", list(POINT_REL))
def test_surrogate_methods_agree_with_direct(cfg, default_artifacts, method):
    tfc = load_aero("tfc", cfg, default_artifacts)
    direct = DirectAero(tfc.vehicle, tfc.atmosphere)
    ref = direct.full(50000.0, 5000.0, 0.05, 0.1)["lift"]
    got = load_aero(method, cfg, default_artifacts).full(50000.0, 5000.0, 0.05, 0.1)["lift"]
    assert got == pytest.approx(ref, rel=POINT_REL[method])


@pytest.mark.parametrize("method", list(SAMPLE_REL))
def test_surrogate_methods_agree_with_direct_across_the_domain(cfg, default_artifacts, method):
    tfc = load_aero("tfc", cfg, default_artifacts)
    direct = DirectAero(tfc.vehicle, tfc.atmosphere)
    rng = np.random.default_rng(0)
    z, v = rng.uniform(20000, 90000, 200), rng.uniform(3500, 6800, 200)
    a, e = rng.uniform(-0.15, 0.18, 200), rng.uniform(-0.15, 0.15, 200)
    ref = direct.full(z, v, a, e)
    got = load_aero(method, cfg, default_artifacts).full(z, v, a, e)
    for name, bound in zip(("lift", "drag", "moment"), SAMPLE_REL[method], strict=True):
        err = np.max(np.abs(got[name] - ref[name])) / np.max(np.abs(ref[name]))
        assert err <= bound, (name, err)


def test_mesh_artifact_units_and_round_trip(default_artifacts, cfg):
    a = read_artifact(default_artifacts / "mesh.h5", stage="build-mesh")
    assert a.units["full/lift"] == "lbf/ft" and a.units["four/axes/altitude"] == "ft"
    axes, _ = meshes.unflatten(a, "full")
    assert [len(x) for x in axes] == [cfg.mesh.full_state] * 3
    xi = read_artifact(default_artifacts / "xi.h5", stage="fit-xi")
    s = TFCSurrogate.from_arrays(xi.group("full"))
    s2 = TFCSurrogate.from_arrays(s.to_arrays())
    assert np.array_equal(s.xi, s2.xi) and s.basis == (6, 6, 6)
