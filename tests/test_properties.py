"""Property tests across the public API (issue 6): finite in, finite out; outside, the documented error.

For every public entry point: any finite input inside the documented domain
gives finite output (or the documented special value: M = ∞ with zero
pressure and temperature for an expansion to vacuum, NaN exactly where trim
reports ``trimmable`` False); any input outside gives the documented
exception (``DomainError`` for a value outside a model's domain,
``InputError`` for NaN or infinity), never a crash and never a silent NaN.

The surrogates are small synthetic fits; ``MachTFCAero`` and
``MachLookupAero`` are built from the real smoke-config meshes through the
pipeline (about a second).
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from hvtfc.aero import DirectAero
from hvtfc.errors import DomainError, InputError
from hvtfc.physics import gasdynamics as gd
from hvtfc.physics.atmosphere import Atmosphere
from hvtfc.physics.panel import panel_method
from hvtfc.physics.trim import trim
from hvtfc.surrogates.lookup import LookupTable
from hvtfc.surrogates.tfc import TFCSurrogate

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
SLOW = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

# the model domain of docs/model.md §8
MACH = st.floats(3.0, 7.0)
ANGLE = st.floats(-0.21, 0.21)
ALTITUDE = st.floats(0.0, 282152.0)  # the model's range, 0 to 86 km: docs/model.md §3
NON_FINITE = st.sampled_from([np.nan, np.inf, -np.inf])


def _finite(*arrays) -> bool:
    return all(np.isfinite(np.asarray(a, dtype=float)).all() for a in arrays)


def _array(values, n, index, value):
    """``values`` repeated to n entries with ``value`` at ``index``."""
    out = np.resize(np.asarray(values, dtype=float), n)
    out[index % n] = value
    return out


# ------------------------------------------------------------------ gas dynamics
@FAST
@given(st.floats(1.01, 50.0), st.floats(0.0, 0.999))
def test_oblique_shock_inside_is_finite(mach, frac):
    theta = frac * float(gd.theta_max(mach))
    s = gd.oblique_shock(mach, theta)
    assert _finite(*s.values())
    assert s["p_ratio"] >= 1.0 - 1e-12 and s["t_ratio"] >= 1.0 - 1e-12 and s["mach2"] > 0.0
    assert gd.mach_angle(mach) - 1e-12 <= s["beta"] <= gd.beta_max(mach) + 1e-12


@FAST
@given(st.floats(1.01, 50.0), st.floats(1.001, 20.0))
def test_oblique_shock_detached_raises(mach, factor):
    theta = min(factor * float(gd.theta_max(mach)), 3.1)
    with pytest.raises(DomainError, match="detached shock"):
        gd.oblique_shock(mach, theta)
    with pytest.raises(DomainError, match="detached shock"):
        gd.turn(mach, 1.0, 1.0, theta)


@FAST
@given(st.floats(-10.0, 1.0), st.floats(1e-3, 0.5))
def test_subsonic_raises_everywhere(mach, theta):
    with pytest.raises(DomainError, match="not supersonic"):
        gd.oblique_shock(mach, theta)
    with pytest.raises(DomainError, match="not supersonic"):
        gd.expansion(mach, -theta)
    for angle in (theta, -theta, 0.0):
        with pytest.raises(DomainError, match="not supersonic"):
            gd.turn(mach, 1.0, 1.0, angle)


@FAST
@given(st.floats(1.01, 50.0), st.floats(-0.5, -1e-9))
def test_oblique_shock_negative_deflection_raises(mach, theta):
    with pytest.raises(DomainError, match="expansion"):
        gd.oblique_shock(mach, theta)


@FAST
@given(st.floats(1.0001, 50.0), st.floats(0.0, 3.0))
def test_expansion_inside_is_finite_or_vacuum(mach, angle):
    e = gd.expansion(mach, -angle)
    vacuum = gd.prandtl_meyer(mach) + angle >= gd.nu_max()
    if vacuum:
        assert np.isinf(e["mach2"]) and e["p_ratio"] == 0.0 and e["t_ratio"] == 0.0
    else:
        assert _finite(*e.values()) and e["mach2"] >= mach * (1 - 1e-12)
        assert 0.0 <= e["p_ratio"] <= 1.0 + 1e-12 and 0.0 < e["t_ratio"] <= 1.0 + 1e-12


@FAST
@given(st.floats(0.0, float(gd.nu_max()) * (1 - 1e-9)))
def test_inverse_prandtl_meyer_inside_is_finite(nu):
    m = gd.inverse_prandtl_meyer(nu)
    assert np.isfinite(m) and m >= 1.0
    assert gd.prandtl_meyer(m) == pytest.approx(nu, abs=1e-9)


@FAST
@given(st.floats(float(gd.nu_max()), 1e6))
def test_inverse_prandtl_meyer_past_vacuum_is_infinite(nu):
    assert np.isinf(gd.inverse_prandtl_meyer(nu))


@FAST
@given(st.floats(-1e3, -1e-12))
def test_inverse_prandtl_meyer_negative_raises(nu):
    with pytest.raises(DomainError, match="nu"):
        gd.inverse_prandtl_meyer(nu)


def test_inverse_prandtl_meyer_nan_raises():
    with pytest.raises(InputError, match="nu"):
        gd.inverse_prandtl_meyer([0.1, np.nan])


@FAST
@given(
    st.lists(st.floats(1.01, 30.0), min_size=1, max_size=6),
    st.floats(0.0, 0.99), st.floats(-1.5, 0.0), st.floats(1.0, 1e5), st.floats(1.0, 5e3),
)
def test_turn_inside_is_finite_or_vacuum(machs, frac, expand, p, t):
    mach = np.array(machs)
    theta = np.where(np.arange(mach.size) % 2 == 0, frac * gd.theta_max(mach), expand)
    m2, p2, t2 = gd.turn(mach, p, t, theta)
    assert _finite(p2, t2) and (p2 >= 0).all() and (t2 >= 0).all()
    vac = np.isinf(m2)
    assert (p2[vac] == 0).all() and (t2[vac] == 0).all()
    assert (m2[~vac] > 0).all()


@FAST
@given(st.integers(0, 5), NON_FINITE, st.sampled_from(["pressure", "temperature", "theta"]))
def test_turn_non_finite_raises_input_error(index, bad, which):
    args = {"pressure": [1.0, 2.0], "temperature": [300.0, 400.0], "theta": [0.1, -0.1, 0.0]}
    args = {k: np.resize(v, 6) for k, v in args.items()}
    args[which] = _array(args[which], 6, index, bad)
    with pytest.raises(InputError, match=which):
        gd.turn(np.full(6, 4.0), args["pressure"], args["temperature"], args["theta"])


@FAST
@given(st.integers(0, 3), NON_FINITE)
def test_shock_and_expansion_non_finite_raise(index, bad):
    theta = _array([0.1], 4, index, bad)
    with pytest.raises(InputError, match="theta"):
        gd.oblique_shock(np.full(4, 3.0), theta)
    with pytest.raises(InputError, match="theta"):
        gd.expansion(np.full(4, 3.0), -theta)
    with pytest.raises((InputError, DomainError), match="mach"):
        gd.oblique_shock(_array([3.0], 4, index, bad), 0.1)


# -------------------------------------------------------------------- atmosphere
@FAST
@given(st.lists(ALTITUDE, min_size=1, max_size=8))
def test_atmosphere_inside_is_finite_positive(zs):
    atm = Atmosphere()
    for z in (np.array(zs), zs[0]):
        delta, phi = atm.ratios(z)
        assert _finite(delta, phi) and (delta > 0).all() and (phi > 0).all()
        assert (delta <= 1.0).all()
        assert _finite(*atm(z).values(), *atm.dratios_dz(z))


@FAST
@given(st.one_of(st.floats(-1e7, -1e-6), st.floats(282152.0 + 1e-6, 1e9)), st.integers(0, 4))
def test_atmosphere_outside_raises_domain_error(z, index):
    atm = Atmosphere()
    with pytest.raises(DomainError, match="altitude_ft"):
        atm.ratios(z)
    with pytest.raises(DomainError, match="outside the allowed range"):
        atm.ratios(_array([1000.0], 5, index, z))


@FAST
@given(NON_FINITE, st.integers(0, 4))
def test_atmosphere_non_finite_raises_input_error(bad, index):
    atm = Atmosphere()
    with pytest.raises(InputError, match="altitude_ft must be finite"):
        atm.ratios(bad)
    with pytest.raises(InputError, match="altitude_ft must be finite"):
        atm.ratios(_array([1000.0], 5, index, bad))
    with pytest.raises(InputError, match="velocity_fps"):
        atm.mach(1000.0, bad)


# ------------------------------------------------------------- panel method, trim
# up to the sea-level pressure [psf], docs/model.md §1.2
FREESTREAM = st.tuples(st.floats(1.0, 2116.22), st.floats(300.0, 520.0))


@FAST
@given(st.lists(st.tuples(MACH, ANGLE, ANGLE), min_size=1, max_size=8), FREESTREAM)
def test_panel_method_inside_is_finite(vehicle, points, free):
    m, a, e = (np.array(c) for c in zip(*points, strict=True))
    r = panel_method(vehicle, m, a, e, *free)
    for name, value in vars(r).items():
        assert np.shape(value) == m.shape and _finite(value), name
    assert (r.t_max >= free[1] * (1 - 1e-12)).all() and (r.p_lower > 0).all()


@FAST
@given(
    st.sampled_from(["mach", "alpha", "elevon", "p_inf", "t_inf"]), NON_FINITE, st.integers(0, 2)
)
def test_panel_method_non_finite_raises(vehicle, which, bad, index):
    args = {"mach": [5.0], "alpha": [0.05], "elevon": [0.0], "p_inf": [2116.22], "t_inf": [518.67]}
    args[which] = _array(args[which], 3, index, bad)
    with pytest.raises(InputError, match=f"{which} must be finite"):
        panel_method(vehicle, *args.values())


@FAST
@given(st.floats(-5.0, 1.0), ANGLE, ANGLE)
def test_panel_method_subsonic_raises(vehicle, mach, alpha, elevon):
    with pytest.raises(DomainError, match="not supersonic"):
        panel_method(vehicle, mach, alpha, elevon, 2116.22, 518.67)


@FAST
@given(MACH, st.floats(0.9, 1.5), ANGLE)
def test_panel_method_detached_raises(vehicle, mach, alpha_magnitude, elevon):
    # a large negative α turns the upper surface's stream beyond θ_max
    assume(vehicle.tau_u + alpha_magnitude > gd.theta_max(mach))
    with pytest.raises(DomainError, match="detached"):
        panel_method(vehicle, mach, -alpha_magnitude, elevon, 2116.22, 518.67)


@FAST
@given(st.lists(st.tuples(MACH, ANGLE), min_size=1, max_size=10), FREESTREAM)
def test_trim_nan_exactly_where_untrimmable(vehicle, points, free):
    m, a = (np.array(c) for c in zip(*points, strict=True))
    t = trim(vehicle, m, a, *free)
    ok = t.trimmable
    assert ok.dtype == bool and ok.shape == m.shape
    for name in ("elevon", "lift", "drag", "moment_residual"):
        value = getattr(t, name)
        assert _finite(value[ok]), name
        assert np.isnan(value[~ok]).all(), name
    assert _finite(t.t_max, t.t_ratio_upper, t.t_ratio_lower)
    lim = vehicle.elevon_limit
    assert (np.abs(t.elevon[ok]) <= lim + 1e-12).all()
    if ok.all():
        ts = trim(vehicle, m, a, *free, strict=True)
        np.testing.assert_array_equal(ts.elevon, t.elevon)
    else:
        with pytest.raises(DomainError, match="cannot be trimmed"):
            trim(vehicle, m, a, *free, strict=True)


def test_trim_sample_has_both_kinds(vehicle):
    """The strategy above reaches untrimmable conditions (α below about −0.12 rad)."""
    t = trim(vehicle, [5.0, 5.0], [0.05, -0.2])
    assert t.trimmable.tolist() == [True, False]


@FAST
@given(st.sampled_from(["mach", "alpha"]), NON_FINITE)
def test_trim_non_finite_raises(vehicle, which, bad):
    args = {"mach": [5.0, 5.0], "alpha": [0.0, 0.1]}
    args[which][1] = bad
    with pytest.raises(InputError, match=f"{which} must be finite"):
        trim(vehicle, args["mach"], args["alpha"])


# ---------------------------------------------------------------- DirectAero
@functools.cache
def _direct(vehicle, atmosphere):
    return DirectAero(vehicle, atmosphere)


FOUR = st.tuples(st.floats(0.0, 1e5), st.floats(3000.0, 7000.0), ANGLE, ANGLE)


@SLOW
@given(st.lists(FOUR, min_size=1, max_size=4), st.booleans())
def test_direct_full_inside_is_finite(vehicle, atmosphere, points, derivatives):
    z, v, a, e = (np.array(c) for c in zip(*points, strict=True))
    r = _direct(vehicle, atmosphere).full(z, v, a, e, derivatives=derivatives)
    assert set(r.values) == {"lift", "drag", "moment", "t_max"}
    assert _finite(*r.values.values(), r.mach)
    if derivatives:
        for name, jac in r.jac.items():
            assert jac.shape == (4,) + z.shape and _finite(jac), name


@pytest.mark.parametrize("z", [0.0, 282152.0])
def test_direct_derivatives_at_the_atmosphere_edges(vehicle, atmosphere, z):
    """Sea level and the top of the atmosphere are inside: the differences must not step out."""
    d = _direct(vehicle, atmosphere)
    r = d.full(z, 6000.0 if z else 5000.0, 0.05, 0.0, derivatives=True)
    assert all(_finite(j) for j in r.jac.values())
    t = d.trimmed(z, 6000.0 if z else 5000.0, 0.05, derivatives=True)
    assert all(_finite(j) for j in t.jac.values())
    # one-sided there, but still the derivative: compare with a step inside
    h = 1.0 if z == 0.0 else -1.0
    up = d.full(z + h, 6000.0 if z else 5000.0, 0.05, 0.0)
    fd = (up.values["lift"] - r.values["lift"]) / h
    assert r.jac["lift"][0] == pytest.approx(fd, rel=1e-3, abs=1e-9)


@SLOW
@given(st.lists(st.tuples(st.floats(0.0, 1e5), st.floats(3000.0, 7000.0), ANGLE),
                min_size=1, max_size=4))
def test_direct_trimmed_finite_or_domain_error(vehicle, atmosphere, points):
    z, v, a = (np.array(c) for c in zip(*points, strict=True))
    try:
        r = _direct(vehicle, atmosphere).trimmed(z, v, a)
    except DomainError as exc:
        assert "cannot be trimmed" in str(exc)
        assert not trim(vehicle, atmosphere.mach(z, v), a).trimmable.all()
        return
    assert _finite(*r.values.values())


@FAST
@given(st.sampled_from(range(4)), NON_FINITE)
def test_direct_non_finite_raises(vehicle, atmosphere, which, bad):
    args = [np.array([1e4, 2e4]), np.array([5000.0, 5000.0]), np.array([0.0, 0.1]), np.array([0.0, 0.0])]
    args[which][1] = bad
    names = ("altitude_ft", "velocity_fps", "alpha", "elevon")
    with pytest.raises(InputError, match=names[which]):
        _direct(vehicle, atmosphere).full(*args)
    if which < 3:
        with pytest.raises(InputError, match=names[which]):
            _direct(vehicle, atmosphere).trimmed(*args[:3])


@FAST
@given(st.one_of(st.floats(-1e5, -1.0), st.floats(282153.0, 1e7)), st.floats(100.0, 900.0))
def test_direct_outside_raises(vehicle, atmosphere, z_out, v_slow):
    d = _direct(vehicle, atmosphere)
    with pytest.raises(DomainError, match="altitude_ft"):
        d.full(z_out, 5000.0, 0.0, 0.0)
    with pytest.raises(DomainError, match="not supersonic"):
        d.full(0.0, v_slow, 0.0, 0.0)
    with pytest.raises(DomainError, match="not supersonic"):
        d.trimmed(0.0, v_slow, 0.0)


# ------------------------------------------------------------ synthetic surrogates
DOMAINS = np.array([[3.0, 7.0], [-0.21, 0.21], [-0.10, 0.21]])
NAMES = ("mach", "alpha", "delta_e")


def _smooth(m, a, e):
    return np.stack([np.sin(m) * np.exp(a) + e, m * a - e**2])


@functools.cache
def _tfc():
    return TFCSurrogate.fit_function(_smooth, DOMAINS, (5, 4, 3), n_points=(7, 6, 5), input_names=NAMES)


@functools.cache
def _lookup():
    return LookupTable.from_function(_smooth, DOMAINS, (6, 5, 4), input_names=NAMES)


def _inside_and_outside(draw, n):
    """n points, each input inside or up to one domain width outside, and the outside mask."""
    cols, bad = [], np.zeros(n, dtype=bool)
    for a, b in DOMAINS:
        w = b - a
        x = np.array(draw(st.lists(st.floats(a - w, b + w), min_size=n, max_size=n)))
        cols.append(x)
        bad |= (x < a) | (x > b)
    return cols, bad


@st.composite
def mixed_points(draw):
    n = draw(st.integers(1, 40))  # both the small-input and the blocked evaluation paths
    return _inside_and_outside(draw, n)


def _evaluate(model, cols, **kw):
    if isinstance(model, TFCSurrogate):
        return model.evaluate(*cols, derivatives=kw.pop("derivatives", 0), **kw)
    kw.pop("derivatives", None)
    return model.evaluate(*cols, **kw)


@pytest.mark.parametrize("make", [_tfc, _lookup], ids=["tfc", "lookup"])
@FAST
@given(points=mixed_points(), derivatives=st.sampled_from([0, 1, 2]))
def test_surrogate_policies(make, points, derivatives):
    model = make()
    cols, bad = points
    # default policy: inside finite, outside DomainError naming the first offending input
    if bad.any():
        first = next(
            j for j in range(3)
            if ((cols[j] < DOMAINS[j, 0]) | (cols[j] > DOMAINS[j, 1])).any()
        )
        with pytest.raises(DomainError, match=f"input '{NAMES[first]}'"):
            _evaluate(model, cols, derivatives=derivatives)
    else:
        out = _evaluate(model, cols, derivatives=derivatives)
        assert all(_finite(o) for o in (out if isinstance(out, tuple) else (out,)))
    # 'nan': NaN exactly at the outside points, the inside ones as if evaluated alone
    out = _evaluate(model, cols, derivatives=derivatives, outside="nan")
    for arr in out if isinstance(out, tuple) else (out,):
        assert np.isnan(arr[..., bad]).all()
        assert _finite(arr[..., ~bad])
    if (~bad).any():
        alone = _evaluate(model, [c[~bad] for c in cols], derivatives=0)
        values = out[0] if isinstance(out, tuple) else out
        np.testing.assert_allclose(values[:, ~bad], alone, rtol=1e-12, atol=1e-12)
    # 'extrapolate': finite everywhere
    out = _evaluate(model, cols, derivatives=derivatives, outside="extrapolate")
    assert all(_finite(o) for o in (out if isinstance(out, tuple) else (out,)))


@pytest.mark.parametrize("make", [_tfc, _lookup], ids=["tfc", "lookup"])
@FAST
@given(index=st.integers(0, 2), bad=NON_FINITE, policy=st.sampled_from(["raise", "nan", "extrapolate"]))
def test_surrogate_non_finite_is_input_error_under_every_policy(make, index, bad, policy):
    cols = [np.array([5.0, 5.0]), np.array([0.0, 0.0]), np.array([0.0, 0.0])]
    cols[index][1] = bad
    with pytest.raises(InputError, match=f"'{NAMES[index]}'"):
        make().evaluate(*cols, outside=policy)


# ----------------------------------------------- surrogate aero models (smoke mesh)
@pytest.fixture(scope="module")
def smoke_models(tmp_path_factory, smoke_cfg):
    from hvtfc.pipeline.aero_loading import load_aero
    from hvtfc.pipeline.stage import run_stage

    art = tmp_path_factory.mktemp("smoke-artifacts")
    for stage in ("build-mesh", "fit-xi", "build-lookup"):
        run_stage(stage, smoke_cfg, art)
    return {
        (m, pol): load_aero(m, smoke_cfg, art, outside=pol)
        for m in ("tfc", "lookup-mach") for pol in ("raise", "nan")
    }


def _speed(atmosphere, z, mach):
    return mach * atmosphere.speed_of_sound(z)


@pytest.mark.parametrize("method", ["tfc", "lookup-mach"])
@SLOW
@given(st.lists(st.tuples(st.floats(0.0, 1e5), MACH, ANGLE, ANGLE), min_size=1, max_size=6))
def test_mach_surrogates_inside_are_finite(smoke_models, atmosphere, method, points):
    z, m, a, e = (np.array(c) for c in zip(*points, strict=True))
    m = np.clip(m, 3.0 + 1e-9, 7.0 - 1e-9)  # v = M a(z) rounds; keep M inside
    model = smoke_models[(method, "raise")]
    v = _speed(atmosphere, z, m)
    r = model.full(z, v, a, e, derivatives=method == "tfc")
    assert _finite(*r.values.values(), *r.jac.values())
    at = np.clip(a, -0.10, 0.21)  # the trimmed surrogates' α domain
    t = model.trimmed(z, v, at, derivatives=method == "tfc")
    assert _finite(*t.values.values(), *t.jac.values())


@pytest.mark.parametrize("method", ["tfc", "lookup-mach"])
@SLOW
@given(st.floats(0.0, 1e5), st.one_of(st.floats(1.5, 2.99), st.floats(7.01, 10.0)))
def test_mach_surrogates_outside_mach(smoke_models, atmosphere, method, z, mach):
    v = _speed(atmosphere, z, mach)
    with pytest.raises(DomainError, match="'mach'"):
        smoke_models[(method, "raise")].full(z, v, 0.0, 0.0)
    with pytest.raises(DomainError, match="'mach'"):
        smoke_models[(method, "raise")].trimmed(z, v, 0.0)
    zz, vv = np.array([z, 0.0]), np.array([v, 5000.0])
    r = smoke_models[(method, "nan")].full(zz, vv, 0.0, 0.0)
    for name, value in r.values.items():
        assert np.isnan(value[0]) and np.isfinite(value[1]), name


@pytest.mark.parametrize("method", ["tfc", "lookup-mach"])
def test_mach_surrogates_bad_inputs(smoke_models, method):
    model = smoke_models[(method, "raise")]
    with pytest.raises(InputError, match="alpha"):
        model.full(0.0, 5000.0, np.nan, 0.0)
    with pytest.raises(DomainError, match="altitude_ft"):
        model.full(-10.0, 5000.0, 0.0, 0.0)
    with pytest.raises(DomainError, match="'alpha'"):
        model.trimmed(0.0, 5000.0, -0.2)  # below the trimmed domain
