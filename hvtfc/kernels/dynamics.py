"""Equations of motion for one state in float arithmetic (docs/model.md §7).

The single-point twins of :mod:`hvtfc.dynamics`: the point-mass rates both
models share, the full-state and zero-moment rates given an aero model's
single-point function, and one RK4 step. They run the same arithmetic, in
the same order, as the array path (:meth:`hvtfc.dynamics.Dynamics.evaluate_rows`
and :func:`hvtfc.dynamics.rk4.rk4_step`), so a trajectory or a rollout gives
the same numbers either way; the array path is the reference.

States are sequences of floats in the order (x [ft], z [ft], θ [rad],
α [rad], v [ft/s][, Q [rad/s]]); rates are lists in the same order, per
second. This module imports nothing of the models: the aero model's
``point_full``/``point_trimmed`` is passed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from hvtfc.errors import DomainError, InputError
from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import model_switch, njit, njit_inline
from hvtfc.kernels.tfc_aero import full_jac_w, trimmed_jac_w, work

# state indices (those of hvtfc.dynamics)
_IX, _IZ, _ITHETA, _IALPHA, _IV, _IQ = range(6)

#: what a rates function may raise where the array path raises its own error or gives
#: NaN (float arithmetic raises on v = 0 or cos(inf)); :func:`rk4_one` turns it into
#: :class:`KernelFallback`
_FAILURES = (DomainError, InputError, ArithmeticError, ValueError)

Rates = Callable[[int, Sequence[float]], tuple[list[float], object]]
"""``rates(stage, x) -> (ẋ, info)``: the rates at one state for RK4 stage 0..3."""


def point_mass_rates(x, q: float, lift: float, drag: float, m: float, g: float) -> list[float]:
    """ẋ, ż, θ̇, α̇, v̇ at one state: lift, drag [lbf/ft], m [slug/ft], g [ft/s²], q = θ̇ [rad/s].

    Args:
        x: one state as floats (x, z [ft], θ, α [rad], v [ft/s], and Q [rad/s] for the full state).
        q: pitch rate [rad/s].
        lift: lift [lbf/ft].
        drag: drag [lbf/ft].
        m: mass [slug/ft].
        g: gravity [ft/s²].
    """
    v, gam = x[_IV], x[_ITHETA] - x[_IALPHA]
    c, s = math.cos(gam), math.sin(gam)
    return [v * c, v * s, q, (g * c - lift / m) / v + q, -drag / m - g * s]


def full_state_rates(point_full, m: float, iyy: float, g: float, x, u: float):
    """Full-state rates (eq. 2.1) at one state and elevon ``u`` [rad].

    ``point_full(z, v, α, δe) -> (lift, drag, moment, T_max, Mach)`` is the
    aero model's single-point function. Returns (ẋ as a list of six floats,
    (δe [rad], T_max [R], Mach)); raises what ``point_full`` raises.

    Args:
        point_full: the aero model's :meth:`~hvtfc.aero.AeroModel.point_full`.
        m: mass [slug/ft].
        iyy: pitch inertia [slug ft²/ft].
        g: gravity [ft/s²].
        x: one state as floats (x, z [ft], θ, α [rad], v [ft/s], and Q [rad/s] for the full state).
        u: elevon [rad].
    """
    lift, drag, mom, t_max, mach = point_full(x[_IZ], x[_IV], x[_IALPHA], u)
    rates = point_mass_rates(x, x[_IQ], lift, drag, m, g)
    rates.append(mom / iyy)
    return rates, (u, t_max, mach)


def zero_moment_rates(point_trimmed, m: float, g: float, x, u: float):
    """Zero-moment rates (eq. 2.23) at one state and pitch rate ``u`` [rad/s].

    ``point_trimmed(z, v, α) -> (lift, drag, δe_trim, T_max, Mach)``. Returns
    (ẋ as a list of five floats, (δe_trim [rad], T_max [R], Mach)).

    Args:
        point_trimmed: the aero model's :meth:`~hvtfc.aero.AeroModel.point_trimmed`.
        m: mass [slug/ft].
        g: gravity [ft/s²].
        x: one state as floats (x, z [ft], θ, α [rad], v [ft/s], and Q [rad/s] for the full state).
        u: pitch rate [rad/s].
    """
    lift, drag, elevon, t_max, mach = point_trimmed(x[_IZ], x[_IV], x[_IALPHA])
    return point_mass_rates(x, u, lift, drag, m, g), (elevon, t_max, mach)


def rates_at(rates: Rates, x, stage: int = 0):
    """``rates(stage, x)`` alone (an output node), raising :class:`KernelFallback` where :func:`rk4_one` would.

    Args:
        rates: the rate function ``rates(stage, x)``.
        x: one state as floats (x, z [ft], θ, α [rad], v [ft/s], and Q [rad/s] for the full state).
        stage: the RK4 stage index (0 for an output node).
    """
    try:
        return rates(stage, x)
    except _FAILURES as exc:
        raise KernelFallback(str(exc)) from exc


def rk4_one(rates: Rates, x, dt: float) -> tuple[list[float], object]:
    """One classical RK4 step of ``dt`` [s] from one state (floats).

    ``rates(stage, x)`` gives the rates at stage 0..3 (at t, t + dt/2,
    t + dt/2, t + dt; the stage index lets a caller evaluate a control law
    there). The same arithmetic, in the same order, as
    :func:`hvtfc.dynamics.rk4.rk4_step`. Returns (x⁺, the info of stage 0).

    Raises:
        KernelFallback: a stage raised (an aero domain error, a float error)
            or itself asked for the array path.

    Args:
        rates: the rate function ``rates(stage, x)``.
        x: one state as floats (x, z [ft], θ, α [rad], v [ft/s], and Q [rad/s] for the full state).
        dt: step [s].
    """
    half = 0.5 * dt
    try:
        k1, info = rates(0, x)
        k2, _ = rates(1, [a + half * b for a, b in zip(x, k1)])
        k3, _ = rates(2, [a + half * b for a, b in zip(x, k2)])
        k4, _ = rates(3, [a + dt * b for a, b in zip(x, k3)])
    except _FAILURES as exc:
        raise KernelFallback(str(exc)) from exc
    sixth = dt / 6.0
    return [a + sixth * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)], info




# -- compiled: the Mach TFC model's rates, Jacobians and RK4 step ------------------


@njit
def combine_k(x, k1, k2, k3, k4, dt, out):
    """``out = x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`` elementwise (``out`` may be ``x``): the compiled
    kernels' one RK4 combination (:func:`hvtfc.dynamics.rk4.combine` for arrays)."""
    sixth = dt / 6.0
    for i in range(x.size):
        out[i] = x[i] + sixth * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i])


