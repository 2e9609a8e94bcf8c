"""Every single-point kernel against its array path (the one paired test of hvtfc.kernels).

Each kernel must give the array path's numbers at random points across its
domain and at its edges, and fall back (KernelFallback) wherever the array
path raises, so that the caller's redo through the array path gives the
same error. Tolerances: 1e-12 relative; quantities that are differences of
much larger terms (pitching moments) get an absolute floor of 1e-12 of the
terms' scale, stated where used.
"""

import dataclasses
import math
import re

import numpy as np
import pytest

from hvtfc.aero import DirectAero
from hvtfc.errors import DomainError, InputError
from hvtfc.kernels import KernelFallback
from hvtfc.kernels import atmosphere as katm
from hvtfc.kernels import gasdynamics as kgd
from hvtfc.kernels import panel as kpanel
from hvtfc.kernels import tfc as ktfc
from hvtfc.physics import gasdynamics as gd
from hvtfc.physics.panel import panel_method
from hvtfc.physics.trim import trim
from hvtfc.surrogates.tfc import DOMAIN_SLACK, TFCSurrogate

RTOL = 1e-12
rng = np.random.default_rng(20261215)


def _close(got, want, rtol=RTOL, atol=0.0):
    np.testing.assert_allclose(np.asarray(got, float), np.asarray(want, float), rtol=rtol, atol=atol)


# ------------------------------------------------------------------ atmosphere
#: random altitudes across 0-86 km, the layer boundaries (geopotential 11, 20, 32, 47, 51, 71 km
#: converted to geometric ft) and both ends
_R = 20_855_531.0  # the 1976 standard's Earth radius [ft]: docs/model.md §3
_BOUNDS_FT = [h * 1000 / 0.3048 * _R / (_R - h * 1000 / 0.3048) for h in (11, 20, 32, 47, 51, 71)]
ALTITUDES = np.concatenate([[0.0, 282_152.0], _BOUNDS_FT, rng.uniform(0.0, 282_152.0, 200)])


def test_atmosphere_ratios_and_slopes(atmosphere):
    delta, phi = atmosphere.ratios(ALTITUDES)
    ddz, dphidz = atmosphere.dratios_dz(ALTITUDES)
    for i, z in enumerate(ALTITUDES):
        d1, p1 = katm.ratios_one(float(z), atmosphere.earth_radius_ft)
        _close([d1, p1], [delta[i], phi[i]])
        _close(katm.dratios_one(float(z), d1, p1, atmosphere.earth_radius_ft), [ddz[i], dphidz[i]])


def test_freestream_one(atmosphere):
    v = rng.uniform(500.0, 9000.0, ALTITUDES.size)
    fs = atmosphere.freestream(ALTITUDES, v)
    for i in range(ALTITUDES.size):
        delta, phi, a, mach = katm.freestream_one(atmosphere, float(ALTITUDES[i]), float(v[i]))
        _close([delta, phi, a, mach], [fs.delta[i], fs.phi[i], fs.speed_of_sound[i], fs.mach[i]])


@pytest.mark.parametrize("z, v", [(-1.0, 5000.0), (300_000.0, 5000.0), (math.nan, 5000.0),
                                  (60_000.0, math.inf)])
def test_freestream_one_falls_back_where_the_array_path_raises(atmosphere, z, v):
    with pytest.raises(KernelFallback):
        katm.freestream_one(atmosphere, z, v)
    with pytest.raises((DomainError, InputError)):
        atmosphere.freestream(z, v)


def test_mach_batch_matches_freestream(atmosphere):
    v = rng.uniform(500.0, 9000.0, ALTITUDES.size)
    fs = atmosphere.freestream(ALTITUDES, v, derivatives=True)
    got = katm.mach_and_partials(atmosphere, ALTITUDES, v)
    for g, w in zip(got, (fs.mach, fs.dmach_dz, fs.dmach_dv), strict=True):
        _close(g, w)


@pytest.mark.parametrize("z, v", [(-1.0, 5000.0), (300_000.0, 5000.0), (math.nan, 5000.0)])
def test_mach_batch_raises_what_freestream_raises(atmosphere, z, v):
    zs, vs = np.array([60_000.0, z]), np.array([5000.0, v])
    ok, *_ = katm.mach_batch_k(katm.atmosphere_params(atmosphere), zs, vs)
    assert not ok
    with pytest.raises((DomainError, InputError)) as array_error:
        atmosphere.freestream(zs, vs, derivatives=True)
    with pytest.raises(type(array_error.value), match=re.escape(str(array_error.value))):
        katm.mach_and_partials(atmosphere, zs, vs)


