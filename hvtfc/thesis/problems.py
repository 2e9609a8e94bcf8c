"""The thesis's three optimal control problems (docs/model.md §10) as DPIP problems.

- OCP 1: full-state model, control δe ∈ [−0.21, 0.21] rad, 10 s on 51 nodes,
  J = w·½∫(α − α_ref)² dt (trapezoidal over the nodes), α ∈ [−0.21, 0.21].
- OCP 2: zero-moment model, control Q, 120 s on 121 nodes, J = w·½∫Q² dt
  (Σ Q_k² Δt, exact for interval-constant controls), two no-fly zones (z ≥
  70,000 ft at the nodes with x in the first zone, z ≤ 50,000 ft at the nodes
  with x in the second), α and M inside the trimmed domain.
- OCP 3: as OCP 2 with T_max ≤ T_limit at every node after the first
  instead of the zones; T_max's partials come from the aero model (analytic
  for the TFC, numerical for the panel method).

Discrete dynamics: one RK4 step per node interval with the control held,
x_{k+1} = f(x_k, u_k), Jacobians exact through the RK4 stages. State
constraints on node k+1 are imposed at stage k through the dynamics
(:func:`hvtfc.ocp.problem.next_state_constraint`), so they have a
u-Jacobian. Constraints are scaled to order one (ft by 10⁴, rad by 0.1,
R by 10) because the interior point starts its slacks at 1.

No-fly zones switch on over x-intervals. Which nodes are inside a zone is
fixed for a whole DPIP solve from a reference trajectory (never from the
trial trajectories of a line search, so it cannot chatter); after a solve the
zones are re-evaluated on the solution, and the problem is re-solved, warm
started, until the set no longer changes (:func:`solve_ocp`). The zones'
geometry is :mod:`hvtfc.thesis.zones`.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from hvtfc._memory import check_fits
from hvtfc.dynamics import IALPHA, IV, IX, IZ, Dynamics, dynamics_from_config
from hvtfc.errors import DomainError, InputError
from hvtfc.ocp.compiled import CompiledStep
from hvtfc.ocp.dpip import Options, Result, WarmStart, solve
from hvtfc.ocp.problem import (
    FD_REL_STEP_JAC,
    LastBatchMemo,
    Problem,
    control_box_constraint,
    next_state_constraint,
    rollout,
    stack_constraints,
)
from hvtfc.thesis import constraint_rows as cr
from hvtfc.thesis.constraint_rows import INEQ_NAMES
from hvtfc.thesis.costs import control_cost, tracking_cost
from hvtfc.thesis.flyable import (
    Sampler,
    at_points,
    between_constraint,
    flyable_masks,
    rate_augmented,
    variant_settings,
    with_rate_penalty,
)
from hvtfc.thesis.path_constraints import (
    alpha_constraint,
    in_domain_check,
    mach_and_grad,
    temperature_constraint,
    trimmed_domain_constraint,
    zone_constraint,
    zone_domain_next_state,
)
from hvtfc.thesis.zones import deepest_incursion, zone_masks


@dataclass(frozen=True)
class OCP:
    """One of the thesis's problems, ready for DPIP.

    Attributes:
        number: 1, 2 or 3.
        dynamics: the continuous model (full-state or zero-moment) and its aero.
        problem: the DPIP problem.
        times: node times ``(N,)`` [s].
        dt: node spacing [s].
        u0: initial controls ``(N − 1, 1)``.
        options: DPIP options (step scaling, stop tolerance, Hessian mode).
        zones: for OCP 2, node masks ``(2, N)`` of the zones used (else None).
        variant: ``thesis`` (the problem as the thesis states it) or ``flyable``
            (:mod:`hvtfc.thesis.flyable`).
        sampler: the between-node points the path constraints also hold at (none for ``thesis``).
        between_zones: for flyable OCP 2, the between-node zone masks ``(2, N − 1, S)``.
        ineq_rows: its inequality rows (:class:`~hvtfc.thesis.constraint_rows.IneqRow`), empty if unknown.
    """

    number: int
    dynamics: Dynamics
    problem: Problem
    times: np.ndarray
    dt: float
    u0: np.ndarray
    options: Options
    zones: np.ndarray | None = None
    variant: str = "thesis"
    sampler: Sampler | None = None
    between_zones: np.ndarray | None = None
    ineq_rows: tuple[cr.IneqRow, ...] = ()


def _section(cfg, number: int):
    return {1: cfg.ocp1, 2: cfg.ocp2, 3: cfg.ocp3}[number]


def _rk4_pair(dyn: Dynamics, dt: float, fast: CompiledStep | None = None):
    """The discrete dynamics and its Jacobians, each behind a :class:`LastBatchMemo`, and the two memos.

    One DPIP iteration asks for the RK4 step and its Jacobians at the same
    nodes several times (the dynamics, then every next-state constraint);
    the memos compute each batch once. With ``fast`` (the Mach TFC model) the
    batches run in compiled code (:class:`~hvtfc.ocp.compiled.CompiledStep`).
    """
    if fast is not None:
        step, jac = LastBatchMemo(fast.step), LastBatchMemo(fast.jacobians)
    else:
        step = LastBatchMemo(lambda X, U: dyn.rk4_step(X, U, dt))
        jac = LastBatchMemo(lambda X, U: dyn.rk4_step(X, U, dt, jacobian=True)[1:])

    def f(X, U, k):
        return step(X, U)

    def f_jac(X, U, k):
        return jac(X, U)

    return f, f_jac, (step, jac)


def _rk4_point(dyn: Dynamics, dt: float, fast: CompiledStep | None = None):
    """The RK4 step of one state ``(n,)`` with its control ``(1,)``: the rollouts' single-point kernel."""
    if fast is not None:
        return lambda x, u, k: fast.point(x, u)

    def f_point(x, u, k):
        return dyn.step_one(x, float(u[0]), dt)

    return f_point


