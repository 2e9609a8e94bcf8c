"""OCP 2 and OCP 3 as one discrete NLP, written once over an operations namespace.

The peer benchmark (:mod:`benchmarks.bench_ipopt`) hands CasADi + IPOPT
exactly the discrete problem DPIP solves (:mod:`hvtfc.thesis.problems`):

- the same TFC ξ of the trimmed (M, α) surrogate, as an expression: the
  inputs mapped to [−1, 1] by z = (x − a)·c − 1, Bonnet's recurrence for the
  Legendre rows, the tensor contraction with ξ (:mod:`hvtfc.surrogates.tfc`);
- the same US 1976 atmosphere (all seven layers, the geopotential altitude
  of the config's Earth radius) giving δ, φ and M = v / (a_SL √φ);
- the same zero-moment rates (eq. 2.23) and one classical RK4 step per node
  interval with the control held (multiple shooting: every node state is a
  variable, the RK4 step an equality);
- the same nodes, dt, start state, initial guess (Q ≡ 0 and its flight),
  cost w·½ Σ Q_k² Δt and constraints at nodes 1 … N−1: α and M in the trim
  domain, the zones on DPIP's (settled) zone node sets for OCP 2,
  T_max ≤ T_limit for OCP 3. DPIP's scaling of the constraints (ft by 10⁴, …)
  does not change the feasible set; IPOPT gets the plain bounds.

Every expression takes an :class:`Ops` namespace: :data:`NUMPY` evaluates the
formulation on arrays (its "numpy twin", which the tests compare with hvtfc's
own TFC, atmosphere and RK4 step whether or not CasADi is installed), and
:func:`casadi_ops` builds the same expressions symbolically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from hvtfc.dynamics import IALPHA, ITHETA, IV, IZ
from hvtfc.physics import atmosphere as _atm


@dataclass(frozen=True)
class Ops:
    """The elementary functions an expression needs, from numpy or CasADi."""

    sin: Any
    cos: Any
    exp: Any
    sqrt: Any
    fmin: Any
    fmax: Any
    where: Any  # where(condition, if_true, if_false)


NUMPY = Ops(np.sin, np.cos, np.exp, np.sqrt, np.minimum, np.maximum, np.where)


def casadi_ops() -> Ops:
    """The same namespace from CasADi (ImportError when it is not installed)."""
    import casadi as ca

    return Ops(ca.sin, ca.cos, ca.exp, ca.sqrt, ca.fmin, ca.fmax, ca.if_else)


def casadi_available() -> bool:
    """True when ``import casadi`` works (the optional ``bench`` extra)."""
    try:
        import casadi  # noqa: F401
    except ImportError:
        return False
    return True


# -- the TFC surrogate ----------------------------------------------------------
def legendre_expr(t, n: int) -> list:
    """P_0(t) … P_{n−1}(t) by Bonnet's recurrence (as :func:`hvtfc.surrogates.legendre.legendre_rows`)."""
    rows = [1.0 + 0.0 * t, t]
    for k in range(1, n - 1):
        rows.append(((2 * k + 1) * t * rows[k] - k * rows[k - 1]) / (k + 1))
    return rows[:n]


def tfc_expr(surrogate, inputs, output: str):
    """One output of a TFC surrogate at physical ``inputs`` (one expression per input), extrapolating."""
    o = list(surrogate.output_names).index(output)
    rows = []
    for x, (a, b), n in zip(inputs, surrogate.domains, surrogate.basis, strict=True):
        t = (x - float(a)) * (2.0 / (float(b) - float(a))) - 1.0
        rows.append(legendre_expr(t, int(n)))
    return _contract(np.asarray(surrogate.xi[o]), rows)


