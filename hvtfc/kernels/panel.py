"""The panel method and trim at one condition (compiled).

Kernels of :func:`hvtfc.physics.panel.panel_method` and
:func:`hvtfc.physics.trim.trim`, by the same relations: each panel's stream
from one turn (:func:`~hvtfc.kernels.gasdynamics.turn_k`), the nacelle and
aft pressures from the lower stream's Prandtl-Meyer angle plus each turn, the
elevon's two faces, body-axis forces and the moment about the centre of
mass. Trim runs the array path's Newton iteration on the elevon deflection;
a condition that it does not settle inside the limits (near a limit, or
untrimmable) is not ok, so the array path's bracketing iteration decides it.

The vehicle enters as :func:`geometry`, a float array. The compiled kernels
(``*_k``) return a status ``ok`` first; :func:`panel_one` and
:func:`trim_one` raise :class:`~hvtfc.kernels.KernelFallback` where it is False.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS, njit
from hvtfc.kernels.atmosphere import freestream_k
from hvtfc.kernels.gasdynamics import NO_TURN, inverse_nu_one, nu_one, pressure_and_slope_k, turn_k
from hvtfc.physics.vehicle import Vehicle

#: Newton iterations of the trim solve (those of the array path).
TRIM_NEWTON_STEPS = 8
_NAN = math.nan


def geometry(vehicle: Vehicle) -> np.ndarray:
    """The vehicle as the kernels take it: angles [rad], lengths [ft], arms (x, z) [ft], chord, limit.

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle` (angles [rad], lengths [ft]).
    """
    v = vehicle
    arms = v.arms()
    out = [v.tau_u, v.tau_l, v.tau_a, v.length_upper, v.length_fore, v.length_nacelle, v.length_aft]
    for k in ("upper", "fore", "nacelle", "aft", "elevon"):
        out.extend(arms[k])
    out.extend([v.elevon_chord, v.elevon_limit])
    return np.array([float(x) for x in out], dtype=np.float64)


@njit
def _lower_aft(m_l, p_l, t_l, tau_l, tau_a, g):
    """(ok, P_nacelle, P_aft) from the lower stream: two expansions add their Prandtl-Meyer angles."""
    if math.isinf(m_l) or not (tau_l > NO_TURN and tau_a > NO_TURN):
        ok, m_n, p_n, t_n = turn_k(m_l, p_l, t_l, -tau_l, g)
        ok2, _, p_a, _ = turn_k(m_n, p_n, t_n, -tau_a, g)
        return ok and ok2, p_n, p_a
    nu = nu_one(m_l, g)
    b1 = 1.0 + (g - 1.0) / 2.0 * m_l * m_l
    expo = g / (g - 1.0)
    m_n = inverse_nu_one(nu + tau_l, g)
    m_a = inverse_nu_one(nu + tau_l + tau_a, g)
    p_n = 0.0 if math.isinf(m_n) else p_l * (b1 / (1.0 + (g - 1.0) / 2.0 * m_n * m_n)) ** expo
    p_a = 0.0 if math.isinf(m_a) else p_l * (b1 / (1.0 + (g - 1.0) / 2.0 * m_a * m_a)) ** expo
    return True, p_n, p_a


@njit
def body_k(geom, m, alpha, p, t, g):
    """(ok, fx, fz [lbf/ft], moment [ft·lbf/ft], T_upper, T_lower [R]) of the body panels."""
    tau_u, tau_l, tau_a, lu, lf, ln, la = geom[0], geom[1], geom[2], geom[3], geom[4], geom[5], geom[6]
    xu, zu, xf, zf, xn, xa, za = geom[7], geom[8], geom[9], geom[10], geom[11], geom[13], geom[14]
    ok1, _, p_u, t_u = turn_k(m, p, t, tau_u - alpha, g)
    ok2, m_l, p_l, t_l = turn_k(m, p, t, tau_l + alpha, g)
    if not (ok1 and ok2):
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    ok3, p_n, p_a = _lower_aft(m_l, p_l, t_l, tau_l, tau_a, g)
    if not ok3:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    fxu, fxf, fxa = -p_u * lu * math.tan(tau_u), -p_l * lf * math.tan(tau_l), p_a * la * math.tan(tau_a)
    fzu, fzf, fzn, fza = p_u * lu, -p_l * lf, -p_n * ln, -p_a * la
    moment = (zu * fxu - xu * fzu) + (zf * fxf - xf * fzf) + (-xn * fzn) + (za * fxa - xa * fza)
    return True, fxu + fxf + fxa, fzu + fzf + fzn + fza, moment, t_u, t_l


@njit
def elevon_k(geom, m, alpha, elevon, p, t, g):
    """(ok, fx, fz [lbf/ft], moment [ft·lbf/ft]) of the elevon: its upper face turns by −δe − α."""
    xe, ze, chord = geom[15], geom[16], geom[17]
    theta = -elevon - alpha
    ok1, _, p_eu, _ = turn_k(m, p, t, theta, g)
    ok2, _, p_el, _ = turn_k(m, p, t, -theta, g)
    if not (ok1 and ok2):
        return False, _NAN, _NAN, _NAN
    dp = (p_eu - p_el) * chord
    fx, fz = dp * math.sin(elevon), dp * math.cos(elevon)
    return True, fx, fz, ze * fx - xe * fz


@njit
def lift_drag_one(fx, fz, alpha):
    """Lift and drag [lbf/ft] from body-axis forces (x forward, z down)."""
    sa, ca = math.sin(alpha), math.cos(alpha)
    return fx * sa - fz * ca, -fx * ca - fz * sa


@njit
def panel_k(geom, m, alpha, elevon, p, t, g):
    """(ok, lift, drag [lbf/ft], moment [ft·lbf/ft], T_max [R]) at one condition.

    Not ok: a non-finite input, a stream that is not supersonic, or a
    detached shock on any panel.
    """
    if not (math.isfinite(alpha) and math.isfinite(elevon)):
        return False, _NAN, _NAN, _NAN, _NAN
    ok1, fxb, fzb, mb, t_u, t_l = body_k(geom, m, alpha, p, t, g)
    if not ok1:
        return False, _NAN, _NAN, _NAN, _NAN
    ok2, fxe, fze, me = elevon_k(geom, m, alpha, elevon, p, t, g)
    if not ok2:
        return False, _NAN, _NAN, _NAN, _NAN
    lift, drag = lift_drag_one(fxb + fxe, fzb + fze, alpha)
    return True, lift, drag, mb + me, max(t_u, t_l)


@njit
def _trim_newton(geom, mb, m, alpha, p, g, xtol):
    """(settled, δe): the array path's Newton iteration on the elevon deflection."""
    xe, ze, chord, lim = geom[15], geom[16], geom[17], geom[18]
    d, done = 0.5 * lim, False
    for _ in range(TRIM_NEWTON_STEPS):
        ok1, pu, su = pressure_and_slope_k(m, p, -d - alpha, g)
        ok2, pl, sl = pressure_and_slope_k(m, p, d + alpha, g)
        if not (ok1 and ok2):
            return False, d
        dp, ddp = (pu - pl) * chord, (-su - sl) * chord
        sd, cd = math.sin(d), math.cos(d)
        f = mb + dp * (ze * sd - xe * cd)
        fp = ddp * (ze * sd - xe * cd) + dp * (ze * cd + xe * sd)
        d_new = min(max(d - (f / fp if fp != 0.0 else 0.0), -lim), lim)
        done = abs(d_new - d) <= xtol
        d = d_new
        if done:
            break
    return done and abs(d) < lim, d


@njit
def trim_k(geom, m, alpha, p, t, g, xtol):
    """(ok, δe_trim [rad], lift, drag [lbf/ft], T_max [R]) at one condition, by Newton on δe.

    Not ok: as :func:`panel_k`, or Newton did not settle strictly inside the
    elevon limits within :data:`TRIM_NEWTON_STEPS` steps.
    """
    if not math.isfinite(alpha):
        return False, _NAN, _NAN, _NAN, _NAN
    ok, fxb, fzb, mb, t_u, t_l = body_k(geom, m, alpha, p, t, g)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN
    ok, d = _trim_newton(geom, mb, m, alpha, p, g, xtol)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN
    ok, fxe, fze, _ = elevon_k(geom, m, alpha, d, p, t, g)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN
    lift, drag = lift_drag_one(fxb + fxe, fzb + fze, alpha)
    return True, d, lift, drag, max(t_u, t_l)


@njit
def direct_full_k(geom, atm, z, v, alpha, elevon, g):
    """(ok, lift, drag, moment, T_max, Mach) of the direct model at (z, v, α, δe) (atmosphere params)."""
    ok, delta, phi, _, mach = freestream_k(atm, z, v)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    ok, lift, drag, mom, t_max = panel_k(geom, mach, alpha, elevon, delta * atm[4], phi * atm[5], g)
    return ok, lift, drag, mom, t_max, mach


@njit
def direct_trimmed_k(geom, atm, z, v, alpha, g):
    """(ok, lift, drag, δe_trim, T_max, Mach) of the direct model trimmed at (z, v, α)."""
    ok, delta, phi, _, mach = freestream_k(atm, z, v)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    ok, d, lift, drag, t_max = trim_k(geom, mach, alpha, delta * atm[4], phi * atm[5], g, 1e-13)
    return ok, lift, drag, d, t_max, mach


def panel_one(geom, m: float, alpha: float, elevon: float, p: float, t: float, g: float):
    """(lift, drag [lbf/ft], moment [ft·lbf/ft], T_max [R]) of :func:`panel_k`.

    Args:
        geom: :func:`geometry` of the vehicle ``(n,)``.
        m: the freestream Mach number [-], > 1.
        alpha: the angle of attack [rad].
        elevon: the elevon deflection [rad].
        p: the freestream pressure [psf].
        t: the freestream temperature [R].
        g: the ratio of specific heats γ [-].

    Raises:
        KernelFallback: where :func:`panel_k` is not ok.
    """
    try:
        ok, lift, drag, mom, t_max = panel_k(geom, float(m), float(alpha), float(elevon), float(p),
                                             float(t), float(g))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return lift, drag, mom, t_max


def trim_one(geom, m: float, alpha: float, p: float, t: float, g: float, xtol: float = 1e-13):
    """(δe_trim [rad], lift, drag [lbf/ft], T_max [R]) of :func:`trim_k`.

    Args:
        geom: :func:`geometry` of the vehicle ``(n,)``.
        m: the freestream Mach number [-], > 1.
        alpha: the angle of attack [rad].
        p: the freestream pressure [psf].
        t: the freestream temperature [R].
        g: the ratio of specific heats γ [-].
        xtol: Newton's tolerance on δe [rad].

    Raises:
        KernelFallback: where :func:`trim_k` is not ok.
    """
    try:
        ok, d, lift, drag, t_max = trim_k(geom, float(m), float(alpha), float(p), float(t), float(g),
                                          float(xtol))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return d, lift, drag, t_max


__all__ = ["TRIM_NEWTON_STEPS", "body_k", "direct_full_k", "direct_trimmed_k", "elevon_k", "geometry",
           "lift_drag_one", "panel_k", "panel_one", "trim_k", "trim_one"]