def _compiled_terms(fast: CompiledStep | None, setup, memos: tuple[LastBatchMemo, LastBatchMemo]) -> dict:
    """The problem's compiled forward pass and second partials, when its step is the plain compiled RK4.

    A rollout that completes every node primes both ``memos`` (the problem's dynamics and
    their Jacobians): its nodes and Jacobians are the batch kernels' own numbers, so the
    trial's next-state constraints do not step the trajectory again, and an accepted trial's
    derivatives are not evaluated a second time.
    """
    if fast is None or setup.x0.size != setup.dyn.n:  # none for OCP 1's rate-augmented state
        return {}
    step_memo, jac_memo = memos

    def rollout(X, U, ku, Ku, step, Xn, Un):
        K, n = U.shape[0], X.shape[1]
        Fx, Fu = np.empty((K, n, n)), np.empty((K, n, 1))
        done = fast.rollout(X, U, ku, Ku, step, Xn, Un, Fx, Fu)
        if done == K > 1:
            step_memo.remember(Xn[:-1], Un, Xn[1:])
            jac_memo.remember(Xn[:-1], Un, (Fx, Fu))
        return done

    return {"feedback_rollout": rollout,
            "dynamics_hess": lambda X, U, k: fast.hessians(X, U, FD_REL_STEP_JAC)}


def _at_points(c, c_jac, setup):
    """A node constraint also at the between-node points (:func:`~hvtfc.thesis.flyable.at_points`)."""
    if setup.sampler is None or setup.sampler.size == 0:
        return []
    return [at_points(c, c_jac, setup.sampler, setup.x0)]


def _options(cfg, number: int, hessian: str | None, max_iter: int | None, aero) -> Options:
    """DPIP options from the problem's section; the Hessian mode defaults by how ``aero`` differentiates."""
    s = _section(cfg, number)
    default_hessian = s.hessian_direct if aero.derivatives == "finite-difference" else s.hessian
    return Options(
        max_iter=max_iter or s.max_iter, step_scale=s.step_scaling, control_change_tol=s.tol_u,
        kkt_tol=s.kkt_tol, initial_barrier=s.mu0, stop_rule=s.stop_rule,
        hessian=hessian or default_hessian,
        full_step_barrier=s.full_step_mu or None, full_step_kkt=s.full_step_kkt or None,
        barrier_factor=s.barrier_factor, barrier_power=s.barrier_power,
        subproblem_tol_factor=s.subproblem_tol, max_barrier_updates=s.barrier_updates,
        infeasibility_tol_factor=s.infeasibility_tol or None,
        dual_step=s.dual_step == "separate", predicted_boundary=s.predicted_boundary,
        # built here, their shapes are held by the tests (test_problems); the check's calls would
        # compile the batch step kernels at a first solve only to look at two rows. A caller who
        # swaps functions of OCP.problem turns it back on (dataclasses.replace(opts, check_problem=True))
        check_problem=False,
    )


