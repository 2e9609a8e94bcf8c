"""US 1976 atmosphere and freestream at one altitude (compiled).

The kernels of :meth:`hvtfc.physics.atmosphere.Atmosphere.ratios`,
:meth:`~hvtfc.physics.atmosphere.Atmosphere.dratios_dz` and
:meth:`~hvtfc.physics.atmosphere.Atmosphere.freestream`, from the same
layer table. :func:`ratios_one` and :func:`dratios_one` do not check the
altitude; :func:`freestream_k` does (status ``ok`` False: outside the
atmosphere's range or not finite) and :func:`freestream_one` raises
:class:`~hvtfc.kernels.KernelFallback` there.

The atmosphere enters compiled code as :func:`atmosphere_params`, a float
array ``(z_min, z_max, earth radius, a_SL, P_SL, T_SL)``.
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS, njit, njit_inline
from hvtfc.physics import atmosphere as _atm

_H_BASE = np.ascontiguousarray(_atm._H_BASE_KM, dtype=np.float64)
_LAPSE = np.ascontiguousarray(_atm._LAPSE_K_PER_KM, dtype=np.float64)
_T_BASE = np.ascontiguousarray(_atm._T_BASE_K, dtype=np.float64)
_P_BASE = np.ascontiguousarray(_atm._P_BASE, dtype=np.float64)
_T_SL_K = float(_atm._T_SL_K)
_GMR = float(_atm._GMR_K_PER_KM)
_FT_PER_KM = float(_atm._FT_PER_KM)
_N_LAYERS = _H_BASE.size


def atmosphere_params(atm) -> np.ndarray:
    """The atmosphere as compiled kernels take it: (z_min, z_max, R_earth [ft], a_SL, P_SL, T_SL).

    Args:
        atm: the :class:`~hvtfc.physics.atmosphere.Atmosphere` (range [ft], sea-level
            a [ft/s], P [psf], T [R]).
    """
    return np.array([atm.z_min_ft, atm.z_max_ft, atm.earth_radius_ft, atm.a_sl, atm.p_sl, atm.t_sl],
                    dtype=np.float64)


@njit
def _layer(h_km):
    i = 0
    for k in range(1, _N_LAYERS):  # searchsorted(side="right") - 1, clipped
        if _H_BASE[k] <= h_km:
            i = k
    return i


@njit
def ratios_one(z, earth_radius_ft):
    """δ = P/P_SL and φ = T/T_SL at one geometric altitude z [ft] (no range check)."""
    h_km = earth_radius_ft * z / (earth_radius_ft + z) / _FT_PER_KM
    i = _layer(h_km)
    dh = h_km - _H_BASE[i]
    lapse, t_b = _LAPSE[i], _T_BASE[i]
    temp = t_b + lapse * dh
    if lapse == 0.0:
        delta = _P_BASE[i] * math.exp(-_GMR * dh / t_b)
    else:
        delta = _P_BASE[i] * (t_b / temp) ** (_GMR / lapse)
    return delta, temp / _T_SL_K


@njit_inline
def dratios_one(z, delta, phi, earth_radius_ft):
    """dδ/dz and dφ/dz [1/ft] at one altitude z [ft], given δ and φ there."""
    r = earth_radius_ft
    dh_dz = (r / (r + z)) ** 2 / _FT_PER_KM
    i = _layer(r * z / (r + z) / _FT_PER_KM)
    return -delta * _GMR / (phi * _T_SL_K) * dh_dz, _LAPSE[i] / _T_SL_K * dh_dz


@njit
def freestream_k(params, z, v):
    """(ok, δ, φ, a [ft/s], Mach) at altitude z [ft] and speed v [ft/s]; ok False outside or not finite."""
    if not (params[0] <= z <= params[1] and math.isfinite(v)):
        return False, math.nan, math.nan, math.nan, math.nan
    delta, phi = ratios_one(z, params[2])
    a = params[3] * math.sqrt(phi)
    return True, delta, phi, a, v / a


@njit
def freestream_derivs_k(params, z, v):
    """(ok, δ, φ, Mach, dδ/dz, dφ/dz, ∂M/∂z, ∂M/∂v): the freestream with its derivatives."""
    ok, delta, phi, a, mach = freestream_k(params, z, v)
    if not ok:
        return False, delta, phi, mach, math.nan, math.nan, math.nan, math.nan
    ddz, dphidz = dratios_one(z, delta, phi, params[2])
    return True, delta, phi, mach, ddz, dphidz, -0.5 * mach / phi * dphidz, 1.0 / a


@njit
def freestream_second_k(params, z, v):
    """:func:`freestream_derivs_k` with the second partials: (ok, δ, φ, M, δ_z, φ_z, M_z, M_v, δ_zz, φ_zz, M_zz,
    M_zv) at altitude z [ft] and speed v [ft/s] (per ft and ft/s; M_vv is 0).

    With h the geopotential altitude, h_z = (R/(R + z))² [km/ft] and h_zz = −2 R²/(R + z)³ [km/ft²]:
    φ_zz = λ/T_SL h_zz, δ_zz = −g₀M/(R T_SL) (δ_z h_z/φ − δ φ_z h_z/φ² + δ h_zz/φ), and from
    M = v/(a_SL √φ): M_zz = −(M_z φ_z + M φ_zz)/(2φ) + M φ_z²/(2φ²), M_zv = −M_v φ_z/(2φ).
    Inside a layer; at a layer base the lapse rate of the layer above is used.
    """
    ok, delta, phi, mach, ddz, dphidz, dmdz, dmdv = freestream_derivs_k(params, z, v)
    if not ok:
        return False, delta, phi, mach, ddz, dphidz, dmdz, dmdv, math.nan, math.nan, math.nan, math.nan
    r = params[2]
    h_z = (r / (r + z)) ** 2 / _FT_PER_KM
    h_zz = -2.0 * r * r / (r + z) ** 3 / _FT_PER_KM
    i = _layer(r * z / (r + z) / _FT_PER_KM)
    phi_zz = _LAPSE[i] / _T_SL_K * h_zz
    k = _GMR / _T_SL_K
    delta_zz = -k * (ddz * h_z / phi - delta * dphidz * h_z / phi**2 + delta * h_zz / phi)
    mach_zz = -(dmdz * dphidz + mach * phi_zz) / (2.0 * phi) + mach * dphidz**2 / (2.0 * phi**2)
    mach_zv = -dmdv * dphidz / (2.0 * phi)
    return True, delta, phi, mach, ddz, dphidz, dmdz, dmdv, delta_zz, phi_zz, mach_zz, mach_zv


@njit
def mach_batch_k(params, z, v):
    """(ok, Mach, ∂M/∂z [1/ft], ∂M/∂v [s/ft]) of a batch of altitudes z [ft] and speeds v [ft/s].

    ``ok`` is False (the rest unfinished) when a row is outside the atmosphere's range or not finite.
    """
    n = z.shape[0]
    mach, dmdz, dmdv = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        ok, _, _, mach[i], _, _, dmdz[i], dmdv[i] = freestream_derivs_k(params, z[i], v[i])
        if not ok:
            return False, mach, dmdz, dmdv
    return True, mach, dmdz, dmdv


def mach_and_partials(atm, z, v) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mach and its partials ∂M/∂z [1/ft], ∂M/∂v [s/ft] at altitudes z [ft] and speeds v [ft/s] (1-D).

    Args:
        atm: the :class:`~hvtfc.physics.atmosphere.Atmosphere`.
        z: geometric altitudes ``(R,)`` [ft].
        v: airspeeds ``(R,)`` [ft/s].

    The batch runs in :func:`mach_batch_k`; where it cannot finish, the array path
    (:meth:`~hvtfc.physics.atmosphere.Atmosphere.freestream`) evaluates the whole batch and
    returns or raises what it always does.
    """
    z = np.ascontiguousarray(z, dtype=np.float64)
    v = np.ascontiguousarray(v, dtype=np.float64)
    try:
        ok, mach, dmdz, dmdv = mach_batch_k(atmosphere_params(atm), z, v)
    except FLOAT_ERRORS:  # only when the kernels run as Python (NUMBA_DISABLE_JIT)
        ok = False
    if ok:
        return mach, dmdz, dmdv
    fs = atm.freestream(z, v, derivatives=True)
    return fs.mach, fs.dmach_dz, fs.dmach_dv


def freestream_one(atm, z: float, v: float) -> tuple[float, float, float, float]:
    """(δ, φ, a [ft/s], Mach) at one altitude z [ft] and speed v [ft/s] of ``atm``.

    Args:
        atm: the :class:`~hvtfc.physics.atmosphere.Atmosphere`.
        z: geometric altitude [ft].
        v: airspeed [ft/s].

    Raises:
        KernelFallback: z outside the atmosphere's range or v not finite (the
            array path names the error).
    """
    z, v = float(z), float(v)
    if not (atm.z_min_ft <= z <= atm.z_max_ft and math.isfinite(v)):
        raise KernelFallback
    try:  # freestream_k's arithmetic without building the parameter array
        delta, phi = ratios_one(z, atm.earth_radius_ft)
        a = atm.a_sl * math.sqrt(phi)
        return delta, phi, a, v / a
    except FLOAT_ERRORS as exc:
        raise KernelFallback from exc


__all__ = [
    "atmosphere_params",
    "dratios_one",
    "freestream_derivs_k",
    "freestream_k",
    "freestream_one",
    "freestream_second_k",
    "mach_and_partials",
    "mach_batch_k",
    "ratios_one",
]
