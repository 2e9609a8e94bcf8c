"""The path constraints of the thesis's OCPs as stage functions, and the trajectory's domain check.

Each builder returns a pair ``(c(X, j), c_jac(X, j))`` on the states of a
node set (``c ≤ 0`` required, rows scaled by :mod:`hvtfc.thesis.constraint_rows`);
:mod:`hvtfc.thesis.problems` imposes them on the next state of every stage.
With the Mach TFC model and ``compiled`` set, the Mach number, T_max and the
domain check run in compiled batch kernels (:mod:`hvtfc.ocp.compiled`), and
OCP 2's zone and trimmed-domain rows on the next state are one compiled batch
(:func:`zone_domain_next_state`); the array path is the reference they are
tested against.
"""

from __future__ import annotations

import numpy as np

from hvtfc.dynamics import IALPHA, IV, IZ, Dynamics
from hvtfc.kernels._jit import FLOAT_ERRORS
from hvtfc.kernels.atmosphere import atmosphere_params, mach_and_partials
from hvtfc.kernels.constraints import zone_domain_jac_k, zone_domain_rows_k
from hvtfc.ocp.compiled import CompiledStep, trimmed_t_max
from hvtfc.ocp.problem import next_state_constraint
from hvtfc.thesis import constraint_rows as cr
from hvtfc.thesis.constraint_rows import INACTIVE
from hvtfc.thesis.zones import zones_from_config


def mach_and_grad(dyn: Dynamics, X, compiled: bool = True):
    """Mach number of states ``(R, n)`` and its partials w.r.t. z [1/ft] and v [s/ft].

    Args:
        dyn: the equations of motion with their aero model.
        X: states ``(R, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        compiled: one compiled batch (:func:`~hvtfc.kernels.atmosphere.mach_and_partials`);
            else the array path's freestream.
    """
    if compiled:
        return mach_and_partials(dyn.aero.atmosphere, X[:, IZ], X[:, IV])
    fs = dyn.aero.atmosphere.freestream(X[:, IZ], X[:, IV], derivatives=True)
    return fs.mach, fs.dmach_dz, fs.dmach_dv


def trimmed_domain_constraint(cfg, dyn: Dynamics, compiled: bool = True):
    """α and M inside the trimmed domain: 4 rows, scaled (Mach by :func:`mach_and_grad`).

    Args:
        cfg: the run configuration (its ``domains``, ``zones`` and OCP sections).
        dyn: the equations of motion with their aero model.
        compiled: compiled batch kernels for the Mach TFC model (False: the array path).
    """
    a_lo, a_hi = cfg.domains.trimmed_alpha
    m_lo, m_hi = cfg.domains.mach
    n = dyn.n

    def c(X, j):
        mach, _, _ = mach_and_grad(dyn, X, compiled)
        a = X[:, IALPHA]
        return np.stack([(a - a_hi) / cr.SCALE_RAD, (a_lo - a) / cr.SCALE_RAD,
                         (mach - m_hi) / cr.SCALE_MACH, (m_lo - mach) / cr.SCALE_MACH], axis=1)

    def c_jac(X, j):
        r = X.shape[0]
        out = np.zeros((r, 4, n))
        _, dmdz, dmdv = mach_and_grad(dyn, X, compiled)
        out[:, 0, IALPHA] = 1.0 / cr.SCALE_RAD
        out[:, 1, IALPHA] = -1.0 / cr.SCALE_RAD
        out[:, 2, IZ], out[:, 2, IV] = dmdz / cr.SCALE_MACH, dmdv / cr.SCALE_MACH
        out[:, 3, IZ], out[:, 3, IV] = -dmdz / cr.SCALE_MACH, -dmdv / cr.SCALE_MACH
        return out

    return c, c_jac