@dataclass(frozen=True)
class _Setup:
    """What every problem shares: dynamics, grid, start state and the discrete step."""

    dyn: Dynamics
    times: np.ndarray
    dt: float
    x0: np.ndarray
    f: object
    f_jac: object
    f_point: object = None
    fly: object = None
    sampler: Sampler | None = None
    compiled: bool = True  # compiled batch kernels where they exist (False: the numpy reference path)
    rollout: object = None  # the compiled forward pass of the plain state (``feedback_rollout``), or None


def _ocp1(cfg, aero, setup: _Setup, zones):
    """OCP 1: elevon box, α bounds on the next state, tracking cost, trimmed start.

    The flyable variant also bounds α between the nodes and, with a rate
    bound or penalty, carries the previous elevon as a seventh state.
    """
    s, x0 = cfg.ocp1, setup.x0
    lim = cfg.domains.elevon
    ca, ca_jac = alpha_constraint(cfg)
    trimmed_elevon0 = float(aero.trimmed(x0[IZ], x0[IV], x0[IALPHA])["elevon"])
    u0 = np.full((s.nodes - 1, 1), trimmed_elevon0)
    cost = tracking_cost(s.weight, setup.dt, s.alpha_ref, s.nodes)
    rate = []
    fly = setup.fly
    if fly is not None and (fly.elevon_rate_max > 0.0 or fly.rate_weight > 0.0):
        aug = rate_augmented(setup.f, setup.f_jac, setup.f_point, x0, trimmed_elevon0, setup.dt, fly.elevon_rate_max)
        setup = dataclasses.replace(setup, x0=aug.x0, f=aug.f, f_jac=aug.f_jac, f_point=aug.f_point)
        cost = with_rate_penalty(cost, fly.rate_weight, setup.dt)
        rate = [(aug.g, aug.g_jac)]
    f, f_jac = setup.f, setup.f_jac
    g, g_jac = stack_constraints(
        control_box_constraint(lim[0], lim[1], 1), next_state_constraint(ca, f, ca_jac, f_jac),
        *_at_points(ca, ca_jac, setup), *rate,
    )
    rows = (*cr.ELEVON_ROWS, *cr.ALPHA_ROWS, *cr.between_rows(cr.ALPHA_ROWS, setup.sampler), *(cr.RATE_ROWS if rate else ()))
    return cost, g, g_jac, u0, None, setup, rows


def _ocp2(cfg, aero, setup: _Setup, zones):
    """OCP 2: the no-fly zones and the trimmed domain on the next state, control cost, Q ≡ 0 start."""
    s, f, f_jac = cfg.ocp2, setup.f, setup.f_jac
    cost = control_cost(s.weight, setup.dt)
    u0 = np.zeros((s.nodes - 1, 1))
    if zones is None:
        flight = Problem(x0=setup.x0, N=s.nodes, dynamics=f, stage_cost=cost["stage_cost"],
                         dynamics_point=setup.f_point, feedback_rollout=setup.rollout)
        X = rollout(flight, u0)
        zones = zone_masks(cfg, X[:, IX]) if setup.fly is None else flyable_masks(cfg, setup.sampler, X, u0)
    node_zones, between = (zones, None) if setup.fly is None else zones
    zrows = cr.zone_rows(cfg)
    rows = (*zrows, *cr.TRIM_DOMAIN_ROWS)
    points = setup.sampler is not None and setup.sampler.size > 0
    if setup.compiled and not points:  # the same rows in one compiled batch each
        pairs = [zone_domain_next_state(cfg, setup.dyn, node_zones, f, f_jac)]
    else:
        zc, zc_jac = zone_constraint(cfg, setup.dyn.n, node_zones)
        dc, dc_jac = trimmed_domain_constraint(cfg, setup.dyn, setup.compiled)
        pairs = [next_state_constraint([(zc, zc_jac), (dc, dc_jac)], f, dynamics_jac=f_jac)]
        if points:
            bz, bz_jac = zone_constraint(cfg, setup.dyn.n, between)
            pairs += [between_constraint(bz, bz_jac, setup.sampler), *_at_points(dc, dc_jac, setup)]
            rows += (*cr.between_rows(zrows, setup.sampler), *cr.between_rows(cr.TRIM_DOMAIN_ROWS, setup.sampler))
    g, g_jac = stack_constraints(*pairs) if len(pairs) > 1 else pairs[0]
    return cost, g, g_jac, u0, (np.asarray(node_zones), between), setup, rows


