"""The truth plant: the direct panel model under a case's dispersions.

:class:`DispersedDirect` is the panel method in a changed atmosphere
(density scale, temperature offset) with its lift, drag and moment multiplied
by the case's factors. :class:`Plant` flies it with a fixed-step RK4 (its own
step, finer than the plans' node spacing), in one of two models:

- ``zero-moment`` (eq. 2.23): the control is the plan's pitch rate Q, held
  over each node interval;
- ``full-state`` (eq. 2.1): the control is the elevon. A plan of the
  zero-moment model is flown with the α feedback of eq. 2.26,
  δe = δe_plan + K (α − α_plan(t)) (δe_plan the plan's trimmed elevon held over
  the interval, α_plan linear between the plan's nodes), which is what the
  unstable vehicle needs; a plan whose control is the elevon (OCP 1) is
  flown with δe = u_plan + K (α − α_plan(t)) (K = 0 flies it as it is).

A constant vertical wind ``w`` (positive up) changes the air-relative
speed and angle of attack the aerodynamics see; the forces act along and
across the air-relative velocity. With ``w = 0`` the rates are exactly those
of :mod:`hvtfc.dynamics`.

Leaving the domain (altitude, Mach, α, an untrimmable point) raises
:class:`~hvtfc.errors.DomainError` naming the time and the bound.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from hvtfc.aero import DirectAero
from hvtfc.aero.base import AeroModel
from hvtfc.errors import DomainError, HvtfcError
from hvtfc.guidance.dispersions import NOMINAL, CaseDispersion
from hvtfc.kernels import KernelFallback
from hvtfc.kernels._jit import FLOAT_ERRORS
from hvtfc.kernels.atmosphere import freestream_one
from hvtfc.kernels.panel import panel_one, trim_one
from hvtfc.kernels.plant import fly_interval_k


class DispersedDirect(DirectAero):
    """The panel model in the case's atmosphere, with the case's force and moment factors.

    Args:
        base: the undispersed panel model (its vehicle, atmosphere and γ).
        d: the case's dispersions (density scale [-], temperature offset [R], force factors [-]).
    """

    name = "direct"

    def __init__(self, base: DirectAero, d: CaseDispersion = NOMINAL):
        super().__init__(base.vehicle, base.atmosphere, base.gamma)
        self.d = d

    def _disperse(self, p, t):
        t2 = t + self.d.temperature_offset_R
        return self.d.density_scale * p * t2 / t, t2

    def _freestream(self, z, v):
        fs = self.atmosphere.freestream(z, v)
        p, t = self._disperse(fs.pressure, fs.temperature)
        if np.any(t <= 0.0):
            raise DomainError("dispersion: the temperature offset makes the temperature non-positive")
        return v / (self.atmosphere.a_sl * np.sqrt(t / self.atmosphere.t_sl)), p, t

    def _point_stream(self, z, v):
        atm = self.atmosphere
        delta, phi, _, _ = freestream_one(atm, float(z), float(v))
        p, t = self._disperse(delta * atm.p_sl, phi * atm.t_sl)
        if t <= 0.0:
            raise DomainError("dispersion: the temperature offset makes the temperature non-positive")
        return v / (self.atmosphere.a_sl * math.sqrt(t / self.atmosphere.t_sl)), p, t

    def kernel_params(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(geometry, atmosphere, dispersion)`` as :mod:`hvtfc.kernels.plant` takes them: the panel
        geometry, the atmosphere parameters, and (density scale, temperature offset [R], lift, drag
        and moment factors)."""
        d = self.d
        disp = np.array([d.density_scale, d.temperature_offset_R, d.lift_factor, d.drag_factor, d.moment_factor])
        return self._geometry, self._atm_params, disp

    def _scaled(self, values: dict) -> dict:
        out = dict(values)
        for key, f in (("lift", self.d.lift_factor), ("drag", self.d.drag_factor),
                       ("moment", self.d.moment_factor)):
            if key in out:
                out[key] = out[key] * f
        return out

    def _full_values(self, z, v, alpha, elevon):
        values, mach = super()._full_values(z, v, alpha, elevon)
        return self._scaled(values), mach

    def _trimmed_values(self, z, v, alpha):
        values, mach = super()._trimmed_values(z, v, alpha)  # M·f = 0 where M = 0: trim is unchanged
        return self._scaled(values), mach

    def point_full(self, z, v, alpha, elevon):
        d = self.d
        try:
            mach, p, t = self._point_stream(z, v)
            lift, drag, mom, t_max = panel_one(self._geometry, mach, alpha, elevon, p, t, self.gamma)
        except KernelFallback:
            return AeroModel.point_full(self, z, v, alpha, elevon)  # scaled in _full_values
        return lift * d.lift_factor, drag * d.drag_factor, mom * d.moment_factor, t_max, mach

    def point_trimmed(self, z, v, alpha):
        d = self.d
        try:
            mach, p, t = self._point_stream(z, v)
            elevon, lift, drag, t_max = trim_one(self._geometry, mach, alpha, p, t, self.gamma)
        except KernelFallback:
            return AeroModel.point_trimmed(self, z, v, alpha)
        return lift * d.lift_factor, drag * d.drag_factor, elevon, t_max, mach


