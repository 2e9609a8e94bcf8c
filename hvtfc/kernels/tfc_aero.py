"""The Mach TFC aero model (``tfc``) at one condition (compiled), with its partials.

The kernels of :meth:`hvtfc.aero.surrogate.MachTFCAero.point_full` and
``point_trimmed`` (and of its analytic Jacobians, the ``jac`` of
:meth:`~hvtfc.aero.base.AeroModel.full` / ``trimmed``): the freestream of
:mod:`hvtfc.kernels.atmosphere`, the TFC contraction of
:mod:`hvtfc.kernels.tfc`, δ(z) and φ(z) scaling and the chain rule through
M(z, v).

The model enters as a *pack*, one flat float array built by :func:`make_pack`
(one array crosses from Python to compiled code far faster than a tuple of
them) and read back by :func:`unpack` as views::

    (atm, axes_full, xi_full, axes_temp, xi_temp, axes_trimmed, xi_trimmed, ints, floats)

``atm`` of :func:`~hvtfc.kernels.atmosphere.atmosphere_params`; ``ints`` =
(lift, drag, moment positions in the full fit, upper, lower, smooth
positions in the temperature fit, lift, drag, δe_trim, upper, lower, smooth
positions in the trimmed fit, smooth-temperature flag, strict flags of the
three fits), stored as floats; ``floats`` = (T_SL,). Every kernel returns
``ok`` first: False where the point is outside the atmosphere or a strict
fit's domain, or not finite (the model's array path then decides).
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels._jit import njit
from hvtfc.kernels.atmosphere import freestream_derivs_k, freestream_k
from hvtfc.kernels.tfc import derivatives_k, values_k

_NAN = math.nan
_N_INTS = 16


def make_pack(atm_params, fits, ints, t_sl: float) -> np.ndarray:
    """The flat pack of :func:`unpack` from the atmosphere, three (axes, ξ matrix) pairs, 16 ints, T_SL.

    Args:
        atm_params: :func:`~hvtfc.kernels.atmosphere.atmosphere_params` ``(6,)``.
        fits: the full, temperature and trimmed fits, each ``(axes (d, 5), ξ (∏N, n_outputs))``.
        ints: the 16 positions and flags of the module docstring ``(16,)``.
        t_sl: the sea-level temperature T_SL [R].
    """
    parts = [np.asarray(ints, dtype=np.float64).reshape(_N_INTS), [float(t_sl)],
             np.asarray(atm_params, dtype=np.float64)]
    for axes, xi_t in fits:
        parts += [[axes.shape[0], xi_t.shape[1], xi_t.shape[0]], axes.reshape(-1), xi_t.reshape(-1)]
    return np.ascontiguousarray(np.concatenate([np.asarray(p, dtype=np.float64) for p in parts]))


@njit
def _fit(pack, at):
    d, n_out, rows = int(pack[at]), int(pack[at + 1]), int(pack[at + 2])
    at += 3
    axes = pack[at:at + 5 * d].reshape(d, 5)
    at += 5 * d
    xi = pack[at:at + rows * n_out].reshape(rows, n_out)
    return axes, xi, at + rows * n_out


@njit
def unpack(pack):
    """(atm, axes_full, xi_full, axes_temp, xi_temp, axes_trimmed, xi_trimmed, ints, floats) as views."""
    ints, fl, atm = pack[:_N_INTS], pack[_N_INTS:_N_INTS + 1], pack[_N_INTS + 1:_N_INTS + 7]
    ax_f, xi_f, at = _fit(pack, _N_INTS + 7)
    ax_t, xi_t, at = _fit(pack, at)
    ax_r, xi_r, at = _fit(pack, at)
    return atm, ax_f, xi_f, ax_t, xi_t, ax_r, xi_r, ints, fl


@njit
def _t_ratio(vals, ints, at, smooth):
    iu, il, ism = int(ints[at]), int(ints[at + 1]), int(ints[at + 2])
    if smooth:
        return vals[ism], ism
    return (vals[iu], iu) if vals[iu] >= vals[il] else (vals[il], il)


@njit
def point_full_k(pack, z, v, alpha, elevon):
    """(ok, lift, drag [lbf/ft], moment [ft·lbf/ft], T_max [R], Mach) of the full-state fits."""
    atm, ax_f, xi_f, ax_t, xi_t, _, _, ints, fl = unpack(pack)
    ok, delta, phi, _, mach = freestream_k(atm, z, v)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    ok, f = values_k(ax_f, xi_f, np.array([mach, alpha, elevon]), ints[13] != 0)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    ok, t = values_k(ax_t, xi_t, np.array([mach, alpha]), ints[14] != 0)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    tr, _ = _t_ratio(t, ints, 3, ints[12] != 0)
    return (True, delta * f[int(ints[0])], delta * f[int(ints[1])], delta * f[int(ints[2])],
            phi * fl[0] * tr, mach)


@njit
def point_trimmed_k(pack, z, v, alpha):
    """(ok, lift, drag [lbf/ft], δe_trim [rad], T_max [R], Mach) of the trimmed fit."""
    atm, _, _, _, _, ax_r, xi_r, ints, fl = unpack(pack)
    ok, delta, phi, _, mach = freestream_k(atm, z, v)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    ok, r = values_k(ax_r, xi_r, np.array([mach, alpha]), ints[15] != 0)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    tr, _ = _t_ratio(r, ints, 9, ints[12] != 0)
    return (True, delta * r[int(ints[6])], delta * r[int(ints[7])], r[int(ints[8])],
            phi * fl[0] * tr, mach)


@njit
def full_jac_k(pack, z, v, alpha, elevon):
    """(ok, values (lift, drag, moment, T_max), jac ``(4, 4)`` over (z, v, α, δe), Mach)."""
    atm, ax_f, xi_f, ax_t, xi_t, _, _, ints, fl = unpack(pack)
    vals, jac = np.full(4, np.nan), np.zeros((4, 4))
    ok, delta, phi, mach, ddz, dphidz, dmdz, dmdv = freestream_derivs_k(atm, z, v)
    if not ok:
        return False, vals, jac, mach
    ok, f, fg, _ = derivatives_k(ax_f, xi_f, np.array([mach, alpha, elevon]), ints[13] != 0, 1)
    if not ok:
        return False, vals, jac, mach
    ok, t, tg, _ = derivatives_k(ax_t, xi_t, np.array([mach, alpha]), ints[14] != 0, 1)
    if not ok:
        return False, vals, jac, mach
    for r in range(3):
        i = int(ints[r])
        vals[r] = delta * f[i]
        jac[r, 0] = ddz * f[i] + delta * fg[i, 0] * dmdz
        jac[r, 1] = delta * fg[i, 0] * dmdv
        jac[r, 2] = delta * fg[i, 1]
        jac[r, 3] = delta * fg[i, 2]
    tr, it = _t_ratio(t, ints, 3, ints[12] != 0)
    ts = fl[0]
    vals[3] = phi * ts * tr
    jac[3, 0] = ts * (dphidz * tr + phi * tg[it, 0] * dmdz)
    jac[3, 1] = ts * phi * tg[it, 0] * dmdv
    jac[3, 2] = ts * phi * tg[it, 1]
    return True, vals, jac, mach


@njit
def trimmed_jac_k(pack, z, v, alpha):
    """(ok, values (lift, drag, δe_trim, T_max), jac ``(4, 3)`` over (z, v, α), Mach)."""
    atm, _, _, _, _, ax_r, xi_r, ints, fl = unpack(pack)
    vals, jac = np.full(4, np.nan), np.zeros((4, 3))
    ok, delta, phi, mach, ddz, dphidz, dmdz, dmdv = freestream_derivs_k(atm, z, v)
    if not ok:
        return False, vals, jac, mach
    ok, r, rg, _ = derivatives_k(ax_r, xi_r, np.array([mach, alpha]), ints[15] != 0, 1)
    if not ok:
        return False, vals, jac, mach
    for row in range(2):
        i = int(ints[6 + row])
        vals[row] = delta * r[i]
        jac[row, 0] = ddz * r[i] + delta * rg[i, 0] * dmdz
        jac[row, 1] = delta * rg[i, 0] * dmdv
        jac[row, 2] = delta * rg[i, 1]
    ie = int(ints[8])
    vals[2] = r[ie]
    jac[2, 0], jac[2, 1], jac[2, 2] = rg[ie, 0] * dmdz, rg[ie, 0] * dmdv, rg[ie, 1]
    tr, it = _t_ratio(r, ints, 9, ints[12] != 0)
    ts = fl[0]
    vals[3] = phi * ts * tr
    jac[3, 0] = ts * (dphidz * tr + phi * rg[it, 0] * dmdz)
    jac[3, 1] = ts * phi * rg[it, 0] * dmdv
    jac[3, 2] = ts * phi * rg[it, 1]
    return True, vals, jac, mach


__all__ = ["full_jac_k", "make_pack", "point_full_k", "point_trimmed_k", "trimmed_jac_k", "unpack"]