def _ocp3(cfg, aero, setup: _Setup, zones):
    """OCP 3: T_max ≤ T_limit and the trimmed domain on the next state, control cost, Q ≡ 0 start."""
    s, f, f_jac = cfg.ocp3, setup.f, setup.f_jac
    tc, tc_jac = temperature_constraint(cfg, setup.dyn, setup.compiled)
    dc, dc_jac = trimmed_domain_constraint(cfg, setup.dyn, setup.compiled)
    pairs = [next_state_constraint([(tc, tc_jac), (dc, dc_jac)], f, dynamics_jac=f_jac), *_at_points(tc, tc_jac, setup),
             *_at_points(dc, dc_jac, setup)]
    g, g_jac = stack_constraints(*pairs) if len(pairs) > 1 else pairs[0]
    rows = (*cr.TEMPERATURE_ROWS, *cr.TRIM_DOMAIN_ROWS, *cr.between_rows(cr.TEMPERATURE_ROWS, setup.sampler),
            *cr.between_rows(cr.TRIM_DOMAIN_ROWS, setup.sampler))
    return control_cost(s.weight, setup.dt), g, g_jac, np.zeros((s.nodes - 1, 1)), None, setup, rows


#: Per problem: the equations of motion it flies and its builder.
PROBLEMS = {1: ("full-state", _ocp1), 2: ("zero-moment", _ocp2), 3: ("zero-moment", _ocp3)}


def build_ocp(number: int, cfg, aero, *, zones=None, hessian: str | None = None,
              max_iter: int | None = None, variant: str = "thesis", compiled: bool = True,
              exact_second: bool = True) -> OCP:
    """OCP ``number`` (1, 2 or 3) with aerodynamics ``aero``, every parameter from ``cfg``.

    Args:
        zones: for OCP 2, node masks ``(2, N)`` of the no-fly zones (the
            flyable variant: the pair of node and between-node masks); default:
            from the initial (Q ≡ 0) flight.
        variant: ``thesis`` (docs/model.md §10 as stated) or ``flyable`` (the
            ``[ocpN.flyable]`` section: path constraints between the nodes, OCP 1's elevon rate).
        hessian: ``full`` or ``gauss-newton`` (default: the config's ``hessian``, or
            ``hessian_direct`` for a model differentiated numerically, the panel model).
        max_iter: DPIP iteration limit (default: the config's).
        compiled: with the Mach TFC model, step, Jacobians, second partials and
            the line search's rollouts in compiled code (:mod:`hvtfc.ocp.compiled`);
            False: the array path throughout (the reference they are tested against).
        exact_second: compiled, the full Hessian's second partials of the zero-moment step
            exact (:mod:`hvtfc.kernels.second_order`); False: central differences of the exact
            Jacobians, the array path's arithmetic.

    The returned options skip DPIP's shape check of the problem's functions
    (``check_problem=False``: the built-in functions are held to their shapes by the tests, and
    the check would compile kernels the solve never uses). Replacing functions of
    ``OCP.problem`` with your own? Solve with ``dataclasses.replace(ocp.options,
    check_problem=True)`` to get the one-line shape errors back.
    """
    if number not in PROBLEMS:
        raise InputError(f"problem {number!r} is unknown; allowed: 1, 2, 3")
    model, builder = PROBLEMS[number]
    s = _section(cfg, number)
    dyn = dynamics_from_config(cfg, model, aero)
    dt = s.tf / (s.nodes - 1)
    start = np.asarray(cfg.simulation.start, dtype=float)
    x0 = start[:dyn.n]
    fast = CompiledStep.for_model(dyn, dt, exact_second) if compiled else None
    f, f_jac, memos = _rk4_pair(dyn, dt, fast)
    fly = variant_settings(cfg, number, variant)
    sampler = None if fly is None else Sampler(dyn, dt, fly.between, fly.samples)
    if sampler is not None and sampler.size:  # the step from the stages the points use (computed once)
        f, f_jac = (lambda X, U, k: sampler.step(X, U)), (lambda X, U, k: sampler.step_jacobians(X, U))
        fast = None
    setup = _Setup(dyn, np.linspace(0.0, s.tf, s.nodes), dt, x0, f, f_jac, _rk4_point(dyn, dt, fast), fly, sampler,
                   compiled)
    setup = dataclasses.replace(setup, rollout=_compiled_terms(fast, setup, memos).get("feedback_rollout"))
    cost, g, g_jac, u0, zones, setup, rows = builder(cfg, aero, setup, zones)
    problem = Problem(x0=setup.x0, N=s.nodes, dynamics=setup.f, dynamics_jac=setup.f_jac, ineq=g, ineq_jac=g_jac,
                      in_domain=in_domain_check(dyn, fast), name=f"OCP {number}", dynamics_point=setup.f_point,
                      ineq_names=INEQ_NAMES[number] if fly is None else None, **cost,
                      **_compiled_terms(fast, setup, memos))
    node_zones, between = zones if zones is not None else (None, None)
    return OCP(number, dyn, problem, setup.times, dt, u0, _options(cfg, number, hessian, max_iter, aero),
               zones=node_zones, variant=variant, sampler=sampler, between_zones=between, ineq_rows=rows)


