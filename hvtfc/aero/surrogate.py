"""Surrogate aerodynamic models behind the one :class:`~hvtfc.aero.base.AeroModel` interface.

- :class:`MachTFCAero` (``tfc``): the "Mach" TFC models: lift, drag, moment
  over (M, α, δe) at sea level scaled by δ(z); trimmed lift and drag and
  δe_trim over (M, α); T_max = φ(z) T_SL · max(T_u/T∞, T_l/T∞) from separate
  fits of the two forward panels (the kink where they are equally hot stays
  exact). Derivatives are analytic: the TFC partials times the chain rule
  through δ(z), φ(z) and M(z, v) of :meth:`Atmosphere.freestream`.
- :class:`FourInputTFCAero` (``tfc4``): one TFC over (z, v, α, δe) at the
  real altitude (full state only).
- :class:`MachLookupAero` (``lookup-mach``): multilinear tables over
  (M, α, δe) and (M, α), scaled the same way; derivatives by central
  differences of the interpolant.
- :class:`FourInputLookupAero` (``lookup4``): a multilinear table over
  (z, v, α, δe) (full state only).

The surrogates' outputs are read by name (``lift``, ``drag``, ``moment``,
``trimmed_elevon``, ``t_ratio_upper``, ``t_ratio_lower``, ``t_ratio``,
``t_max``), never by position. Every model is built from surrogate objects
(arrays); :mod:`hvtfc.aero.registry` says which each method needs.
"""

from __future__ import annotations

import numpy as np

from hvtfc.aero.base import (
    FULL_OUTPUTS,
    TRIMMED_OUTPUTS,
    AeroModel,
    AeroResult,
    Validity,
    _interval,
)
from hvtfc.errors import InputError
from hvtfc.kernels._jit import FLOAT_ERRORS
from hvtfc.kernels.atmosphere import atmosphere_params
from hvtfc.kernels.tfc_aero import make_pack, point_full_k, point_trimmed_k, scaled_pack
from hvtfc.surrogates.lookup import LookupTable
from hvtfc.surrogates.tfc import TFCSurrogate

FULL_TFC_OUTPUTS = ("lift", "drag", "moment")
TEMPERATURE_OUTPUTS = ("t_ratio_upper", "t_ratio_lower", "t_ratio")
TRIMMED_TFC_OUTPUTS = ("lift", "drag", "trimmed_elevon", "t_ratio_upper", "t_ratio_lower", "t_ratio")


def _indices(surrogate, names: tuple[str, ...], what: str) -> tuple[int, ...]:
    """Positions of the named outputs in ``surrogate`` (InputError naming any that is missing)."""
    have = tuple(surrogate.output_names)
    missing = [n for n in names if n not in have]
    if missing:
        raise InputError(f"the {what} surrogate lacks the outputs {', '.join(missing)} "
                         f"(it has {', '.join(have)})")
    return tuple(have.index(n) for n in names)


def _freestream(atmosphere, z, v, derivatives: bool):
    fs = atmosphere.freestream(z, v, derivatives)
    return fs, fs.delta, fs.phi, fs.mach