# --------------------------------------------------------------- gas dynamics
def _turn_cases():
    mach = rng.uniform(1.05, 20.0, 300)
    tmax = gd.theta_max(mach)
    theta = np.where(rng.random(300) < 0.5, rng.uniform(0.0, 0.999, 300) * tmax, -rng.uniform(0.0, 0.6, 300))
    # the edges: no turn, tiny turns either way, nearly detached, expansion to vacuum, a vacuum stream
    extra_m = [3.0, 3.0, 3.0, 5.0, 5.0, 20.0, math.inf]
    extra_t = [0.0, 2e-13, -2e-13, float(gd.theta_max(5.0)) * (1 - 1e-9), -2.0, -1.0, 0.1]
    return np.concatenate([mach, extra_m]), np.concatenate([theta, extra_t])


def test_turn_one_matches_turn():
    mach, theta = _turn_cases()
    p, t = rng.uniform(10.0, 3000.0, mach.size), rng.uniform(300.0, 600.0, mach.size)
    m2, p2, t2 = gd.turn(mach, p, t, theta)
    near_detached = theta > 0.9999 * gd.theta_max(np.where(np.isinf(mach), 2.0, mach))
    for i in range(mach.size):
        got = kgd.turn_one(float(mach[i]), float(p[i]), float(t[i]), float(theta[i]), 1.4)
        # within 1e-4 of θ_max the weak and strong roots of the cubic nearly merge and both
        # routes lose digits: measured 3.3e-12 there, so 1e-11; 1e-12 everywhere else
        _close(got, [m2[i], p2[i], t2[i]], rtol=1e-11 if near_detached[i] else RTOL)


@pytest.mark.parametrize("m, theta", [
    (5.0, 1.2),                    # detached
    (5.0, math.pi / 2),            # exactly π/2, where an earlier float path returned M2 = -0.617
    (5.0, 2.0),                    # past π/2
    (0.8, 0.05),                   # subsonic
    (math.nan, 0.05),
    (5.0, math.nan),
])
def test_turn_one_falls_back_where_turn_raises(m, theta):
    with pytest.raises(KernelFallback):
        kgd.turn_one(m, 100.0, 400.0, theta, 1.4)
    with pytest.raises((DomainError, InputError)):
        gd.turn(np.array([m]), 100.0, 400.0, np.array([theta]))


def test_pressure_and_slope_one():
    mach = rng.uniform(1.5, 12.0, 200)
    theta = rng.uniform(-0.4, 0.4, 200) * np.minimum(1.0, gd.theta_max(mach) / 0.4 * 0.99)
    p2, slope = gd.pressure_and_slope(mach, 1000.0, theta)
    for i in range(mach.size):
        _close(kgd.pressure_and_slope_one(float(mach[i]), 1000.0, float(theta[i]), 1.4), [p2[i], slope[i]])


# ---------------------------------------------------------------------- panel
def _conditions(n=150):
    return rng.uniform(2.5, 12.0, n), rng.uniform(-0.21, 0.21, n), rng.uniform(-0.21, 0.21, n)


def test_panel_one_matches_panel_method(vehicle):
    geom = kpanel.geometry(vehicle)
    mach, alpha, elevon = _conditions()
    r = panel_method(vehicle, mach, alpha, elevon, 1000.0, 450.0)
    for i in range(mach.size):
        lift, drag, moment, t_max = kpanel.panel_one(geom, float(mach[i]), float(alpha[i]), float(elevon[i]),
                                                     1000.0, 450.0, 1.4)
        _close([lift, drag, t_max], [r.lift[i], r.drag[i], r.t_max[i]])
        # the moment is a difference of panel moments of order |lift| x 100 ft
        _close(moment, r.moment[i], atol=1e-12 * 100.0 * abs(r.lift[i]))


def test_trim_one_matches_trim(vehicle):
    geom = kpanel.geometry(vehicle)
    mach, alpha = rng.uniform(3.0, 9.0, 150), rng.uniform(-0.08, 0.2, 150)
    t = trim(vehicle, mach, alpha, 1000.0, 450.0)
    done = 0
    for i in range(mach.size):
        try:
            elevon, lift, drag, t_max = kpanel.trim_one(geom, float(mach[i]), float(alpha[i]), 1000.0, 450.0, 1.4)
        except KernelFallback:
            continue  # near a limit or untrimmable: the array path decides (checked below)
        done += 1
        assert t.trimmable[i]
        _close([elevon, lift, drag, t_max], [t.elevon[i], t.lift[i], t.drag[i], t.t_max[i]])
    assert done > 100