@dataclass(frozen=True)
class OCPSolution:
    """A solved (or not) OCP with what the report needs.

    Attributes:
        number: 1, 2 or 3.
        aero: the aero model's name.
        result: the last DPIP result (controls, states, multipliers, history).
        times: node times [s].
        elevon: recovered elevon history at the nodes [rad] (OCP 1: the control).
        t_max: T_max at the nodes [R].
        uncontrolled: states of the initial-control flight (N, n).
        time_s: wall time of all solves [s].
        outer_iterations: zone re-evaluations (OCP 2), else 1.
        converged: True only when DPIP converged (KKT error at or below its tolerance, constraints
            met) and (OCP 2) the zones settled.
        stop_reason: why it stopped.
        stop_rule: the rule that ended the last solve (``kkt``, ``thesis`` for the ‖Δu‖ rule, or None).
        kkt_error: the KKT error of the returned point.
        violations: worst violation of each constraint at the nodes, in its own unit (the
            key says which: ``alpha_rad``, ``elevon_rad``, ``mach``, ``no_fly_ft``,
            ``temperature_R``); 0 where met.
        variant: ``thesis`` or ``flyable`` (:mod:`hvtfc.thesis.flyable`).
        history: every solve's DPIP history, one after the other (``ineq_violation`` per row).
        ineq_rows: the rows (:class:`~hvtfc.thesis.constraint_rows.IneqRow`) of ``result.s``, empty if unknown.
    """

    number: int
    aero: str
    result: Result
    times: np.ndarray
    elevon: np.ndarray
    t_max: np.ndarray
    uncontrolled: np.ndarray
    time_s: float
    outer_iterations: int
    converged: bool
    stop_reason: str
    violations: dict[str, float]
    history: dict = field(default_factory=dict)
    variant: str = "thesis"
    stop_rule: str | None = None
    kkt_error: float = float("nan")
    ineq_rows: tuple[cr.IneqRow, ...] = ()