class MachTFCAero(AeroModel):
    """TFC surrogates over Mach (the thesis's TFC method), analytic derivatives.

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere` (freestream, valid altitudes).
        full: TFC of lift, drag, moment over (M, α, δe) at sea level.
        temperature: TFC of T_u/T∞, T_l/T∞ and the smooth T_max/T∞ over (M, α).
        trimmed: TFC of trimmed lift, drag, δe_trim and the temperature ratios over (M, α).
        t_sl: sea-level temperature [R].
        smooth_temperature: take T_max from the one smooth fit instead of the larger panel.
    """

    name = "tfc"
    derivatives = "analytic"

    def __init__(self, vehicle, atmosphere, full: TFCSurrogate, temperature: TFCSurrogate,
                 trimmed: TFCSurrogate, t_sl: float, smooth_temperature: bool = False):
        super().__init__(vehicle, atmosphere)
        self.full_tfc, self.temperature_tfc, self.trimmed_tfc = full, temperature, trimmed
        self.t_sl = t_sl
        self.smooth_temperature = smooth_temperature
        self._full_idx = _indices(full, FULL_TFC_OUTPUTS, "full-state")
        self._temp_idx = _indices(temperature, TEMPERATURE_OUTPUTS, "temperature")
        self._trimmed_idx = _indices(trimmed, TRIMMED_TFC_OUTPUTS, "trimmed")

    def validity(self, trimmed: bool = False) -> Validity:
        base = super().validity()
        if trimmed:
            d = self.trimmed_tfc.domains
            return Validity(altitude=base.altitude, mach=_interval(d[0]), alpha=_interval(d[1]))
        d = self.full_tfc.domains
        return Validity(altitude=base.altitude, mach=_interval(d[0]), alpha=_interval(d[1]),
                        elevon=_interval(d[2]))

    def _tmax(self, values, grads, iu, il, ismooth):
        """T_max/T∞ and its (M, α) gradient: the larger forward panel, or the smooth fit."""
        if self.smooth_temperature:
            return values[ismooth], (None if grads is None else grads[ismooth])
        upper = values[iu] >= values[il]
        tr = np.where(upper, values[iu], values[il])
        if grads is None:
            return tr, None
        return tr, np.where(upper, grads[iu], grads[il])

    def _full(self, z, v, alpha, elevon, derivatives):
        fs, delta, phi, mach = _freestream(self.atmosphere, z, v, derivatives)
        order = 1 if derivatives else 0
        f = self.full_tfc.evaluate(mach, alpha, elevon, derivatives=order)
        t = self.temperature_tfc.evaluate(mach, alpha, derivatives=order)
        fv, fg = (f, None) if not derivatives else (f[0], f[1])
        tv, tg = (t, None) if not derivatives else (t[0], t[1])
        tr, trg = self._tmax(tv, tg, *self._temp_idx)
        il, idr, im = self._full_idx
        values = {"lift": delta * fv[il], "drag": delta * fv[idr], "moment": delta * fv[im],
                  "t_max": phi * self.t_sl * tr}
        jac = {}
        if derivatives:
            ddz, dmdz, dmdv = fs.ddelta_dz, fs.dmach_dz, fs.dmach_dv
            for i, name in zip(self._full_idx, FULL_TFC_OUTPUTS):
                g = fg[i]  # (3, ...) d/d(M, α, δe)
                jac[name] = np.stack([
                    ddz * fv[i] + delta * g[0] * dmdz, delta * g[0] * dmdv, delta * g[1], delta * g[2],
                ])
            ts = self.t_sl
            jac["t_max"] = np.stack([
                ts * (fs.dphi_dz * tr + phi * trg[0] * dmdz), ts * phi * trg[0] * dmdv, ts * phi * trg[1],
                np.zeros_like(tr),
            ])
        return AeroResult(values, mach, jac)

    def _trimmed(self, z, v, alpha, derivatives):
        fs, delta, phi, mach = _freestream(self.atmosphere, z, v, derivatives)
        r = self.trimmed_tfc.evaluate(mach, alpha, derivatives=1 if derivatives else 0)
        rv, rg = (r, None) if not derivatives else (r[0], r[1])
        il, idr, ie = self._trimmed_idx[:3]
        tr, trg = self._tmax(rv, rg, *self._trimmed_idx[3:])
        values = {"lift": delta * rv[il], "drag": delta * rv[idr], "elevon": rv[ie],
                  "t_max": phi * self.t_sl * tr}
        jac = {}
        if derivatives:
            ddz, dmdz, dmdv = fs.ddelta_dz, fs.dmach_dz, fs.dmach_dv
            for i, name in ((il, "lift"), (idr, "drag")):
                g = rg[i]
                jac[name] = np.stack([ddz * rv[i] + delta * g[0] * dmdz, delta * g[0] * dmdv, delta * g[1]])
            g = rg[ie]
            jac["elevon"] = np.stack([g[0] * dmdz, g[0] * dmdv, g[1]])
            ts = self.t_sl
            jac["t_max"] = np.stack([
                ts * (fs.dphi_dz * tr + phi * trg[0] * dmdz), ts * phi * trg[0] * dmdv, ts * phi * trg[1],
            ])
        return AeroResult(values, mach, jac)

    def scaled(self, lift: float = 1.0, drag: float = 1.0) -> MachTFCAero:
        """The same model with every lift multiplied by ``lift`` and every drag by ``drag``.

        Args:
            lift: factor on lift [-] (positive, finite).
            drag: factor on drag [-] (positive, finite).

        The fits are linear in their weights, so scaling the lift and drag rows of ξ
        (full-state and trimmed fits) scales the values and their derivatives exactly, on
        the array path and in the compiled kernels alike. Moment, δe_trim and
        temperatures are unchanged. Guidance uses it to fly its plans with the force
        levels it has measured.
        """
        for name, f in (("lift", lift), ("drag", drag)):
            if not (np.isfinite(f) and f > 0.0):
                raise InputError(f"the {name} factor must be positive and finite, got {f!r}")
        if lift == 1.0 and drag == 1.0:
            return self

        (fl, fd), (tl, td) = self._full_idx[:2], self._trimmed_idx[:2]
        out = MachTFCAero(self.vehicle, self.atmosphere, self.full_tfc.with_scaled_outputs({fl: lift, fd: drag}),
                          self.temperature_tfc, self.trimmed_tfc.with_scaled_outputs({tl: lift, td: drag}),
                          self.t_sl, self.smooth_temperature)
        # the packs already built, with the same columns scaled (the same numbers as building them
        # again, in a fraction of the time: guidance scales its model at every re-plan)
        for key, trimmed_cols in (("_pack", (tl, td)), ("_forces_pack", (0, 1))):
            if (pack := self.__dict__.get(key)) is not None:
                out.__dict__[key] = scaled_pack(pack, ((0, fl, lift), (0, fd, drag),
                                                       (2, trimmed_cols[0], lift), (2, trimmed_cols[1], drag)))
        if (pack := self.__dict__.get("_temperature_pack")) is not None:  # T_max only: unscaled
            out.__dict__["_temperature_pack"] = pack
        return out

    # -- one condition: the compiled kernels of hvtfc.kernels.tfc_aero ---------
    def _built_pack(self, key: str, columns, positions) -> np.ndarray:
        """The pack of the three fits restricted to ``columns`` (None: all), with output ``positions``, built once."""
        pack = self.__dict__.get(key)
        if pack is None:
            fits = (self.full_tfc, self.temperature_tfc, self.trimmed_tfc)
            strict = [int(f.outside != "extrapolate") for f in fits]
            parts = [(f._point_axes, np.ascontiguousarray(f._xi_t if c is None else f._xi_t[:, list(c)],
                                                          dtype=np.float64))
                     for f, c in zip(fits, columns, strict=True)]
            ints = np.array([*positions, *strict], dtype=np.int64)
            pack = self.__dict__[key] = make_pack(atmosphere_params(self.atmosphere), parts, ints, self.t_sl)
        return pack

    def kernel_pack(self) -> np.ndarray:
        """The model as the compiled kernels take it (see :mod:`hvtfc.kernels.tfc_aero`), built once."""
        return self._built_pack("_pack", (None, None, None),
                                (*self._full_idx, *self._temp_idx, *self._trimmed_idx, int(self.smooth_temperature)))

    def forces_pack(self) -> np.ndarray:
        """A :meth:`kernel_pack` for the equations of motion only, built once.

        Its lift, drag and moment are the model's (the full-state fit whole, the trimmed fit's
        lift and drag columns); it drops the columns the rates never read (δe_trim and the
        temperature ratios), so each kernel call contracts ξ over two or three outputs instead
        of six. Its δe_trim and T_max are NOT the model's: use :meth:`kernel_pack` for those.
        """
        # positions: the full fit's own; temperature column 0; trimmed lift 0, drag 1 (δe and the
        # temperature ratios pointed at them); the smooth-temperature flag set (T_max from column 0)
        return self._built_pack("_forces_pack", (None, self._temp_idx[:1], self._trimmed_idx[:2]),
                                (*self._full_idx, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1))

    def temperature_pack(self) -> np.ndarray:
        """A :meth:`kernel_pack` for the trimmed fit's T_max only, built once.

        Its trimmed fit keeps the three temperature columns, so T_max and its partials over
        (z, v, α) are the model's to the bit at half the contraction; its forces, δe_trim and
        the full-state fits are NOT the model's: use :meth:`kernel_pack` for those.
        """
        return self._built_pack("_temperature_pack", (self._full_idx[:1], self._temp_idx[:1], self._trimmed_idx[3:]),
                                (0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 2, int(self.smooth_temperature)))

    def point_full(self, z, v, alpha, elevon):
        try:
            ok, lift, drag, mom, t_max, mach = point_full_k(self.kernel_pack(), float(z), float(v),
                                                            float(alpha), float(elevon))
        except FLOAT_ERRORS:  # only when the kernels run as Python (NUMBA_DISABLE_JIT)
            ok = False
        if not ok:
            return super().point_full(z, v, alpha, elevon)
        return lift, drag, mom, t_max, mach

    def point_trimmed(self, z, v, alpha):
        try:
            ok, lift, drag, elevon, t_max, mach = point_trimmed_k(self.kernel_pack(), float(z), float(v),
                                                                  float(alpha))
        except FLOAT_ERRORS:
            ok = False
        if not ok:
            return super().point_trimmed(z, v, alpha)
        return lift, drag, elevon, t_max, mach