def zone_constraint(cfg, n: int, zones: np.ndarray):
    """Each zone's margin at the nodes of its node set, switched off (INACTIVE) elsewhere.

    Args:
        cfg: the run configuration (its ``domains``, ``zones`` and OCP sections).
        n: the state size.
        zones: ``(2, ...)``, indexed by the constraint's point index ``j`` (a node, or for the
            between-node points the pair ``(k, s)``).
    """
    geometry = zones_from_config(cfg)
    zones = np.asarray(zones, dtype=bool)

    def c(X, *j):
        j = tuple(np.asarray(a) for a in j)
        return np.stack([np.where(zones[(i, *j)], zone.margin(X[:, IZ]) / cr.SCALE_FT, INACTIVE)
                         for i, zone in enumerate(geometry)], axis=1)

    def c_jac(X, *j):
        j = tuple(np.asarray(a) for a in j)
        out = np.zeros((X.shape[0], len(geometry), X.shape[1]))
        for i, zone in enumerate(geometry):
            out[:, i, IZ] = np.where(zones[(i, *j)], zone.dmargin_dz / cr.SCALE_FT, 0.0)
        return out

    return c, c_jac


def zone_domain_next_state(cfg, dyn: Dynamics, zones: np.ndarray, f, f_jac):
    """OCP 2's node rows (each zone, then the trimmed domain) on the next state: the stage pair (g, g_jac).

    The rows and numbers of :func:`~hvtfc.ocp.problem.next_state_constraint` over
    :func:`zone_constraint` and :func:`trimmed_domain_constraint`, each call one compiled batch
    (:mod:`hvtfc.kernels.constraints`): the values to the bit, the Jacobians to rounding (the
    chain product sums the rows' nonzero partials only). Where a batch cannot finish (a state
    outside the atmosphere or not finite, a step Jacobian not finite, a node outside ``zones``)
    that pair answers, returning or raising what it always does.

    Args:
        cfg: the run configuration (its ``domains`` and ``ocp2`` sections).
        dyn: the equations of motion with their aero model.
        zones: the zones' node sets ``(number of zones, N)``.
        f, f_jac: the stage dynamics ``f(X, U, k)`` and its Jacobians.
    """
    zc, zc_jac = zone_constraint(cfg, dyn.n, zones)
    dc, dc_jac = trimmed_domain_constraint(cfg, dyn, True)
    ref_g, ref_g_jac = next_state_constraint([(zc, zc_jac), (dc, dc_jac)], f, dynamics_jac=f_jac)
    geometry = zones_from_config(cfg)
    (a_lo, a_hi), (m_lo, m_hi) = cfg.domains.trimmed_alpha, cfg.domains.mach
    prm = np.array([cr.SCALE_FT, INACTIVE, a_lo, a_hi, cr.SCALE_RAD, m_lo, m_hi, cr.SCALE_MACH, len(geometry),
                    *[v for zone in geometry for v in (zone.z, float(zone.side == "floor"))]])
    atm, active = atmosphere_params(dyn.aero.atmosphere), np.ascontiguousarray(zones, dtype=np.bool_)
    p = len(geometry) + 4
    shaped = active.ndim == 2 and active.shape[0] == len(geometry)  # else the array pair decides

    def rows(X, U, k):
        Xn = np.ascontiguousarray(f(X, U, k), dtype=np.float64)
        j = np.asarray(k, dtype=np.int64).reshape(-1) + 1
        if not shaped or (j.size and (j.min() < 0 or j.max() >= active.shape[1])):
            return None  # the array pair indexes the node sets (and raises what numpy raises)
        c, dz, dv = np.empty((Xn.shape[0], p)), np.empty(Xn.shape[0]), np.empty(Xn.shape[0])
        try:
            ok = zone_domain_rows_k(prm, atm, Xn, active, j, c, dz, dv)
        except FLOAT_ERRORS:  # only when the kernels run as Python (NUMBA_DISABLE_JIT)
            ok = False
        return (c, j, dz, dv) if ok else None

    def g(X, U, k):
        out = rows(X, U, k)
        return ref_g(X, U, k) if out is None else out[0]

    def g_jac(X, U, k):
        out = rows(X, U, k)
        if out is None:
            return ref_g_jac(X, U, k)
        _, j, dz, dv = out
        fx, fu = (np.ascontiguousarray(a, dtype=np.float64) for a in f_jac(X, U, k))
        gx, gu = np.empty((fx.shape[0], p, fx.shape[2])), np.empty((fx.shape[0], p, fu.shape[2]))
        try:
            ok = zone_domain_jac_k(prm, active, j, dz, dv, fx, fu, gx, gu)
        except FLOAT_ERRORS:
            ok = False
        return (gx, gu) if ok else ref_g_jac(X, U, k)

    return g, g_jac


