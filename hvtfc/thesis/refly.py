"""Re-flight of an OCP solution through the direct panel model (the check of §4).

Each solution's control history is flown again through the panel model with
the adaptive integrator, sampled :data:`SAMPLES` times per node interval, and
checked **continuously** (issue 13): the deepest no-fly incursion [ft], the
largest T_max excess [R] and α excess [rad] anywhere on the sampled flight,
and the largest elevon rate [rad/s]. A solution meets its constraints only
when it does so continuously, within :data:`TOLERANCES`.

The re-flown cost is a check for OCP 1 only: OCP 2 and 3's cost depends on
the controls alone, so their re-flown cost equals DPIP's by construction;
there the re-flight's terminal state is compared with DPIP's instead.
"""

from __future__ import annotations

import numpy as np

from hvtfc.dynamics import IALPHA, IV, IX, IZ, dynamics_from_config
from hvtfc.thesis.flyable import elevon_rate_max
from hvtfc.thesis.problems import OCPSolution, constraint_violations, ocp_cost
from hvtfc.thesis.zones import deepest_incursion, zones_from_config

#: The re-flight's key for OCP 2's deepest no-fly incursion between nodes [ft] (not a
#: violation of the constraints, which docs/model.md §10 sets at the nodes).
BETWEEN_NODES = "no_fly_between_nodes_ft"
#: re-flight samples per node interval (the continuous checks)
SAMPLES = 20
#: how far a continuous check may exceed its constraint and still count as met
TOLERANCES = {"zone_incursion_ft": 10.0, "temperature_excess_R": 0.5, "alpha_excess_rad": 1e-4}
#: the words the report uses for a solution that meets its constraints at the nodes but not between
NODES_ONLY = "meets its constraints at the nodes only"


def continuous_checks(cfg, number: int, dyn, fine_states, U, dt: float, rate_bound: float | None) -> dict:
    """The continuous checks of a sampled flight: each excess in its unit (None where the problem has none).

    Args:
        cfg: the loaded config.
        number: the problem, 1, 2 or 3.
        dyn: the :class:`~hvtfc.dynamics.Dynamics` of the re-flight.
        fine_states: the flight sampled :data:`SAMPLES` times per node interval ``(M, n)``
            [ft, ft, rad, rad, ft/s(, rad/s)].
        U: the held controls ``(N−1, 1)`` [rad or rad/s].
        dt: the node spacing [s].
        rate_bound: the elevon-rate bound the solution was solved with [rad/s] (None: none).
    """
    F = np.asarray(fine_states, dtype=float)
    out = {"zone_incursion_ft": None, "temperature_excess_R": None}
    lo, hi = cfg.domains.alpha if number == 1 else cfg.domains.trimmed_alpha
    a = F[:, IALPHA]
    out["alpha_excess_rad"] = _worst(np.maximum(a - hi, lo - a))
    if number == 2:
        geometry = zones_from_config(cfg)
        out["zone_incursion_ft"] = _worst(np.max([z.depth(F[:, IX], F[:, IZ]) for z in geometry], axis=0))
    if number == 3:
        t = np.asarray(dyn.aero.trimmed(F[:, IZ], F[:, IV], F[:, IALPHA])["t_max"])
        out["temperature_excess_R"] = _worst(t - cfg.ocp3.t_limit)
    if number == 1:  # the held elevon commands, node to node
        out["elevon_rate_max_rad_s"] = elevon_rate_max(U, dt)
    else:  # the trimmed elevon along the sampled flight
        U = np.asarray(U, dtype=float)
        held = U[np.minimum(np.arange(F.shape[0]) // SAMPLES, U.shape[0] - 1)]
        elevon = np.asarray(dyn.outputs(F, held)["elevon"], dtype=float)
        out["elevon_rate_max_rad_s"] = elevon_rate_max(elevon, dt / SAMPLES)
    out["elevon_rate_bound_rad_s"] = rate_bound
    return out


def _worst(excess) -> float:
    """The largest excess (0 when met) of a sampled flight; a constraint the fixed start itself
    violates (OCP 3 starts above T_limit) is checked from the first node on, where the problem imposes it."""
    e = np.asarray(excess, dtype=float)
    if e[0] > 0.0:
        e = e[SAMPLES:]
    return float(max(0.0, np.max(e, initial=0.0)))


def verdict(checks: dict) -> bool:
    """True when every continuous check is within its tolerance (and the rate within its bound).

    Args:
        checks: :func:`continuous_checks`.
    """
    ok = all(checks.get(k) is None or checks[k] <= tol for k, tol in TOLERANCES.items())
    bound = checks.get("elevon_rate_bound_rad_s")
    if bound:
        ok = ok and checks["elevon_rate_max_rad_s"] <= bound * (1.0 + 1e-6)
    return bool(ok)


def _rate_bound(cfg, sol: OCPSolution) -> float | None:
    if sol.number != 1 or sol.variant != "flyable" or cfg.ocp1.flyable.elevon_rate_max <= 0.0:
        return None
    return float(cfg.ocp1.flyable.elevon_rate_max)


def refly(cfg, sol: OCPSolution) -> dict:
    """Fly a solution's controls through the panel model with the adaptive integrator.

    Returns the re-flown node states, the cost (OCP 1; None for OCP 2 and 3),
    the terminal-state difference from DPIP's, the violations at the nodes
    (ft, rad, R), the continuous checks (:func:`continuous_checks`, under
    ``checks``) with their verdict (``meets_constraints``) and, for OCP 2, the
    deepest no-fly incursion between nodes.

    Args:
        cfg: the loaded config.
        sol: the :class:`~hvtfc.thesis.problems.OCPSolution` to fly.
    """
    from hvtfc.aero import DirectAero
    from hvtfc.physics import atmosphere_from_config, vehicle_from_config
    from hvtfc.simulate import NodeControl, integrate_adaptive

    model = "full-state" if sol.number == 1 else "zero-moment"
    direct = DirectAero(vehicle_from_config(cfg), atmosphere_from_config(cfg), cfg.constants.gamma)
    dyn = dynamics_from_config(cfg, model, direct)
    s = cfg.simulation
    U = sol.result.U
    ctrl = NodeControl(sol.times, U, kind="hold")
    x0 = sol.result.X[0]
    fine = np.linspace(sol.times[0], sol.times[-1], SAMPLES * (sol.times.size - 1) + 1)
    traj = integrate_adaptive(dyn, x0, ctrl, fine, s.rtol, s.atol, s.max_step)
    out = {"status": traj.status, "message": traj.message}
    if not traj.completed:
        out.update(cost=None, violations={}, states=np.full((sol.times.size, dyn.n), np.nan), checks={},
                   meets_constraints=False, terminal_error=None)
        return out
    X = traj.states[::SAMPLES]
    out["states"] = X
    out["cost"] = ocp_cost(cfg, sol.number, sol.times, X, U) if sol.number == 1 else None
    out["terminal_error"] = (X[-1] - sol.result.X[-1]).tolist()
    viol = constraint_violations(cfg, sol.number, dyn, X, U)
    if sol.number == 2:
        viol[BETWEEN_NODES] = deepest_incursion(cfg, traj.states[:, IX], traj.states[:, IZ])
    out["violations"] = viol
    dt = float(sol.times[1] - sol.times[0])
    out["checks"] = continuous_checks(cfg, sol.number, dyn, traj.states, U, dt, _rate_bound(cfg, sol))
    out["meets_constraints"] = verdict(out["checks"])
    out["fine_t"], out["fine_states"] = traj.t, traj.states
    return out
