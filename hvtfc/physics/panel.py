"""Panel method (docs/model.md §5): pressures, temperatures, forces and moment.

Each panel's stream is reached from the freestream (or from the previous
panel's stream) by one oblique shock or Prandtl-Meyer expansion; its pressure
acts on the panel's horizontal length at its centre. Body axes: x forward,
z down; pitching moment positive nose-up about the centre of mass.

Everything is vectorised: ``mach``, ``alpha`` and ``elevon`` broadcast
together, and so do the freestream pressure and temperature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvtfc._checks import as_finite_array, broadcast
from hvtfc.physics.gasdynamics import (
    NO_TURN,
    _check_supersonic,
    _expansion_pressures,
    _plain_streams,
    _sin_cos,
    _turn_both_ways,
    turn,
)
from hvtfc.physics.vehicle import Vehicle


@dataclass(frozen=True)
class PanelResult:
    """Panel-method output at an array of conditions (all arrays of one shape).

    Attributes:
        p_upper, p_lower, p_nacelle, p_aft: body panel pressures [psf].
        p_elevon_upper, p_elevon_lower: elevon face pressures [psf].
        t_upper, t_lower: forward panel static temperatures [R].
        t_max: the hotter forward panel, max(t_upper, t_lower) [R].
        fx_body, fz_body: body-only forces, body axes [lbf/ft].
        fx_elevon, fz_elevon: elevon forces, body axes [lbf/ft].
        lift, drag: total lift and drag [lbf/ft].
        moment: total pitching moment about the centre of mass [ft·lbf/ft].
        lift_body, drag_body, moment_body: body-only values (no elevon).
    """

    p_upper: np.ndarray
    p_lower: np.ndarray
    p_nacelle: np.ndarray
    p_aft: np.ndarray
    p_elevon_upper: np.ndarray
    p_elevon_lower: np.ndarray
    t_upper: np.ndarray
    t_lower: np.ndarray
    t_max: np.ndarray
    fx_body: np.ndarray
    fz_body: np.ndarray
    fx_elevon: np.ndarray
    fz_elevon: np.ndarray
    lift: np.ndarray
    drag: np.ndarray
    moment: np.ndarray
    lift_body: np.ndarray
    drag_body: np.ndarray
    moment_body: np.ndarray


def lift_drag(fx, fz, alpha):
    """Lift and drag [lbf/ft] from body-axis forces (x forward, z down).

    Args:
        fx: body-axis force along x [lbf/ft].
        fz: body-axis force along z [lbf/ft].
        alpha: angle of attack [rad].
    """
    return _lift_drag(fx, fz, *_sin_cos(alpha))


def _lift_drag(fx, fz, sa, ca):
    """:func:`lift_drag` given sin α and cos α."""
    return fx * sa - fz * ca, -fx * ca - fz * sa


def body_panels(vehicle: Vehicle, mach, alpha, p_inf, t_inf, gamma: float = 1.4) -> dict:
    """Pressures, temperatures, forces and moment of the body panels only.

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        mach: freestream Mach number [-], > 1.
        alpha: angle of attack [rad].
        p_inf: freestream pressure [psf].
        t_inf: freestream temperature [R].
        gamma: ratio of specific heats [-].

    Returns a dict of arrays: p_upper, p_lower, p_nacelle, p_aft [psf],
    t_upper, t_lower [R], fx, fz [lbf/ft] and moment [ft·lbf/ft].
    """
    v = vehicle
    _, p_u, t_u = turn(mach, p_inf, t_inf, v.tau_u - alpha, gamma)
    m_l, p_l, t_l = turn(mach, p_inf, t_inf, v.tau_l + alpha, gamma)
    if v.tau_l > NO_TURN and v.tau_a > NO_TURN and _plain_streams(m_l, p_l, t_l):
        # nacelle, then aft: two successive expansions of the lower stream, whose
        # Prandtl-Meyer angles add up (one forward ν instead of two)
        p_n, p_a = _expansion_pressures(m_l, p_l, (v.tau_l, v.tau_a), gamma)
    else:  # vacuum, a subsonic lower stream (turn raises), one point: turn by turn
        m_n, p_n, t_n = turn(m_l, p_l, t_l, -v.tau_l * np.ones_like(m_l), gamma)
        _, p_a, _ = turn(m_n, p_n, t_n, -v.tau_a * np.ones_like(m_n), gamma)
    arms = v.arms()
    fx = {
        "upper": -p_u * v.length_upper * np.tan(v.tau_u),
        "fore": -p_l * v.length_fore * np.tan(v.tau_l),
        "nacelle": np.zeros_like(p_n),
        "aft": p_a * v.length_aft * np.tan(v.tau_a),
    }
    fz = {
        "upper": p_u * v.length_upper,
        "fore": -p_l * v.length_fore,
        "nacelle": -p_n * v.length_nacelle,
        "aft": -p_a * v.length_aft,
    }
    moment = sum(arms[k][1] * fx[k] - arms[k][0] * fz[k] for k in fx)
    return {
        "p_upper": p_u, "p_lower": p_l, "p_nacelle": p_n, "p_aft": p_a,
        "t_upper": t_u, "t_lower": t_l,
        "fx": sum(fx.values()), "fz": sum(fz.values()), "moment": moment,
    }


def elevon_forces(vehicle: Vehicle, mach, alpha, elevon, p_inf, t_inf, gamma: float = 1.4) -> dict:
    """Elevon face pressures [psf], body-axis forces [lbf/ft] and moment [ft·lbf/ft].

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        mach: freestream Mach number [-].
        alpha: angle of attack [rad].
        elevon: elevon deflection [rad].
        p_inf: freestream pressure [psf].
        t_inf: freestream temperature [R].
        gamma: ratio of specific heats [-].
    """
    theta_e = -elevon - alpha
    # the upper face turns the stream by θ_e and the lower by −θ_e
    p_eu, p_el = _turn_both_ways(mach, p_inf, t_inf, theta_e, gamma)
    dp = (p_eu - p_el) * vehicle.elevon_chord
    se, ce = _sin_cos(elevon)
    fx = dp * se
    fz = dp * ce
    xe, ze = vehicle.arms()["elevon"]
    return {"p_eu": p_eu, "p_el": p_el, "fx": fx, "fz": fz, "moment": ze * fx - xe * fz}


def _inputs(mach, alpha, elevon, p_inf, t_inf):
    arrays = {
        "mach": as_finite_array(mach, "mach"),
        "alpha": as_finite_array(alpha, "alpha"),
        "elevon": as_finite_array(elevon, "elevon"),
        "p_inf": as_finite_array(p_inf, "p_inf"),
        "t_inf": as_finite_array(t_inf, "t_inf"),
    }
    out = broadcast(arrays)
    _check_supersonic(out[0])
    return out


def panel_method(vehicle: Vehicle, mach, alpha, elevon, p_inf, t_inf, gamma: float = 1.4) -> PanelResult:
    """The full panel method at arrays of conditions.

    Args:
        vehicle: geometry and mass.
        mach: freestream Mach number [-], > 1.
        alpha: angle of attack [rad].
        elevon: elevon deflection, positive trailing-edge down [rad].
        p_inf: freestream pressure [psf].
        t_inf: freestream temperature [R].
        gamma: ratio of specific heats [-].

    Raises:
        InputError: non-finite values or shapes that do not broadcast.
        DomainError: a subsonic stream or a detached shock on any panel.
    """
    mach, alpha, elevon, p_inf, t_inf = _inputs(mach, alpha, elevon, p_inf, t_inf)
    b = body_panels(vehicle, mach, alpha, p_inf, t_inf, gamma)
    e = elevon_forces(vehicle, mach, alpha, elevon, p_inf, t_inf, gamma)
    sa, ca = _sin_cos(alpha)
    lb, db = _lift_drag(b["fx"], b["fz"], sa, ca)
    lift, drag = _lift_drag(b["fx"] + e["fx"], b["fz"] + e["fz"], sa, ca)
    return PanelResult(
        p_upper=b["p_upper"], p_lower=b["p_lower"], p_nacelle=b["p_nacelle"], p_aft=b["p_aft"],
        p_elevon_upper=e["p_eu"], p_elevon_lower=e["p_el"],
        t_upper=b["t_upper"], t_lower=b["t_lower"], t_max=np.maximum(b["t_upper"], b["t_lower"]),
        fx_body=b["fx"], fz_body=b["fz"], fx_elevon=e["fx"], fz_elevon=e["fz"],
        lift=lift, drag=drag, moment=b["moment"] + e["moment"],
        lift_body=lb, drag_body=db, moment_body=b["moment"],
    )


def forward_temperatures(vehicle: Vehicle, mach, alpha, gamma: float = 1.4):
    """Static temperature ratios T_u/T∞ and T_l/T∞ of the two forward panels.

    Args:
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        mach: freestream Mach number [-].
        alpha: angle of attack [rad].
        gamma: ratio of specific heats [-].
    """
    mach = as_finite_array(mach, "mach")
    alpha = as_finite_array(alpha, "alpha")
    mach, alpha = broadcast({"mach": mach, "alpha": alpha})
    _check_supersonic(mach)
    one = np.ones_like(mach)
    _, _, t_u = turn(mach, one, one, vehicle.tau_u - alpha, gamma)
    _, _, t_l = turn(mach, one, one, vehicle.tau_l + alpha, gamma)
    return t_u, t_l
