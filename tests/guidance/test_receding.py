"""The receding-horizon loop's bookkeeping: a failed re-plan keeps the last good plan and is counted.

A toy plant (x' = u, one state, flown exactly) and a stub solver make the outcome of every
re-plan known in advance, so what the loop flies can be checked to the bit.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from hvtfc.guidance import Plan, fly_closed_loop, receding


class _Integrator:
    """x' = u held over each interval: x(t1) = x(t0) + u (t1 − t0)."""

    n = 1

    def fly_interval(self, x, t0, t1, u, a0, a1):
        return [np.array([x[0] + u * (t1 - t0)])], [t1]


class _Planner:
    """Nodes 0 .. 4, 1 s apart; the fallback (if any) is a marker the stub solver recognises."""

    def __init__(self, with_fallback: bool):
        self.times = np.arange(5.0)
        self.n = 1
        self.with_fallback = with_fallback

    def problem(self, x0, start, guess):
        return SimpleNamespace(start=start, x0=float(x0[0])), SimpleNamespace(attempt="first")

    def references(self, plan):
        return plan.U[:, 0], np.zeros(plan.U.shape[0] + 1)

    def fallback(self, options):
        return (SimpleNamespace(attempt="fallback"), 1e-3) if self.with_fallback else None


def _plan(start: int, u: float, n_nodes: int = 5) -> Plan:
    k = n_nodes - 1 - start
    return Plan(start, np.zeros((k + 1, 1)), np.full((k, 1), u), np.ones((k, 1)), np.ones((k, 1)), 1e-6)


def _stub(converges, failure: str = "iteration limit", last_step: float = 0.5):
    """A solver whose re-plan at node j (attempt a) converges iff ``converges(j, a)``; its control is 10 + j.

    A failed attempt stops with ``failure`` after a last line search of step ``last_step`` (0: it
    failed); each call records (node, attempt, barrier floor, the warm start's first control), and
    whether it was asked to follow the guess's feedback policy in ``solve.tracks``.
    """
    calls = []

    def solve(problem, options, guess, barrier_floor=0.0, track=False):
        j, attempt = problem.start, options.attempt
        calls.append((j, attempt, barrier_floor, float(guess.U[0, 0])))
        solve.tracks.append(track)
        p = _plan(j, 10.0 + j)
        ok = converges(j, attempt)
        return SimpleNamespace(X=p.X, U=p.U, s=p.s, y=p.y, mu=p.mu, converged=ok, iterations=3,
                               stop_reason="converged" if ok else failure,
                               history=SimpleNamespace(step=np.array([1.0, last_step])))

    solve.tracks = []
    return solve, calls


def test_a_failed_replan_keeps_the_last_good_plan_and_is_counted(monkeypatch):
    # re-plans at nodes 0 and 1 converge, at 2 and 3 they fail: nodes 2 and 3 fly node 1's plan (u = 11)
    solve, calls = _stub(lambda j, a: j < 2)
    monkeypatch.setattr(receding, "warm_solve", solve)
    fl = fly_closed_loop(_Planner(with_fallback=False), _Integrator(), np.array([0.0]), _plan(0, 0.0), 1)
    assert fl.replan_ok == [True, True, False, False]
    assert fl.replan_failures == 2 and fl.replan_fallback == [False] * 4
    np.testing.assert_array_equal(fl.controls[:, 0], [10.0, 11.0, 11.0, 11.0])
    assert fl.node_states[-1, 0] == pytest.approx(10.0 + 11.0 * 3)
    assert [c[1] for c in calls] == ["first"] * 4
    assert "node 2" in fl.replan_messages[2] and "iteration limit" in fl.replan_messages[2]


def test_the_planner_s_warm_feedback_reaches_every_warm_attempt(monkeypatch):
    """A planner with ``warm_feedback`` has each attempt from the guess follow its policy (here the first
    fails by a line search, so the fallback restarts from the guess too); without it none does."""
    for flag in (True, False):
        solve, calls = _stub(lambda j, a: a == "fallback", failure="line-search failure")
        monkeypatch.setattr(receding, "warm_solve", solve)
        planner = _Planner(with_fallback=True)
        if flag:
            planner.warm_feedback = True
        fly_closed_loop(planner, _Integrator(), np.array([0.0]), _plan(0, 0.0), 1)
        assert len(solve.tracks) == len(calls) > 4 and set(solve.tracks) == {flag}