@njit_inline
def _rows_full(pack, W, x, u):
    return full_jac_w(pack, W, x[_IZ], x[_IV], x[_IALPHA], u)[0], x[_IQ]


@njit_inline
def _rows_zero_moment(pack, W, x, u):
    return trimmed_jac_w(pack, W, x[_IZ], x[_IV], x[_IALPHA])[0], u


def _jacobian_rows_of_state(full_state, pack, W, x, u):
    """(ok, Q [rad/s]): the model's aero values and Jacobian rows at ``x``, ``u`` into ``W`` (a
    literal ``full_state`` compiles one model's fits only: :func:`~hvtfc.kernels._jit.model_switch`)."""
    return _rows_full(pack, W, x, u) if full_state else _rows_zero_moment(pack, W, x, u)


model_switch(_jacobian_rows_of_state, _rows_full, _rows_zero_moment)


@njit_inline
def tfc_field_w(pack, W, full_state, m, iyy, g, x, u, f, fx, fu):
    """ẋ, ∂ẋ/∂x, ∂ẋ/∂u of eq. 2.1 (``full_state``) or 2.23 with the Mach TFC model ``pack``
    (work area ``W`` of :func:`~hvtfc.kernels.tfc_aero.work`), into f, fx, fu.

    The point-mass rows are the arithmetic of :func:`hvtfc.dynamics.models._point_mass_jacobian`.
    Returns ok (False outside the fits or the atmosphere: the array path decides).
    """
    fx[:, :] = 0.0
    fu[:, :] = 0.0
    ok, q = _jacobian_rows_of_state(full_state, pack, W, x, u)
    if not ok:
        return False
    lift, drag = W[0], W[1]  # the values, then the Jacobian rows (4 each) from W[4]
    v, gam = x[_IV], x[_ITHETA] - x[_IALPHA]
    c, s = math.cos(gam), math.sin(gam)
    f[_IX], f[_IZ], f[_ITHETA] = v * c, v * s, q
    f[_IALPHA] = (g * c - lift / m) / v + q
    f[_IV] = -drag / m - g * s
    fx[_IX, _ITHETA] = -v * s
    fx[_IX, _IALPHA] = v * s
    fx[_IX, _IV] = c
    fx[_IZ, _ITHETA] = v * c
    fx[_IZ, _IALPHA] = -v * c
    fx[_IZ, _IV] = s
    fx[_IALPHA, _IZ] = -W[4] / (m * v)
    fx[_IALPHA, _ITHETA] = -g * s / v
    fx[_IALPHA, _IALPHA] = g * s / v - W[6] / (m * v)
    fx[_IALPHA, _IV] = -(g * c - lift / m) / v**2 - W[5] / (m * v)
    fx[_IV, _IZ] = -W[8] / m
    fx[_IV, _ITHETA] = -g * c
    fx[_IV, _IALPHA] = g * c - W[10] / m
    fx[_IV, _IV] = -W[9] / m
    if full_state:
        f[_IQ] = W[2] / iyy
        fx[_ITHETA, _IQ] = 1.0
        fx[_IALPHA, _IQ] = 1.0
        fx[_IQ, _IZ] = W[12] / iyy
        fx[_IQ, _IALPHA] = W[14] / iyy
        fx[_IQ, _IV] = W[13] / iyy
        fu[_IALPHA, 0] = -W[7] / (m * v)
        fu[_IV, 0] = -W[11] / m
        fu[_IQ, 0] = W[15] / iyy
    else:
        fu[_ITHETA, 0] = 1.0
        fu[_IALPHA, 0] = 1.0
    return True