def test_trim_one_falls_back_when_untrimmable(vehicle):
    geom = kpanel.geometry(vehicle)
    t = trim(vehicle, 3.0, -0.2, 1000.0, 450.0)  # far below the trimmed domain's alpha
    assert not t.trimmable
    with pytest.raises(KernelFallback):
        kpanel.trim_one(geom, 3.0, -0.2, 1000.0, 450.0, 1.4)


# ------------------------------------------------------------------------ TFC
@pytest.fixture(scope="module")
def surrogate():
    return TFCSurrogate.fit_function(
        lambda x, y, w: np.stack([np.sin(x) * y + w * w, np.exp(0.3 * x) - y * w]),
        domains=[(3.0, 7.0), (-0.2, 0.2), (-0.2, 0.2)], basis=(7, 5, 4), n_points=12)


@pytest.mark.parametrize("strict", [True, False])
def test_tfc_values_one(surrogate, strict):
    pts = np.column_stack([rng.uniform(3.0, 7.0, 100), rng.uniform(-0.2, 0.2, 100), rng.uniform(-0.2, 0.2, 100)])
    pts = np.vstack([pts, [[3.0, -0.2, -0.2], [7.0, 0.2, 0.2]]])
    want = surrogate.evaluate(*pts.T, outside="raise")
    axes = ktfc.point_axes(surrogate.domains, surrogate.basis, DOMAIN_SLACK)
    xi_t = surrogate.xi.reshape(surrogate.n_outputs, -1).T
    for i, p in enumerate(pts):
        _close(ktfc.values_one(axes, xi_t, p.tolist(), strict), want[:, i])


def test_tfc_values_one_falls_back_outside_or_not_finite(surrogate):
    axes = ktfc.point_axes(surrogate.domains, surrogate.basis, DOMAIN_SLACK)
    xi_t = surrogate.xi.reshape(surrogate.n_outputs, -1).T
    for p in ([8.0, 0.0, 0.0], [math.nan, 0.0, 0.0], [5.0, 0.0]):
        with pytest.raises(KernelFallback):
            ktfc.values_one(axes, xi_t, p, True)
    with pytest.raises(KernelFallback):
        ktfc.values_one(axes, xi_t, [math.inf, 0.0, 0.0], False)
    # extrapolation is the same polynomial
    _close(ktfc.values_one(axes, xi_t, [7.5, 0.25, 0.0], False),
           surrogate.evaluate(7.5, 0.25, 0.0, outside="extrapolate"))


# ------------------------------------------------- the aero models' point paths
def _flight_points(n=60):
    return rng.uniform(20_000.0, 90_000.0, n), rng.uniform(3500.0, 6500.0, n), rng.uniform(-0.05, 0.2, n)


def test_direct_point_paths_match_the_array_path(vehicle, atmosphere):
    aero = DirectAero(vehicle, atmosphere)
    z, v, a = _flight_points()
    e = rng.uniform(-0.2, 0.2, z.size)
    full = aero.full(z, v, a, e)
    trimmed = aero.trimmed(z, v, a[:] * 0.0 + 0.05)
    for i in range(z.size):
        got = aero.point_full(float(z[i]), float(v[i]), float(a[i]), float(e[i]))
        _close([got[0], got[1], got[3], got[4]], [full["lift"][i], full["drag"][i], full["t_max"][i], full.mach[i]])
        _close(got[2], full["moment"][i], atol=1e-12 * 100.0 * abs(full["lift"][i]))
        got = aero.point_trimmed(float(z[i]), float(v[i]), 0.05)
        _close(got, [trimmed[k][i] for k in ("lift", "drag", "elevon", "t_max")] + [trimmed.mach[i]],
               rtol=1e-11)  # δe_trim solves to 1e-13 rad by either route


@pytest.mark.parametrize("elevon", [math.pi / 2, 1.2, math.nan])
def test_direct_point_full_raises_what_the_array_path_raises(vehicle, atmosphere, elevon):
    aero = DirectAero(vehicle, atmosphere)
    with pytest.raises((DomainError, InputError)) as array_error:
        aero.full(np.array([0.0, 0.0]), np.array([5.0 * 1116.45, 5.0 * 1116.45]), 0.0, np.array([elevon, 0.0]))
    with pytest.raises(type(array_error.value)):
        aero.point_full(0.0, 5.0 * 1116.45, 0.0, elevon)


