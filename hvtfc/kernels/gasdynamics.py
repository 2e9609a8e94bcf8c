"""One oblique shock or Prandtl-Meyer expansion (compiled).

The kernels of :func:`hvtfc.physics.gasdynamics.turn` and
:func:`~hvtfc.physics.gasdynamics.pressure_and_slope`, by the same
relations and the same iterations as the array path: the weak shock's sin²β
from the trigonometric root of the cubic, polished by one Newton step on the
θ-β-M relation in x = sin²β; the inverse Prandtl-Meyer function from Hall's
approximation and two Newton steps in ln M.

Anything unusual gives status ``ok`` False (the Python wrappers
:func:`turn_one` and :func:`pressure_and_slope_one` raise
:class:`~hvtfc.kernels.KernelFallback`): a non-finite input, a stream that
is not supersonic, a deflection at or past π/2, or a cubic with one real
root where θ exceeds θ_max (a detached shock; below θ_max a positive
discriminant is rounding, as the array path also decides).
"""

from __future__ import annotations

import math

from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS, njit
from hvtfc.physics.gasdynamics import NO_TURN as _NO_TURN

NO_TURN = float(_NO_TURN)
_SIXTH_PI = math.pi / 6.0
_HALF_PI = 0.5 * math.pi


@njit
def theta_max_one(m2, g):
    """Largest deflection [rad] of an attached shock at M² = ``m2`` (closed-form β_max)."""
    s2 = ((g + 1) * m2 / 4 - 1 + math.sqrt((g + 1) * (1 + (g - 1) * m2 / 2 + (g + 1) * m2 * m2 / 16))) / (g * m2)
    beta = math.asin(math.sqrt(min(max(s2, 0.0), 1.0)))
    sb = math.sin(beta)
    return math.atan(2.0 / math.tan(beta) * (m2 * sb * sb - 1.0) / (m2 * (g + math.cos(2.0 * beta)) + 2.0))


@njit
def _theta_slope(m2, x, g):
    """(u, w, dθ/dx) of θ(x) = atan(u/w) on the θ-β-M relation in x = sin²β."""
    cot = math.sqrt(max((1.0 - x) / x, 1e-300))
    mx1 = m2 * x - 1.0
    u = 2.0 * cot * mx1
    w = (g + 1.0 - 2.0 * x) * m2 + 2.0
    du = 2.0 * m2 * cot - mx1 / (x * x * cot)
    return u, w, (du * w + 2.0 * m2 * u) / (w * w + u * u)


@njit
def weak_shock_x(m2, theta, g):
    """(ok, sin²β of the weak shock, sin²θ) for M² = ``m2`` and a deflection θ > 0 [rad]."""
    if not theta < _HALF_PI:
        return False, math.nan, math.nan
    st = math.sin(theta)
    s = st * st
    inv = 1.0 / m2
    b = -(1.0 + 2.0 * inv + g * s)
    c = ((g + 1.0) ** 2 / 4.0 + (g - 1.0) * inv) * s + 2.0 * inv + inv * inv
    d = (s - 1.0) * inv * inv
    b3 = b / 3.0
    p = c - b * b3
    q = 2.0 * b3 * b3 * b3 - c * b3 + d
    if 4.0 * p * p * p + 27.0 * q * q > 0.0 and theta > theta_max_one(m2, g):
        return False, math.nan, s  # detached (a positive discriminant below θ_max is rounding)
    r = max(-p / 3.0, 1e-300)
    sr = math.sqrt(r)
    arg = min(1.0, max(-1.0, q / (-2.0 * r * sr)))
    x = 2.0 * sr * math.sin(math.acos(arg) / 3.0 - _SIXTH_PI) - b3
    x = min(1.0, max(inv, x))
    u, w, slope = _theta_slope(m2, x, g)  # one Newton step on θ(x) - θ = 0, as the array path
    if abs(slope) > 1e-12:
        x -= (math.atan(u / w) - theta) / slope
    return True, min(1.0, max(inv, x)), s


@njit
def normal_shock(mn2, g):
    """(P₂/P₁, T₂/T₁, M²_n2) across a shock of normal Mach number squared ``mn2``."""
    t_ratio = ((1.0 + (g - 1.0) / 2.0 * mn2) * (2.0 * g / (g - 1.0) * mn2 - 1.0)) / (
        (g + 1.0) ** 2 / (2.0 * (g - 1.0)) * mn2
    )
    mn2_after = (mn2 + 2.0 / (g - 1.0)) / (2.0 * g / (g - 1.0) * mn2 - 1.0)
    return 1.0 + 2.0 * g / (g + 1.0) * (mn2 - 1.0), t_ratio, mn2_after


@njit
def nu_one(m, g):
    """Prandtl-Meyer angle ν(M) [rad] of a finite supersonic Mach number."""
    k = math.sqrt((g + 1.0) / (g - 1.0))
    r = math.sqrt(m * m - 1.0)
    return k * math.atan(r / k) - math.atan(r)