def test_the_planner_is_told_each_re_plan_s_outcome(monkeypatch):
    """``replanned(ok)`` after every re-plan that ran its attempts, in order."""
    solve, _ = _stub(lambda j, a: j != 2)
    monkeypatch.setattr(receding, "warm_solve", solve)
    planner = _Planner(with_fallback=False)
    told = []
    planner.replanned = told.append
    fly_closed_loop(planner, _Integrator(), np.array([0.0]), _plan(0, 0.0), 1)
    assert told == [True, True, False, True]


def test_a_first_attempt_out_of_iterations_is_continued_by_the_fallback(monkeypatch):
    # every first attempt runs out of iterations, every fallback converges: the fallback starts from
    # the first attempt's last iterate (its control 10 + j) at the loop's barrier floor (0)
    solve, calls = _stub(lambda j, a: a == "fallback")
    monkeypatch.setattr(receding, "warm_solve", solve)
    fl = fly_closed_loop(_Planner(with_fallback=True), _Integrator(), np.array([0.0]), _plan(0, 0.0), 2)
    assert fl.replan_ok == [True, True] and fl.replan_failures == 0
    assert fl.replan_fallback == [True, True] and fl.iterations == [6, 6]
    assert calls == [(0, "first", 0.0, 0.0), (0, "fallback", 0.0, 10.0),
                     (2, "first", 0.0, 10.0), (2, "fallback", 0.0, 12.0)]
    np.testing.assert_array_equal(fl.controls[:, 0], [10.0, 10.0, 12.0, 12.0])


def test_a_stalled_first_attempt_is_not_continued(monkeypatch):
    # out of iterations but its last line search failed (step 0): continuing would stall again, so
    # the fallback restarts from the shifted previous plan with its own barrier floor
    solve, calls = _stub(lambda j, a: a == "fallback", last_step=0.0)
    monkeypatch.setattr(receding, "warm_solve", solve)
    fl = fly_closed_loop(_Planner(with_fallback=True), _Integrator(), np.array([0.0]), _plan(0, 0.0), 2)
    assert fl.replan_ok == [True, True] and fl.iterations == [6, 6]
    assert calls == [(0, "first", 0.0, 0.0), (0, "fallback", 1e-3, 0.0),
                     (2, "first", 0.0, 10.0), (2, "fallback", 1e-3, 10.0)]


def test_a_first_attempt_that_failed_otherwise_restarts_from_the_guess(monkeypatch):
    # a line-search failure hands nothing on: the fallback starts from the shifted previous plan
    # (node 0: the nominal's control 0; node 2: node 0's plan, 10) with its own barrier floor
    solve, calls = _stub(lambda j, a: a == "fallback", failure="line-search failure")
    monkeypatch.setattr(receding, "warm_solve", solve)
    fl = fly_closed_loop(_Planner(with_fallback=True), _Integrator(), np.array([0.0]), _plan(0, 0.0), 2)
    assert fl.replan_ok == [True, True] and fl.iterations == [6, 6]
    assert calls == [(0, "first", 0.0, 0.0), (0, "fallback", 1e-3, 0.0),
                     (2, "first", 0.0, 10.0), (2, "fallback", 1e-3, 10.0)]


def test_a_failed_continuation_restarts_from_the_guess(monkeypatch):
    # no attempt converges: out of iterations, the continuation, then the restart from the guess
    solve, calls = _stub(lambda j, a: False)
    monkeypatch.setattr(receding, "warm_solve", solve)
    fl = fly_closed_loop(_Planner(with_fallback=True), _Integrator(), np.array([0.0]), _plan(0, -2.0), 4)
    assert fl.replan_ok == [False] and fl.iterations == [9]
    assert calls == [(0, "first", 0.0, -2.0), (0, "fallback", 0.0, 10.0), (0, "fallback", 1e-3, -2.0)]


