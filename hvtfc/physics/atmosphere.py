"""US Standard Atmosphere 1976, geometric altitude in ft.

Valid from sea level to 86 km geometric (282,152 ft), the seven layers below
the mesopause. Geometric altitude is converted to geopotential with the
Earth radius of the 1976 standard (20,855,531 ft). Ratios are computed from
the standard's SI layer table (they are unit free) and returned against the
sea-level values passed in, so the English constants come from the config.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from hvtfc._checks import as_finite_array, check_range

# Layer table of the 1976 standard (geopotential km, K/km, K); these are the
# definition of the standard, not model parameters.
_H_BASE_KM = np.array([0.0, 11.0, 20.0, 32.0, 47.0, 51.0, 71.0])
_LAPSE_K_PER_KM = np.array([-6.5, 0.0, 1.0, 2.8, 0.0, -2.8, -2.0])
_T_SL_K = 288.15
_GMR_K_PER_KM = 34.163195  # g0 * M0 / R*, K/km
_FT_PER_KM = 1000.0 / 0.3048


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    """Base temperature (K) and pressure ratio of every layer."""
    t_base = np.empty_like(_H_BASE_KM)
    p_base = np.empty_like(_H_BASE_KM)
    t_base[0], p_base[0] = _T_SL_K, 1.0
    for i in range(1, len(_H_BASE_KM)):
        dh = _H_BASE_KM[i] - _H_BASE_KM[i - 1]
        lapse = _LAPSE_K_PER_KM[i - 1]
        t_base[i] = t_base[i - 1] + lapse * dh
        if lapse == 0.0:
            p_base[i] = p_base[i - 1] * np.exp(-_GMR_K_PER_KM * dh / t_base[i - 1])
        else:
            p_base[i] = p_base[i - 1] * (t_base[i - 1] / t_base[i]) ** (_GMR_K_PER_KM / lapse)
    return t_base, p_base


_T_BASE_K, _P_BASE = _layer_bases()
_H_BASE_LIST, _LAPSE_LIST = _H_BASE_KM.tolist(), _LAPSE_K_PER_KM.tolist()
_T_BASE_LIST, _P_BASE_LIST = _T_BASE_K.tolist(), _P_BASE.tolist()


@dataclass(frozen=True)
class Atmosphere:
    """The standard atmosphere with the sea-level constants of the config.

    Attributes:
        gamma: ratio of specific heats [-].
        p_sl: sea-level pressure [psf].
        t_sl: sea-level temperature [R].
        a_sl: sea-level speed of sound [ft/s].
        earth_radius_ft: radius for geometric-to-geopotential conversion [ft].
        z_min_ft, z_max_ft: the valid geometric altitude range [ft].
    """

    gamma: float = 1.4
    p_sl: float = 2116.22
    t_sl: float = 518.67
    a_sl: float = 1116.45
    earth_radius_ft: float = 20_855_531.0
    z_min_ft: float = 0.0
    z_max_ft: float = 282_152.0

    def ratios(self, altitude_ft) -> tuple[np.ndarray, np.ndarray]:
        """Pressure ratio δ = P/P_SL and temperature ratio φ = T/T_SL.

        Args:
            altitude_ft: geometric altitude [ft], any shape.

        Raises:
            InputError: a non-finite altitude.
            DomainError: an altitude outside [z_min_ft, z_max_ft].
        """
        z = as_finite_array(altitude_ft, "altitude_ft")
        if z.size == 1:
            return self._ratios_one(z)
        check_range(z, "altitude_ft", self.z_min_ft, self.z_max_ft, "ft")
        h_km = (self.earth_radius_ft * z / (self.earth_radius_ft + z)) / _FT_PER_KM
        layer = np.clip(np.searchsorted(_H_BASE_KM, h_km, side="right") - 1, 0, len(_H_BASE_KM) - 1)
        dh = h_km - _H_BASE_KM[layer]
        lapse = _LAPSE_K_PER_KM[layer]
        t_b = _T_BASE_K[layer]
        temp = t_b + lapse * dh
        iso = lapse == 0.0
        safe_lapse = np.where(iso, 1.0, lapse)
        p_grad = (t_b / temp) ** (_GMR_K_PER_KM / safe_lapse)
        p_iso = np.exp(-_GMR_K_PER_KM * dh / t_b)
        delta = _P_BASE[layer] * np.where(iso, p_iso, p_grad)
        phi = temp / _T_SL_K
        return delta, phi

    def _ratios_one(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The same relations for one altitude in scalar arithmetic (the trajectory hot path)."""
        zf = float(z.reshape(-1)[0])
        if not self.z_min_ft <= zf <= self.z_max_ft:
            check_range(z, "altitude_ft", self.z_min_ft, self.z_max_ft, "ft")
        delta, phi = self.ratios_scalar(zf)
        shape = z.shape
        return np.full(shape, delta), np.full(shape, phi)

    def ratios_scalar(self, zf: float) -> tuple[float, float]:
        """δ and φ at one altitude [ft] inside the range, as floats (no checks)."""
        h_km = self.earth_radius_ft * zf / (self.earth_radius_ft + zf) / _FT_PER_KM
        i = min(max(bisect.bisect_right(_H_BASE_LIST, h_km) - 1, 0), len(_H_BASE_LIST) - 1)
        dh = h_km - _H_BASE_LIST[i]
        lapse, t_b = _LAPSE_LIST[i], _T_BASE_LIST[i]
        temp = t_b + lapse * dh
        if lapse == 0.0:
            delta = _P_BASE_LIST[i] * math.exp(-_GMR_K_PER_KM * dh / t_b)
        else:
            delta = _P_BASE_LIST[i] * (t_b / temp) ** (_GMR_K_PER_KM / lapse)
        return delta, temp / _T_SL_K

    def __call__(self, altitude_ft) -> dict[str, np.ndarray]:
        """Every atmospheric quantity at a geometric altitude [ft].

        Returns a dict with ``delta`` (P/P_SL), ``phi`` (T/T_SL), ``pressure``
        [psf], ``temperature`` [R], ``density`` [slug/ft^3] and
        ``speed_of_sound`` [ft/s].
        """
        delta, phi = self.ratios(altitude_ft)
        pressure = delta * self.p_sl
        temperature = phi * self.t_sl
        # R_air in ft*lbf/(slug*R) from a_SL^2 = gamma R T_SL.
        r_air = self.a_sl**2 / (self.gamma * self.t_sl)
        return {
            "delta": delta,
            "phi": phi,
            "pressure": pressure,
            "temperature": temperature,
            "density": pressure / (r_air * temperature),
            "speed_of_sound": self.a_sl * np.sqrt(phi),
        }

    def speed_of_sound(self, altitude_ft) -> np.ndarray:
        """Speed of sound a = a_SL √φ [ft/s] at a geometric altitude [ft]."""
        _, phi = self.ratios(altitude_ft)
        return self.a_sl * np.sqrt(phi)

    def mach(self, altitude_ft, velocity_fps) -> np.ndarray:
        """Mach number of a speed [ft/s] at a geometric altitude [ft]."""
        v = as_finite_array(velocity_fps, "velocity_fps")
        return v / self.speed_of_sound(altitude_ft)

    def dratios_dz(self, altitude_ft) -> tuple[np.ndarray, np.ndarray]:
        """dδ/dz and dφ/dz [1/ft] at a geometric altitude [ft] (analytic, per layer)."""
        z = np.asarray(altitude_ft, dtype=float)
        delta, phi = self.ratios(z)
        r = self.earth_radius_ft
        if z.size == 1:  # scalar arithmetic on the trajectory hot path
            zf = float(z.reshape(-1)[0])
            dh_dz = (r / (r + zf)) ** 2 / _FT_PER_KM
            h = r * zf / (r + zf) / _FT_PER_KM
            i = min(max(bisect.bisect_right(_H_BASE_LIST, h) - 1, 0), len(_H_BASE_LIST) - 1)
            t_k = float(phi.reshape(-1)[0]) * _T_SL_K
            dd = -float(delta.reshape(-1)[0]) * _GMR_K_PER_KM / t_k * dh_dz
            return np.full(z.shape, dd), np.full(z.shape, _LAPSE_LIST[i] / _T_SL_K * dh_dz)
        dh_dz_km = (r / (r + z)) ** 2 / _FT_PER_KM  # geopotential km per geometric ft
        h_km = (r * z / (r + z)) / _FT_PER_KM
        layer = np.clip(np.searchsorted(_H_BASE_KM, h_km, side="right") - 1, 0, len(_H_BASE_KM) - 1)
        temp_k = phi * _T_SL_K
        ddelta = -delta * _GMR_K_PER_KM / temp_k * dh_dz_km
        dphi = _LAPSE_K_PER_KM[layer] / _T_SL_K * dh_dz_km
        return ddelta, dphi