# ------------------------------------------- compiled TFC derivatives (any d, any basis)
@pytest.mark.parametrize("basis, doms", [
    ((7,), [(3.0, 7.0)]),
    ((6, 6), [(3.0, 7.0), (-0.2, 0.2)]),
    ((6, 6, 6), [(3.0, 7.0), (-0.2, 0.2), (-0.2, 0.2)]),
    ((1, 5, 3), [(3.0, 7.0), (-0.2, 0.2), (-0.2, 0.2)]),
    ((5, 3, 4, 2), [(2e4, 9e4), (3e3, 7e3), (-0.2, 0.2), (-0.2, 0.2)]),
])
def test_tfc_derivatives_match_evaluate(basis, doms):
    """Value, gradient and Hessian of one point against the array path's derivatives=2.

    The contraction order differs from the Khatri-Rao product, so agreement is
    1e-12 of each output's largest |value| (gradient: of its largest entry),
    measured at ≤ 1e-15 of it (not relative to a near-zero entry)."""
    d = len(basis)
    rng_l = np.random.default_rng(d * 100 + sum(basis))
    xi = rng_l.standard_normal((2,) + basis)
    s = TFCSurrogate(domains=doms, basis=basis, xi=xi)
    axes = ktfc.point_axes(s.domains, s.basis, DOMAIN_SLACK)
    lo, hi = s.domains[:, 0], s.domains[:, 1]
    pts = np.vstack([rng_l.uniform(lo, hi, (40, d)), lo, hi])  # random, and both corners
    for p in pts:
        got = ktfc.derivatives_one(axes, s._xi_t, p, True, 2)
        want = s.evaluate(*[np.array([q]) for q in p], derivatives=2)
        for g, w in zip(got, want):
            w = w[..., 0]
            scale = np.abs(w).reshape(w.shape[0], -1).max(axis=1)
            np.testing.assert_allclose(g, w, rtol=RTOL, atol=RTOL * scale.max())
        for order in (0, 1):  # lower orders give the same leading arrays
            low = ktfc.derivatives_one(axes, s._xi_t, p, True, order)
            np.testing.assert_array_equal(low[0], got[0])
            if order == 1:
                np.testing.assert_array_equal(low[1], got[1])
    for order in (0, 1, 2):  # the one-array entry computes the same numbers, to the bit
        pack = ktfc.point_pack(axes, s._xi_t, True, order)
        x, val, grad, hess = ktfc.pack_views(pack)
        for p in pts[:5]:
            x[:] = p
            assert ktfc.point_into_k(pack)
            want = ktfc.derivatives_one(axes, s._xi_t, p, True, order)
            for g, w in zip((val, grad, hess)[:order + 1], want, strict=False):
                np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize("basis, n_out", [((6, 6), 2), ((10, 10), 3), ((1, 5), 1), ((5, 1), 2), ((3, 8), 6)])
def test_two_input_fits_equal_the_general_contraction_to_the_bit(basis, n_out):
    """The two-input path of fit_eval (the trimmed and temperature fits) sums what the general
    contraction sums, in the same order: values, gradient and Hessian equal to the bit."""
    rng_l = np.random.default_rng(sum(basis) * 10 + n_out)
    doms = np.array([(3.0, 7.0), (-0.1, 0.21)])
    axes = ktfc.point_axes(doms, basis, DOMAIN_SLACK)
    xi_t = rng_l.standard_normal((basis[0] * basis[1], n_out))
    size = 2 + ktfc.fit_work_size(axes[:, 4], n_out)
    filled = {0: n_out, 1: n_out * 3, 2: n_out * 7}  # values, + gradient (n_out, 2), + Hessian (n_out, 2, 2)
    for p in np.vstack([rng_l.uniform(doms[:, 0], doms[:, 1], (30, 2)), doms[:, 0], doms[:, 1]]):
        for order in (0, 1, 2):
            outs = []
            for kernel in (ktfc.fit_eval, ktfc.fit_eval_generic):
                W = np.zeros(size)
                W[:2] = p
                assert kernel(axes.reshape(-1), 0, xi_t.reshape(-1), 0, 2, n_out, True, order, W, 0)
                outs.append(W[2:2 + filled[order]].copy())
            np.testing.assert_array_equal(outs[0], outs[1])
            assert np.all(np.isfinite(outs[0]))


