"""Direct-model benchmarks: the vectorised panel method against two baselines.

- ``panel-batch`` (the ratio target, ≥ 5×): what a numpy user would write, the
  same shock (θ–β–M) and Prandtl–Meyer relations solved for all conditions at
  once by ``scipy.optimize.newton`` on arrays; the bench asserts it agrees
  with hvtfc's panel method (to 1e-9 of each output's scale).
- ``panel-batch-fsolve``: the thesis's route, for every condition each shock
  angle and each inverse Prandtl-Meyer function found by
  ``scipy.optimize.fsolve`` (as MATLAB's fsolve) in plain Python, one point at
  a time; timed on a subset and scaled to the full set (the row's baseline
  says so). No target: it is the thesis's cost, not a fair baseline.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import fsolve, newton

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


# -- the vectorised baseline: what a numpy user would write with scipy.optimize.newton --------
def _beta_vec(m, theta):
    """Weak shock angles for arrays (M, θ > 0): one vectorised secant solve from the Mach angle."""
    def f(b):
        return np.arctan(2 / np.tan(b) * (m * m * np.sin(b) ** 2 - 1) / (m * m * (G + np.cos(2 * b)) + 2)) - theta

    return newton(f, np.arcsin(1 / m) + theta, tol=1e-14, maxiter=100)


def _nu_vec(m):
    k = math.sqrt((G + 1) / (G - 1))
    return k * np.arctan(np.sqrt(m * m - 1) / k) - np.arctan(np.sqrt(m * m - 1))


def _turn_vec(m, p, t, theta):
    """Oblique shock (θ > 0) or Prandtl–Meyer expansion (θ < 0) for arrays, as :func:`_turn_scalar`."""
    m, p, t = (np.array(np.broadcast_to(x, np.shape(theta)), dtype=float) for x in (m, p, t))
    theta = np.asarray(theta, dtype=float)
    m2, p2, t2 = m.copy(), p.copy(), t.copy()
    c = (theta > 1e-13) & np.isfinite(m)
    if c.any():
        b = _beta_vec(m[c], theta[c])
        mn2 = (m[c] * np.sin(b)) ** 2
        tr = (1 + (G - 1) / 2 * mn2) * (2 * G / (G - 1) * mn2 - 1) / ((G + 1) ** 2 / (2 * (G - 1)) * mn2)
        mn2b = (mn2 + 2 / (G - 1)) / (2 * G / (G - 1) * mn2 - 1)
        m2[c], p2[c], t2[c] = np.sqrt(mn2b) / np.sin(b - theta[c]), p[c] * (1 + 2 * G / (G + 1) * (mn2 - 1)), t[c] * tr
    x = (theta < -1e-13) & np.isfinite(m)
    nu2 = np.full(m.shape, np.inf)
    nu2[x] = _nu_vec(m[x]) - theta[x]
    m2[x & (nu2 >= NU_MAX)], p2[x & (nu2 >= NU_MAX)], t2[x & (nu2 >= NU_MAX)] = np.inf, 0.0, 0.0  # vacuum
    x &= nu2 < NU_MAX
    if x.any():
        # Newton on ln M (a relative tolerance on M) with dν/d(ln M), from the upstream Mach number
        def f(y):
            return _nu_vec(np.exp(y)) - nu2[x]

        def df(y):
            em = np.exp(y)
            return np.sqrt(em * em - 1) / (1 + (G - 1) / 2 * em * em)

        me = np.exp(newton(f, np.log(m[x]), fprime=df, tol=1e-10, maxiter=100))
        tr = (1 + (G - 1) / 2 * m[x] ** 2) / (1 + (G - 1) / 2 * me**2)
        m2[x], p2[x], t2[x] = me, p[x] * tr ** (G / (G - 1)), t[x] * tr
    return m2, p2, t2


def panel_vectorised(v, m, a, e, p, t):
    """Lift, drag, moment and T_max for arrays of conditions, root solves by scipy ``newton`` on arrays."""
    _, pu, tu = _turn_vec(m, p, t, v.tau_u - a)
    ml, pl, tl = _turn_vec(m, p, t, v.tau_l + a)
    mn, pn, tn = _turn_vec(ml, pl, tl, np.full_like(a, -v.tau_l))
    _, pa, _ = _turn_vec(mn, pn, tn, np.full_like(a, -v.tau_a))
    _, peu, _ = _turn_vec(m, p, t, -e - a)
    _, pel, _ = _turn_vec(m, p, t, e + a)
    arms = v.arms()
    fx = {"upper": -pu * v.length_upper * math.tan(v.tau_u), "fore": -pl * v.length_fore * math.tan(v.tau_l),
          "nacelle": 0.0 * pn, "aft": pa * v.length_aft * math.tan(v.tau_a),
          "elevon": (peu - pel) * v.elevon_chord * np.sin(e)}
    fz = {"upper": pu * v.length_upper, "fore": -pl * v.length_fore, "nacelle": -pn * v.length_nacelle,
          "aft": -pa * v.length_aft, "elevon": (peu - pel) * v.elevon_chord * np.cos(e)}
    mom = sum(arms[k][1] * fx[k] - arms[k][0] * fz[k] for k in fx)
    fxs, fzs = sum(fx.values()), sum(fz.values())
    return (fxs * np.sin(a) - fzs * np.cos(a), -fxs * np.cos(a) - fzs * np.sin(a), mom, np.maximum(tu, tl))


def _agreement(ours, ref) -> float:
    """Largest |difference| of L, D, M, T_max relative to each output's largest magnitude."""
    names = ("lift", "drag", "moment", "t_max")
    return float(max(np.max(np.abs(o - np.asarray(getattr(ref, n)))) / np.max(np.abs(getattr(ref, n)))
                     for o, n in zip(ours, names, strict=True)))


