"""The DPIP driver: :func:`solve` starts from the initial controls and repeats
one iteration (derivatives and optimality, barrier and multiplier updates,
regularised backward pass, filtered line search, stopping rules) until a stop
reason is set, then reports a :class:`~hvtfc.ocp.dpip.result.Result`.

The state carried between iterations is one explicit object, :class:`_State`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hvtfc.errors import DomainError, InputError
from hvtfc.ocp.dpip.backward import (
    Quad,
    augment,
    next_regularisation,
    regularised_backward,
    stationarity,
)
from hvtfc.ocp.dpip.evaluation import Derivatives, Evaluator, Reject
from hvtfc.ocp.dpip.iterate import (
    Point,
    al_terms,
    barrier_error,
    eq_violation,
    ineq_violation,
    kkt_error,
)
from hvtfc.ocp.dpip.linesearch import Filter, LineSearch, line_search, merit, tracking_controls
from hvtfc.ocp.dpip.options import Options
from hvtfc.ocp.dpip.result import (
    STOP_CALLBACK,
    STOP_CONVERGED,
    STOP_DOMAIN,
    STOP_DU_RULE,
    STOP_ITER,
    STOP_LINESEARCH,
    STOP_NUMERICAL,
    History,
    IterationInfo,
    Result,
)
from hvtfc.ocp.dpip.warm import WarmStart
from hvtfc.ocp.problem import Problem, check_problem, infeasibility, rollout

__all__ = ["solve"]

Array = NDArray[np.float64]

_HISTORY_KEYS = ("cost", "violation", "du", "kkt_error", "mu", "step", "reg")


def solve(
    problem: Problem,
    U0: ArrayLike | None,
    options: Options | None = None,
    *,
    s0: ArrayLike | None = None,
    y0: ArrayLike | None = None,
    warm: WarmStart | Result | None = None,
) -> Result:
    """Solve ``problem`` by interior-point DDP from the initial controls ``U0``.

    Parameters
    ----------
    problem:
        The :class:`~hvtfc.ocp.problem.Problem`.
    U0:
        Initial controls, shape ``(N-1, m)``; ``None`` takes ``warm.U``.  Their
        rollout must stay in the model's domain; with the feasible variant
        they must satisfy ``g < 0`` strictly.
    options:
        :class:`~hvtfc.ocp.dpip.options.Options` (defaults if ``None``).
    s0, y0:
        Optional warm-start duals ``(N-1, p)`` (positive) and slacks (positive,
        infeasible variant only); they take precedence over ``warm``'s.
    warm:
        A previous solution to start from (:class:`~hvtfc.ocp.dpip.warm.WarmStart`,
        e.g. :func:`~hvtfc.ocp.dpip.warm.shift` of a result, or a
        :class:`Result` itself): its controls (unless ``U0`` is given), duals,
        slacks, equality multipliers, penalty and barrier (a ``None`` entry
        falls back to the cold-start rule).  Started from a converged
        result's own point, the run stops at once (0 iterations).

    Returns
    -------
    Result
        Never raises for a non-converged run: the reason is in
        ``stop_reason`` (and its code in ``status``).  Invalid input raises
        :class:`~hvtfc.errors.InputError`; an initial trajectory outside the
        model's domain raises :class:`~hvtfc.errors.DomainError`.
    """
    t_start = time.perf_counter()
    opts = Options() if options is None else options
    if not isinstance(problem, Problem):
        raise InputError("problem must be a hvtfc.ocp.problem.Problem")
    if isinstance(warm, Result):
        warm = WarmStart.from_result(warm)
    from_warm = U0 is None  # the warm start's own controls (its X and K belong to them)
    if U0 is None:
        if warm is None:
            raise InputError("U0 is None and no warm start is given")
        U0 = warm.U
    U = _initial_controls(problem, U0)
    if opts.check_problem:
        check_problem(problem, U)  # one-line errors for functions that return the wrong shapes
    ev = Evaluator(problem, opts, U.shape[1])
    X0 = None  # the initial flight, when the tracking start has already flown it
    if warm is not None:
        if from_warm:
            X0, U = _tracked(ev, U, warm)
        s0 = warm.s if s0 is None else s0
        y0 = warm.y if y0 is None else y0
    st = _start(ev, U, opts, s0, y0, warm, X0)
    if opts.verbose:
        print(f"{'iter':>5} {'cost':>14} {'viol':>9} {'kkt':>9} {'mu':>9} "
              f"{'step':>7} {'reg':>8} {'|du|':>9}")
    while st.stop_reason is None:
        _iteration(ev, st, opts)
    _final_kkt(ev, st, opts)
    res = _result(st, opts, time.perf_counter() - t_start)
    if res.feedback is None and from_warm and warm is not None and warm.K is not None:
        res = dataclasses.replace(res, feedback=np.array(warm.K, dtype=float))  # no backward pass ran
    note = None if res.converged else infeasibility(problem, st.pt.c, st.pt.h, st.pt.hf,
                                                    opts.inequality_tol, opts.equality_tol)
    return res if note is None else dataclasses.replace(res, message=f"{note} ({res.stop_reason}: {res.message})")


@dataclass
class _State:
    """Everything that changes from one DPIP iteration to the next.

    ``pt`` the current iterate, ``mu`` the barrier, ``lam_h``, ``lam_f`` and
    ``rho_al`` the augmented-Lagrangian multipliers and penalty (with
    ``prev_eq_at_update`` the equality violation at their last update and
    ``al_stale`` set until the iterate moves after an update), ``filt`` the
    line-search filter, ``reg`` the regularisation, ``d``/``Q`` the
    derivatives and augmented stage terms at ``pt`` (``None`` once ``pt``
    moved), ``kkt`` the last KKT error, ``Ku`` the last backward pass's control
    feedback gains, and the stop reason, rule and message
    once a stop is decided.
    """

    pt: Point
    mu: float
    infeasible: bool
    variant: str
    lam_h: Array
    lam_f: Array
    rho_al: float
    prev_eq_at_update: float
    filt: Filter
    reg: float
    it: int = 0
    ls_failures: int = 0
    last_fail_reason: str = ""
    d: Derivatives | None = None
    Q: Quad | None = None
    kkt: float = math.inf
    Ku: Array | None = None  # the control feedback gains of the last backward pass
    al_stale: bool = False
    stop_reason: str | None = None
    stop_rule: str | None = None
    message: str = ""
    hist: dict[str, list[float]] = field(default_factory=lambda: {k: [] for k in _HISTORY_KEYS})
    hist_rows: list[Array] = field(default_factory=list)  # per iteration: each inequality row's worst violation

    def stop(self, reason: str, message: str, rule: str | None = None) -> None:
        self.stop_reason, self.message, self.stop_rule = reason, message, rule


# ---------------------------------------------------------------------------
# Start
# ---------------------------------------------------------------------------


def _initial_controls(problem: Problem, U0: ArrayLike) -> Array:
    U = np.array(U0, dtype=float)
    if U.ndim == 1:  # one control per node
        U = U[:, None]
    if U.ndim != 2 or U.shape[0] != problem.N - 1 or U.shape[1] < 1:
        raise InputError(f"U0 must have shape (N-1, m) = ({problem.N - 1}, m), got {U.shape}")
    if not np.all(np.isfinite(U)):
        raise InputError("U0 has non-finite entries")
    return U


def _tracked(ev: Evaluator, U: Array, warm: WarmStart) -> tuple[Array | None, Array]:
    """``(X, U)``, as :func:`~hvtfc.ocp.dpip.linesearch.tracking_controls`: ``U`` corrected by ``warm``'s
    feedback gains for the problem's ``x0``, and its flight (``None`` and ``U`` unchanged without gains).

    With ``warm.X`` ``(N, n)`` and ``warm.K`` ``(N-1, m, n)`` (and no ``U0`` of
    the caller's) the controls are ``U_k + K_k (x_k - X_k)`` along their own rollout from ``x0``
    (:func:`~hvtfc.ocp.dpip.linesearch.tracking_controls`); where that rollout
    is unusable the controls stay ``U``.
    """
    if warm.X is None or warm.K is None:
        return None, U
    N, n, (K, m) = ev.pb.N, ev.n, U.shape
    X_ref, gains = np.asarray(warm.X, dtype=float), np.asarray(warm.K, dtype=float)
    if X_ref.shape != (N, n) or gains.shape != (K, m, n):
        raise InputError(f"warm.X and warm.K must have shapes ({N}, {n}) and ({K}, {m}, {n}), "
                         f"got {X_ref.shape} and {gains.shape}")
    if not (np.all(np.isfinite(X_ref)) and np.all(np.isfinite(gains))):
        raise InputError("warm.X and warm.K must be finite")
    tracked = tracking_controls(ev, X_ref, U, gains)
    return (None, U) if tracked is None else tracked


def _initial_trajectory(ev: Evaluator, U: Array, X: Array | None = None) -> tuple[Array, Array, float]:
    """Roll out ``U`` (unless its flight ``X`` is given), check it, read the constraint sizes: ``(X, c, J0)``."""
    name = ev.pb.name
    try:
        X = rollout(ev.pb, U) if X is None else X
    except DomainError as exc:
        raise DomainError(f"{name}: initial controls leave the model domain: {exc}") from exc
    if not np.all(np.isfinite(X)):
        raise DomainError(f"{name}: initial rollout is not finite")
    if not ev.in_domain(X, U):
        raise DomainError(f"{name}: initial trajectory fails the domain check")
    ev.set_sizes(X, U)
    c = ev.ineq(X[:-1], U)
    if not np.all(np.isfinite(c)):
        raise InputError(f"{name}: constraints are not finite at the initial trajectory")
    J0 = float(np.sum(ev.stage_cost(X[:-1], U)) + ev.terminal_cost(X[-1]))
    if not math.isfinite(J0):
        raise InputError(f"{name}: cost is not finite at the initial trajectory")
    return X, c, J0


def _variant(ev: Evaluator, c: Array, opts: Options) -> tuple[str, bool]:
    """``(variant, infeasible)`` from ``Options.infeasible`` and the initial constraints."""
    if ev.p == 0:
        return "unconstrained", False
    strictly = bool(np.all(c < 0.0))
    infeasible = (not strictly) if opts.infeasible is None else bool(opts.infeasible)
    if not infeasible and not strictly:
        raise InputError(
            f"{ev.pb.name}: initial controls violate an inequality (max g = "
            f"{float(np.max(c)):.3g}); use Options(infeasible=True) or None"
        )
    return ("infeasible" if infeasible else "feasible"), infeasible


def _initial_duals(ev: Evaluator, c: Array, mu: float, infeasible: bool, opts: Options,
                   s0: ArrayLike | None, y0: ArrayLike | None,
                   floor_duals: bool = False) -> tuple[Array, Array]:
    """Slacks ``y = max(-c, y_0)`` (or ``-c``) and duals ``s = mu / y`` unless given.

    With ``floor_duals`` given duals are raised to at least ``mu / y`` (a warm
    start whose barrier was reset: duals of a converged run are tiny where a
    constraint is inactive, far from the new central path).
    """
    K, p = ev.K, ev.p
    if infeasible:
        y = np.maximum(-c, opts.initial_slack_floor) if y0 is None else np.array(y0, dtype=float)
    else:
        y = -c
    if s0 is None:
        s = np.clip(mu / y, 1e-12, 1e12) if p else np.zeros((K, 0))
    else:
        s = np.array(s0, dtype=float)
    if s.shape != (K, p) or y.shape != (K, p):
        raise InputError(f"s0/y0 must have shape ({K}, {p})")
    if p and (not np.all(s > 0) or not np.all(y > 0)):
        raise InputError("s0 and y0 must be positive")
    if p and floor_duals:
        s = np.maximum(s, np.clip(mu / y, 1e-12, 1e12))
    return s, y


def _warm_multipliers(ev: Evaluator, opts: Options,
                      warm: WarmStart | None) -> tuple[Array, Array, float]:
    """Equality multipliers and penalty: zeros and ``initial_penalty``, or ``warm``'s."""
    K = ev.K
    lam_h, lam_f = np.zeros((K, ev.q)), np.zeros(ev.r)
    rho_al = opts.initial_penalty if (ev.q or ev.r) else 0.0
    if warm is None:
        return lam_h, lam_f, rho_al
    if ev.q and warm.eq_multipliers is not None:
        lam_h = np.array(warm.eq_multipliers, dtype=float)
    if ev.r and warm.terminal_multipliers is not None:
        lam_f = np.array(warm.terminal_multipliers, dtype=float).reshape(-1)
    if lam_h.shape != (K, ev.q) or lam_f.shape != (ev.r,):
        raise InputError(f"warm multipliers must have shapes ({K}, {ev.q}) and ({ev.r},)")
    if (ev.q or ev.r) and warm.penalty is not None:
        rho_al = float(warm.penalty)
    return lam_h, lam_f, rho_al


def _start(ev: Evaluator, U: Array, opts: Options, s0: ArrayLike | None,
           y0: ArrayLike | None, warm: WarmStart | None = None, X0: Array | None = None) -> _State:
    X, c, J0 = _initial_trajectory(ev, U, X0)
    K, p, tol = ev.K, ev.p, opts.kkt_tol
    variant, infeasible = _variant(ev, c, opts)
    if p and warm is not None and warm.mu is not None:
        mu = max(float(warm.mu), tol / 10.0)
    elif p and opts.initial_barrier is None:
        mu = float(np.clip(max(abs(J0) / (K * p), 1e-2), 10 * tol, 1e2))
    elif p:
        mu = float(opts.initial_barrier)  # type: ignore[arg-type]
    else:
        mu = 0.0
    reset = warm is not None and warm.mu is None
    s, y = _initial_duals(ev, c, mu, infeasible, opts, s0, y0, floor_duals=reset)
    lam_h, lam_f, rho_al = _warm_multipliers(ev, opts, warm)
    h, hf = ev.eq(X[:-1], U), ev.terminal_eq(X[-1])
    pt = Point(X, U, s, y, c, h, hf, J0, al_terms(h, hf, lam_h, lam_f, rho_al))
    return _State(pt=pt, mu=mu, infeasible=infeasible, variant=variant, lam_h=lam_h,
                  lam_f=lam_f, rho_al=rho_al, prev_eq_at_update=eq_violation(pt),
                  filt=Filter([merit(pt, mu, infeasible, tol)]), reg=opts.initial_reg)


# ---------------------------------------------------------------------------
# One iteration
# ---------------------------------------------------------------------------


def _iteration(ev: Evaluator, st: _State, opts: Options) -> None:
    """One DPIP iteration; sets ``st.stop_reason`` when the run ends."""
    measured = _measure(ev, st, opts)
    if measured is None:
        return
    _continuation(ev, st, opts, *measured)
    assert st.d is not None and st.Q is not None
    gains, st.reg = regularised_backward(st.d, st.Q, st.pt, st.mu, st.reg, opts)
    if gains is None:
        st.stop(STOP_NUMERICAL, f"Q_uu not positive definite up to reg_max={opts.reg_max:.3g}")
        return
    reg_used, st.Ku = st.reg, gains.Ku
    ls = line_search(ev, st.pt, gains, st.filt, step_scale=_step_scale(st, opts), mu=st.mu,
                     infeasible=st.infeasible, tol=opts.kkt_tol,
                     max_backtracks=opts.max_backtracks, lam_h=st.lam_h, lam_f=st.lam_f,
                     rho=st.rho_al, dual_step=opts.dual_step,
                     predicted=st.d if opts.predicted_boundary else None)
    du = _take_step(st, ls, opts)
    st.it += 1
    _record(st, opts, du, ls.alpha, reg_used)
    if st.stop_reason is not None:
        return
    if ls.point is None:
        _check_linesearch_failures(st, opts)
    else:
        _thesis_rule(ev, st, opts, du, ls.alpha)


def _step_scale(st: _State, opts: Options) -> float:
    """The thesis's ``a``, or 1 in the end-game (small barrier and KKT error)."""
    if (opts.full_step_barrier is not None and opts.full_step_kkt is not None
            and st.mu <= opts.full_step_barrier and st.kkt <= opts.full_step_kkt):
        return 1.0
    return opts.step_scale


def _measure(ev: Evaluator, st: _State, opts: Options) -> tuple[float, float] | None:
    """Derivatives and optimality at ``st.pt`` and the KKT and iteration-limit stops.

    Returns ``(stationarity, max |h|)``, or ``None`` once a stop is set.
    """
    try:
        if st.d is None:
            st.d = ev.derivatives(st.pt.X, st.pt.U)
    except DomainError as exc:
        st.stop(STOP_DOMAIN, f"a finite-difference evaluation left the domain: {exc}")
        return None
    except Reject as exc:
        st.stop(STOP_NUMERICAL, str(exc))
        return None
    st.Q = augment(st.d, st.pt.s, st.lam_h, st.lam_f, st.rho_al, ev.full)
    stat = stationarity(st.d, st.Q)
    st.kkt = kkt = kkt_error(stat, st.pt, st.infeasible)
    eqv = eq_violation(st.pt)
    tol = opts.kkt_tol
    if not math.isfinite(kkt):
        st.stop(STOP_NUMERICAL, "non-finite optimality error")
    elif opts.stop_rule in ("either", "kkt") and kkt <= tol and eqv <= opts.equality_tol:
        st.stop(STOP_CONVERGED, f"KKT error {kkt:.3g} <= tol {tol:.3g}, max|h| {eqv:.3g} <= tol_h",
                "kkt")
    elif st.it >= opts.max_iter:
        st.stop(STOP_ITER, f"{st.it} iterations; KKT error {kkt:.3g}, max|h| {eqv:.3g}")
    return None if st.stop_reason is not None else (stat, eqv)


def _continuation(ev: Evaluator, st: _State, opts: Options, stat: float, eqv: float) -> None:
    """Barrier and multiplier updates once the inner subproblem is solved.

    The inner (barrier, augmented-Lagrangian) subproblem counts as solved when
    its error is below ``kappa mu`` (or ``tol`` once ``mu`` is at its floor);
    then both continuation parameters move at once and the filter is reset.
    """
    tol = opts.kkt_tol
    berr = barrier_error(stat, st.pt, st.mu, st.infeasible)
    inner_solved = berr <= max(tol, opts.subproblem_tol_factor * st.mu)
    changed = ev.p > 0 and _barrier_update(st, opts, stat)
    if (ev.q or ev.r) and eqv > opts.equality_tol and inner_solved and not st.al_stale:
        pt = st.pt
        st.lam_h = st.lam_h + st.rho_al * pt.h
        st.lam_f = st.lam_f + st.rho_al * pt.hf
        if eqv > 0.25 * st.prev_eq_at_update:
            st.rho_al = min(opts.penalty_max, st.rho_al * opts.penalty_growth)
        st.prev_eq_at_update = eqv
        pt.al = al_terms(pt.h, pt.hf, st.lam_h, st.lam_f, st.rho_al)
        assert st.d is not None
        st.Q = augment(st.d, pt.s, st.lam_h, st.lam_f, st.rho_al, ev.full)
        st.al_stale = True  # no second update before the iterate moves
        changed = True
    if changed:
        st.filt = Filter([merit(st.pt, st.mu, st.infeasible, tol)])


def _barrier_update(st: _State, opts: Options, stat: float) -> bool:
    """``mu <- max(tol/10, min(kappa mu, mu^theta))`` while the barrier subproblem counts as solved.

    Solved: its error is ``<= max(tol, kappa_eps mu)`` and (with
    ``Options.infeasibility_tol_factor``) the infeasibility ``||c + y||_inf``
    is ``<= max(tol, kappa_f mu)``; at most ``max_barrier_updates`` drops.
    Returns whether ``mu`` changed (the regularisation is then reset).
    """
    tol = opts.kkt_tol
    mu_min = tol / 10.0
    pt = st.pt
    infeas = float(np.max(np.abs(pt.c + pt.y))) if st.infeasible and pt.c.size else 0.0
    updates = 0
    while st.mu > mu_min and updates < opts.max_barrier_updates:
        solved = barrier_error(stat, pt, st.mu, st.infeasible) <= max(
            tol, opts.subproblem_tol_factor * st.mu)
        if opts.infeasibility_tol_factor is not None:
            solved = solved and infeas <= max(tol, opts.infeasibility_tol_factor * st.mu)
        if not solved:
            break
        st.mu = max(mu_min, min(opts.barrier_factor * st.mu, st.mu ** opts.barrier_power))
        updates += 1
    if updates:
        st.reg = opts.initial_reg
    return updates > 0


def _take_step(st: _State, ls: LineSearch, opts: Options) -> float:
    """Move to the accepted point (if any), update the regularisation; returns ``|du|``."""
    if ls.point is None:
        st.ls_failures += 1
        st.last_fail_reason = ls.last_rejection
        st.reg = next_regularisation(st.reg, None, opts)
        return 0.0
    du = float(np.max(np.abs(ls.point.U - st.pt.U)))
    st.pt = ls.point
    st.d = None
    st.ls_failures = 0
    st.al_stale = False
    st.reg = next_regularisation(st.reg, ls.alpha, opts)
    return du


def _record(st: _State, opts: Options, du: float, alpha: float, reg_used: float) -> None:
    """History, the verbose line and the callback (which may stop the run)."""
    pt = st.pt
    viol = max(ineq_violation(pt), eq_violation(pt))
    for key, value in zip(_HISTORY_KEYS, (pt.cost, viol, du, st.kkt, st.mu, alpha, reg_used)):
        st.hist[key].append(value)
    st.hist_rows.append(np.max(np.maximum(pt.c, 0.0), axis=0) if pt.c.size else np.zeros(pt.c.shape[1:]))
    if opts.verbose:
        print(f"{st.it:5d} {pt.cost:14.7e} {viol:9.2e} {st.kkt:9.2e} {st.mu:9.2e} "
              f"{alpha:7.4f} {reg_used:8.1e} {du:9.2e}")
    if opts.callback is not None:
        info = IterationInfo(st.it, pt.X.copy(), pt.U.copy(), pt.cost, viol, du, st.kkt, st.mu,
                             alpha, reg_used)
        if opts.callback(info) is True:
            st.stop(STOP_CALLBACK, "the callback asked to stop")


def _check_linesearch_failures(st: _State, opts: Options) -> None:
    if st.ls_failures < opts.max_linesearch_failures and st.reg <= opts.reg_max:
        return
    if st.last_fail_reason == "domain":
        st.stop(STOP_DOMAIN, "every line-search trial left the model domain "
                f"({st.ls_failures} consecutive failed line searches)")
    else:
        st.stop(STOP_LINESEARCH, f"{st.ls_failures} consecutive failed line searches "
                f"(last rejection: {st.last_fail_reason or 'none'})")


def _thesis_rule(ev: Evaluator, st: _State, opts: Options, du: float, alpha: float) -> None:
    """The thesis's stop after a full step: small ``|du|``, equalities and inequalities met."""
    pt, p = st.pt, ev.p
    if (opts.stop_rule in ("either", "thesis") and alpha == 1.0
            and (p == 0 or st.mu <= opts.kkt_tol)
            and du <= opts.control_change_tol and eq_violation(pt) <= opts.equality_tol
            and (p == 0 or float(np.max(pt.c)) <= opts.inequality_tol)):
        # provisional: _final_kkt decides between "converged" and the |du| rule
        st.stop(STOP_DU_RULE, f"stopped by the |du| rule: |du| {du:.3g} <= tol_u, "
                f"max|h| {eq_violation(pt):.3g} <= tol_h, max g <= tol_g", "thesis")
        st.d = None


# ---------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------


def _final_kkt(ev: Evaluator, st: _State, opts: Options) -> None:
    """The KKT error of the returned point, where the loop did not leave it current.

    A stop by the thesis's ``|du|`` rule counts as converged only if the KKT
    test holds at the returned point too; else it stays ``STOP_DU_RULE``.
    """
    if st.d is None or st.Q is None or st.stop_rule == "thesis":
        try:
            d = ev.derivatives(st.pt.X, st.pt.U)
            Q = augment(d, st.pt.s, st.lam_h, st.lam_f, st.rho_al, ev.full)
            st.kkt = kkt_error(stationarity(d, Q), st.pt, st.infeasible)
        except (DomainError, Reject):
            st.kkt = math.nan
    if st.stop_reason == STOP_DU_RULE:
        eqv = eq_violation(st.pt)
        if st.kkt <= opts.kkt_tol and eqv <= opts.equality_tol:
            st.stop(STOP_CONVERGED, f"{st.message}; KKT error {st.kkt:.3g} <= tol "
                    f"{opts.kkt_tol:.3g}", "thesis")
        else:
            st.message += f"; KKT error {st.kkt:.3g} > tol {opts.kkt_tol:.3g} (not converged)"


def _result(st: _State, opts: Options, wall_time: float) -> Result:
    assert st.stop_reason is not None
    pt = st.pt
    converged = st.stop_reason == STOP_CONVERGED
    return Result(
        X=pt.X.copy(),
        U=pt.U.copy(),
        s=pt.s.copy(),
        y=pt.y.copy(),
        eq_multipliers=st.lam_h + st.rho_al * pt.h,
        terminal_multipliers=st.lam_f + st.rho_al * pt.hf,
        cost=float(pt.cost),
        max_violation=max(ineq_violation(pt), eq_violation(pt)),
        eq_violation=eq_violation(pt),
        kkt_error=float(st.kkt),
        converged=converged,
        stop_reason=st.stop_reason,
        stop_rule=st.stop_rule,
        message=st.message,
        iterations=st.it,
        wall_time=wall_time,
        hessian=opts.hessian,
        variant=st.variant,
        mu=st.mu,
        history=History(**{k: np.asarray(v, dtype=float) for k, v in st.hist.items()},
                        ineq_violation=np.asarray(st.hist_rows, dtype=float) if st.hist_rows
                        else np.zeros((0, pt.c.shape[-1]))),
        penalty=float(st.rho_al),
        feedback=None if st.Ku is None else np.array(st.Ku, dtype=float),
    )