def test_when_no_replan_converges_the_nominal_plan_is_flown(monkeypatch):
    solve, _ = _stub(lambda j, a: False)
    monkeypatch.setattr(receding, "warm_solve", solve)
    fl = fly_closed_loop(_Planner(with_fallback=True), _Integrator(), np.array([0.0]), _plan(0, -2.0), 1)
    assert fl.replan_failures == 4 and all(fl.replan_fallback)
    np.testing.assert_array_equal(fl.controls[:, 0], [-2.0] * 4)
    assert fl.node_states[-1, 0] == pytest.approx(-8.0)


def _drift_planner(gain: float):
    from hvtfc.thesis.closed_loop import OCPPlanner

    p = OCPPlanner.__new__(OCPPlanner)  # the drift estimate needs only the node times, targets and config
    p.times = np.arange(11.0)
    p.targets = {"altitude_ft": 50_000.0, "velocity_fps": 3_500.0}
    p.cfg = SimpleNamespace(closed_loop=SimpleNamespace(drift_gain=gain))
    p._drift, p._last_start = [0.0, 0.0], -1
    return p


def _predicted(origin: int, start: int, v: float) -> Plan:
    """A plan solved at ``origin``, shifted to ``start``, that predicted speed ``v`` there."""
    x = np.zeros((11 - start, 5))
    x[0, 4] = v
    return Plan(start, x, np.zeros((10 - start, 1)), np.ones((10 - start, 1)), np.ones((10 - start, 1)), 1e-6,
                origin)


def test_the_speed_target_leads_by_the_drift_still_to_come():
    """The truth loses 0.5 ft/s per second more than each plan predicts: after two re-plans 2 s apart
    the rate is −0.5 ft/s², and the re-plan at node 4 aims 0.5 × 6 s = 3 ft/s above v*."""
    p = _drift_planner(gain=1.0)
    x = np.zeros(5)
    assert p.replan_targets(x, 0, _predicted(0, 0, 0.0))["velocity_fps"] == 3_500.0  # nothing seen yet
    x[4] = 4_000.0 - 1.0
    assert p.speed_drift(x, 2, _predicted(0, 2, 4_000.0)) == pytest.approx(-0.5)
    x[4] = 3_900.0 - 1.0
    tgt = p.replan_targets(x, 4, _predicted(2, 4, 3_900.0))
    assert tgt["velocity_fps"] == pytest.approx(3_503.0) and tgt["altitude_ft"] == 50_000.0
    # a failed re-plan at node 4: the plan flown on is node 2's, whose interval is already counted
    x[4] = 3_800.0 - 5.0
    assert p.speed_drift(x, 6, _predicted(2, 6, 3_800.0)) == pytest.approx(-0.5)
    assert _drift_planner(gain=0.0).replan_targets(x, 6, _predicted(4, 6, 0.0))["velocity_fps"] == 3_500.0


def test_a_replan_whose_warm_attempts_fail_is_solved_once_more_cold(monkeypatch):
    # every warm attempt fails; the planner's cold start (its own controls) converges: nothing fails
    solve, calls = _stub(lambda j, a: False, failure="line-search failure")
    monkeypatch.setattr(receding, "warm_solve", solve)
    cold = []

    def cold_solve(problem, U0, options):
        cold.append((problem.start, float(U0[0, 0]), options.attempt))
        p = _plan(problem.start, -5.0)
        return SimpleNamespace(X=p.X, U=p.U, s=p.s, y=p.y, mu=p.mu, converged=True, iterations=7,
                               stop_reason="converged")

    monkeypatch.setattr(receding.dpip, "solve", cold_solve)
    planner = _Planner(with_fallback=True)
    planner.cold_start = lambda: (np.full((4, 1), 0.5), SimpleNamespace(attempt="cold"))
    fl = fly_closed_loop(planner, _Integrator(), np.array([0.0]), _plan(0, 0.0), 2)
    assert fl.replan_ok == [True, True] and fl.replan_failures == 0
    assert fl.iterations == [13, 13]  # 3 (first) + 3 (fallback from the guess) + 7 (cold)
    assert cold == [(0, 0.5, "cold"), (2, 0.5, "cold")]
    assert [c[:3] for c in calls] == [(0, "first", 0.0), (0, "fallback", 1e-3), (2, "first", 0.0), (2, "fallback", 1e-3)]
    np.testing.assert_array_equal(fl.controls[:, 0], [-5.0] * 4)