class FourInputTFCAero(AeroModel):
    """One TFC over (z, v, α, δe) at the real altitude; T_max from the Mach temperature fits.

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere` (freestream, valid altitudes).
        four: TFC of lift, drag, moment over (z [ft], v [ft/s], α [rad], δe [rad]).
        temperature: the :class:`MachTFCAero` whose temperature fits give T_max [R].
    """

    name = "tfc4"
    derivatives = "analytic"

    def __init__(self, vehicle, atmosphere, four: TFCSurrogate, temperature: MachTFCAero):
        super().__init__(vehicle, atmosphere)
        self.four_tfc = four
        self.temperature = temperature
        self._idx = _indices(four, FULL_TFC_OUTPUTS, "four-input")

    def validity(self, trimmed: bool = False) -> Validity:
        if trimmed:
            raise InputError("the four-input TFC has no zero-moment model; use tfc for trimmed flight")
        d = self.four_tfc.domains
        atm = self.atmosphere
        return Validity(altitude=(max(atm.z_min_ft, float(d[0][0])), min(atm.z_max_ft, float(d[0][1]))),
                        velocity=_interval(d[1]), alpha=_interval(d[2]), elevon=_interval(d[3]))

    def _full(self, z, v, alpha, elevon, derivatives):
        f = self.four_tfc.evaluate(z, v, alpha, elevon, derivatives=1 if derivatives else 0)
        fv, fg = (f, None) if not derivatives else (f[0], f[1])
        t = self.temperature.full(z, v, alpha, elevon, derivatives)
        values = {name: fv[i] for i, name in zip(self._idx, FULL_TFC_OUTPUTS)}
        values["t_max"] = t.values["t_max"]
        jac = {}
        if derivatives:
            jac = {name: fg[i] for i, name in zip(self._idx, FULL_TFC_OUTPUTS)}
            jac["t_max"] = t.jac["t_max"]
        return AeroResult(values, t.mach, jac)

    def _trimmed(self, z, v, alpha, derivatives):
        raise InputError("the four-input TFC has no zero-moment model; use --aero tfc for trimmed flight")


