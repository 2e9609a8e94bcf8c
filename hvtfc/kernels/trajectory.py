"""One trajectory of the Mach TFC model integrated entirely in compiled code.

The compiled twin of :func:`hvtfc.simulate.fixed_step._rk4_single` for the
``tfc`` aero model (:mod:`hvtfc.kernels.tfc_aero`) with a control known at
every RK4 stage time beforehand (a function of time, or a node history):
the same domain checks as :meth:`hvtfc.dynamics.Dynamics.inside_one`, the
same rates as :mod:`hvtfc.kernels.dynamics` and the same RK4 arithmetic, in
the same order. It stops at the first step whose stages are not all plainly
inside (outside the limits, a fit's domain, a control or rate that is not
finite) and returns that step's index; the caller's array loop redoes the
step from there and reports, exactly as after the float kernel.

Limits enter as :func:`limits_array`: (has limits, α lo, α hi, z lo, z hi,
v lo, v hi, check elevon, δe lo, δe hi, check Mach, M lo, M hi).
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels._jit import model_switch, njit, njit_inline
from hvtfc.kernels.atmosphere import ratios_one
from hvtfc.kernels.dynamics import combine_k
from hvtfc.kernels.tfc_aero import atmosphere_of, point_full_w, point_trimmed_w, work

_INF = math.inf


def limits_array(limits, full_state: bool) -> np.ndarray:
    """A :class:`~hvtfc.dynamics.Limits` (or None) as the compiled domain check takes it.

    Args:
        limits: the domain (α [rad], z [ft], v [ft/s], δe [rad], Mach [-]); None: no check.
        full_state: the model has the elevon as its control (its limit is checked).
    """
    if limits is None:
        return np.array([0.0] + [0.0] * 12)
    vel = limits.velocity or (-_INF, _INF)
    elev = limits.elevon if (full_state and limits.elevon is not None) else None
    mach = limits.mach
    return np.array([1.0, *limits.alpha, *limits.altitude, *vel,
                     1.0 if elev else 0.0, *(elev or (0.0, 0.0)),
                     1.0 if mach else 0.0, *(mach or (0.0, 0.0))], dtype=np.float64)


@njit
def inside_k(lim, atm, x, u, full_state):
    """:meth:`~hvtfc.dynamics.Dynamics.inside_one` on compiled arrays."""
    if lim[0] == 0.0:
        return True
    alpha, z, v = x[3], x[1], x[4]
    if not (lim[1] <= alpha <= lim[2] and lim[3] <= z <= lim[4] and v > 0.0):
        return False
    if not lim[5] <= v <= lim[6]:
        return False
    if full_state and lim[7] != 0.0 and not lim[8] <= u <= lim[9]:
        return False
    if lim[10] != 0.0:
        _, phi = ratios_one(z, atm[2])
        mach = v / (atm[3] * math.sqrt(phi))
        if not lim[11] <= mach <= lim[12]:
            return False
    return True


@njit
def tfc_rates_k(pack, full_state, m, iyy, g, x, u, xdot):
    """(ok, δe [rad], T_max [R], Mach) and ẋ written into ``xdot``: the rates of eq. 2.1 / 2.23."""
    return tfc_rates_w(pack, work(pack), full_state, m, iyy, g, x, u, xdot)


@njit_inline
def _aero_full(pack, W, x, u):
    ok, lift, drag, mom, t_max, mach = point_full_w(pack, W, x[1], x[4], x[3], u)
    return ok, lift, drag, mom, u, x[5], t_max, mach


@njit_inline
def _aero_zero_moment(pack, W, x, u):
    ok, lift, drag, elevon, t_max, mach = point_trimmed_w(pack, W, x[1], x[4], x[3])
    return ok, lift, drag, 0.0, elevon, u, t_max, mach


def _aero_of_state(full_state, pack, W, x, u):
    """(ok, lift, drag, moment, δe, Q, T_max, Mach) at state ``x`` with control ``u`` (a literal
    ``full_state`` compiles one model's fits only: :func:`~hvtfc.kernels._jit.model_switch`)."""
    return _aero_full(pack, W, x, u) if full_state else _aero_zero_moment(pack, W, x, u)


model_switch(_aero_of_state, _aero_full, _aero_zero_moment)


@njit
def tfc_rates_w(pack, W, full_state, m, iyy, g, x, u, xdot):
    """:func:`tfc_rates_k` in the work area ``W`` (:func:`~hvtfc.kernels.tfc_aero.work`)."""
    ok, lift, drag, mom, elevon, q, t_max, mach = _aero_of_state(full_state, pack, W, x, u)
    if not ok:
        return False, elevon, t_max, mach
    v, gam = x[4], x[2] - x[3]
    c, s = math.cos(gam), math.sin(gam)
    xdot[0] = v * c
    xdot[1] = v * s
    xdot[2] = q
    xdot[3] = (g * c - lift / m) / v + q
    xdot[4] = -drag / m - g * s
    if full_state:
        xdot[5] = mom / iyy
    for i in range(xdot.size):
        if not math.isfinite(xdot[i]):
            return False, elevon, t_max, mach
    return True, elevon, t_max, mach


@njit
def _stage(pack, W, atm, full_state, m, iyy, g, lim, x, u, xdot):
    if not (math.isfinite(u) and inside_k(lim, atm, x, u, full_state)):
        return False, 0.0, 0.0, 0.0
    return tfc_rates_w(pack, W, full_state, m, iyy, g, x, u, xdot)


@njit
def integrate_tfc_k(pack, full_state, m, iyy, g, lim, t, ustage, states, controls, rec):
    """RK4 over the nodes ``t`` from ``states[0]``; returns the nodes completed (``t.size`` for all).

    ``ustage[k, 0..3]``: the control at the four stages of step k (row
    ``N - 1``, column 0: at the last node). Fills ``states[k + 1]``,
    ``controls[k]`` and ``rec[k] = (δe, T_max, Mach)`` of every step done.
    """
    nn, n = t.size, states.shape[1]
    W = work(pack)
    atm = atmosphere_of(pack)
    x = states[0].copy()
    xs = np.empty(n)
    k1, k2, k3, k4 = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for k in range(nn - 1):
        tk = t[k]
        h = t[k + 1] - tk
        half = 0.5 * h
        ok, el, tm, ma = _stage(pack, W, atm, full_state, m, iyy, g, lim, x, ustage[k, 0], k1)
        if not ok:
            return k
        for i in range(n):
            xs[i] = x[i] + half * k1[i]
        if not _stage(pack, W, atm, full_state, m, iyy, g, lim, xs, ustage[k, 1], k2)[0]:
            return k
        for i in range(n):
            xs[i] = x[i] + half * k2[i]
        if not _stage(pack, W, atm, full_state, m, iyy, g, lim, xs, ustage[k, 2], k3)[0]:
            return k
        for i in range(n):
            xs[i] = x[i] + h * k3[i]
        if not _stage(pack, W, atm, full_state, m, iyy, g, lim, xs, ustage[k, 3], k4)[0]:
            return k
        combine_k(x, k1, k2, k3, k4, h, x)
        controls[k] = ustage[k, 0]
        rec[k, 0], rec[k, 1], rec[k, 2] = el, tm, ma
        states[k + 1] = x
    k = nn - 1  # the last node: outputs only
    ok, el, tm, ma = _stage(pack, W, atm, full_state, m, iyy, g, lim, x, ustage[k, 0], k1)
    if not ok:
        return k
    controls[k] = ustage[k, 0]
    rec[k, 0], rec[k, 1], rec[k, 2] = el, tm, ma
    return nn


__all__ = ["inside_k", "integrate_tfc_k", "limits_array", "tfc_rates_k", "tfc_rates_w"]