def _contract(xi: np.ndarray, rows: list[list]):
    """Σ ξ[k_1, …, k_d] P_{k_1} ⋯ P_{k_d}: the last axis first, one row list per axis."""
    if xi.ndim == 1:
        total = 0.0
        for k, p in enumerate(rows[0]):
            total = total + float(xi[k]) * p
        return total
    total = 0.0
    for k, p in enumerate(rows[0]):
        total = total + p * _contract(xi[k], rows[1:])
    return total


# -- the atmosphere -------------------------------------------------------------
def ratios_expr(z, earth_radius_ft: float, ops: Ops):
    """US 1976 δ and φ at geometric altitude z [ft] (as :meth:`Atmosphere.ratios`, every layer).

    Each layer's formula is evaluated at h clamped to that layer, so the
    layers not selected stay finite (no NaN in a branch ``where`` discards).
    """
    h = (earth_radius_ft * z / (earth_radius_ft + z)) / _atm._FT_PER_KM
    bases = _atm._H_BASE_KM.tolist()
    delta = phi = None
    for i, h_b in enumerate(bases):
        lo = -math.inf if i == 0 else h_b
        hi = bases[i + 1] if i + 1 < len(bases) else math.inf
        hc = ops.fmin(ops.fmax(h, lo), hi)
        dh = hc - h_b
        lapse, t_b, p_b = (float(_atm._LAPSE_K_PER_KM[i]), float(_atm._T_BASE_K[i]),
                           float(_atm._P_BASE[i]))
        temp = t_b + lapse * dh
        if lapse == 0.0:
            d_i = p_b * ops.exp(-_atm._GMR_K_PER_KM * dh / t_b)
        else:
            d_i = p_b * (t_b / temp) ** (_atm._GMR_K_PER_KM / lapse)
        p_i = temp / _atm._T_SL_K
        if delta is None:
            delta, phi = d_i, p_i
        else:
            delta, phi = ops.where(h >= h_b, d_i, delta), ops.where(h >= h_b, p_i, phi)
    return delta, phi


# -- the dynamics ---------------------------------------------------------------
@dataclass(frozen=True)
class ZeroMomentSpec:
    """The constants of the zero-moment model flown with the Mach TFC (:class:`MachTFCAero`)."""

    mass: float
    g: float
    a_sl: float
    t_sl: float
    earth_radius_ft: float
    trimmed: Any  # the trimmed (M, α) TFCSurrogate
    smooth_temperature: bool = False

    @classmethod
    def from_dynamics(cls, dyn) -> ZeroMomentSpec:
        aero = dyn.aero
        return cls(dyn.mass, float(dyn.g), aero.atmosphere.a_sl, aero.t_sl, aero.atmosphere.earth_radius_ft,
                   aero.trimmed_tfc, aero.smooth_temperature)


def mach_expr(spec: ZeroMomentSpec, z, v, ops: Ops):
    """(δ, φ, M) at altitude z [ft] and speed v [ft/s]."""
    delta, phi = ratios_expr(z, spec.earth_radius_ft, ops)
    return delta, phi, v / (spec.a_sl * ops.sqrt(phi))


def zero_moment_rates_expr(spec: ZeroMomentSpec, x, q, ops: Ops) -> list:
    """ẋ of the zero-moment model (eq. 2.23) at state ``x`` (5 entries) and pitch rate q [rad/s]."""
    z, alpha, v = x[IZ], x[IALPHA], x[IV]
    delta, _, mach = mach_expr(spec, z, v, ops)
    lift = delta * tfc_expr(spec.trimmed, (mach, alpha), "lift")
    drag = delta * tfc_expr(spec.trimmed, (mach, alpha), "drag")
    gam = x[ITHETA] - alpha
    c, s = ops.cos(gam), ops.sin(gam)
    m, g = spec.mass, spec.g
    return [v * c, v * s, q, (g * c - lift / m) / v + q, -drag / m - g * s]


