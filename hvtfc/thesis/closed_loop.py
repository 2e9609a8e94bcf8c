"""The thesis's OCPs flown closed loop: receding-horizon guidance against the dispersed panel model.

The guidance re-plans OCP 1, 2 or 3 with the surrogate (the problems of
:mod:`hvtfc.thesis.problems`, same costs and constraints) over the remaining
nodes to the fixed final time, from the truth plant's state
(:mod:`hvtfc.guidance`). Targets:

- OCP 2 and 3: the nominal open-loop plan's terminal altitude and velocity.
  Each re-plan adds the terminal penalty
  ½ w ((z_N − z*)/s_z)² + ½ w ((v_N − v*)/s_v)² (``closed_loop.terminal_*``),
  zero with zero gradient at the nominal plan, so without dispersions the
  nominal plan stays the solution;
- OCP 1: α_ref at the final time (its cost already tracks it).

A case succeeds when its flight completed, every re-plan converged (its
first attempt or its fallback, :meth:`OCPPlanner.fallback`; a re-plan that
fails both keeps the vehicle on the last good plan and is counted in the
case's ``replan_failures``, and the case then fails), the
terminal errors are within ``closed_loop.tol_*`` and the worst no-fly-zone
incursion (OCP 2, sampled at every plant step, between the nodes too) or
T_max excess (OCP 3) is within its tolerance. Statistics over the cases are
:mod:`hvtfc.thesis.closed_loop_summary`'s.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hvtfc.dynamics import IALPHA, IV, IX, IZ
from hvtfc.errors import HvtfcError
from hvtfc.guidance import (
    DispersedDirect,
    DispersionSpec,
    Plan,
    Plant,
    PlantLimits,
    draw,
    fly_closed_loop,
    fly_open_loop,
)
from hvtfc.thesis.problems import _section, build_ocp, ocp_cost
from hvtfc.thesis.zones import deepest_incursion, zone_masks


def targets(number: int, cfg, nominal: Plan) -> dict[str, float]:
    """The terminal targets: α_ref for OCP 1, the nominal plan's final z [ft] and v [ft/s] for OCP 2, 3.

    Args:
        number: the problem, 1, 2 or 3.
        cfg: the loaded config (OCP 1's α_ref [rad]).
        nominal: the nominal open-loop plan.
    """
    if number == 1:
        return {"alpha_rad": float(cfg.ocp1.alpha_ref)}
    return {"altitude_ft": float(nominal.X[-1, IZ]), "velocity_fps": float(nominal.X[-1, IV])}


def terminal_errors(number: int, tgt: dict, x) -> dict[str, float]:
    """Signed terminal errors of the final state ``x`` against the targets.

    Args:
        number: the problem, 1, 2 or 3.
        tgt: :func:`targets` (``alpha_rad`` [rad], or ``altitude_ft`` [ft] and ``velocity_fps`` [ft/s]).
        x: the final state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
    """
    if number == 1:
        return {"alpha_rad": float(x[IALPHA] - tgt["alpha_rad"])}
    return {"altitude_ft": float(x[IZ] - tgt["altitude_ft"]),
            "velocity_fps": float(x[IV] - tgt["velocity_fps"])}


def _terminal_penalty(w: float, tgt: dict, sz: float, sv: float, n: int):
    """½ w ((z − z*)/sz)² + ½ w ((v − v*)/sv)² with its gradient and Hessian."""
    z0, v0 = tgt["altitude_ft"], tgt["velocity_fps"]
    h = np.zeros((n, n))
    h[IZ, IZ], h[IV, IV] = w / sz**2, w / sv**2

    def lf(x):
        return 0.5 * w * (((x[IZ] - z0) / sz) ** 2 + ((x[IV] - v0) / sv) ** 2)

    def lf_grad(x):
        g = np.zeros_like(x)
        g[IZ], g[IV] = w * (x[IZ] - z0) / sz**2, w * (x[IV] - v0) / sv**2
        return g

    return lf, lf_grad, lambda x: h


@dataclass(frozen=True)
class Payload:
    """Everything a worker needs for any case (sent to each worker once).

    Attributes:
        cfg: the config; number: the OCP; aero: the guidance's model (the surrogate);
        direct: the panel model the truth plant disperses; nominal: the open-loop plan;
        zones: OCP 2's nominal zone node masks (else None).
    """

    cfg: object
    number: int
    aero: object
    direct: object
    nominal: Plan
    zones: np.ndarray | None = None

    @property
    def targets(self) -> dict[str, float]:
        return targets(self.number, self.cfg, self.nominal)


class OCPPlanner:
    """The planner of :mod:`hvtfc.guidance.receding` for OCP ``number`` (shrinking horizon).

    Args:
        payload: the Monte Carlo's :class:`Payload` (config, OCP number, surrogate, zones).
        plant_model: the truth plant's model, ``"zero-moment"`` or ``"full-state"`` (a full-state
            plant of OCP 2 or 3 flies the plan's trim elevon).
    """

    def __init__(self, payload: Payload, plant_model: str):
        cfg, self.number = payload.cfg, payload.number
        self.cfg, self.aero = cfg, payload.aero
        s = _section(cfg, self.number)
        self.times = np.linspace(0.0, s.tf, s.nodes)
        self.dt = s.tf / (s.nodes - 1)
        self.n = 6 if self.number == 1 else 5
        self.targets = payload.targets
        self._drift = [0.0, 0.0]  # speed innovations summed [ft/s] over the time they built up in [s]
        self._last_start = -1
        self._failed_run = 0  # consecutive re-plans that failed every attempt, up to the last (replanned)
        self.elevon_plant = plant_model == "full-state" and self.number != 1
        self.full_state_plant = plant_model == "full-state" or self.number == 1
        self.force_factors = [1.0, 1.0]  # the estimated truth/model lift and drag factors [-]
        self._cold = None  # the last problem's cold start (its controls and options)
        self._last = None  # the last re-plan's (x0, start, targets, zones)
        self._resolves = 0  # its re-solves with other zones (rezoned)
        self.fallbacks = 0  # re-plans of this flight that needed the fallback
        self.warm_feedback = bool(cfg.closed_loop.warm_feedback)  # warm starts follow the previous plan's policy
        self._options_from = None  # the OCP options the re-plans' options were made from (_replan_options)
        self._options_memo: dict[bool, tuple] = {}  # by full Hessian: (base, re-plan) options
        self._ocp0 = build_ocp(self.number, cfg, self.aero, zones=payload.zones)

    def observe(self, x, u: float, lift: float, drag: float) -> None:
        """Update the force factors from what the vehicle senses at state ``x``.

        Args:
            x: the plant's state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            u: the control flown there: Q [rad/s] (zero-moment plant) or δe [rad] (full-state).
            lift: the sensed lift [lbf/ft].
            drag: the sensed drag [lbf/ft].

        Each measured factor (sensed ÷ the surrogate's value at the same state and control,
        clipped to ``closed_loop.force_estimate_bounds``) enters the estimate through the
        filter k ← k + g (measured − k), g = ``closed_loop.force_estimate_gain`` (0: off).
        """
        c = self.cfg.closed_loop
        g = c.force_estimate_gain
        if g <= 0.0:
            return
        z, alpha, v = float(x[IZ]), float(x[IALPHA]), float(x[IV])
        if self.full_state_plant:
            model = self.aero.point_full(z, v, alpha, float(u))
        else:
            model = self.aero.point_trimmed(z, v, alpha)
        lo, hi = c.force_estimate_bounds
        for i, (sensed, predicted) in enumerate(((lift, model[0]), (drag, model[1]))):
            if predicted != 0.0 and np.isfinite(sensed):
                measured = min(hi, max(lo, sensed / predicted))
                self.force_factors[i] += g * (measured - self.force_factors[i])

    def _config_from(self, x0, start: int):
        cfg, s = self.cfg, _section(self.cfg, self.number)
        nodes = s.nodes - start
        x = tuple(float(v) for v in x0) + (0.0,) * (6 - len(x0))
        sim = dataclasses.replace(cfg.simulation, start=x)
        sec = dataclasses.replace(s, nodes=nodes, tf=self.dt * (nodes - 1))
        return dataclasses.replace(cfg, simulation=sim, **{f"ocp{self.number}": sec})

    def speed_drift(self, x0, start: int, guess: Plan) -> float:
        """The mean rate [ft/s²] at which the flown speed has departed from the plans' predictions.

        Args:
            x0: the plant's state at node ``start`` ``(n,)`` [ft, ft, rad, rad, ft/s].
            start: the re-plan's node.
            guess: the previous plan shifted to ``start`` (its row 0: what it predicted there).

        Each re-plan adds the innovation ``x0[IV] − guess.X[0, IV]`` and the time since the previous
        re-plan when ``guess`` is that re-plan's own plan (not after a failed one, whose interval is
        already counted); the rate is their quotient (0 before the second re-plan). It is the speed
        the surrogate does not know the truth loses (drag, density errors), per second.
        """
        if 0 <= guess.origin == self._last_start < start:
            self._drift[0] += float(x0[IV] - guess.X[0, IV])
            self._drift[1] += float(self.times[start] - self.times[guess.origin])
        self._last_start = start
        return self._drift[0] / self._drift[1] if self._drift[1] > 0.0 else 0.0

    def replan_targets(self, x0, start: int, guess: Plan) -> dict[str, float]:
        """The re-plan's terminal targets: the speed target raised by the drift still to come.

        Args:
            x0: the plant's state at node ``start`` ``(n,)`` [ft, ft, rad, rad, ft/s].
            start: the re-plan's node.
            guess: the previous plan shifted to ``start``.

        v* − k · (speed drift) · (time left) with k = ``closed_loop.drift_gain`` (0: the targets as
        they are): the surrogate's plan aims where the truth, losing speed at the rate seen so far,
        arrives at v*. The altitude target is kept.
        """
        tgt = dict(self.targets)
        k = self.cfg.closed_loop.drift_gain
        rate = self.speed_drift(x0, start, guess)
        if k > 0.0:
            tgt["velocity_fps"] -= k * rate * float(self.times[-1] - self.times[start])
        return tgt

    def problem(self, x0, start: int, guess: Plan):
        """OCP ``number`` over nodes ``start .. N − 1`` from ``x0`` (zones from ``guess``'s x).

        Args:
            x0: the plant's current state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            start: the full-horizon index of the re-plan's first node.
            guess: the previous plan shifted to ``start``.

        The DPIP options are ``closed_loop.replan_*``; with at most ``closed_loop.full_hessian_stages``
        stages left the Hessian is the full one (there an unreachable terminal target leaves a large
        residual that Gauss–Newton converges to slowly, and the stages are few), and so it is once
        ``closed_loop.full_hessian_after`` re-plans of the flight needed the fallback (a hard case:
        Gauss–Newton would crawl to its iteration limit every time).
        """
        zones = zone_masks(self.cfg, guess.X[:, IX]) if self.number == 2 else None
        c = self.cfg.closed_loop
        tgt = self.replan_targets(x0, start, guess) if self.number != 1 and c.terminal_weight > 0.0 else None
        self._last = (np.array(x0, dtype=float), start, tgt, zones)
        self._resolves = 0
        return self._build(x0, start, tgt, zones)

    def rezoned(self, res):
        """The last re-plan's problem again with the zone node sets of ``res``'s own trajectory, or None.

        Args:
            res: a DPIP result of the problem :meth:`problem` built last.

        OCP 2's zones cover the nodes whose downrange x lies in a zone's band. A re-plan takes them
        from the previous plan's x, but the vehicle flies faster or slower than that plan: a node
        can then be held below a zone's ceiling short of the zone (a constraint the re-plan may not
        be able to meet: it fails), or left free inside it. :mod:`~hvtfc.guidance.receding` asks
        after a re-plan that failed every attempt. None when ``res``'s zones are the ones it
        was solved with (or for OCP 1 and 3, which have no zones), or after ``closed_loop.zone_resolves``
        calls for this re-plan, or while :meth:`first_attempt_only`; otherwise (problem, options) with
        ``res``'s zones, the same state, targets and settings, to be solved once more.
        """
        if (self.number != 2 or self._last is None or self._resolves >= self.cfg.closed_loop.zone_resolves
                or self.first_attempt_only()
                or not np.all(np.isfinite(res.X))):
            return None
        x0, start, tgt, zones = self._last
        new = zone_masks(self.cfg, res.X[:, IX])
        if np.array_equal(new, zones):
            return None
        self._last = (x0, start, tgt, new)
        self._resolves += 1
        return self._build(x0, start, tgt, new)

    def _build(self, x0, start: int, tgt, zones):
        """(problem, options) of the re-plan from ``x0`` at ``start`` with targets ``tgt`` and ``zones``."""
        cfg = self._config_from(x0, start)
        ocp = build_ocp(self.number, cfg, self.guidance_aero(), zones=zones)
        problem = ocp.problem
        c = self.cfg.closed_loop
        if tgt is not None:
            lf, lg, lh = _terminal_penalty(c.terminal_weight, tgt, c.terminal_scale_ft,
                                           c.terminal_scale_fps, self.n)
            problem = dataclasses.replace(problem, terminal_cost=lf, terminal_cost_grad=lg,
                                          terminal_cost_hess=lh)
        full = (len(self.times) - 1 - start <= c.full_hessian_stages  # the end: a large residual, few stages
                or 0 < c.full_hessian_after <= self.fallbacks)
        base, opts = self._replan_options(ocp.options, full)
        self._cold = (ocp.u0, base)
        return problem, opts

    def _replan_options(self, options, full: bool):
        """(base, re-plan) DPIP options from the OCP's own ``options``, the Hessian full or not.

        The same for every re-plan of the flight that builds the same OCP options, so they are
        made once per Hessian choice (each made again only when ``options`` change).
        """
        if self._options_from != options:
            self._options_from, self._options_memo = options, {}
        if full not in self._options_memo:
            c = self.cfg.closed_loop
            # the functions are the built-in OCP's (whose options already skip the shape check) and
            # this module's terminal penalty (tested)
            base = dataclasses.replace(options, kkt_tol=c.replan_kkt_tol,
                                       max_linesearch_failures=c.replan_linesearch_failures)
            hessian = "full" if full else (c.replan_hessian if c.replan_hessian != "problem" else base.hessian)
            self._options_memo[full] = (base, dataclasses.replace(base, max_iter=c.replan_max_iter, hessian=hessian))
        return self._options_memo[full]

    def guidance_aero(self):
        """The surrogate the re-plans fly: scaled by the estimated force factors (:meth:`observe`)."""
        kl, kd = self.force_factors
        if kl == 1.0 and kd == 1.0:
            return self.aero
        if not hasattr(self.aero, "scaled"):
            raise HvtfcError(f"closed_loop.force_estimate_gain > 0 needs a model that scales its forces; "
                             f"{self.aero.name!r} cannot (set the gain to 0)")
        return self.aero.scaled(lift=kl, drag=kd)

    def fallback(self, options):
        """The second attempt of a re-plan that did not converge: ``(options, barrier floor)`` or None.

        Args:
            options: the first attempt's DPIP options (``closed_loop.replan_*``).

        ``closed_loop.fallback_hessian`` ("none": no second attempt) from a barrier of at
        least ``closed_loop.fallback_barrier``, at most ``closed_loop.fallback_max_iter``
        iterations, the same KKT tolerance. Each call that gives one counts one re-plan that
        needed it (:attr:`fallbacks`, which :meth:`problem` reads); None while
        :meth:`first_attempt_only`.
        """
        c = self.cfg.closed_loop
        if c.fallback_hessian == "none" or self.first_attempt_only():
            return None
        self.fallbacks += 1
        hessian = options.hessian if c.fallback_hessian == "problem" else c.fallback_hessian
        return (dataclasses.replace(options, hessian=hessian, max_iter=c.fallback_max_iter),
                float(c.fallback_barrier))

    def cold_start(self):
        """The last attempt of a re-plan every warm attempt failed: ``(U0, options)`` or None.

        The open-loop OCP's own start (its initial controls, barrier, Hessian and iteration
        limit) for the last problem :meth:`problem` built, at ``closed_loop.replan_kkt_tol``;
        None when ``closed_loop.cold_start`` is off, and right after a failed re-plan unless
        ``closed_loop.cold_start_after_failure`` is on (where a re-plan failed every attempt, the
        flight can nearly never meet its constraints, and the next cold start fails too, at most of
        its iteration limit), and while :meth:`first_attempt_only`.
        """
        c = self.cfg.closed_loop
        if (not c.cold_start or self._cold is None or (self._failed_run > 0 and not c.cold_start_after_failure)
                or self.first_attempt_only()):
            return None
        return self._cold

    def first_attempt_only(self) -> bool:
        """Whether the re-plans make their first attempt only (no fallback, cold start or zone re-solve).

        True once ``closed_loop.first_attempt_only_after`` consecutive re-plans failed every
        attempt (0: never), until a re-plan converges again. A failed re-plan already fails the
        case, so this changes only how the rest of a doomed flight is guided: its re-plans keep
        running, each at the cost of its first attempt (200 default cases: the four flights whose
        re-plans fail nearly all the way ran about twice as fast, the same successes). The count is
        :meth:`replanned`'s: a re-plan that raised (its start left the model's domain) neither
        extends nor ends a run of failures.
        """
        after = self.cfg.closed_loop.first_attempt_only_after
        return 0 < after <= self._failed_run

    def replanned(self, ok: bool) -> None:
        """Told after every re-plan that ran its attempts whether it converged (:meth:`cold_start` reads it).

        Args:
            ok: the re-plan converged.
        """
        self._failed_run = 0 if ok else self._failed_run + 1

    def references(self, plan: Plan):
        """Per interval the control the plant flies, and the plan's α at the nodes.

        Args:
            plan: the plan (its controls: elevon [rad] for OCP 1, pitch rate [rad/s] otherwise).
        """
        alpha = plan.X[:, IALPHA]
        if not self.elevon_plant:
            return plan.U[:, 0], alpha
        X = plan.X[:-1]
        return np.asarray(self.aero.trimmed(X[:, IZ], X[:, IV], X[:, IALPHA])["elevon"]), alpha


def plant_for(payload: Payload, d) -> Plant:
    """The truth plant of a case with dispersions ``d``.

    Args:
        payload: the Monte Carlo's :class:`Payload`.
        d: the case's :class:`~hvtfc.guidance.dispersions.CaseDispersion`.
    """
    cfg = payload.cfg
    c = cfg.closed_loop
    model = "full-state" if payload.number == 1 else c.plant
    unstable = cfg.vehicle.variant == "unstable"
    gain = cfg.simulation.feedback_gain if model == "full-state" and (payload.number != 1 or unstable) else 0.0
    dt = cfg.simulation.rk4_dt if model == "full-state" else c.plant_dt
    alpha = cfg.domains.alpha if model == "full-state" else cfg.domains.trimmed_alpha
    atm = payload.direct.atmosphere
    limits = PlantLimits((atm.z_min_ft, atm.z_max_ft), tuple(cfg.domains.mach), tuple(alpha))
    return Plant(DispersedDirect(payload.direct, d), model, cfg.constants.g, dt, limits, gain, d.wind_fps)


def _flight_summary(payload: Payload, plant: Plant, fl, t_final: float) -> dict:
    """Terminal errors, margins, cost and the flown trajectory of one flight."""
    cfg, number = payload.cfg, payload.number
    states, times = np.asarray(fl.states), np.asarray(fl.times)
    out = {"times": times, "states": states, "node_states": fl.node_states, "error": fl.error,
           "completed": fl.completed}
    try:
        t_max = plant.temperatures(states, check_from=times[-1] if fl.completed else None)
    except HvtfcError as exc:  # the final state is outside the domain
        out["error"], out["completed"] = out["error"] or str(exc), False
        t_max = np.full(len(states), np.nan)
    out["t_max"] = t_max
    out["zone_ft"] = deepest_incursion(cfg, states[:, IX], states[:, IZ])
    out["temperature_excess_R"] = float(np.nanmax(t_max) - cfg.ocp3.t_limit) if np.isfinite(t_max).any() else np.nan
    done = out["completed"] and abs(times[-1] - t_final) < 1e-9
    out["final_state"] = states[-1] if done else None
    out["terminal_errors"] = terminal_errors(number, payload.targets, states[-1]) if done else None
    ctl = fl.controls if fl.controls is not None else np.zeros((0, 1))
    out["cost"] = (float(ocp_cost(cfg, number, np.linspace(0.0, t_final, ctl.shape[0] + 1),
                                  fl.node_states[:, :6], ctl)) if done else None)
    return out


def _success(payload: Payload, f: dict, replans_ok: bool) -> bool:
    c = payload.cfg.closed_loop
    if not f["completed"] or f["terminal_errors"] is None or not replans_ok:
        return False
    tol = {"altitude_ft": c.tol_altitude_ft, "velocity_fps": c.tol_velocity_fps, "alpha_rad": c.tol_alpha_rad}
    if any(abs(v) > tol[k] for k, v in f["terminal_errors"].items()):
        return False
    if payload.number == 2 and f["zone_ft"] > c.tol_zone_ft:
        return False
    return not (payload.number == 3 and not f["temperature_excess_R"] <= c.tol_temperature_R)


def fly_case(payload: Payload, case: int) -> dict:
    """Case ``case`` flown closed loop and open loop under the same dispersions (the Monte Carlo task).

    Args:
        payload: the Monte Carlo's :class:`Payload`.
        case: the case number (its dispersions are drawn from ``(closed_loop.seed, case)``).
    """
    cfg = payload.cfg
    c = cfg.closed_loop
    d = draw(DispersionSpec.from_config(c.dispersions), c.seed, case)
    plant = plant_for(payload, d)
    planner = OCPPlanner(payload, plant.model)
    x0 = d.perturb_start(np.asarray(cfg.simulation.start, dtype=float)[:plant.n])
    replan_nodes = max(1, round(c.replan_s / planner.dt))
    closed = fly_closed_loop(planner, plant, x0, payload.nominal, replan_nodes, c.warm_barrier)
    opened = fly_open_loop(planner, plant, x0, payload.nominal)
    t_final = float(planner.times[-1])
    fc = _flight_summary(payload, plant, closed, t_final)
    fo = _flight_summary(payload, plant, opened, t_final)
    replans_ok = closed.replan_failures == 0
    error = fc["error"]
    if error is None and not replans_ok:
        bad = [m for ok, m in zip(closed.replan_ok, closed.replan_messages) if not ok]
        error = f"{len(bad)} of {len(closed.replan_ok)} re-plans failed (first: {bad[0]})"
    return {
        "case": int(case), "seed": [int(c.seed), int(case)], "success": _success(payload, fc, replans_ok),
        "error": error, "dispersion": d.as_dict(), "closed": fc, "open": fo,
        "solve_times": np.asarray(closed.solve_times), "iterations": np.asarray(closed.iterations),
        "replan_ok": np.asarray(closed.replan_ok), "replan_failures": int(closed.replan_failures),
        "replan_fallbacks": int(sum(closed.replan_fallback)),
    }


def nominal_plan(number: int, cfg, aero) -> tuple[Plan, np.ndarray | None]:
    """The open-loop solution (the first warm start and the targets' source) and OCP 2's zone masks.

    Args:
        number: the problem, 1, 2 or 3.
        cfg: the loaded config.
        aero: the guidance's aero model (the TFC surrogate).
    """
    from hvtfc.thesis.problems import solve_ocp

    sol = solve_ocp(number, cfg, aero)
    zones = zone_masks(cfg, sol.result.X[:, IX]) if number == 2 else None
    return Plan.from_result(sol.result), zones