def temperature_constraint(cfg, dyn: Dynamics, compiled: bool = True):
    """OCP 3's T_max [R] at most ``ocp3.t_limit``: 1 row, scaled.

    Args:
        cfg: the run configuration (its ``domains``, ``zones`` and OCP sections).
        dyn: the equations of motion with their aero model.
        compiled: compiled batch kernels for the Mach TFC model (False: the array path).
    """
    limit = cfg.ocp3.t_limit
    n = dyn.n

    def t_max(X, derivatives):
        fast = trimmed_t_max(dyn.aero, X[:, IZ], X[:, IV], X[:, IALPHA]) if compiled else None
        if fast is not None:
            return fast[0], fast[1].T
        r = dyn.aero.trimmed(X[:, IZ], X[:, IV], X[:, IALPHA], derivatives=derivatives)
        return np.asarray(r["t_max"]), (np.asarray(r.jac["t_max"]) if derivatives else None)

    def c(X, j):
        return ((t_max(X, False)[0] - limit) / cr.SCALE_R).reshape(-1, 1)

    def c_jac(X, j):
        jt = t_max(X, True)[1]  # d/d(altitude, velocity, alpha)
        out = np.zeros((X.shape[0], 1, n))
        out[:, 0, IZ], out[:, 0, IV], out[:, 0, IALPHA] = jt[0] / cr.SCALE_R, jt[1] / cr.SCALE_R, jt[2] / cr.SCALE_R
        return out

    return c, c_jac


def in_domain_check(dyn: Dynamics, fast: CompiledStep | None = None):
    """The trajectory check: every node inside ``dyn``'s limits.

    Args:
        dyn: the equations of motion with their aero model.
        fast: the compiled step (its :meth:`~hvtfc.ocp.compiled.CompiledStep.inside`), or None for
            the array path (:meth:`~hvtfc.dynamics.Dynamics.violations`).
    """
    def check(X, U):
        if fast is not None and (inside := fast.inside(X, U)) is not None:
            return inside
        X = X[:, :dyn.n]
        bad, _ = dyn.violations(X[:-1], U)
        bad_last, _ = dyn.violations(X[-1:], U[-1:])
        return not (bad.any() or bad_last.any())

    return check


def alpha_constraint(cfg):
    """OCP 1's α [rad] inside ``domains.alpha``: 2 rows, scaled.

    Args:
        cfg: the run configuration (its ``domains``, ``zones`` and OCP sections).
    """
    a_lo, a_hi = cfg.domains.alpha

    def ca(X, j):
        a = X[:, IALPHA]
        return np.stack([(a - a_hi) / cr.SCALE_RAD, (a_lo - a) / cr.SCALE_RAD], axis=1)

    def ca_jac(X, j):
        out = np.zeros((X.shape[0], 2, X.shape[1]))
        out[:, 0, IALPHA], out[:, 1, IALPHA] = 1.0 / cr.SCALE_RAD, -1.0 / cr.SCALE_RAD
        return out

    return ca, ca_jac


__all__ = ["alpha_constraint", "in_domain_check", "mach_and_grad", "temperature_constraint",
           "trimmed_domain_constraint", "zone_constraint"]