class _ZonedPlanner(_Planner):
    """Offers ``resolves`` rebuilt problems (attempt ``"rezoned"``) for failed re-plans."""

    def __init__(self, resolves: int):
        super().__init__(with_fallback=False)
        self.asked, self.resolves = [], resolves

    def rezoned(self, res):
        self.asked.append(float(res.U[0, 0]))
        if len(self.asked) > self.resolves:
            return None
        return SimpleNamespace(start=99, x0=0.0), SimpleNamespace(attempt="rezoned", kkt_tol=1e-6)


def test_a_failed_replan_is_solved_again_with_the_planners_rezoned_problem(monkeypatch):
    # node 2's warm attempt fails; the rezoned problem's solve (from the failed controls, at the
    # barrier floor but at least the KKT tolerance) converges and is flown; a converged re-plan is
    # never rezoned
    solve, calls = _stub(lambda j, a: j != 2)
    monkeypatch.setattr(receding, "warm_solve", solve)
    resolves = []

    def rezoned_solve(problem, U0, options, warm=None):
        resolves.append((options.attempt, float(warm.U[0, 0]), warm.mu, U0))
        p = _plan(2, 7.0)
        return SimpleNamespace(X=p.X, U=p.U, s=p.s, y=p.y, mu=p.mu, converged=True, iterations=5,
                               stop_reason="converged", history=SimpleNamespace(step=np.array([1.0])))

    monkeypatch.setattr(receding.dpip, "solve", rezoned_solve)
    planner = _ZonedPlanner(resolves=2)
    fl = fly_closed_loop(planner, _Integrator(), np.array([0.0]), _plan(0, 0.0), 1, barrier_floor=1e-7)
    assert planner.asked == [12.0]  # only the failed re-plan at node 2 (its control 10 + 2)
    assert [c[0] for c in calls] == [0, 1, 2, 3]  # one warm attempt per node (no fallback offered)
    assert resolves == [("rezoned", 12.0, 1e-6, None)]
    assert fl.replan_ok == [True, True, True, True]
    assert fl.iterations[2] == 3 + 5
    np.testing.assert_array_equal(fl.controls[:, 0], [10.0, 11.0, 7.0, 13.0])


def test_rezoned_re_solves_stop_when_the_planner_offers_no_more(monkeypatch):
    # every solve of node 1 fails: the planner's two rezoned problems are tried, then it says None
    solve, _ = _stub(lambda j, a: j != 1)
    monkeypatch.setattr(receding, "warm_solve", solve)
    tried = []

    def failing(problem, U0, options, warm=None):
        tried.append(float(warm.U[0, 0]))
        p = _plan(1, 20.0 + len(tried))
        return SimpleNamespace(X=p.X, U=p.U, s=p.s, y=p.y, mu=p.mu, converged=False, iterations=4,
                               stop_reason="iteration limit", history=SimpleNamespace(step=np.array([0.5])))

    monkeypatch.setattr(receding.dpip, "solve", failing)
    planner = _ZonedPlanner(resolves=2)
    fl = fly_closed_loop(planner, _Integrator(), np.array([0.0]), _plan(0, 0.0), 1)
    assert tried == [11.0, 21.0]  # each from the previous solve's controls
    assert planner.asked == [11.0, 21.0, 22.0]
    assert fl.replan_ok == [True, False, True, True] and fl.iterations[1] == 3 + 4 + 4
    np.testing.assert_array_equal(fl.controls[:, 0], [10.0, 10.0, 12.0, 13.0])  # node 1 flies node 0's plan