def constraint_violations(cfg, number: int, dyn: Dynamics, X: np.ndarray, U: np.ndarray) -> dict[str, float]:
    """Worst violation of each constraint at the nodes after the first, in ft, rad or R (0 when met).

    No-fly zones are evaluated on the trajectory's own x positions.

    Args:
        cfg, number, dyn: the loaded config, the problem (1, 2 or 3) and its Dynamics.
        X, U: node states ``(N, n)`` [ft, ft, rad, rad, ft/s(, rad/s)], held controls ``(N−1, 1)``.
    """
    out = {}
    if number == 1:
        lo, hi = cfg.domains.alpha
        a = X[1:, IALPHA]
        out["alpha_rad"] = float(max(0.0, np.max(a - hi), np.max(lo - a)))
        elo, ehi = cfg.domains.elevon
        out["elevon_rad"] = float(max(0.0, np.max(U - ehi), np.max(elo - U)))
        return out
    lo, hi = cfg.domains.trimmed_alpha
    a = X[1:, IALPHA]
    out["alpha_rad"] = float(max(0.0, np.max(a - hi), np.max(lo - a)))
    mach, _, _ = mach_and_grad(dyn, X[1:])
    m_lo, m_hi = cfg.domains.mach
    out["mach"] = float(max(0.0, np.max(mach - m_hi), np.max(m_lo - mach)))
    if number == 2:
        out["no_fly_ft"] = deepest_incursion(cfg, X[1:, IX], X[1:, IZ])
    else:
        t = np.asarray(dyn.aero.trimmed(X[1:, IZ], X[1:, IV], X[1:, IALPHA])["t_max"])
        out["temperature_R"] = float(max(0.0, np.max(t - cfg.ocp3.t_limit)))
    return out


def ocp_cost(cfg, number: int, times: np.ndarray, X: np.ndarray, U: np.ndarray) -> float:
    """The problem's cost by docs/model.md §10's quadrature from node states and held controls.

    ``cfg``, ``number``, ``X``, ``U`` as in :func:`constraint_violations`; node ``times`` ``(N,)`` [s].
    """
    s = _section(cfg, number)
    dt = np.diff(times)
    if number == 1:
        e2 = (X[:, IALPHA] - s.alpha_ref) ** 2
        return float(0.5 * s.weight * np.sum(0.5 * (e2[:-1] + e2[1:]) * dt))
    return float(0.5 * s.weight * np.sum(np.asarray(U).reshape(-1) ** 2 * dt))


def _zones_of(cfg, ocp: OCP, X, U):
    """The zone masks of a solution, in the form :func:`build_ocp` takes for its variant."""
    if ocp.variant == "thesis":
        return zone_masks(cfg, X[:, IX])
    # the flyable sets only grow (a point once constrained stays so), so the re-solves
    # end; widened sets can otherwise alternate between two solutions
    nodes, between = flyable_masks(cfg, ocp.sampler, X, U)
    return nodes | ocp.zones, between | ocp.between_zones


def _same_zones(ocp: OCP, zones) -> bool:
    if ocp.variant == "thesis":
        return bool(np.array_equal(zones, ocp.zones))
    return bool(np.array_equal(zones[0], ocp.zones) and np.array_equal(zones[1], ocp.between_zones))


def _solve_settling_zones(number, cfg, aero, ocp: OCP, progress, max_outer: int, build: dict):
    """DPIP on ``ocp``; for OCP 2 re-solved, warm, until its zone node sets are its own trajectory's.

    OCP 2's first solve, from the zones of the initial flight, goes only to
    ``ocp2.zone_search_tol``: its zones are re-evaluated on that solution,
    and every later solve goes to ``kkt_tol``: the same problem finished from
    where it stopped (controls, duals, slacks and barrier), or the problem
    with the new zones from the previous controls alone (measured: warm duals
    and a small barrier there end in a failed line search, the new zone
    nodes starting infeasible). Returns (the last problem, its result,
    the number of solves, whether the zones settled, the histories).
    """
    search = number == 2 and cfg.ocp2.zone_search_tol > ocp.options.kkt_tol
    warm, outer, histories, settled = None, 0, [], True
    while True:
        outer += 1
        opts = ocp.options
        if search:
            opts = dataclasses.replace(opts, kkt_tol=cfg.ocp2.zone_search_tol)
        if progress is not None:  # the phase in words; no fraction of the iteration limit (issue 15.11)
            phase = f"re-solve {outer - 1} (zones changed), " if outer > 1 else ""
            opts = dataclasses.replace(
                opts, callback=lambda info, ph=phase: progress(
                    f"OCP {number} ({aero.name}) {ph}iteration {info.iteration}", 0.0
                )
            )
        try:
            res = solve(ocp.problem, ocp.u0 if warm is None else None, opts, warm=warm)
        except DomainError as exc:
            raise DomainError(f"OCP {number}: the initial flight leaves the model's domain: {exc}") from None
        histories.append(res.history)
        if number != 2 or not res.converged:
            break
        new_zones = _zones_of(cfg, ocp, res.X, res.U)
        same = _same_zones(ocp, new_zones)
        if same and not search:
            break
        if outer >= max_outer:
            settled = same
            break
        # the same problem goes on from where it stopped; a problem with new zones starts
        # from the controls alone (its new zone nodes start infeasible, and need the barrier's room)
        warm = WarmStart.from_result(res) if same else WarmStart(U=res.U)
        search = False  # (a warm start below the loose solve's barrier floor would raise the barrier)
        if not same:
            ocp = build_ocp(number, cfg, aero, zones=new_zones, **build)
    return ocp, res, outer, settled, histories


