"""Trim (docs/model.md §6): the elevon deflection that zeroes the pitching moment.

δe_trim(M, α) solves M_body(M, α) + M_elevon(M, α, δe) = 0 for |δe| ≤ the
elevon limit, for arrays of conditions at once: Newton steps on δe with the
analytic slope of the elevon moment, and where they do not settle inside the
limits a vectorised Illinois (modified regula falsi) iteration inside the
bracket [−limit, +limit]. A
condition whose moment has the same sign at both limits is untrimmable: it is
flagged in the result's ``trimmable`` mask and its outputs are NaN, never
clamped to a limit silently (``strict=True`` raises instead).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvtfc._checks import _where, as_finite_array, broadcast
from hvtfc.errors import DomainError
from hvtfc.physics.gasdynamics import _check_supersonic
from hvtfc.physics.panel import body_panels, elevon_forces, lift_drag
from hvtfc.physics.vehicle import Vehicle


@dataclass(frozen=True)
class TrimResult:
    """Trimmed flight at an array of conditions (arrays of one shape).

    Attributes:
        elevon: δe_trim [rad]; NaN where untrimmable.
        trimmable: True where a root lies inside the elevon limits.
        lift, drag: trimmed lift and drag, elevon included [lbf/ft].
        t_max: hotter forward panel temperature [R].
        t_ratio_upper, t_ratio_lower: forward panel temperatures over T∞.
        moment_residual: pitching moment left at δe_trim [ft·lbf/ft].
    """

    elevon: np.ndarray
    trimmable: np.ndarray
    lift: np.ndarray
    drag: np.ndarray
    t_max: np.ndarray
    t_ratio_upper: np.ndarray
    t_ratio_lower: np.ndarray
    moment_residual: np.ndarray


def trim(
    vehicle: Vehicle,
    mach,
    alpha,
    p_inf=2116.22,
    t_inf=518.67,
    gamma: float = 1.4,
    strict: bool = False,
    xtol: float = 1e-13,
    max_iter: int = 100,
) -> TrimResult:
    """Trim the vehicle at arrays of (Mach, α).

    Args:
        vehicle: geometry and mass.
        mach: freestream Mach number [-], > 1.
        alpha: angle of attack [rad].
        p_inf: freestream pressure [psf] (the trimmed elevon does not depend on it).
        t_inf: freestream temperature [R].
        strict: raise DomainError at the first untrimmable condition.
        xtol: bracket width [rad] at which the iteration stops.
        gamma: ratio of specific heats [-].
        max_iter: the most bracketing iterations.

    Raises:
        DomainError: subsonic or detached conditions, or (strict) untrimmable ones.
    """
    mach, alpha, p_inf, t_inf = broadcast(
        {
            "mach": as_finite_array(mach, "mach"),
            "alpha": as_finite_array(alpha, "alpha"),
            "p_inf": as_finite_array(p_inf, "p_inf"),
            "t_inf": as_finite_array(t_inf, "t_inf"),
        }
    )
    _check_supersonic(mach)
    shape = mach.shape  # the iterations work on flat arrays (a 0-d array would turn into scalars)
    mach, alpha, p_inf, t_inf = (a.reshape(-1) for a in (mach, alpha, p_inf, t_inf))
    body = body_panels(vehicle, mach, alpha, p_inf, t_inf, gamma)
    lim = vehicle.elevon_limit

    def residual_at(d, rows):
        return body["moment"][rows] + elevon_forces(
            vehicle, mach[rows], alpha[rows], d, p_inf[rows], t_inf[rows], gamma)["moment"]

    x, ok = _newton(vehicle, mach, alpha, p_inf, body["moment"], gamma, xtol)
    if not ok.all():  # near the limits, untrimmable, or slow: the bracketing iteration decides
        redo = ~ok
        xr, okr = _illinois(
            lambda d: residual_at(d, redo), lim, xtol, max_iter, strict, mach[redo], alpha[redo])
        x[redo], ok[redo] = xr, okr
    elevon = np.where(ok, x, np.nan)
    e = elevon_forces(vehicle, mach, alpha, np.where(ok, elevon, 0.0), p_inf, t_inf, gamma)
    lift, drag = lift_drag(body["fx"] + e["fx"], body["fz"] + e["fz"], alpha)
    nan = np.where(ok, 1.0, np.nan)
    out = {
        "elevon": elevon,
        "trimmable": ok,
        "lift": lift * nan,
        "drag": drag * nan,
        "t_max": np.maximum(body["t_upper"], body["t_lower"]),
        "t_ratio_upper": body["t_upper"] / t_inf,
        "t_ratio_lower": body["t_lower"] / t_inf,
        "moment_residual": (body["moment"] + e["moment"]) * nan,
    }
    return TrimResult(**{k: np.reshape(v, shape) for k, v in out.items()})


def _newton(vehicle, mach, alpha, p_inf, body_moment, gamma, xtol, iterations: int = 8):
    """Newton on the elevon deflection with the analytic slope of the elevon moment.

    Starts mid-range and stays inside the limits; returns (δe, converged mask).
    Points that do not converge inside the limits within ``iterations`` are
    left to the bracketing iteration.
    """
    from hvtfc.physics.gasdynamics import pressure_and_slope

    lim = vehicle.elevon_limit
    xe, ze = vehicle.arms()["elevon"]
    chord = vehicle.elevon_chord
    d = np.full(mach.shape, 0.5 * lim)
    done = np.zeros(mach.shape, dtype=bool)
    for _ in range(iterations):
        pu, su = pressure_and_slope(mach, p_inf, -d - alpha, gamma)
        pl, sl = pressure_and_slope(mach, p_inf, d + alpha, gamma)
        dp = (pu - pl) * chord
        ddp = (-su - sl) * chord
        sd, cd = np.sin(d), np.cos(d)
        f = body_moment + dp * (ze * sd - xe * cd)
        fp = ddp * (ze * sd - xe * cd) + dp * (ze * cd + xe * sd)
        step = np.divide(f, fp, out=np.zeros_like(f), where=fp != 0)
        d_new = np.clip(d - step, -lim, lim)
        done = np.abs(d_new - d) <= xtol
        d = d_new
        if done.all():
            break
    return d, done & (np.abs(d) < lim)


def _illinois(residual, lim, xtol, max_iter, strict, mach, alpha):
    """Vectorised Illinois (modified regula falsi) on [−lim, lim]; (root, bracketed mask)."""
    a = np.full(mach.shape, -lim)
    b = np.full(mach.shape, lim)
    fa, fb = residual(a), residual(b)
    ok = np.sign(fa) * np.sign(fb) <= 0
    if strict and not ok.all():
        bad = ~ok
        raise DomainError(
            f"Mach {mach[bad].flat[0]:g}, alpha {alpha[bad].flat[0]:g} rad{_where(bad)} cannot be "
            f"trimmed within the elevon limits ±{lim:g} rad"
        )
    side = np.zeros(mach.shape, dtype=int)
    x = np.where(fa == 0, a, b)
    x_prev = np.full(mach.shape, np.inf)
    for _ in range(max_iter):
        if np.all((np.abs(b - a) <= xtol) | (np.abs(x - x_prev) <= xtol) | ~ok):
            break
        x_prev = x
        denom = fb - fa
        x = np.where(denom != 0, (a * fb - b * fa) / np.where(denom == 0, 1.0, denom), 0.5 * (a + b))
        x = np.where((x <= np.minimum(a, b)) | (x >= np.maximum(a, b)), 0.5 * (a + b), x)
        fx = residual(x)
        left = np.sign(fx) == np.sign(fa)  # root lies in [x, b]
        # Illinois: halve the retained end's value when it is kept twice.
        fb = np.where(left & (side == 1), fb / 2, fb)
        fa = np.where(~left & (side == -1), fa / 2, fa)
        a, fa = np.where(left, x, a), np.where(left, fx, fa)
        b, fb = np.where(left, b, x), np.where(left, fb, fx)
        side = np.where(left, 1, -1)
        done = fx == 0
        a, b = np.where(done, x, a), np.where(done, x, b)
    return x, ok


def static_margin_sign(vehicle: Vehicle, mach, alpha, dalpha: float = 1e-4, **kw) -> np.ndarray:
    """dM/dα at fixed trimmed elevon [ft·lbf/ft/rad]; negative means statically stable.

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        mach: freestream Mach number [-].
        alpha: angle of attack [rad].
        dalpha: the α step of the finite difference [rad].
    """
    t = trim(vehicle, mach, alpha, **kw)
    p_inf = kw.get("p_inf", 2116.22)
    t_inf = kw.get("t_inf", 518.67)

    def moment(al):
        b = body_panels(vehicle, mach, al, p_inf, t_inf)
        return b["moment"] + elevon_forces(vehicle, mach, al, t.elevon, p_inf, t_inf)["moment"]

    return (moment(np.asarray(alpha) + dalpha) - moment(np.asarray(alpha) - dalpha)) / (2 * dalpha)
