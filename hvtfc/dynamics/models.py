"""The two models of the equations of motion (docs/model.md §7) and their Jacobians.

Two models, both vectorised over a leading batch axis (``B`` trajectories or
nodes at once), both calling only the :class:`hvtfc.aero.AeroModel` interface,
so the panel method, the lookup tables and the TFC surrogates are
interchangeable:

- :class:`FullState` (eq. 2.1): state ``x = (x, z, θ, α, v, Q)`` — downrange
  position [ft], altitude [ft], pitch angle [rad], angle of attack [rad],
  airspeed [ft/s], pitch rate [rad/s]; control ``u = (δe,)`` — elevon
  deflection [rad], trailing edge down positive. With γ = θ − α the flight
  path angle [rad]::

      ẋ = v cos γ,  ż = v sin γ,  θ̇ = Q,
      α̇ = (g cos γ − L/m)/v + Q,  v̇ = −D/m − g sin γ,  Q̇ = M/I_yy.

- :class:`ZeroMoment` (eq. 2.23): state ``x = (x, z, θ, α, v)`` in the same
  units, control ``u = (Q,)`` — the pitch rate [rad/s] as a pseudo-control;
  L and D are the trimmed values and δe_trim is recovered along the way
  (:meth:`Dynamics.outputs`).

Forces are per unit span (lbf/ft), the mass m [slug/ft] and inertia I_yy
[slug·ft²/ft] come from the aero model's vehicle, g [ft/s²] from the config.

Jacobians of the continuous dynamics are analytic given the aero model's
``jac`` (its partials with respect to altitude, velocity, α and δe — finite
differences for the panel method, analytic for the TFC models: this module
does not care which). :meth:`Dynamics.rk4_step` takes one classical RK4 step
with the control held over it (:func:`hvtfc.dynamics.rk4.rk4_step`, the one
RK4 of the package) and, on request, its exact Jacobians with respect to the
state and the control; :meth:`Dynamics.step_one` does it for one state with
the float kernel of :mod:`hvtfc.kernels.dynamics`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from hvtfc.aero import AeroModel, AeroResult
from hvtfc.dynamics.rk4 import rk4_step
from hvtfc.errors import DomainError, InputError
from hvtfc.kernels import KernelFallback
from hvtfc.kernels.atmosphere import freestream_one
from hvtfc.kernels.dynamics import full_state_rates, rk4_one, zero_moment_rates

FULL_STATE_NAMES = ("x", "z", "theta", "alpha", "v", "q")
FULL_STATE_UNITS = ("ft", "ft", "rad", "rad", "ft/s", "rad/s")
ZERO_MOMENT_STATE_NAMES = FULL_STATE_NAMES[:5]
ZERO_MOMENT_STATE_UNITS = FULL_STATE_UNITS[:5]

# state indices shared by both models
IX, IZ, ITHETA, IALPHA, IV, IQ = range(6)



@dataclass(frozen=True)
class Limits:
    """Where a dynamics model is defined; a trajectory leaving it stops.

    Attributes:
        alpha: angle-of-attack range [rad].
        altitude: altitude range [ft] (the atmosphere's, or a surrogate's).
        mach: Mach range [-], or None when the model has no Mach limit.
        velocity: airspeed range [ft/s], or None.
        elevon: elevon range [rad] (full-state control), or None.
    """

    alpha: tuple[float, float]
    altitude: tuple[float, float]
    mach: tuple[float, float] | None = None
    velocity: tuple[float, float] | None = None
    elevon: tuple[float, float] | None = None


@dataclass(frozen=True)
class Evaluation:
    """The dynamics at a batch of (state, control) pairs.

    Attributes:
        xdot: state derivatives ``(B, n)``, units of the state per second.
        aero: the aero model's result (values, Mach, jac when asked for).
        fx: ``∂ẋ/∂x`` ``(B, n, n)`` (None unless derivatives were asked for).
        fu: ``∂ẋ/∂u`` ``(B, n, m)`` (None unless derivatives were asked for).
    """

    xdot: np.ndarray
    aero: AeroResult
    fx: np.ndarray | None = None
    fu: np.ndarray | None = None


@dataclass(frozen=True)
class Dynamics:
    """Base of the two models: the aero model, gravity and the domain.

    Attributes:
        aero: the aerodynamics (any :class:`~hvtfc.aero.AeroModel`).
        g: gravitational acceleration [ft/s²].
        limits: the domain (:class:`Limits`); None skips the checks of
            :meth:`violations` (the aero model still raises outside its own).
    """

    aero: AeroModel
    g: float
    limits: Limits | None = field(default=None)

    name: ClassVar[str] = "abstract"
    state_names: ClassVar[tuple[str, ...]] = ()
    state_units: ClassVar[tuple[str, ...]] = ()
    control_names: ClassVar[tuple[str, ...]] = ()
    control_units: ClassVar[tuple[str, ...]] = ()

    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @property
    def m(self) -> int:
        """Number of controls."""
        return len(self.control_names)

    @property
    def mass(self) -> float:
        """Vehicle mass per span [slug/ft]."""
        return float(self.aero.vehicle.mass)

    # -- shapes ---------------------------------------------------------------
    def _as_batch(self, x, u):
        """States as ``(B, n)``, controls as ``(B, m)``, and whether ``x`` was a single state."""
        x = np.asarray(x, dtype=float)
        single = x.ndim == 1
        x2 = x.reshape(1, -1) if single else x
        if x2.ndim != 2 or x2.shape[1] != self.n:
            raise InputError(f"{self.name} state must have shape (B, {self.n}), got {x.shape}")
        b = x2.shape[0]
        u = np.asarray(u, dtype=float)
        if u.ndim == 0 or (u.ndim == 1 and (single or self.m == 1)):
            u2 = u.reshape(-1, self.m) if u.size % self.m == 0 else u
        else:
            u2 = u
        if u2.ndim != 2 or u2.shape[1] != self.m or u2.shape[0] not in (1, b):
            raise InputError(
                f"{self.name} control must have shape ({b}, {self.m}), got {u.shape}"
            )
        return x2, np.broadcast_to(u2, (b, self.m)), single

    # -- subclasses -----------------------------------------------------------
    def evaluate_rows(self, x, u, derivatives: bool = False) -> Evaluation:
        """ẋ (and with ``derivatives`` its Jacobians) at rows ``x`` ``(B, n)``, ``u`` ``(B, m)`` already shaped.

        The equations themselves (what a subclass defines), without the shape
        checks of :meth:`evaluate`: the integrators call it on arrays they built.
        """
        raise NotImplementedError

    def _elevon(self, x, u, aero: AeroResult) -> np.ndarray:
        raise NotImplementedError

    # -- public ---------------------------------------------------------------
    def evaluate(self, x, u, derivatives: bool = False) -> Evaluation:
        """ẋ (and with ``derivatives`` its Jacobians) at states ``x`` ``(B, n)``, controls ``u`` ``(B, m)``.

        Raises:
            DomainError: from the aero model (altitude outside the atmosphere,
                Mach outside a surrogate's range, untrimmable, ...).
        """
        x2, u2, _ = self._as_batch(x, u)
        return self.evaluate_rows(x2, u2, derivatives)

    def rhs(self, x, u) -> np.ndarray:
        """ẋ at states ``x`` ``(B, n)`` (or ``(n,)``) and controls ``u`` ``(B, m)``; same shape as ``x``."""
        x2, u2, single = self._as_batch(x, u)
        out = self.evaluate_rows(x2, u2, False).xdot
        return out[0] if single else out

    def jacobians(self, x, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ẋ ``(B, n)``, ∂ẋ/∂x ``(B, n, n)``, ∂ẋ/∂u ``(B, n, m)``) at states ``x``, controls ``u``; unbatched for ``(n,)``."""
        x2, u2, single = self._as_batch(x, u)
        ev = self.evaluate_rows(x2, u2, True)
        if single:
            return ev.xdot[0], ev.fx[0], ev.fu[0]
        return ev.xdot, ev.fx, ev.fu

    def outputs(self, x, u) -> dict[str, np.ndarray]:
        """Recorded quantities at states ``x`` ``(B, n)``, controls ``u``: ``elevon`` [rad], ``t_max`` [R], ``mach`` [-]."""
        x2, u2, _ = self._as_batch(x, u)
        ev = self.evaluate_rows(x2, u2, False)
        return self.outputs_from(x2, u2, ev.aero)

    def outputs_from(self, x, u, aero: AeroResult) -> dict[str, np.ndarray]:
        """The recorded quantities from ``aero``, the aero result already computed at states ``x``, controls ``u``.

        Args:
            x: states ``(B, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: controls ``(B, m)`` [rad or rad/s].
            aero: the aero result at those rows.
        """
        return {
            "elevon": np.asarray(self._elevon(x, u, aero), dtype=float).reshape(-1),
            "t_max": np.asarray(aero["t_max"], dtype=float).reshape(-1),
            "mach": np.asarray(aero.mach, dtype=float).reshape(-1),
        }

    def violations(self, x, u) -> tuple[np.ndarray, list[str]]:
        """Rows of states ``x`` and controls ``u`` outside :attr:`limits`: (mask ``(B,)``, one reason per bad row).

        Checked in order: α, altitude, velocity (positive, and its range when
        set), the elevon (full state), then the Mach number of the rows that
        passed (when the limits have a Mach range).
        """
        x2, u2, _ = self._as_batch(x, u)
        b = x2.shape[0]
        lim = self.limits
        if lim is None:
            return np.zeros(b, dtype=bool), []
        bad = np.zeros(b, dtype=bool)
        checks = [
            (x2[:, IALPHA], lim.alpha, "alpha", " rad"),
            (x2[:, IZ], lim.altitude, "altitude", " ft"),
            (x2[:, IV], (np.finfo(float).tiny, np.inf), "velocity", " ft/s"),
        ]
        if lim.velocity is not None:
            checks.append((x2[:, IV], lim.velocity, "velocity", " ft/s"))
        if lim.elevon is not None and self.control_names == ("elevon",):
            checks.append((u2[:, 0], lim.elevon, "elevon", " rad"))
        masks = [~((vals >= lo) & (vals <= hi)) for vals, (lo, hi), _, _ in checks]
        for m in masks:
            bad |= m
        if lim.mach is not None and not bad.all():
            ok = ~bad
            mach = np.full(b, 0.5 * (lim.mach[0] + lim.mach[1]))
            mach[ok] = self.aero.atmosphere.mach(x2[ok, IZ], x2[ok, IV])
            checks.append((mach, lim.mach, "Mach", ""))
            masks.append(~((mach >= lim.mach[0]) & (mach <= lim.mach[1])))
            bad |= masks[-1]
        if not bad.any():
            return bad, []
        reasons = {}
        for (vals, (lo, hi), label, unit), m in zip(checks, masks):
            for i in np.flatnonzero(m):
                reasons.setdefault(
                    int(i), f"{label} = {vals[i]:.6g}{unit} outside [{lo:g}, {hi:g}]{unit}"
                )
        return bad, [reasons[int(i)] for i in np.flatnonzero(bad)]

    def inside_one(self, x, u) -> bool:
        """True when one state ``x`` and control ``u`` (sequences of floats) are inside every limit.

        The single-point twin of :meth:`violations` (float arithmetic, no
        reasons); True when the model has no limits.

        Args:
            x: one state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: its control ``(m,)`` [rad or rad/s].
        """
        lim = self.limits
        if lim is None:
            return True
        alpha, z, v = float(x[IALPHA]), float(x[IZ]), float(x[IV])
        if not (lim.alpha[0] <= alpha <= lim.alpha[1] and lim.altitude[0] <= z <= lim.altitude[1] and v > 0.0):
            return False
        if lim.velocity is not None and not lim.velocity[0] <= v <= lim.velocity[1]:
            return False
        if (lim.elevon is not None and self.control_names == ("elevon",)
                and not lim.elevon[0] <= float(u[0]) <= lim.elevon[1]):
            return False
        if lim.mach is not None:
            mach = freestream_one(self.aero.atmosphere, z, v)[3]  # z is inside the atmosphere here
            if not lim.mach[0] <= mach <= lim.mach[1]:
                return False
        return True

    def check(self, x, u) -> None:
        """Raise DomainError naming the first row of states ``x``, controls ``u`` outside :attr:`limits`.

        Args:
            x: states ``(B, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: controls ``(B, m)`` [rad or rad/s].
        """
        bad, reasons = self.violations(x, u)
        if bad.any():
            raise DomainError(f"{self.name} model: {reasons[0]}")

    # -- the discretisation --------------------------------------------------
    def field(self, x, u, order: int = 0):
        """ẋ at rows ``x`` ``(B, n)``, ``u`` ``(B, m)`` in the form :func:`~hvtfc.dynamics.rk4.rk4_step` takes.

        ``order`` 0: ẋ ``(B, n)``; 1: (ẋ, ∂ẋ/∂x ``(B, n, n)``, ∂ẋ/∂u ``(B, n, m)``).
        The models have no second derivatives (order 2 raises InputError).
        """
        if order == 0:
            return self.evaluate_rows(x, u, False).xdot
        if order == 1:
            ev = self.evaluate_rows(x, u, True)
            return ev.xdot, ev.fx, ev.fu
        raise InputError(f"the {self.name} model has no derivatives of order {order}")

    def rk4_step(self, x, u, dt: float, jacobian: bool = False):
        """One classical RK4 step of ``dt`` [s] with the control held constant over it.

        Args:
            x: states ``(B, n)`` (or ``(n,)``).
            u: controls ``(B, m)`` (or ``(m,)``, or a scalar when ``m == 1``).
            dt: step [s].
            jacobian: also return ``∂x⁺/∂x`` ``(B, n, n)`` and ``∂x⁺/∂u``
                ``(B, n, m)``, exact given exact aero derivatives.

        Returns:
            ``x⁺`` shaped like ``x``; with ``jacobian`` the tuple ``(x⁺, Fx, Fu)``.
            (:func:`hvtfc.dynamics.rk4.rk4_step` on :meth:`field`; one state
            in float arithmetic is :meth:`step_one`.)
        """
        x2, u2, single = self._as_batch(x, u)
        if not jacobian:
            out = rk4_step(self.field, x2, u2, dt)
            return out[0] if single else out
        xn, fx, fu = rk4_step(self.field, x2, u2, dt, order=1)
        if single:
            return xn[0], fx[0], fu[0]
        return xn, fx, fu

    # -- one state as floats (single trajectories, OCP rollouts) -------------
    def point_rates(self):
        """The model's single-point kernel bound to its constants, or None when it has none.

        ``rates(x, u) -> (ẋ list, (δe [rad], T_max [R], Mach))`` at one state
        (a sequence of n floats) and control ``u`` [the control's unit], from
        :mod:`hvtfc.kernels.dynamics`; it raises what the aero model raises.
        A subclass that redefines :meth:`evaluate_rows` without its own
        ``point_rates`` has none, so that the inherited kernel never flies the
        parent's equations.
        """

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if "evaluate_rows" in cls.__dict__ and "point_rates" not in cls.__dict__:
            cls.point_rates = Dynamics.point_rates

    @property
    def has_kernel(self) -> bool:
        """True when the model has a single-point kernel (:meth:`point_rates`) and one control."""
        return self.m == 1 and self.point_rates() is not None

    def rates_one(self, x, u: float) -> tuple[list[float], tuple[float, float, float]]:
        """ẋ at one state ``x`` (floats) and control ``u`` with the kernel of :meth:`point_rates`.

        Returns (ẋ as a list, (δe [rad], T_max [R], Mach)); raises what the
        aero model raises (InputError when the model has no kernel).

        Args:
            x: one state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: its control, elevon [rad] (full-state) or pitch rate [rad/s] (zero-moment).
        """
        rates = self.point_rates()
        if rates is None:
            raise InputError(f"the {self.name} model {type(self).__name__} has no single-point kernel")
        return rates(x, u)

    def step_one(self, x, u: float, dt: float) -> np.ndarray:
        """One RK4 step of ``dt`` [s] from one state ``x`` ``(n,)`` with the control ``u`` held.

        The single-point kernel (:func:`hvtfc.kernels.dynamics.rk4_one`, the
        same arithmetic as :meth:`rk4_step`) when the model has one; where it
        falls back (:class:`~hvtfc.kernels.KernelFallback`), or without a
        kernel, :meth:`rk4_step` (which gives its own error or numbers there).
        """
        rates = self.point_rates() if self.m == 1 else None
        if rates is not None:
            try:
                xn, _ = rk4_one(lambda s, xs: rates(xs, u), x.tolist(), dt)
                return np.array(xn)
            except KernelFallback:
                pass
        return self.rk4_step(x, u, dt)


def _flight_path(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """cos γ and sin γ of the flight-path angle γ = θ − α of states ``(B, n)``."""
    gam = x[:, ITHETA] - x[:, IALPHA]
    return np.cos(gam), np.sin(gam)


def _point_mass_rates(xdot, x, q, c, s, lift, drag, m, g) -> None:
    """The five rates both models share (x, z, θ, α, v), written into ``xdot``."""
    v = x[:, IV]
    xdot[:, IX] = v * c
    xdot[:, IZ] = v * s
    xdot[:, ITHETA] = q
    xdot[:, IALPHA] = (g * c - lift / m) / v + q
    xdot[:, IV] = -drag / m - g * s


def _point_mass_jacobian(fx, x, c, s, lift, jl, jd, m, g) -> None:
    """Their state partials, given the aero partials ``jl``, ``jd`` (axis 0: z, v, α, …)."""
    v = x[:, IV]
    fx[:, IX, ITHETA] = -v * s
    fx[:, IX, IALPHA] = v * s
    fx[:, IX, IV] = c
    fx[:, IZ, ITHETA] = v * c
    fx[:, IZ, IALPHA] = -v * c
    fx[:, IZ, IV] = s
    fx[:, IALPHA, IZ] = -jl[0] / (m * v)
    fx[:, IALPHA, ITHETA] = -g * s / v
    fx[:, IALPHA, IALPHA] = g * s / v - jl[2] / (m * v)
    fx[:, IALPHA, IV] = -(g * c - lift / m) / v**2 - jl[1] / (m * v)
    fx[:, IV, IZ] = -jd[0] / m
    fx[:, IV, ITHETA] = -g * c
    fx[:, IV, IALPHA] = g * c - jd[2] / m
    fx[:, IV, IV] = -jd[1] / m


@dataclass(frozen=True)
class FullState(Dynamics):
    """Full-state model (eq. 2.1): state (x [ft], z [ft], θ [rad], α [rad], v [ft/s], Q [rad/s]),
    control δe [rad]."""

    name = "full-state"
    state_names = FULL_STATE_NAMES
    state_units = FULL_STATE_UNITS
    control_names = ("elevon",)
    control_units = ("rad",)

    @property
    def iyy(self) -> float:
        """Pitch inertia per span [slug·ft²/ft]."""
        return float(self.aero.vehicle.iyy)

    def evaluate_rows(self, x, u, derivatives=False):
        m, iyy, g = self.mass, self.iyy, self.g
        z, alpha, v, q = x[:, IZ], x[:, IALPHA], x[:, IV], x[:, IQ]
        de = u[:, 0]
        c, s = _flight_path(x)
        a = self.aero.full(z, v, alpha, de, derivatives=derivatives)
        lift, drag, mom = (np.asarray(a[k], dtype=float) for k in ("lift", "drag", "moment"))
        xdot = np.empty_like(x)
        _point_mass_rates(xdot, x, q, c, s, lift, drag, m, g)
        xdot[:, IQ] = mom / iyy
        if not derivatives:
            return Evaluation(xdot, a)
        b = x.shape[0]
        fx = np.zeros((b, 6, 6))
        fu = np.zeros((b, 6, 1))
        jl, jd, jm = (np.asarray(a.jac[k], dtype=float) for k in ("lift", "drag", "moment"))
        # aero jac axis 0: altitude, velocity, alpha, elevon
        _point_mass_jacobian(fx, x, c, s, lift, jl, jd, m, g)
        fx[:, ITHETA, IQ] = 1.0
        fx[:, IALPHA, IQ] = 1.0
        fx[:, IQ, IZ] = jm[0] / iyy
        fx[:, IQ, IALPHA] = jm[2] / iyy
        fx[:, IQ, IV] = jm[1] / iyy
        fu[:, IALPHA, 0] = -jl[3] / (m * v)
        fu[:, IV, 0] = -jd[3] / m
        fu[:, IQ, 0] = jm[3] / iyy
        return Evaluation(xdot, a, fx, fu)

    def _elevon(self, x, u, aero):
        return u[:, 0]

    def point_rates(self):
        return functools.partial(full_state_rates, self.aero.point_full, self.mass, self.iyy, self.g)


@dataclass(frozen=True)
class ZeroMoment(Dynamics):
    """Zero-moment model (eq. 2.23): state (x [ft], z [ft], θ [rad], α [rad], v [ft/s]),
    pseudo-control Q [rad/s]; trimmed lift and drag, δe_trim recovered."""

    name = "zero-moment"
    state_names = ZERO_MOMENT_STATE_NAMES
    state_units = ZERO_MOMENT_STATE_UNITS
    control_names = ("q",)
    control_units = ("rad/s",)

    def evaluate_rows(self, x, u, derivatives=False):
        m, g = self.mass, self.g
        z, alpha, v = x[:, IZ], x[:, IALPHA], x[:, IV]
        q = u[:, 0]
        c, s = _flight_path(x)
        a = self.aero.trimmed(z, v, alpha, derivatives=derivatives)
        lift, drag = (np.asarray(a[k], dtype=float) for k in ("lift", "drag"))
        xdot = np.empty_like(x)
        _point_mass_rates(xdot, x, q, c, s, lift, drag, m, g)
        if not derivatives:
            return Evaluation(xdot, a)
        b = x.shape[0]
        fx = np.zeros((b, 5, 5))
        fu = np.zeros((b, 5, 1))
        jl, jd = (np.asarray(a.jac[k], dtype=float) for k in ("lift", "drag"))
        # aero jac axis 0: altitude, velocity, alpha
        _point_mass_jacobian(fx, x, c, s, lift, jl, jd, m, g)
        fu[:, ITHETA, 0] = 1.0
        fu[:, IALPHA, 0] = 1.0
        return Evaluation(xdot, a, fx, fu)

    def _elevon(self, x, u, aero):
        return aero["elevon"]

    def point_rates(self):
        return functools.partial(zero_moment_rates, self.aero.point_trimmed, self.mass, self.g)


MODELS = {"full-state": FullState, "zero-moment": ZeroMoment}


def limits_from_config(cfg, model: str, aero: AeroModel) -> Limits:
    """The domain of ``model`` flown with ``aero``: the model's validity box, completed by the config ``cfg``.

    The aero model says where it is valid (:meth:`~hvtfc.aero.base.AeroModel.validity`:
    the atmosphere's altitude range for every model; surrogates add the Mach,
    α and δe ranges they were fitted on, the four-input ones their altitude
    and velocity ranges). Inputs the box leaves open take the config's
    ``[domains]``: α in ``domains.alpha``, the full-state elevon in ``domains.elevon``.
    """
    d = cfg.domains
    box = aero.validity(trimmed=model == "zero-moment")
    atm = aero.atmosphere
    return Limits(
        alpha=tuple(box.alpha or d.alpha),
        altitude=tuple(box.altitude or (atm.z_min_ft, atm.z_max_ft)),
        mach=box.mach, velocity=box.velocity,
        elevon=tuple(box.elevon or d.elevon) if model == "full-state" else None,
    )


def dynamics_from_config(cfg, model: str, aero: AeroModel, limits: bool = True) -> Dynamics:
    """The ``model`` (``full-state`` or ``zero-moment``) dynamics with ``aero``, g and limits from ``cfg``.

    With ``limits=False`` the dynamics carry no domain (only the aero model's own checks).
    """
    if model not in MODELS:
        raise InputError(f"model {model!r} is unknown; allowed: {', '.join(MODELS)}")
    lim = limits_from_config(cfg, model, aero) if limits else None
    return MODELS[model](aero=aero, g=cfg.constants.g, limits=lim)


__all__ = [
    "FULL_STATE_NAMES",
    "FULL_STATE_UNITS",
    "ZERO_MOMENT_STATE_NAMES",
    "ZERO_MOMENT_STATE_UNITS",
    "Dynamics",
    "Evaluation",
    "FullState",
    "Limits",
    "ZeroMoment",
    "dynamics_from_config",
    "limits_from_config",
]
