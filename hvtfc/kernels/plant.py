"""The truth plant's RK4 over one node interval: the dispersed panel model, compiled.

:class:`hvtfc.guidance.plant.Plant` flies the direct panel model in a case's
atmosphere (density scale, temperature offset) with its lift, drag and moment
scaled by the case's factors, in a constant vertical wind, with RK4 steps
finer than the plans' nodes. Its Python loop calls the panel kernels point by
point (four trims per step); :func:`fly_interval_k` runs the same steps, with
the same arithmetic in the same order, in one compiled call.

The kernel decides nothing unusual: it stops at the first step that meets a
case the Python path judges (the plant leaving its domain, an untrimmable or
non-finite point, a non-positive dispersed temperature) and returns how many
steps it completed; the caller flies the rest in Python, which raises what it
always raises there.

Arguments shared by the kernels:

- ``geom``: :func:`hvtfc.kernels.panel.geometry` of the vehicle;
- ``atm``: :func:`hvtfc.kernels.atmosphere.atmosphere_params`;
- ``disp``: (density scale [-], temperature offset [R], lift, drag and moment factors [-]);
- ``veh``: (mass [slug/ft], I_yy [slug·ft²/ft], g [ft/s²], γ [-], α-feedback gain [rad/rad],
  vertical wind [ft/s], positive up);
- ``lim``: (altitude min, max [ft], Mach min, max [-], α min, max [rad]).
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels._jit import njit
from hvtfc.kernels.atmosphere import ratios_one
from hvtfc.kernels.dynamics import combine_k
from hvtfc.kernels.panel import panel_k, trim_k


@njit
def _rates(geom, atm, disp, veh, full_state, s, u, out):
    """ẋ of state ``s`` with control ``u`` (Q, or δe for the full-state model) into ``out``; (ok, Mach)."""
    z, theta, alpha, v = s[1], s[2], s[3], s[4]
    gam = theta - alpha
    cg, sg = math.cos(gam), math.sin(gam)
    ax, az = v * cg, v * sg - veh[5]
    gam_a = math.atan2(az, ax)
    va, alpha_a = math.hypot(ax, az), theta - gam_a
    if not (atm[0] <= z <= atm[1] and math.isfinite(va)):
        return False, math.nan
    delta, phi = ratios_one(z, atm[2])
    p, t = delta * atm[4], phi * atm[5]
    t2 = t + disp[1]
    if not t2 > 0.0:
        return False, math.nan
    p2 = disp[0] * p * t2 / t
    mach = va / (atm[3] * math.sqrt(t2 / atm[5]))
    if full_state:
        ok, lift, drag, mom, _ = panel_k(geom, mach, alpha_a, u, p2, t2, veh[3])
        q, qdot = s[5], mom * disp[4] / veh[1]
    else:
        ok, _, lift, drag, _ = trim_k(geom, mach, alpha_a, p2, t2, veh[3], 1e-13)
        q, qdot = u, 0.0
    if not ok:
        return False, mach
    lift, drag = lift * disp[2], drag * disp[3]
    m, g = veh[0], veh[2]
    ca, sa = math.cos(gam_a), math.sin(gam_a)
    fx, fz = -drag * ca - lift * sa, -drag * sa + lift * ca
    out[0], out[1], out[2] = v * cg, v * sg, q
    out[3] = q - ((-fx * sg + fz * cg) / (m * v) - g * cg / v)
    out[4] = (fx * cg + fz * sg) / m - g * sg
    if full_state:
        out[5] = qdot
    return True, mach


@njit
def _control(veh, full_state, u_plan, alpha_plan, s):
    return u_plan + veh[4] * (s[3] - alpha_plan) if full_state else u_plan


@njit
def _inside(lim, s, mach):
    return (lim[0] <= s[1] <= lim[1] and math.isfinite(s[1]) and lim[2] <= mach <= lim[3]
            and math.isfinite(mach) and lim[4] <= s[3] <= lim[5] and math.isfinite(s[3]))


@njit
def fly_interval_k(geom, atm, disp, veh, lim, full_state, x0, h, steps, u_plan, alpha0, alpha1, out):
    """RK4 steps of length ``h`` [s] from ``x0`` ``(n,)`` holding ``u_plan``; the states after each into
    ``out`` ``(steps, n)``. Returns the steps completed (``steps``: all).

    The full-state model flies δe = ``u_plan`` + gain (α − α_plan), α_plan linear from ``alpha0`` to
    ``alpha1`` over the interval; the zero-moment model flies Q = ``u_plan``. A step stops the kernel
    (and is not written) where a stage point is outside the atmosphere, untrimmable, or has a
    non-positive temperature, where its first stage is outside ``lim``, or where it ends non-finite.
    """
    n = x0.shape[0]
    x = x0.copy()
    k1, k2, k3, k4, xs = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for i in range(steps):
        a0 = alpha0 + (alpha1 - alpha0) * i / steps
        a1 = alpha0 + (alpha1 - alpha0) * (i + 1) / steps
        am = 0.5 * (a0 + a1)
        ok, mach = _rates(geom, atm, disp, veh, full_state, x, _control(veh, full_state, u_plan, a0, x), k1)
        if not ok or not _inside(lim, x, mach):
            return i
        for j in range(n):
            xs[j] = x[j] + 0.5 * h * k1[j]
        ok, _ = _rates(geom, atm, disp, veh, full_state, xs, _control(veh, full_state, u_plan, am, xs), k2)
        if not ok:
            return i
        for j in range(n):
            xs[j] = x[j] + 0.5 * h * k2[j]
        ok, _ = _rates(geom, atm, disp, veh, full_state, xs, _control(veh, full_state, u_plan, am, xs), k3)
        if not ok:
            return i
        for j in range(n):
            xs[j] = x[j] + h * k3[j]
        ok, _ = _rates(geom, atm, disp, veh, full_state, xs, _control(veh, full_state, u_plan, a1, xs), k4)
        if not ok:
            return i
        combine_k(x, k1, k2, k3, k4, h, xs)
        for j in range(n):
            if not math.isfinite(xs[j]):
                return i
        for j in range(n):
            x[j] = xs[j]
            out[i, j] = xs[j]
    return steps


__all__ = ["fly_interval_k"]