@njit
def inverse_nu_one(nu, g):
    """Mach number of Prandtl-Meyer angle ν ≥ 0 [rad]; ∞ at or past ν_max."""
    k = math.sqrt((g + 1.0) / (g - 1.0))
    numax = (k - 1.0) * math.pi / 2.0
    if nu >= numax:
        return math.inf
    if nu <= 0.0:
        return 1.0
    kap = (g - 1.0) / 2.0
    y = (nu / numax) ** (2.0 / 3.0)
    m = (1.0 + y * (1.3604 + y * (0.0962 - 0.5127 * y))) / (1.0 + y * (-0.6722 - 0.3278 * y))
    lnm = math.log(max(m, 1.0 + 1e-12))
    for _ in range(2):
        m2 = math.exp(lnm) ** 2
        r = math.sqrt(m2 - 1.0)
        f = k * math.atan(r / k) - math.atan(r) - nu
        lnm = max(lnm - f * (1.0 + kap * m2) / r, 1e-12)
    return math.exp(lnm)


@njit
def expansion_one(m, theta, g):
    """(M₂, P₂/P₁, T₂/T₁) of a Prandtl-Meyer expansion by |θ| (vacuum: ∞, 0, 0)."""
    m_out = inverse_nu_one(nu_one(m, g) + abs(theta), g)
    if math.isinf(m_out):
        return m_out, 0.0, 0.0
    t_ratio = (1.0 + (g - 1.0) / 2.0 * m * m) / (1.0 + (g - 1.0) / 2.0 * m_out * m_out)
    return m_out, t_ratio ** (g / (g - 1.0)), t_ratio


@njit
def turn_k(m, p, t, theta, g):
    """(ok, M₂, P₂, T₂) after turning one stream (M, P, T) by θ [rad]: a shock for θ > 0.

    A stream at vacuum (M = ∞) stays at vacuum, as in the array path; ok is
    False in the cases of the module docstring.
    """
    if not (math.isfinite(p) and math.isfinite(t) and math.isfinite(theta) and m > 1.0):
        return False, math.nan, math.nan, math.nan
    if math.isinf(m):
        return True, m, 0.0, 0.0
    if theta > NO_TURN:
        m2 = m * m
        ok, x, s2 = weak_shock_x(m2, theta, g)
        if not ok:
            return False, math.nan, math.nan, math.nan
        p_ratio, t_ratio, mn2_after = normal_shock(m2 * x, g)
        sin_bt = math.sqrt(x * (1.0 - s2)) - math.sqrt((1.0 - x) * s2)
        return True, math.sqrt(mn2_after) / sin_bt, p * p_ratio, t * t_ratio
    if theta < -NO_TURN:
        m_out, p_ratio, t_ratio = expansion_one(m, theta, g)
        return True, m_out, p * p_ratio, t * t_ratio
    return True, m, p, t


@njit
def pressure_and_slope_k(m, p, theta, g):
    """(ok, P₂, dP₂/dθ [P per rad]) after turning a checked supersonic stream (M, P) by θ."""
    m2 = m * m
    if theta > NO_TURN:
        ok, x, _ = weak_shock_x(m2, theta, g)
        if not ok:
            return False, math.nan, math.nan
        _, _, dtheta_dx = _theta_slope(m2, x, g)
        return True, p * (1.0 + 2.0 * g / (g + 1.0) * (m2 * x - 1.0)), p * 2.0 * g / (g + 1.0) * m2 / dtheta_dx
    if theta < -NO_TURN:
        mo = inverse_nu_one(nu_one(m, g) - theta, g)
        if math.isinf(mo):
            return True, 0.0, 0.0
        b1 = 1.0 + (g - 1.0) / 2.0 * m2
        b2 = 1.0 + (g - 1.0) / 2.0 * mo * mo
        p2 = p * (b1 / b2) ** (g / (g - 1.0))
        dnu = math.sqrt(mo * mo - 1.0) / (mo * b2)
        return True, p2, g * p2 * mo / (b2 * dnu)
    return True, p, g * m2 * p / math.sqrt(m2 - 1.0)


def turn_one(m: float, p: float, t: float, theta: float, g: float) -> tuple[float, float, float]:
    """(M₂, P₂, T₂) of :func:`turn_k`; raises :class:`~hvtfc.kernels.KernelFallback` where it is not ok.

    Args:
        m: the upstream Mach number [-], > 1.
        p: the upstream pressure [psf] (P₂ comes back in the same unit).
        t: the upstream temperature [R] (T₂ likewise).
        theta: the turn [rad], > 0 a compression (shock), < 0 an expansion.
        g: the ratio of specific heats γ [-].
    """
    try:
        ok, m2, p2, t2 = turn_k(float(m), float(p), float(t), float(theta), float(g))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return m2, p2, t2


def pressure_and_slope_one(m: float, p: float, theta: float, g: float) -> tuple[float, float]:
    """(P₂, dP₂/dθ) of :func:`pressure_and_slope_k`; raises KernelFallback where it is not ok.

    Args:
        m: the upstream Mach number [-], > 1.
        p: the upstream pressure [psf] (P₂ in the same unit, dP₂/dθ in it per rad).
        theta: the turn [rad].
        g: the ratio of specific heats γ [-].
    """
    try:
        ok, p2, slope = pressure_and_slope_k(float(m), float(p), float(theta), float(g))
    except FLOAT_ERRORS:
        ok = False
    if not ok:
        raise KernelFallback
    return p2, slope


__all__ = ["expansion_one", "inverse_nu_one", "normal_shock", "nu_one", "pressure_and_slope_k",
           "pressure_and_slope_one", "theta_max_one", "turn_k", "turn_one", "weak_shock_x"]
