"""OCP 2's compiled node rows (zones and trimmed domain on the next state) against the array path."""

from __future__ import annotations

import numpy as np
import pytest

from hvtfc.kernels.atmosphere import atmosphere_params
from hvtfc.kernels.constraints import zone_domain_rows_k
from hvtfc.ocp.problem import next_state_constraint
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.thesis.path_constraints import (
    trimmed_domain_constraint,
    zone_constraint,
    zone_domain_next_state,
)
from hvtfc.thesis.problems import build_ocp
from hvtfc.thesis.zones import zones_from_config


@pytest.fixture(scope="module")
def ocp2(cfg, default_artifacts):
    return build_ocp(2, cfg, load_aero("tfc", cfg, default_artifacts, outside="extrapolate"))


def _pairs(cfg, ocp, zones):
    pb, dyn = ocp.problem, ocp.dynamics
    zc, zc_jac = zone_constraint(cfg, dyn.n, zones)
    dc, dc_jac = trimmed_domain_constraint(cfg, dyn, False)  # the freestream of the array path
    ref = next_state_constraint([(zc, zc_jac), (dc, dc_jac)], pb.dynamics, dynamics_jac=pb.dynamics_jac)
    return zone_domain_next_state(cfg, dyn, zones, pb.dynamics, pb.dynamics_jac), ref


def _states(ocp, rng, rows):
    """Random stage states and controls around the start, spread over altitude, speed and α."""
    X = np.tile(ocp.problem.x0, (rows, 1))
    X[:, 1] += rng.uniform(-15_000.0, 15_000.0, rows)
    X[:, 3] = rng.uniform(-0.05, 0.2, rows)
    X[:, 4] *= rng.uniform(0.6, 1.2, rows)
    return X, rng.uniform(-0.02, 0.02, (rows, 1))


def test_rows_equal_the_array_path(cfg, ocp2):
    """The values to the bit (the same arithmetic, Mach from the same freestream); the chained
    Jacobians to rounding: the array path's matrix products add the rows' zero partials (measured
    over 20 seeds: worst 2.4e-16 relative to each row's largest entry; bound 2e-15)."""
    rng = np.random.default_rng(7)
    K = ocp2.problem.N - 1
    zones = rng.random((2, K + 1)) < 0.5  # each zone switched on at random nodes
    (g, g_jac), (rg, rg_jac) = _pairs(cfg, ocp2, zones)
    X, U = _states(ocp2, rng, K)
    k = rng.permutation(K)  # any nodes, in any order
    c, dz, dv = np.empty((K, 6)), np.empty(K), np.empty(K)  # the batch itself finishes here ...
    assert zone_domain_rows_k(_prm(cfg), atmosphere_params(ocp2.dynamics.aero.atmosphere),
                              ocp2.problem.dynamics(X, U, k), zones, k + 1, c, dz, dv)
    np.testing.assert_array_equal(g(X, U, k), rg(X, U, k))  # ... so these are its numbers
    assert np.any(g(X, U, k)[:, :2] == -1.0) and np.any(g(X, U, k)[:, :2] != -1.0)  # both kinds of zone rows
    for got, want in zip(g_jac(X, U, k), rg_jac(X, U, k)):
        scale = np.maximum(np.max(np.abs(want), axis=2, keepdims=True), 1e-300)
        assert np.max(np.abs(got - want) / scale) <= 2e-15


@pytest.mark.parametrize("bad", [-5.0e4, 4.0e5, np.nan])
def test_a_state_the_batch_cannot_finish_gets_the_array_paths_answer(cfg, ocp2, bad):
    """A next state below or above the atmosphere, or not finite (an identity step hands the rows
    the states as given): the compiled batch stops and the array pair answers, returning or
    raising exactly what it does on its own."""
    dyn, K = ocp2.dynamics, 4
    zones = np.ones((2, ocp2.problem.N), dtype=bool)

    def f(X, U, k):
        return X.copy()

    def f_jac(X, U, k):
        return np.tile(np.eye(dyn.n), (X.shape[0], 1, 1)), np.ones((X.shape[0], dyn.n, 1))

    g, g_jac = zone_domain_next_state(cfg, dyn, zones, f, f_jac)
    zc, zc_jac = zone_constraint(cfg, dyn.n, zones)
    dc, dc_jac = trimmed_domain_constraint(cfg, dyn, False)
    rg, rg_jac = next_state_constraint([(zc, zc_jac), (dc, dc_jac)], f, dynamics_jac=f_jac)
    X, U = _states(ocp2, np.random.default_rng(8), K)
    X[2, 1] = bad

    def outcome(fn):
        try:
            out = fn(X, U, np.arange(K))
        except Exception as exc:  # noqa: BLE001 - the comparison is of whatever comes out
            return "raised", type(exc), str(exc)
        return "returned", *(np.atleast_1d(a).tolist() for a in (out if isinstance(out, tuple) else (out,)))

    for mine, ref in ((g, rg), (g_jac, rg_jac)):
        got, want = outcome(mine), outcome(ref)
        np.testing.assert_equal(got, want)
    if np.isfinite(bad):  # outside the atmosphere: the array path's DomainError, from both
        assert outcome(g)[0] == "raised"
    # and the compiled batch itself stops at that state (so the answer above is the fallback's)
    c, dz, dv = np.empty((K, 6)), np.empty(K), np.empty(K)
    assert not zone_domain_rows_k(_prm(cfg), atmosphere_params(dyn.aero.atmosphere), X, zones,
                                  np.arange(K) + 1, c, dz, dv)


def _prm(cfg):
    """The config's constants in the layout :func:`zone_domain_next_state` packs."""
    (a_lo, a_hi), (m_lo, m_hi) = cfg.domains.trimmed_alpha, cfg.domains.mach
    zones = [v for zone in zones_from_config(cfg) for v in (zone.z, float(zone.side == "floor"))]
    return np.array([1e4, -1.0, a_lo, a_hi, 0.1, m_lo, m_hi, 1.0, 2, *zones])


def test_node_sets_of_the_wrong_size_raise_as_on_the_array_path(cfg, ocp2):
    """A zone mask shorter than the horizon: the compiled pair never indexes past it (compiled code
    does not check); the array pair answers and raises numpy's IndexError, as it always did."""
    K = ocp2.problem.N - 1
    zones = np.ones((2, K - 5), dtype=bool)
    (g, g_jac), (rg, rg_jac) = _pairs(cfg, ocp2, zones)
    X, U = _states(ocp2, np.random.default_rng(9), K)
    for fn in (g, g_jac, rg, rg_jac):
        with pytest.raises(IndexError, match="out of bounds"):
            fn(X, U, np.arange(K))
