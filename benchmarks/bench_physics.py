"""Direct-model benchmarks: the vectorised panel method against a per-point scalar one.

The baseline is the thesis's approach: for every condition, each shock angle
and each inverse Prandtl-Meyer function is found by scipy root finding
(``scipy.optimize.fsolve``, as MATLAB's fsolve) in plain Python, one point at a time. It is timed
on a subset and scaled to the full set (reported in the row's name).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import fsolve

from benchmarks.common import median_time, row, test_conditions
from hvtfc.physics.panel import panel_method
from hvtfc.physics.trim import trim

G = 1.4


def _beta_scalar(m, theta):
    mu = math.asin(1 / m)

    def f(b):
        return math.atan(2 / math.tan(b) * (m * m * math.sin(b) ** 2 - 1) / (m * m * (G + math.cos(2 * b)) + 2)) - theta

    # fsolve from just above the Mach angle converges to the weak root
    return float(fsolve(lambda b: f(b[0]), [mu + theta], xtol=1e-14)[0])


def _nu(m):
    k = math.sqrt((G + 1) / (G - 1))
    return k * math.atan(math.sqrt(m * m - 1) / k) - math.atan(math.sqrt(m * m - 1))


NU_MAX = (math.sqrt((G + 1) / (G - 1)) - 1) * math.pi / 2


def _turn_scalar(m, p, t, theta):
    if math.isinf(m):
        return m, 0.0, 0.0
    if theta > 1e-13:
        b = _beta_scalar(m, theta)
        mn2 = (m * math.sin(b)) ** 2
        pr = 1 + 2 * G / (G + 1) * (mn2 - 1)
        tr = (1 + (G - 1) / 2 * mn2) * (2 * G / (G - 1) * mn2 - 1) / ((G + 1) ** 2 / (2 * (G - 1)) * mn2)
        mn2b = (mn2 + 2 / (G - 1)) / (2 * G / (G - 1) * mn2 - 1)
        return math.sqrt(mn2b) / math.sin(b - theta), p * pr, t * tr
    if theta < -1e-13:
        nu2 = _nu(m) - theta
        if nu2 >= NU_MAX:
            return math.inf, 0.0, 0.0
        m2 = float(fsolve(lambda x: _nu(max(x[0], 1.0)) - nu2, [m + 1.0], xtol=1e-14)[0])
        tr = (1 + (G - 1) / 2 * m * m) / (1 + (G - 1) / 2 * m2 * m2)
        return m2, p * tr ** (G / (G - 1)), t * tr
    return m, p, t


def panel_scalar(v, m, a, e, p, t):
    """Lift, drag, moment and T_max at one condition, one root find per shock and expansion."""
    _, pu, tu = _turn_scalar(m, p, t, v.tau_u - a)
    ml, pl, tl = _turn_scalar(m, p, t, v.tau_l + a)
    mn, pn, tn = _turn_scalar(ml, pl, tl, -v.tau_l)
    _, pa, _ = _turn_scalar(mn, pn, tn, -v.tau_a)
    _, peu, _ = _turn_scalar(m, p, t, -e - a)
    _, pel, _ = _turn_scalar(m, p, t, e + a)
    arms = v.arms()
    fx = {"upper": -pu * v.length_upper * math.tan(v.tau_u), "fore": -pl * v.length_fore * math.tan(v.tau_l),
          "nacelle": 0.0, "aft": pa * v.length_aft * math.tan(v.tau_a),
          "elevon": (peu - pel) * v.elevon_chord * math.sin(e)}
    fz = {"upper": pu * v.length_upper, "fore": -pl * v.length_fore, "nacelle": -pn * v.length_nacelle,
          "aft": -pa * v.length_aft, "elevon": (peu - pel) * v.elevon_chord * math.cos(e)}
    mom = sum(arms[k][1] * fx[k] - arms[k][0] * fz[k] for k in fx)
    fxs, fzs = sum(fx.values()), sum(fz.values())
    lift = fxs * math.sin(a) - fzs * math.cos(a)
    drag = -fxs * math.cos(a) - fzs * math.sin(a)
    return lift, drag, mom, max(tu, tl)


def run(cfg=None, quick: bool = False, artifacts=None) -> list[dict]:
    from benchmarks.common import default_cfg
    from hvtfc.physics import atmosphere_from_config, vehicle_from_config

    cfg = cfg or default_cfg()
    v = vehicle_from_config(cfg)
    atm = atmosphere_from_config(cfg)
    z, vel, a, e = test_conditions(cfg)
    n = len(z)
    d, phi = atm.ratios(z)
    mach = vel / (atm.a_sl * np.sqrt(phi))
    p, t = d * cfg.constants.p_sl, phi * cfg.constants.t_sl
    direct = median_time(lambda: panel_method(v, mach, a, e, p, t), repeats=31)
    sub = 100 if quick else 300
    base_sub = median_time(
        lambda: [panel_scalar(v, mach[i], a[i], e[i], p[i], t[i]) for i in range(sub)],
        repeats=1 if quick else 3,
    )
    base = base_sub * n / sub
    # the scalar baseline must agree with the vectorised model
    ref = panel_method(v, mach[:20], a[:20], e[:20], p[:20], t[:20])
    chk = np.array([panel_scalar(v, mach[i], a[i], e[i], p[i], t[i]) for i in range(20)])
    assert np.allclose(chk[:, 0], ref.lift, rtol=1e-9), "scalar baseline disagrees with the panel method"
    rng = np.random.default_rng(3)
    mt = rng.uniform(*cfg.domains.mach, n)
    at = rng.uniform(*cfg.domains.trim_alpha, n)
    trim_t = median_time(lambda: trim(v, mt, at), repeats=3)
    from hvtfc.surrogates import meshes

    m = cfg.mesh
    sizes = {"full": m.full_state, "trim": m.zero_moment, "four": m.four_input}
    t_mesh = median_time(lambda: meshes.build_all(cfg, meshes.cgl_axes, sizes), repeats=1 if quick else 3)
    return [
        row(f"build-mesh: all three CGL meshes ({m.full_state}^3, {m.zero_moment}^2, {m.four_input}^4)",
            t_mesh, None, None, 20.0),
        row(f"direct model, {n} conditions (L, D, M, T_max)", direct,
            f"per-point scalar fsolve (timed on {sub}, scaled)", base, 0.050, target_ratio=300.0),
        row(f"trim of {n} (M, alpha) pairs", trim_t, None, None, 0.5),
    ]