def solve_ocp(number: int, cfg, aero, *, hessian: str | None = None, max_iter: int | None = None,
              max_outer: int = 6, progress=None, variant: str = "thesis") -> OCPSolution:
    """Solve OCP ``number`` with DPIP; OCP 2 re-solves until its zone node sets settle.

    Never reports a non-converged run as converged: ``converged`` is DPIP's
    verdict (and, for OCP 2, that the zones the solution was solved with are
    the zones its own trajectory passes through). ``variant`` is ``thesis``
    or ``flyable`` (:func:`build_ocp`); the returned states are the model's
    (OCP 1's carried previous elevon is dropped).

    Args:
        number, cfg, aero: the problem (1, 2 or 3), the loaded config, the aero model it uses.
        hessian, max_iter: ``full``, ``gauss-newton`` or None; DPIP's iteration limit or None.
        max_outer, progress: the most OCP 2 zone re-solves; ``progress(text, fraction)`` or None.
    """
    t0 = time.perf_counter()
    nodes = _section(cfg, number).nodes  # DPIP holds about 8 KB per node (Jacobians, Hessians, gains)
    check_fits(f"config ocp{number}.nodes = {nodes}", 8e3 * nodes, "use fewer nodes")
    ocp = build_ocp(number, cfg, aero, hessian=hessian, max_iter=max_iter, variant=variant)
    uncontrolled = rollout(ocp.problem, ocp.u0)
    build = {"hessian": hessian, "max_iter": max_iter, "variant": variant}
    ocp, res, outer, settled, histories = _solve_settling_zones(number, cfg, aero, ocp, progress, max_outer, build)
    elapsed = time.perf_counter() - t0
    if res.X.shape[1] > ocp.dynamics.n:
        res = dataclasses.replace(res, X=res.X[:, :ocp.dynamics.n])
        uncontrolled = uncontrolled[:, :ocp.dynamics.n]
    X, U = res.X, res.U
    outs = ocp.dynamics.outputs(np.vstack([X[:-1], X[-1:]]), np.vstack([U, U[-1:]]))
    elevon = U[:, 0].copy() if number == 1 else outs["elevon"]
    viol = constraint_violations(cfg, number, ocp.dynamics, X, U)
    converged = bool(res.converged and settled)
    reason = res.stop_reason if settled else f"no-fly zone node sets did not settle in {max_outer} solves"
    if settled and res.message.startswith("infeasible"):  # which constraint stays violated, not only the limit
        reason = res.message
    hist = {k: np.concatenate([np.asarray(getattr(h, k)) for h in histories]) for k in
            ("cost", "violation", "du", "kkt_error", "mu", "step", "ineq_violation")}
    return OCPSolution(
        number=number, aero=aero.name, result=res, times=ocp.times, elevon=np.asarray(elevon),
        t_max=outs["t_max"], uncontrolled=uncontrolled, time_s=elapsed, outer_iterations=outer,
        converged=converged, stop_reason=reason, violations=viol, history=hist, variant=variant,
        stop_rule=res.stop_rule, kkt_error=float(res.kkt_error), ineq_rows=ocp.ineq_rows,
    )