def _panel_rows(v, mach, a, e, p, t, quick):
    n = len(mach)
    direct = median_time(lambda: panel_method(v, mach, a, e, p, t), repeats=31)
    ref = panel_method(v, mach, a, e, p, t)
    agree = _agreement(panel_vectorised(v, mach, a, e, p, t), ref)
    assert agree < 1e-9, f"the vectorised newton baseline disagrees with the panel method by {agree:.3g}"
    vec = median_time(lambda: panel_vectorised(v, mach, a, e, p, t), repeats=3 if quick else 7)
    sub = 100 if quick else 300
    base_sub = median_time(
        lambda: [panel_scalar(v, mach[i], a[i], e[i], p[i], t[i]) for i in range(sub)],
        repeats=1 if quick else 3,
    )
    # the scalar baseline must agree with the vectorised model
    chk = np.array([panel_scalar(v, mach[i], a[i], e[i], p[i], t[i]) for i in range(20)])
    assert np.allclose(chk[:, 0], ref.lift[:20], rtol=1e-9), "scalar baseline disagrees with the panel method"
    return [
        row(f"direct model, {n} conditions (L, D, M, T_max)", direct,
            "vectorised scipy.optimize.newton on the same shock and Prandtl-Meyer relations", vec, 0.050,
            id="panel-batch", target_ratio=5.0, baseline_max_rel_diff=agree),
        row(f"direct model, {n} conditions, against the thesis's route", direct,
            f"the thesis's route: per-point scalar fsolve, as MATLAB's (timed on {sub}, scaled)",
            base_sub * n / sub, None, id="panel-batch-fsolve"),
    ]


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
    rows = _panel_rows(v, mach, a, e, p, t, quick)
    rng = np.random.default_rng(3)
    mt = rng.uniform(*cfg.domains.mach, n)
    at = rng.uniform(*cfg.domains.trimmed_alpha, n)
    trim_t = median_time(lambda: trim(v, mt, at), repeats=3)
    from hvtfc.surrogates import meshes

    m = cfg.mesh
    sizes = {"full": m.full_state, "trimmed": m.trimmed, "four": m.four_input}
    t_mesh = median_time(lambda: meshes.build_all(cfg, meshes.cgl_axes, sizes), repeats=1 if quick else 3)
    return [
        row(f"build-mesh: all three CGL meshes ({m.full_state}^3, {m.trimmed}^2, {m.four_input}^4)",
            t_mesh, None, None, 20.0, id="build-mesh"),
        *rows,
        row(f"trim of {n} (M, alpha) pairs", trim_t, None, None, 0.5, id="trim-batch"),
    ]