class MachLookupAero(AeroModel):
    """Multilinear tables over Mach at sea level, scaled by δ and φ (§3.1.3).

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere` (freestream, valid altitudes).
        full: table of lift, drag, moment and T_max/T∞ over (M, α, δe).
        trimmed: table of trimmed lift, drag, δe_trim and T_max/T∞ over (M, α).
        t_sl: sea-level temperature [R].
    """

    name = "lookup-mach"

    def __init__(self, vehicle, atmosphere, full: LookupTable, trimmed: LookupTable, t_sl: float):
        super().__init__(vehicle, atmosphere)
        self.full_table, self.trimmed_table, self.t_sl = full, trimmed, t_sl
        self._full_idx = _indices(full, ("lift", "drag", "moment", "t_ratio"), "Mach lookup")
        self._trimmed_idx = _indices(trimmed, ("lift", "drag", "trimmed_elevon", "t_ratio"), "trimmed lookup")

    def validity(self, trimmed: bool = False) -> Validity:
        base = super().validity()
        d = (self.trimmed_table if trimmed else self.full_table).domains
        return Validity(altitude=base.altitude, mach=_interval(d[0]), alpha=_interval(d[1]),
                        elevon=None if trimmed else _interval(d[2]))

    def _full_values(self, z, v, alpha, elevon):
        _, delta, phi, mach = _freestream(self.atmosphere, z, v, False)
        f = self.full_table.evaluate(mach, alpha, elevon)
        il, idr, im, it = self._full_idx
        return {"lift": delta * f[il], "drag": delta * f[idr], "moment": delta * f[im],
                "t_max": phi * self.t_sl * f[it]}, mach

    def _trimmed_values(self, z, v, alpha):
        _, delta, phi, mach = _freestream(self.atmosphere, z, v, False)
        f = self.trimmed_table.evaluate(mach, alpha)
        il, idr, ie, it = self._trimmed_idx
        return {"lift": delta * f[il], "drag": delta * f[idr], "elevon": f[ie],
                "t_max": phi * self.t_sl * f[it]}, mach

    def _full(self, z, v, alpha, elevon, derivatives):
        values, mach = self._full_values(z, v, alpha, elevon)
        jac = {}
        if derivatives:  # one-sided at the table's α and δe edges (its Mach edge depends on z, v)
            bounds = self._fd_bounds()[:2] + [tuple(b) for b in self.full_table.domains[1:3]]
            jac = self._fd_jacobian(lambda *x: self._full_values(*x)[0], [z, v, alpha, elevon], FULL_OUTPUTS,
                                    bounds)
        return AeroResult(values, mach, jac)

    def _trimmed(self, z, v, alpha, derivatives):
        values, mach = self._trimmed_values(z, v, alpha)
        jac = {}
        if derivatives:
            bounds = self._fd_bounds()[:2] + [tuple(self.trimmed_table.domains[1])]
            jac = self._fd_jacobian(lambda *x: self._trimmed_values(*x)[0], [z, v, alpha], TRIMMED_OUTPUTS, bounds)
        return AeroResult(values, mach, jac)