def test_tfc_derivatives_fall_back_where_the_array_path_raises(surrogate):
    axes = ktfc.point_axes(surrogate.domains, surrogate.basis, DOMAIN_SLACK)
    for p, strict in (([8.0, 0.0, 0.0], True), ([math.nan, 0.0, 0.0], False), ([5.0, math.inf, 0.0], False),
                      ([5.0, 0.0], True)):
        with pytest.raises(KernelFallback):
            ktfc.derivatives_one(axes, surrogate._xi_t, p, strict, 1)
    with pytest.raises((DomainError, InputError)):
        surrogate.evaluate(8.0, 0.0, 0.0, derivatives=1)
    pack = surrogate.point_pack(1)  # the fit's own strictness: it raises outside
    x, val, _, _ = ktfc.pack_views(pack)
    for p in ([8.0, 0.0, 0.0], [math.nan, 0.0, 0.0]):
        x[:] = p
        assert not ktfc.point_into_k(pack) and np.isnan(val).all()


# ------------------------------------------------------- compiled lookup interpolation
@pytest.fixture(scope="module")
def table():
    from hvtfc.surrogates.lookup import LookupTable

    return LookupTable.from_function(
        lambda m, a, e: np.stack([np.sin(m) * a + e * e, np.exp(0.3 * m) - a * e]),
        domains=[(3.0, 7.0), (-0.2, 0.2), (-0.2, 0.2)], nodes=(9, 7, 5))


def test_lookup_point_matches_evaluate(table):
    lo, hi = table.domains[:, 0], table.domains[:, 1]
    nodes = np.stack(np.meshgrid(*table.axes, indexing="ij"), -1).reshape(-1, 3)[::7]
    pts = np.vstack([rng.uniform(lo, hi, (200, 3)), lo, hi, nodes])
    want = table.evaluate(*pts.T)
    for i, p in enumerate(pts):
        _close(table.evaluate_point(*p.tolist()), want[:, i])
    for p in nodes:  # a node comes back exactly
        np.testing.assert_array_equal(table.evaluate_point(*p.tolist()), table.evaluate(*p)[:, ...])


def test_lookup_point_falls_back_like_the_array_path(table):
    from dataclasses import replace

    with pytest.raises(DomainError):
        table.evaluate_point(8.0, 0.0, 0.0)
    with pytest.raises(InputError):
        table.evaluate_point(math.nan, 0.0, 0.0)
    with pytest.raises(InputError):
        table.evaluate_point(5.0, 0.0)
    assert np.isnan(replace(table, outside="nan").evaluate_point(8.0, 0.0, 0.0)).all()
    ext = replace(table, outside="extrapolate")
    _close(ext.evaluate_point(7.5, 0.25, -0.3), ext.evaluate(7.5, 0.25, -0.3))


# ------------------------------------- compiled Mach-TFC model: values, Jacobians, RK4
@pytest.fixture(scope="module")
def tfc_aero(vehicle, atmosphere, cfg):
    from hvtfc.aero import MachTFCAero

    doms3 = [(3.0, 7.0), (-0.2, 0.2), (-0.2, 0.2)]
    full = TFCSurrogate.fit_function(
        lambda m, a, e: np.stack([3e4 * a * m + 500 * e, 2e3 + 3e4 * a * a + 1e3 * e * e, -1e4 * a + 2e5 * e * m]),
        domains=doms3, basis=(6, 6, 6), n_points=10, output_names=("lift", "drag", "moment"))
    temp = TFCSurrogate.fit_function(
        lambda m, a: np.stack([1 + 0.1 * m * m * (0.1 - a), 1 + 0.1 * m * m * (0.1 + a), 1 + 0.12 * m * m]),
        domains=doms3[:2], basis=(6, 6), n_points=10, output_names=("t_ratio_upper", "t_ratio_lower", "t_ratio"))
    trimmed = TFCSurrogate.fit_function(
        lambda m, a: np.stack([3e4 * a * m, 2e3 + 3e4 * a * a, 0.05 * a * m, 1 + 0.1 * m * m * (0.1 - a),
                               1 + 0.1 * m * m * (0.1 + a), 1 + 0.12 * m * m]),
        domains=doms3[:2], basis=(8, 8), n_points=12,
        output_names=("lift", "drag", "trimmed_elevon", "t_ratio_upper", "t_ratio_lower", "t_ratio"))
    return MachTFCAero(vehicle, atmosphere, full, temp, trimmed, cfg.constants.t_sl)