@njit_inline
def _chain_into(fx, fu, kx, ku, cdt, nkx, nku):
    """(f_x (I + c dt kx), f_x c dt ku + f_u) into ``nkx``, ``nku``: one stage's Jacobians from the previous stage's."""
    n = fx.shape[0]
    for i in range(n):
        for j in range(n):
            acc = fx[i, j]
            for p in range(n):
                acc += fx[i, p] * (cdt * kx[p, j])
            nkx[i, j] = acc
        acc = 0.0
        for p in range(n):
            acc += fx[i, p] * (cdt * ku[p, 0])
        nku[i, 0] = acc + fu[i, 0]


@njit
def rk4_work(n):
    """Work arrays of :func:`tfc_rk4_into` for ``n`` states: allocated once per compiled loop."""
    return (np.empty(n), np.empty((n, n)), np.empty((n, 1)), np.empty((2, n, n)), np.empty((2, n, 1)),
            np.empty(n), np.empty(n), np.empty((n, n)), np.empty((n, 1)))


@njit
def tfc_rk4_k(pack, full_state, m, iyy, g, x, u, dt):
    """(ok, x⁺, ∂x⁺/∂x, ∂x⁺/∂u) of one RK4 step with u held: :func:`hvtfc.dynamics.rk4.rk4_step`
    at order 1 (the stage Jacobians chained, kx_i = f_x,i (I + c dt kx_(i-1)))."""
    n = x.size
    xn, big_fx, big_fu = np.full(n, np.nan), np.zeros((n, n)), np.zeros((n, 1))
    ok = tfc_rk4_into(pack, work(pack), rk4_work(n), full_state, m, iyy, g, x, u, dt, xn, big_fx, big_fu)
    if not ok:
        xn[:], big_fx[:, :], big_fu[:, :] = np.nan, 0.0, 0.0
    return ok, xn, big_fx, big_fu


@njit
def tfc_rk4_into(pack, W, wk, full_state, m, iyy, g, x, u, dt, xn, big_fx, big_fu):
    """:func:`tfc_rk4_k` into ``xn``, ``big_fx``, ``big_fu``; returns ok.

    ``W``: :func:`~hvtfc.kernels.tfc_aero.work`; ``wk``: :func:`rk4_work`. When not ok the
    outputs are left untouched.
    """
    n = x.size
    f, fx, fu, kx2, ku2, xs, inc, incx, incu = wk
    for i in range(n):
        xs[i] = x[i]
        inc[i] = 0.0
        incu[i, 0] = 0.0
        for j in range(n):
            incx[i, j] = 0.0
    cur = 0
    for st in range(4):
        cdt = (0.0 if st == 0 else (1.0 if st == 3 else 0.5)) * dt
        w = 1.0 if st == 0 or st == 3 else 2.0
        if st > 0:
            for i in range(n):
                xs[i] = x[i] + cdt * f[i]
        if not tfc_field_w(pack, W, full_state, m, iyy, g, xs, u, f, fx, fu):
            return False
        nxt = 1 - cur
        kx, ku = kx2[nxt], ku2[nxt]
        if st == 0:  # element by element: an array assignment compiles numba's shape-mismatch message
            for i in range(n):
                ku[i, 0] = fu[i, 0]
                for j in range(n):
                    kx[i, j] = fx[i, j]
        else:
            _chain_into(fx, fu, kx2[cur], ku2[cur], cdt, kx, ku)
        cur = nxt
        for i in range(n):  # k1 + 2 k2 + 2 k3 + k4, summed in that order
            inc[i] += f[i] if w == 1.0 else w * f[i]
            incu[i, 0] += ku[i, 0] if w == 1.0 else w * ku[i, 0]
            for j in range(n):
                incx[i, j] += kx[i, j] if w == 1.0 else w * kx[i, j]
    sixth = dt / 6.0
    for i in range(n):
        xn[i] = x[i] + sixth * inc[i]
        big_fu[i, 0] = sixth * incu[i, 0]
        for j in range(n):
            big_fx[i, j] = (1.0 if i == j else 0.0) + sixth * incx[i, j]
    return True


__all__ = ["combine_k", "full_state_rates", "point_mass_rates", "rates_at", "rk4_one",
           "rk4_work", "tfc_field_w", "tfc_rk4_into", "tfc_rk4_k", "zero_moment_rates"]