class FourInputLookupAero(AeroModel):
    """A multilinear table over (z, v, α, δe) at the real altitude (§3.1.1).

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere` (freestream, valid altitudes).
        table: table of lift, drag, moment and T_max over (z [ft], v [ft/s], α [rad], δe [rad]).
    """

    name = "lookup4"

    def __init__(self, vehicle, atmosphere, table: LookupTable):
        super().__init__(vehicle, atmosphere)
        self.table = table
        self._idx = _indices(table, FULL_OUTPUTS, "four-input lookup")

    def validity(self, trimmed: bool = False) -> Validity:
        if trimmed:
            raise InputError("the four-input lookup has no trimmed table; use lookup-mach for trimmed flight")
        d = self.table.domains
        atm = self.atmosphere
        return Validity(altitude=(max(atm.z_min_ft, float(d[0][0])), min(atm.z_max_ft, float(d[0][1]))),
                        velocity=_interval(d[1]), alpha=_interval(d[2]), elevon=_interval(d[3]))

    def _values(self, z, v, alpha, elevon):
        f = self.table.evaluate(z, v, alpha, elevon)
        return {name: f[i] for i, name in zip(self._idx, FULL_OUTPUTS)}

    def _full(self, z, v, alpha, elevon, derivatives):
        values = self._values(z, v, alpha, elevon)
        mach = self.atmosphere.mach(z, v)
        jac = {}
        if derivatives:  # one-sided at the table's edges
            jac = self._fd_jacobian(self._values, [z, v, alpha, elevon], FULL_OUTPUTS,
                                    [tuple(b) for b in self.table.domains])
        return AeroResult(values, mach, jac)

    def _trimmed(self, z, v, alpha, derivatives):
        raise InputError("the four-input lookup has no trimmed table; use lookup-mach for trimmed flight")


__all__ = [
    "FourInputLookupAero",
    "FourInputTFCAero",
    "MachLookupAero",
    "MachTFCAero",
]