def _tfc_points(n=40):
    return (rng.uniform(40_000.0, 80_000.0, n), rng.uniform(4000.0, 6500.0, n), rng.uniform(-0.15, 0.15, n),
            rng.uniform(-0.15, 0.15, n))


def test_tfc_model_kernels_match_the_array_path(tfc_aero):
    from hvtfc.kernels.tfc_aero import full_jac_k, trimmed_jac_k

    z, v, a, e = _tfc_points()
    full, trimmed = tfc_aero.full(z, v, a, e, derivatives=True), tfc_aero.trimmed(z, v, a, derivatives=True)
    pack = tfc_aero.kernel_pack()
    for i in range(z.size):
        _close(tfc_aero.point_full(z[i], v[i], a[i], e[i]),
               [full[k][i] for k in ("lift", "drag", "moment", "t_max")] + [full.mach[i]])
        _close(tfc_aero.point_trimmed(z[i], v[i], a[i]),
               [trimmed[k][i] for k in ("lift", "drag", "elevon", "t_max")] + [trimmed.mach[i]])
        ok, vals, jac, _ = full_jac_k(pack, z[i], v[i], a[i], e[i])
        assert ok
        _close(vals, [full[k][i] for k in ("lift", "drag", "moment", "t_max")])
        want = np.stack([full.jac[k][:, i] for k in ("lift", "drag", "moment", "t_max")])
        _close_rows(jac, want)
        ok, vals, jac, _ = trimmed_jac_k(pack, z[i], v[i], a[i])
        assert ok
        _close(vals, [trimmed[k][i] for k in ("lift", "drag", "elevon", "t_max")])
        want = np.stack([trimmed.jac[k][:, i] for k in ("lift", "drag", "elevon", "t_max")])
        _close_rows(jac, want)


def test_a_scaled_models_packs_are_those_built_from_its_scaled_fits(tfc_aero):
    """The packs a scaled model derives from its parent's (re-plans scale the model every time) are
    the packs built from the scaled fits, to the bit; its T_max pack gives the same T_max."""
    from hvtfc.aero import MachTFCAero
    from hvtfc.ocp.compiled import trimmed_t_max

    for build in (tfc_aero.kernel_pack, tfc_aero.forces_pack, tfc_aero.temperature_pack):
        build()
    derived = tfc_aero.scaled(lift=1.07, drag=0.93)
    fresh = MachTFCAero(derived.vehicle, derived.atmosphere, derived.full_tfc, derived.temperature_tfc,
                        derived.trimmed_tfc, derived.t_sl, derived.smooth_temperature)
    for name in ("kernel_pack", "forces_pack"):
        assert not np.array_equal(getattr(derived, name)(), getattr(tfc_aero, name)())
        np.testing.assert_array_equal(getattr(derived, name)(), getattr(fresh, name)())
    z, v, a, _ = _tfc_points(10)
    for got, want in zip(trimmed_t_max(derived, z, v, a), trimmed_t_max(fresh, z, v, a), strict=True):
        np.testing.assert_array_equal(got, want)
    scaled_xi = np.array(tfc_aero.trimmed_tfc.xi)
    il, idr = (tfc_aero.trimmed_tfc.output_names.index(k) for k in ("lift", "drag"))
    scaled_xi[il] *= 1.07
    scaled_xi[idr] *= 0.93
    np.testing.assert_array_equal(derived.trimmed_tfc.xi, scaled_xi)


def test_a_scaled_tfc_model_scales_lift_and_drag_only(tfc_aero):
    """ξ is linear: scaling the lift and drag weights scales those outputs and their partials
    exactly, on the array path and in the kernels; moment, δe_trim and T_max stay."""
    z, v, a, e = _tfc_points(10)
    scaled = tfc_aero.scaled(lift=1.1, drag=0.9)
    factor = {"lift": 1.1, "drag": 0.9}
    for kind, args in (("full", (z, v, a, e)), ("trimmed", (z, v, a))):
        base = getattr(tfc_aero, kind)(*args, derivatives=True)
        got = getattr(scaled, kind)(*args, derivatives=True)
        for key in base.jac:
            _close(got[key], factor.get(key, 1.0) * np.asarray(base[key]))
            _close_rows(got.jac[key], factor.get(key, 1.0) * np.asarray(base.jac[key]))
    for i in range(z.size):
        want = np.array(tfc_aero.point_trimmed(z[i], v[i], a[i])) * [1.1, 0.9, 1.0, 1.0, 1.0]
        _close(scaled.point_trimmed(z[i], v[i], a[i]), want)
        want = np.array(tfc_aero.point_full(z[i], v[i], a[i], e[i])) * [1.1, 0.9, 1.0, 1.0, 1.0]
        _close(scaled.point_full(z[i], v[i], a[i], e[i]), want)
    assert tfc_aero.scaled() is tfc_aero
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(InputError, match="drag factor must be positive and finite"):
            tfc_aero.scaled(drag=bad)


