"""The direct model: the panel method and trim at the real altitude.

Arrays go through :func:`hvtfc.physics.panel.panel_method` and
:func:`hvtfc.physics.trim.trim`; derivatives are central differences of them,
all points in one call. One condition (``point_full``, ``point_trimmed``)
goes through the kernels of :mod:`hvtfc.kernels.panel`, falling back to the
array path for anything unusual.
"""

from __future__ import annotations

from hvtfc.aero.base import FULL_OUTPUTS, TRIMMED_OUTPUTS, AeroModel, AeroResult
from hvtfc.kernels._jit import FLOAT_ERRORS
from hvtfc.kernels.atmosphere import atmosphere_params
from hvtfc.kernels.panel import direct_full_k, direct_trimmed_k, geometry
from hvtfc.physics.atmosphere import Atmosphere
from hvtfc.physics.panel import panel_method
from hvtfc.physics.trim import trim
from hvtfc.physics.vehicle import Vehicle


class DirectAero(AeroModel):
    """The panel method itself, at the real altitude (trim by root finding).

    Parameters
    ----------
    vehicle:
        The :class:`~hvtfc.physics.vehicle.Vehicle` (geometry, centre of mass).
    atmosphere:
        The :class:`~hvtfc.physics.atmosphere.Atmosphere` giving the freestream.
    gamma:
        Ratio of specific heats [-].
    """

    name = "direct"

    def __init__(self, vehicle: Vehicle, atmosphere: Atmosphere, gamma: float = 1.4):
        super().__init__(vehicle, atmosphere)
        self.gamma = float(gamma)
        self._geometry = geometry(vehicle)
        self._atm_params = atmosphere_params(atmosphere)

    def _freestream(self, z, v):
        fs = self.atmosphere.freestream(z, v)
        return fs.mach, fs.pressure, fs.temperature

    def _full_values(self, z, v, alpha, elevon):
        mach, p, t = self._freestream(z, v)
        r = panel_method(self.vehicle, mach, alpha, elevon, p, t, self.gamma)
        return {"lift": r.lift, "drag": r.drag, "moment": r.moment, "t_max": r.t_max}, mach

    def _trimmed_values(self, z, v, alpha):
        mach, p, t = self._freestream(z, v)
        r = trim(self.vehicle, mach, alpha, p, t, self.gamma, strict=True)
        return {"lift": r.lift, "drag": r.drag, "elevon": r.elevon, "t_max": r.t_max}, mach

    def _full(self, z, v, alpha, elevon, derivatives):
        values, mach = self._full_values(z, v, alpha, elevon)
        jac = {}
        if derivatives:
            jac = self._fd_jacobian(
                lambda *x: self._full_values(*x)[0], [z, v, alpha, elevon], FULL_OUTPUTS
            )
        return AeroResult(values, mach, jac)

    def _trimmed(self, z, v, alpha, derivatives):
        values, mach = self._trimmed_values(z, v, alpha)
        jac = {}
        if derivatives:
            jac = self._fd_jacobian(
                lambda *x: self._trimmed_values(*x)[0], [z, v, alpha], TRIMMED_OUTPUTS
            )
        return AeroResult(values, mach, jac)

    # -- one condition: the compiled panel kernels ----------------------------
    def point_full(self, z, v, alpha, elevon):
        try:
            ok, lift, drag, mom, t_max, mach = direct_full_k(
                self._geometry, self._atm_params, float(z), float(v), float(alpha), float(elevon), self.gamma)
        except FLOAT_ERRORS:  # only when the kernels run as Python (NUMBA_DISABLE_JIT)
            ok = False
        if not ok:
            return super().point_full(z, v, alpha, elevon)
        return lift, drag, mom, t_max, mach

    def point_trimmed(self, z, v, alpha):
        try:
            ok, lift, drag, elevon, t_max, mach = direct_trimmed_k(
                self._geometry, self._atm_params, float(z), float(v), float(alpha), self.gamma)
        except FLOAT_ERRORS:
            ok = False
        if not ok:
            return super().point_trimmed(z, v, alpha)
        return lift, drag, elevon, t_max, mach