@dataclass(frozen=True)
class PlantLimits:
    """Where the plant may fly: altitude [ft], Mach and α [rad] ranges."""

    altitude: tuple[float, float]
    mach: tuple[float, float]
    alpha: tuple[float, float]


@dataclass(frozen=True)
class Plant:
    """The truth vehicle: ``model`` (``zero-moment`` or ``full-state``) with ``aero``.

    Attributes:
        aero: usually a :class:`DispersedDirect`.
        model: ``zero-moment`` or ``full-state``.
        g: gravity [ft/s²].
        dt: the RK4 step [s] (a node interval is split into equal steps no longer than it).
        limits: the domain the flight must stay in.
        gain: K of the α feedback (full-state plant) [rad/rad].
        wind_fps: constant vertical wind, positive up [ft/s].
        compiled: fly a :class:`DispersedDirect` plant's intervals with the compiled kernel
            (:func:`hvtfc.kernels.plant.fly_interval_k`; the same numbers) where it can; False: the
            Python steps throughout (the reference the kernel is tested against).
    """

    aero: AeroModel
    model: str
    g: float
    dt: float
    limits: PlantLimits
    gain: float = 0.0
    wind_fps: float = 0.0
    compiled: bool = True

    @property
    def n(self) -> int:
        return 5 if self.model == "zero-moment" else 6

    def rates(self, s, u: float) -> tuple[list[float], float, float]:
        """(ẋ, Mach, T_max) at state ``s`` with control ``u`` (Q or δe).

        Args:
            s: the state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: the control: pitch rate Q [rad/s] (zero-moment) or elevon δe [rad] (full-state).
        """
        z, v = s[1], s[4]
        cg, sg, va, gam_a, alpha_a = self._air(s)
        vx, vz = v * cg, v * sg
        m = self.aero.vehicle.mass
        if self.model == "zero-moment":
            lift, drag, _, t_max, mach = self.aero.point_trimmed(z, va, alpha_a)
            q, qdot = u, None
        else:
            lift, drag, mom, t_max, mach = self.aero.point_full(z, va, alpha_a, u)
            q, qdot = s[5], mom / self.aero.vehicle.iyy
        ca, sa = math.cos(gam_a), math.sin(gam_a)
        fx, fz = -drag * ca - lift * sa, -drag * sa + lift * ca
        vdot = (fx * cg + fz * sg) / m - self.g * sg
        gdot = (-fx * sg + fz * cg) / (m * v) - self.g * cg / v
        out = [vx, vz, q, q - gdot, vdot]
        if qdot is not None:
            out.append(qdot)
        return out, mach, t_max

    def _air(self, s) -> tuple[float, float, float, float, float]:
        """(cos γ, sin γ, air-relative speed [ft/s], its flight-path angle [rad], α [rad]) at state ``s``."""
        theta, alpha, v = s[2], s[3], s[4]
        gam = theta - alpha
        cg, sg = math.cos(gam), math.sin(gam)
        ax, az = v * cg, v * sg - self.wind_fps
        gam_a = math.atan2(az, ax)
        return cg, sg, math.hypot(ax, az), gam_a, theta - gam_a

    def sensed(self, s, u: float) -> tuple[float, float]:
        """(lift, drag) [lbf/ft] the vehicle senses at state ``s``: its accelerometers' reading times the mass.

        Args:
            s: the state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: the control flown there: Q [rad/s] (zero-moment; unused) or the elevon δe [rad].
        """
        _, _, va, _, alpha_a = self._air(s)
        if self.model == "zero-moment":
            lift, drag, *_ = self.aero.point_trimmed(s[1], va, alpha_a)
        else:
            lift, drag, *_ = self.aero.point_full(s[1], va, alpha_a, u)
        return float(lift), float(drag)

    def control(self, u_plan: float, alpha_plan: float, s) -> float:
        """The control flown at state ``s``: the plan's (zero-moment), or δe with the α feedback [rad].

        Args:
            u_plan: the plan's control: Q [rad/s] (zero-moment) or its (trim) elevon [rad].
            alpha_plan: the plan's α at that time [rad] (the feedback's reference).
            s: the state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        """
        if self.model == "zero-moment":
            return u_plan
        return u_plan + self.gain * (s[3] - alpha_plan)

    def _check(self, s, mach: float, t: float) -> None:
        lim = self.limits
        for name, val, (lo, hi) in (("altitude", s[1], lim.altitude), ("Mach", mach, lim.mach),
                                    ("alpha", s[3], lim.alpha)):
            if not (lo <= val <= hi) or not math.isfinite(val):
                raise DomainError(f"the plant left its domain at t = {t:.3f} s: {name} {val:.6g} "
                                  f"outside [{lo:g}, {hi:g}]")

    def fly_interval(self, s, t0: float, t1: float, u_plan: float, alpha0: float, alpha1: float):
        """Fly from ``t0`` to ``t1`` holding the plan's control; returns the states and times after each step.

        Args:
            s: the state at ``t0`` ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            t0: the interval's start [s].
            t1: its end [s].
            u_plan: the plan's control held over it: Q [rad/s] (zero-moment plan) or the
                (trim) elevon [rad] (full-state plant).
            alpha0: the plan's α at ``t0`` [rad] (the full-state feedback's reference).
            alpha1: the plan's α at ``t1`` [rad].
        """
        steps = max(1, math.ceil((t1 - t0) / self.dt - 1e-9))
        h = (t1 - t0) / steps
        x = np.array(s, dtype=float)
        states = np.empty((steps, x.size))
        done = self._compiled_steps(x, h, steps, u_plan, alpha0, alpha1, states)
        if done:
            x = states[done - 1].copy()
        for i in range(done, steps):  # the Python steps: all, or from where the kernel stopped
            t = t0 + i * h
            a_lo = alpha0 + (alpha1 - alpha0) * i / steps
            a_hi = alpha0 + (alpha1 - alpha0) * (i + 1) / steps
            try:
                x = self._rk4(x, t, h, u_plan, a_lo, a_hi)
            except DomainError as exc:
                if "left its domain" in str(exc):
                    raise
                raise DomainError(f"the plant left its domain at t = {t:.3f} s: {exc}") from None
            except (HvtfcError, ValueError, ZeroDivisionError, OverflowError) as exc:
                raise DomainError(f"the plant left its domain at t = {t:.3f} s: {exc}") from None
            states[i] = x
        return states, (t0 + np.arange(steps) * h) + h

    @cached_property
    def _kernel_args(self):
        """The compiled kernel's parameter arrays, or None where it does not apply."""
        a = self.aero
        if not self.compiled or not isinstance(a, DispersedDirect):
            return None
        lim, veh = self.limits, a.vehicle
        params = np.array([veh.mass, veh.iyy, self.g, a.gamma, self.gain, self.wind_fps])
        limits = np.array([*lim.altitude, *lim.mach, *lim.alpha], dtype=float)
        return *a.kernel_params(), params, limits, self.model == "full-state"

    def _compiled_steps(self, x, h: float, steps: int, u_plan: float, alpha0: float, alpha1: float,
                        out: np.ndarray) -> int:
        """The steps :func:`~hvtfc.kernels.plant.fly_interval_k` completed into ``out`` (0: none, or no kernel)."""
        args = self._kernel_args
        if args is None:
            return 0
        try:
            return int(fly_interval_k(*args, x, float(h), int(steps), float(u_plan), float(alpha0),
                                      float(alpha1), out))
        except FLOAT_ERRORS:  # the kernels running as Python (NUMBA_DISABLE_JIT=1) met a float error
            return 0

    def _rk4(self, x, t, h, u_plan, a0, a1):
        """One RK4 step; the feedback's α reference is linear over the step (a0 → a1)."""
        am = 0.5 * (a0 + a1)
        k1, mach, _ = self.rates(x, self.control(u_plan, a0, x))
        self._check(x, mach, t)
        x2 = x + 0.5 * h * np.asarray(k1)
        k2, _, _ = self.rates(x2, self.control(u_plan, am, x2))
        x3 = x + 0.5 * h * np.asarray(k2)
        k3, _, _ = self.rates(x3, self.control(u_plan, am, x3))
        x4 = x + h * np.asarray(k3)
        k4, _, _ = self.rates(x4, self.control(u_plan, a1, x4))
        xn = x + h / 6.0 * (np.asarray(k1) + 2.0 * np.asarray(k2) + 2.0 * np.asarray(k3) + np.asarray(k4))
        return xn

    def temperatures(self, states: np.ndarray, check_from: float | None = None) -> np.ndarray:
        """T_max [R] of the (trimmed) truth vehicle at each state; with ``check_from`` (the time
        of the last state) the last state's domain is checked too.

        Args:
            states: the states ``(M, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            check_from: the last state's time [s] (None: no domain check).
        """
        out = np.empty(len(states))
        for i, s in enumerate(states):
            _, _, _, out[i], mach = self.aero.point_trimmed(s[1], s[4], s[3])
            if check_from is not None and i == len(states) - 1:
                self._check(s, mach, check_from)
        return out
