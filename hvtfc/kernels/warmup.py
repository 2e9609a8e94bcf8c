"""Compile every kernel once and say how long each first call took.

numba compiles a kernel at its first call (and, with ``cache=True``, stores
the machine code on disk, so later processes only load it). :func:`compile_all`
makes those first calls with representative arguments and returns the wall
time of each, so a caller (the benchmarks, a CLI) can report the compile
cost a new user pays once, with an empty cache, against the load cost with
a warm one. It prints nothing.
"""

from __future__ import annotations

import time

import numpy as np


def _model_cases(ocp, pack, x5):
    """The per-model entry points of :mod:`hvtfc.kernels.ocp` (zero-moment, then full-state)."""
    out = []
    for full, x, m_iyy in ((False, x5, (10.0, 0.0)), (True, np.append(x5, 0.0), (10.0, 1e5))):
        n, tag, k = x.size, "full" if full else "zero_moment", ocp.BY_MODEL[full]
        head = (pack, *m_iyy, 32.174, 0.5)
        out += [
            (f"ocp.feedback_rollout_{tag}_k", k.rollout,
             (*head, np.tile(x, (3, 1)), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1, n)), 1.0,
              np.zeros((3, n)), np.zeros((2, 1)))),
            (f"ocp.feedback_rollout_jac_{tag}_k", k.rollout_jac,
             (*head, np.tile(x, (3, 1)), np.zeros((2, 1)), np.zeros((2, 1)), np.zeros((2, 1, n)), 1.0,
              np.zeros((3, n)), np.zeros((2, 1)), np.zeros((2, n, n)), np.zeros((2, n, 1)))),
            (f"ocp.rk4_batch_{tag}_k", k.step, (*head, np.tile(x, (2, 1)), np.zeros((2, 1)), np.zeros((2, n)))),
            (f"ocp.rk4_jac_batch_{tag}_k", k.jacobians,
             (*head, np.tile(x, (2, 1)), np.zeros((2, 1)), np.zeros((2, n)), np.zeros((2, n, n)),
              np.zeros((2, n, 1)))),
        ]
    return out


def _constraint_cases(constraints, atm, x):
    """OCP 2's compiled node rows (:mod:`hvtfc.kernels.constraints`): two zones, three nodes."""
    prm = np.array([1e4, -1.0, -0.1, 0.2, 0.1, 3.0, 7.0, 1.0, 2, 5e4, 0.0, 7e4, 1.0])
    active, j = np.ones((2, 3), dtype=np.bool_), np.arange(1, 3)
    return [
        ("constraints.zone_domain_rows_k", constraints.zone_domain_rows_k,
         (prm, atm, np.tile(x, (2, 1)), active, j, np.zeros((2, 6)), np.zeros(2), np.zeros(2))),
        ("constraints.zone_domain_jac_k", constraints.zone_domain_jac_k,
         (prm, active, j, np.zeros(2), np.zeros(2), np.zeros((2, 5, 5)), np.zeros((2, 5, 1)), np.zeros((2, 6, 5)),
          np.zeros((2, 6, 1)))),
    ]