def t_max_expr(spec: ZeroMomentSpec, x, ops: Ops):
    """T_max [R]: φ T_SL times the hotter forward panel's ratio (or the smooth fit)."""
    z, alpha, v = x[IZ], x[IALPHA], x[IV]
    _, phi, mach = mach_expr(spec, z, v, ops)
    if spec.smooth_temperature:
        ratio = tfc_expr(spec.trimmed, (mach, alpha), "t_ratio")
    else:
        ratio = ops.fmax(tfc_expr(spec.trimmed, (mach, alpha), "t_ratio_upper"),
                         tfc_expr(spec.trimmed, (mach, alpha), "t_ratio_lower"))
    return phi * spec.t_sl * ratio


def rk4_expr(rates, x, q, dt: float) -> list:
    """One classical RK4 step of ``dt`` with q held (as :func:`hvtfc.dynamics.rk4.rk4_step`)."""
    k1 = rates(x, q)
    k2 = rates([xi + 0.5 * dt * ki for xi, ki in zip(x, k1, strict=True)], q)
    k3 = rates([xi + 0.5 * dt * ki for xi, ki in zip(x, k2, strict=True)], q)
    k4 = rates([xi + dt * ki for xi, ki in zip(x, k3, strict=True)], q)
    return [xi + dt / 6.0 * (a + 2.0 * b + 2.0 * c + d)
            for xi, a, b, c, d in zip(x, k1, k2, k3, k4, strict=True)]


# -- the discrete problem ---------------------------------------------------------
@dataclass(frozen=True)
class Bounds:
    """The bounds of the node states 1 … N−1 and of the nonlinear node functions.

    Attributes:
        x_lo, x_hi: ``(N − 1, 5)`` state bounds (α in the trimmed domain, the zones' altitude limits,
            the atmosphere's altitude range; ±inf elsewhere).
        mach: (low, high) at every node.
        t_max_hi: T_limit [R] for OCP 3, else None.
    """

    x_lo: np.ndarray
    x_hi: np.ndarray
    mach: tuple[float, float]
    t_max_hi: float | None


def node_bounds(number: int, cfg, dyn, nodes: int, zones: np.ndarray | None) -> Bounds:
    """OCP ``number``'s constraints at nodes 1 … N−1 as bounds (zones: DPIP's node masks ``(2, N)``)."""
    lo = np.full((nodes - 1, dyn.n), -np.inf)
    hi = np.full((nodes - 1, dyn.n), np.inf)
    lo[:, IALPHA], hi[:, IALPHA] = cfg.domains.trimmed_alpha
    lo[:, IZ], hi[:, IZ] = dyn.limits.altitude
    if number == 2:
        from hvtfc.thesis.zones import zones_from_config

        for mask, zone in zip(np.asarray(zones, dtype=bool), zones_from_config(cfg), strict=True):
            sel = mask[1:]
            if zone.side == "floor":
                lo[sel, IZ] = np.maximum(lo[sel, IZ], zone.z)
            else:
                hi[sel, IZ] = np.minimum(hi[sel, IZ], zone.z)
    return Bounds(lo, hi, tuple(cfg.domains.mach), cfg.ocp3.t_limit if number == 3 else None)


def numpy_defects(spec: ZeroMomentSpec, x0, X, U, dt: float) -> np.ndarray:
    """The multiple-shooting defects X_{k+1} − RK4(X_k, U_k) ``(N − 1, 5)`` by the numpy twin."""
    X = np.asarray(X, dtype=float)
    prev = np.vstack([np.asarray(x0, dtype=float)[None], X[:-1]]).T

    def rates(x, q):
        return zero_moment_rates_expr(spec, x, q, NUMPY)

    nxt = np.stack(rk4_expr(rates, list(prev), np.asarray(U, dtype=float).reshape(-1), dt), axis=1)
    return X - nxt


def objective(weight: float, dt: float, U) -> float:
    """w·½ Σ Q_k² Δt (:func:`hvtfc.thesis.problems.ocp_cost` for OCP 2 and 3)."""
    return 0.5 * weight * dt * float(np.sum(np.asarray(U, dtype=float) ** 2))