def _close_rows(got, want):
    """Each row (one output's partials) to 1e-12 relative, floor 1e-12 of the row's largest entry."""
    for g, w in zip(got, want):
        _close(g, w, atol=RTOL * float(np.abs(w).max()))


@pytest.mark.parametrize("z, v, a", [(-10.0, 5000.0, 0.0), (60_000.0, 1000.0, 0.0), (60_000.0, math.nan, 0.0),
                                     (60_000.0, 5000.0, math.inf), (60_000.0, 5000.0, 0.5)])
def test_tfc_model_kernels_raise_what_the_array_path_raises(tfc_aero, z, v, a):
    with pytest.raises((DomainError, InputError)) as array_error:
        tfc_aero.trimmed(np.array([z]), np.array([v]), np.array([a]))
    with pytest.raises(type(array_error.value), match=re.escape(str(array_error.value)[:40])):
        tfc_aero.point_trimmed(z, v, a)
    with pytest.raises(type(array_error.value)):
        tfc_aero.point_full(z, v, a, 0.0)


@pytest.mark.parametrize("model", ["zero-moment", "full-state"])
def test_tfc_rk4_step_with_jacobians_matches_rk4_step(tfc_aero, cfg, model):
    from hvtfc.dynamics import dynamics_from_config
    from hvtfc.kernels.dynamics import tfc_rk4_k

    dyn = dynamics_from_config(cfg, model, tfc_aero)
    full = model == "full-state"
    for _ in range(10):
        z, v, a, e = (float(q[0]) for q in _tfc_points(1))
        x = np.array([0.0, z, a + 0.01, a, v] + ([0.01] if full else []))
        u = e if full else 0.01
        ok, xn, fx, fu = tfc_rk4_k(tfc_aero.kernel_pack(), full, dyn.mass, dyn.iyy if full else 0.0, dyn.g,
                                   x, u, 0.05)
        want = dyn.rk4_step(x, u, 0.05, jacobian=True)
        assert ok
        _close(xn, want[0])
        _close(fx, want[1], atol=RTOL * np.abs(want[1]).max())
        _close(fu, want[2], atol=RTOL * np.abs(want[2]).max())


@pytest.mark.parametrize("model", ["zero-moment", "full-state"])
def test_compiled_trajectory_equals_the_float_kernel_loop(tfc_aero, cfg, model, monkeypatch):
    """The whole-loop compiled run gives the float-kernel loop's numbers bit for bit, and the
    same stop (a run that leaves the fit's Mach range; one at v = 0 without limits)."""
    import hvtfc.simulate.fixed_step as fs
    from hvtfc.dynamics import dynamics_from_config
    from hvtfc.simulate import integrate_rk4, time_grid
    from hvtfc.thesis.scenarios import elevon_profile, q_profile, start_state

    dyn = dynamics_from_config(cfg, model, tfc_aero)
    ctrl = q_profile(cfg) if model == "zero-moment" else elevon_profile(cfg)
    grid = time_grid(40.0, 0.5) if model == "zero-moment" else time_grid(2.0, 0.05)
    x0 = start_state(cfg, model)
    slow = x0.copy()
    slow[4] = 3100.0 if model == "zero-moment" else 3000.0
    runs = [integrate_rk4(dyn, s, ctrl, grid) for s in (x0, slow)]
    monkeypatch.setattr(fs, "_rk4_compiled", lambda *args: None)
    for run, s in zip(runs, (x0, slow)):
        ref = integrate_rk4(dyn, s, ctrl, grid)
        assert run.status == ref.status and run.message == ref.message
        for key in ("states", "controls", "elevon", "t_max", "mach"):
            np.testing.assert_array_equal(getattr(run, key), getattr(ref, key))