def _cases():
    """(name, kernel, args) of every compiled entry point, on small synthetic inputs."""
    from hvtfc.kernels import (
        atmosphere,
        constraints,
        dynamics,
        gasdynamics,
        lookup,
        ocp,
        panel,
        plant,
        riccati,
        second_order,
        tfc,
        tfc_aero,
        trajectory,
    )

    atm = np.array([0.0, 282_152.0, 20_855_531.0, 1116.45, 2116.22, 518.67])
    geom = np.array([0.05, 0.09, 0.15, 50.0, 50.0, 20.0, 30.0] + [1.0] * 10 + [10.0, 0.35])
    axes3 = tfc.point_axes(np.array([[3.0, 7.0], [-0.2, 0.2], [-0.2, 0.2]]), (6, 6, 6), 1e-12)
    axes2 = tfc.point_axes(np.array([[3.0, 7.0], [-0.2, 0.2]]), (6, 6), 1e-12)
    xi3, xi2, xi6 = np.full((216, 3), 1e-3), np.full((36, 3), 1e-3), np.full((36, 6), 1e-3)
    pack = tfc_aero.make_pack(atm, [(axes3, xi3), (axes2, xi2), (axes2, xi6)], list(range(3)) * 2
                              + list(range(6)) + [0, 1, 1, 1], 518.67)
    lax = lookup.point_axes(np.array([[3.0, 7.0], [-0.2, 0.2]]), (5, 5), 1e-12)
    x = np.array([0.0, 60_000.0, 0.05, 0.05, 5000.0])
    t = np.linspace(0.0, 1.0, 3)
    lim = trajectory.limits_array(None, False)
    return [
        ("atmosphere.freestream_k", atmosphere.freestream_k, (atm, 60_000.0, 5000.0)),
        ("atmosphere.freestream_derivs_k", atmosphere.freestream_derivs_k, (atm, 60_000.0, 5000.0)),
        ("atmosphere.freestream_second_k", atmosphere.freestream_second_k, (atm, 60_000.0, 5000.0)),
        ("atmosphere.mach_batch_k", atmosphere.mach_batch_k, (atm, np.full(2, 60_000.0), np.full(2, 5000.0))),
        ("gasdynamics.turn_k", gasdynamics.turn_k, (5.0, 100.0, 400.0, 0.1, 1.4)),
        ("gasdynamics.pressure_and_slope_k", gasdynamics.pressure_and_slope_k, (5.0, 100.0, 0.1, 1.4)),
        ("panel.panel_k", panel.panel_k, (geom, 5.0, 0.05, 0.1, 100.0, 400.0, 1.4)),
        ("panel.trim_k", panel.trim_k, (geom, 5.0, 0.05, 100.0, 400.0, 1.4, 1e-13)),
        ("panel.direct_full_k", panel.direct_full_k, (geom, atm, 60_000.0, 5000.0, 0.05, 0.1, 1.4)),
        ("panel.direct_trimmed_k", panel.direct_trimmed_k, (geom, atm, 60_000.0, 5000.0, 0.05, 1.4)),
        ("tfc.values_k", tfc.values_k, (axes3, xi3, np.array([5.0, 0.0, 0.0]), True)),
        ("tfc.derivatives_k", tfc.derivatives_k, (axes3, xi3, np.array([5.0, 0.0, 0.0]), True, 2)),
        ("tfc.point_into_k", tfc.point_into_k, (tfc.point_pack(axes3, xi3, True, 1),)),
        ("lookup.interpolate_k", lookup.interpolate_k, (lax, np.ones((2, 25)), np.array([5.0, 0.0]), True, 1e-12)),
        ("tfc_aero.point_full_k", tfc_aero.point_full_k, (pack, 60_000.0, 5000.0, 0.05, 0.1)),
        ("tfc_aero.point_trimmed_k", tfc_aero.point_trimmed_k, (pack, 60_000.0, 5000.0, 0.05)),
        ("tfc_aero.full_jac_k", tfc_aero.full_jac_k, (pack, 60_000.0, 5000.0, 0.05, 0.1)),
        ("tfc_aero.trimmed_jac_k", tfc_aero.trimmed_jac_k, (pack, 60_000.0, 5000.0, 0.05)),
        ("dynamics.tfc_rk4_k", dynamics.tfc_rk4_k, (pack, False, 10.0, 0.0, 32.174, x, 0.01, 0.5)),
        ("riccati.sweep_k", riccati.sweep_k,
         (np.zeros((2, 5)), np.zeros((2, 1)), np.tile(np.eye(5), (2, 1, 1)), np.zeros((2, 5, 1)), np.ones((2, 1, 1)),
          np.tile(np.eye(5), (2, 1, 1)), np.ones((2, 5, 1)), np.zeros((1, 5, 36)), False, np.zeros((2, 1, 5)),
          np.zeros((2, 1, 1)), np.ones((2, 1)), np.ones((2, 1)), -np.ones((2, 1)), 0.1, np.zeros(5), np.eye(5), 0.0,
          np.zeros((2, 1)), np.zeros((2, 1, 5)), np.zeros((2, 1)), np.zeros((2, 1, 5)), np.zeros((2, 1)),
          np.zeros((2, 1, 5)))),
        *_model_cases(ocp, pack, x),
        ("ocp.rk4_hess_fd_batch_k", ocp.rk4_hess_fd_batch_k,
         (pack, False, 10.0, 0.0, 32.174, 0.5, np.tile(x, (2, 1)), np.zeros((2, 1)), 6e-6, np.zeros((2, 5, 6, 6)))),
        ("second_order.zero_moment_rk4_second_batch_k", second_order.zero_moment_rk4_second_batch_k,
         (pack, 10.0, 32.174, 0.5, np.tile(x, (2, 1)), np.zeros((2, 1)), np.zeros((2, 5, 6, 6)))),
        ("tfc_aero.trimmed_t_max_batch_k", tfc_aero.trimmed_t_max_batch_k,
         (pack, np.full(2, 60_000.0), np.full(2, 5000.0), np.full(2, 0.05), np.zeros(2), np.zeros((2, 3)))),
        *_constraint_cases(constraints, atm, x),
        ("ocp.inside_limits_k", ocp.inside_limits_k,
         (trajectory.limits_array(None, False), atm, False, np.tile(x, (3, 1)), np.zeros((2, 1)))),
        ("riccati.linear_rollout_k", riccati.linear_rollout_k,
         (np.zeros((2, 5, 5)), np.zeros((2, 5, 1)), np.zeros((2, 1)), np.zeros((2, 1, 5)), np.zeros((3, 5)),
          np.zeros((2, 1)))),
        ("riccati.stationarity_k", riccati.stationarity_k,
         (np.zeros((2, 5, 5)), np.zeros((2, 5, 1)), np.zeros((2, 5)), np.zeros((2, 1)), np.zeros(5))),
        ("plant.fly_interval_k", plant.fly_interval_k,
         (geom, atm, np.array([1.0, 0.0, 1.0, 1.0, 1.0]), np.array([300.0, 1e5, 32.174, 1.4, 0.0, 0.0]),
          np.array([0.0, 2e5, 3.0, 10.0, -0.1, 0.2]), False, x, 0.25, 2, 0.0, 0.05, 0.05, np.zeros((2, 5)))),
        ("trajectory.integrate_tfc_k (zero moment)", trajectory.integrate_tfc_k,
         (pack, False, 10.0, 0.0, 32.174, lim, t, np.zeros((3, 4)), np.tile(x, (3, 1)), np.zeros(3),
          np.zeros((3, 3)))),
    ]


def compile_all() -> dict[str, float]:
    """Call every compiled kernel once; returns {kernel: seconds of that first call} in call order.

    With an empty numba cache the seconds are compile time; with a warm one
    they are the time to load the cached machine code (and a kernel already
    called in this process costs microseconds).
    """
    out = {}
    for name, kernel, args in _cases():
        t0 = time.perf_counter()
        kernel(*args)
        out[name] = time.perf_counter() - t0
    return out


__all__ = ["compile_all"]
