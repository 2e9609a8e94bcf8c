"""Receding-horizon guidance over a shrinking horizon to a fixed final time.

The plant (:class:`~hvtfc.guidance.plant.Plant`, the truth) flies; every
``replan_nodes`` node intervals (``replan_s`` seconds) the guidance re-solves
the optimal control problem from the plant's current state over the
remaining nodes to the final time, warm-started from the previous plan
shifted in time (:mod:`hvtfc.guidance.warm`). Between re-plans the plant flies
the latest plan's controls, held over each node interval (the OCPs'
convention).

The problem itself comes from a *planner* (the thesis's OCPs are one,
:mod:`hvtfc.thesis.closed_loop`), any object with:

- ``times``: node times of the full horizon ``(N,)`` [s];
- ``n``: the plan's state size (the plant's first ``n`` states);
- ``problem(x0, start, guess) -> (Problem, Options)``: the problem over nodes
  ``start .. N − 1`` from state ``x0`` (``guess``, the shifted previous plan,
  e.g. to fix which nodes a zone covers);
- ``references(plan) -> (u (K,), alpha (K + 1,))``: per interval the control
  the plant flies (Q, or the elevon for a full-state plant with the α
  feedback) and the plan's α at the nodes (the feedback's reference);
- optionally ``fallback(options) -> (Options, barrier_floor) | None``: the
  settings of a second attempt when a re-plan does not converge (e.g. the
  Gauss–Newton Hessian from a larger barrier), or None for no second attempt;
- optionally ``cold_start() -> (U0, Options) | None``: the last attempt of a
  re-plan whose warm attempts all failed (e.g. the open-loop problem's own
  initial controls and settings);
- optionally ``observe(x, u, lift, drag)``: called before every re-plan but
  the first with the plant's state, the control flown there and the lift and
  drag the vehicle senses (:meth:`~hvtfc.guidance.plant.Plant.sensed`, what
  its accelerometers measure), e.g. to estimate how far the truth's forces
  are from the model's;
- optionally ``warm_feedback``: true to start each warm attempt from the
  previous plan's feedback policy (:func:`~hvtfc.guidance.warm.warm_solve`);
- optionally ``rezoned(res) -> (Problem, Options) | None``: for a re-plan
  that failed every attempt, its problem rebuilt for its last iterate
  ``res`` (e.g. with the zone nodes of that iterate's own trajectory), to be
  solved once more from ``res``'s controls; None to stop;
- optionally ``replanned(ok)``: called after every re-plan that ran its
  attempts (not one that raised) with whether it converged, e.g. to skip a
  cold start right after one that failed them all.

A re-plan that does not converge (after every attempt) is *failed*:
it is counted (``Flight.replan_ok``) and the vehicle keeps flying the last
good plan, shifted to the current node (the usual guidance practice: an
unconverged iterate is not flown).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from hvtfc.errors import DomainError, HvtfcError
from hvtfc.guidance.warm import Plan, warm_solve
from hvtfc.ocp import dpip
from hvtfc.ocp.dpip.result import STOP_ITER


@dataclass
class Flight:
    """One flown trajectory (closed or open loop).

    Attributes:
        times: plant step times [s] (the start first); states: plant states there.
        node_states: the plant's state at the plan nodes (``(N, n)``; rows past an abort are NaN).
        controls: the control flown per node interval (NaN past an abort).
        solve_times: wall time of each re-plan [s] (both attempts); iterations: DPIP iterations of each
            (both attempts).
        replan_ok: whether each re-plan converged (a failed one flies the last good plan);
        replan_fallback: whether each needed the planner's fallback attempt;
        replan_messages: DPIP's stop reasons (the last attempt's).
        error: None, or why the flight stopped early (the plant left its domain ...).
    """

    times: list = field(default_factory=list)
    states: list = field(default_factory=list)
    node_states: np.ndarray | None = None
    controls: np.ndarray | None = None
    solve_times: list = field(default_factory=list)
    iterations: list = field(default_factory=list)
    replan_ok: list = field(default_factory=list)
    replan_fallback: list = field(default_factory=list)
    replan_messages: list = field(default_factory=list)
    error: str | None = None

    @property
    def completed(self) -> bool:
        return self.error is None

    @property
    def replan_failures(self) -> int:
        """How many re-plans failed (did not converge, so the last good plan was flown on)."""
        return sum(not ok for ok in self.replan_ok)


def _start_flight(plant, x0, n_nodes: int, m: int) -> Flight:
    fl = Flight(times=[0.0], states=[np.array(x0, dtype=float)])
    fl.node_states = np.full((n_nodes, plant.n), np.nan)
    fl.node_states[0] = x0
    fl.controls = np.full((n_nodes - 1, m), np.nan)
    return fl


def _fly_intervals(plant, planner, fl: Flight, plan: Plan, first: int,
                   count: int) -> tuple[np.ndarray, tuple[float, float]]:
    """Fly node intervals ``first .. first + count − 1`` with ``plan``'s controls.

    Returns the state reached and the last interval's references there: the plan's control
    (Q [rad/s] or δe [rad]) and its α at the end node [rad].
    """
    times = planner.times
    u, alpha = planner.references(plan)
    x, ref = fl.states[-1], (float("nan"), float("nan"))
    for j in range(first, first + count):
        k = j - plan.start
        seg, st = plant.fly_interval(x, times[j], times[j + 1], float(u[k]), float(alpha[k]),
                                     float(alpha[k + 1]))
        fl.states.extend(seg)
        fl.times.extend(st)
        x = seg[-1]
        ref = (float(u[k]), float(alpha[k + 1]))
        fl.node_states[j + 1] = x
        fl.controls[j] = plan.U[k]
    return x, ref


def _attempts(planner, x, j: int, guess: Plan, barrier_floor: float):
    """The re-plan's solves: the planner's settings, then (not converged) its fallback's.

    A first attempt that only ran out of iterations, still moving (its last line search found a
    step), hands its last iterate (controls, duals, barrier) to the fallback's settings, which
    continue from there (cheap where the first was crawling close to the solution; from a
    stalled iterate they would only stall again). Failing that, or after any other failure, the fallback
    starts again from ``guess`` with its barrier floor (far from the solution a larger barrier
    lets the iterate move off the constraints). If that fails too and the planner has a
    ``cold_start()``, the problem is solved once more from its own cold start.
    """
    problem, options = planner.problem(x[:planner.n], j, guess)
    track = bool(getattr(planner, "warm_feedback", False))
    res = warm_solve(problem, options, guess, barrier_floor, track)
    iterations, fallback = int(res.iterations), False
    second = planner.fallback(options) if not res.converged and hasattr(planner, "fallback") else None
    if second is None:
        return res, iterations, fallback
    fallback = True
    stalled = len(res.history.step) > 0 and res.history.step[-1] == 0.0  # its last line search failed
    if res.stop_reason == STOP_ITER and not stalled and np.all(np.isfinite(res.U)):
        res = warm_solve(problem, second[0], Plan.from_result(res, start=j), barrier_floor)
        iterations += int(res.iterations)
    if not res.converged:
        res = warm_solve(problem, second[0], guess, max(barrier_floor, second[1]), track)
        iterations += int(res.iterations)
    cold = planner.cold_start() if not res.converged and hasattr(planner, "cold_start") else None
    if cold is not None:
        try:
            res = dpip.solve(problem, cold[0], cold[1])
            iterations += int(res.iterations)
        except HvtfcError:  # the cold start's own rollout leaves the domain: the warm attempts' result stands
            pass
    return res, iterations, fallback


def _resolve_zones(planner, res, iterations: int, barrier_floor: float):
    """A failed ``res`` solved again while the planner's ``rezoned(res)`` gives its problem with other node sets.

    Each re-solve starts from ``res``'s controls alone (new constraint nodes may start
    violated: the duals start afresh) at the barrier ``barrier_floor`` (at least the KKT
    tolerance), and they stop at the first that converges. A converged re-plan is
    not solved again (measured in 200 cases: re-solving those too cost 22 % more time
    for one more success, re-solving the failed ones 4 % for two). Returns (the
    result, the iterations of every solve).
    """
    rezoned = getattr(planner, "rezoned", None)
    while rezoned is not None and not res.converged and np.all(np.isfinite(res.U)):
        again = rezoned(res)
        if again is None:
            break
        problem, options = again
        res = dpip.solve(problem, None, options,
                         warm=dpip.WarmStart(U=res.U.copy(), mu=max(barrier_floor, options.kkt_tol)))
        iterations += int(res.iterations)
    return res, iterations


def _replan(planner, x, j: int, guess: Plan, barrier_floor: float, fl: Flight) -> Plan:
    """One re-plan from state ``x`` at node ``j``; a failed one keeps flying ``guess`` (the last good plan)."""
    t0 = time.perf_counter()
    try:
        res, iterations, fallback = _attempts(planner, x, j, guess, barrier_floor)
        res, iterations = _resolve_zones(planner, res, iterations, barrier_floor)
    except (HvtfcError, FloatingPointError, np.linalg.LinAlgError) as exc:
        # the shifted plan's own flight from x leaves the model's domain, or a trial of the
        # solve produced values the model refuses: fly the shifted previous plan
        fl.solve_times.append(time.perf_counter() - t0)
        fl.iterations.append(0)
        fl.replan_ok.append(False)
        fl.replan_fallback.append(False)
        fl.replan_messages.append(f"re-plan at node {j}: {exc}")
        return guess
    fl.solve_times.append(time.perf_counter() - t0)
    fl.iterations.append(iterations)
    ok = bool(res.converged) and bool(np.all(np.isfinite(res.U)))
    if hasattr(planner, "replanned"):
        planner.replanned(ok)
    fl.replan_ok.append(ok)
    fl.replan_fallback.append(fallback)
    fl.replan_messages.append(str(res.stop_reason) if ok else f"re-plan at node {j}: {res.stop_reason}")
    return Plan.from_result(res, start=j) if ok else guess


def fly_closed_loop(planner, plant, x0, nominal: Plan, replan_nodes: int,
                    barrier_floor: float = 0.0) -> Flight:
    """Fly ``plant`` from ``x0`` under receding-horizon guidance.

    Args:
        planner: the problem builder (see the module docstring).
        plant: the truth (:class:`~hvtfc.guidance.plant.Plant`).
        x0: the plant's start state (dispersed) ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        nominal: the open-loop plan over the whole horizon (the first warm start).
        replan_nodes: node intervals between re-plans (≥ 1).
        barrier_floor: smallest barrier μ a warm start begins with [-].

    The flight ends early (``Flight.error``) when the plant leaves its domain.
    """
    n_nodes = len(planner.times)
    fl = _start_flight(plant, x0, n_nodes, nominal.U.shape[1])
    plan, x, j = nominal, np.array(x0, dtype=float), 0
    observe = getattr(planner, "observe", None)
    try:
        while j < n_nodes - 1:
            plan = _replan(planner, x, j, plan.shifted(j), barrier_floor, fl)
            r = min(replan_nodes, n_nodes - 1 - j)
            x, ref = _fly_intervals(plant, planner, fl, plan, j, r)
            j += r
            if observe is not None and j < n_nodes - 1:
                u_end = plant.control(*ref, x)
                observe(x, u_end, *plant.sensed(x, u_end))
    except DomainError as exc:
        fl.error = str(exc)
    return fl


def fly_open_loop(planner, plant, x0, nominal: Plan) -> Flight:
    """Fly ``plant`` from ``x0`` with the nominal plan's controls, never re-planning.

    Args:
        planner: the problem builder (see the module docstring; its ``times`` and ``references``).
        plant: the truth (:class:`~hvtfc.guidance.plant.Plant`).
        x0: the plant's start state (dispersed) ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        nominal: the open-loop plan over the whole horizon.

    The flight ends early (``Flight.error``) when the plant leaves its domain.
    """
    n_nodes = len(planner.times)
    fl = _start_flight(plant, x0, n_nodes, nominal.U.shape[1])
    try:
        _fly_intervals(plant, planner, fl, nominal, 0, n_nodes - 1)
    except DomainError as exc:
        fl.error = str(exc)
    return fl