# ------------------------------------------------------------- the compiled DPIP sweep
@pytest.mark.parametrize("n, m, p, full", [(5, 1, 6, False), (4, 2, 3, True), (6, 1, 0, True), (5, 1, 0, False)])
def test_compiled_backward_pass_matches_the_numpy_pass(n, m, p, full):
    """The one compiled sweep (stage terms with the inequalities folded in, gains, dual and slack
    gains) against the numpy pass (vectorised stage terms, then a node loop with numpy's Cholesky
    and solve): the same numbers up to summation order (measured: 6e-14 relative at worst)."""
    from hvtfc.ocp.dpip.backward import CholeskyFailure, Quad, backward, backward_numpy
    from hvtfc.ocp.dpip.evaluation import Derivatives

    r = np.random.default_rng(n * 100 + m * 10 + p)
    K, nz = 30, n + m
    a = r.standard_normal((K, nz, nz))
    qzz = np.einsum("kij,klj->kil", a, a) + 0.1 * np.eye(nz)
    fx, fu = np.eye(n) + 0.05 * r.standard_normal((K, n, n)), r.standard_normal((K, n, m))
    second = [1e-3 * r.standard_normal(sh) for sh in ((K, n, n, n), (K, n, n, m), (K, n, m, m))] if full else [None] * 3
    cx, cu = r.standard_normal((K, p, n)), r.standard_normal((K, p, m))
    s, y = r.uniform(0.1, 2.0, (K, p)), r.uniform(0.1, 2.0, (K, p))
    c = -y + 0.01 * r.standard_normal((K, p))  # the infeasible variant: c + y small, not zero
    d = Derivatives(fx, fu, *second, np.zeros((K, n)), np.zeros((K, m)), qzz[:, :n, :n],
                    qzz[:, :n, n:], qzz[:, n:, n:], cx, cu, None, None, None, np.zeros((K, 0)), np.zeros((K, 0, n)),
                    np.zeros((K, 0, m)), np.zeros(n), np.eye(n), np.zeros(0), np.zeros((0, n)))
    Q = Quad(r.standard_normal((K, n)), r.standard_normal((K, m)), qzz[:, :n, :n], qzz[:, :n, n:], qzz[:, n:, n:],
             r.standard_normal(n), np.eye(n))
    got, want = backward(d, Q, s, y, c, 0.05, 1e-6, full), backward_numpy(d, Q, s, y, c, 0.05, 1e-6, full)
    for name in ("ku", "Ku", "ks", "Ks", "ky", "Ky"):
        g, w = getattr(got, name), getattr(want, name)
        assert g.shape == w.shape
        np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-13 * max(1.0, np.abs(w).max(initial=0.0)))
    assert got.dV == pytest.approx(want.dV, rel=1e-12)
    bad = Quad(Q.qx, Q.qu, -Q.qxx, -Q.qxu, -Q.quu - 10.0 * np.eye(m), Q.Vx, 0.0 * Q.Vxx)
    d_bad = dataclasses.replace(d, lxx=-d.lxx, cx=0.0 * cx, cu=0.0 * cu)  # not positive definite: both fail
    for run in (backward, backward_numpy):
        with pytest.raises(CholeskyFailure):
            run(d_bad, bad, s, y, c, 0.05, 0.0, full)


def test_compile_all_calls_every_kernel():
    from hvtfc.kernels.warmup import compile_all

    times = compile_all()
    assert len(times) >= 18 and all(t >= 0.0 for t in times.values())
    assert "riccati.sweep_k" in times and "trajectory.integrate_tfc_k (zero moment)" in times


def test_the_kernel_cache_is_dropped_when_any_kernel_source_changes(tmp_path):
    """numba checks a cached kernel against its own file only; a changed callee elsewhere must
    drop the whole cache, and an unchanged tree must keep it."""
    from hvtfc.kernels._jit import clear_stale_cache

    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    (cache / "a.f-1.py311.nbi").write_text("index")
    (cache / "a.f-1.py311.1.nbc").write_text("code")
    assert clear_stale_cache(tmp_path)  # no fingerprint yet: nothing cached can be trusted
    assert not list(cache.glob("*.nb[ic]"))
    (cache / "a.f-1.py311.nbi").write_text("index")  # numba writes it again
    assert not clear_stale_cache(tmp_path) and (cache / "a.f-1.py311.nbi").exists()
    (tmp_path / "b.py").write_text("y = 3\n")  # a callee's module changes
    assert clear_stale_cache(tmp_path) and not (cache / "a.f-1.py311.nbi").exists()
    assert not clear_stale_cache(tmp_path)
