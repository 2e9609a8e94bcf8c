"""The forward pass of DPIP: backtracking over ``alpha = 1, 1/2, 1/4, ...``.

:func:`trial` rolls out one step (rejecting it if it leaves the model domain,
turns non-finite or breaks the fraction-to-boundary rule), :func:`merit` gives
its (barrier merit, infeasibility) pair and :class:`Filter` accepts or rejects
it; :func:`line_search` runs the trials in order and returns the first
accepted one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from hvtfc.errors import DomainError
from hvtfc.kernels.riccati import linear_rollout_k
from hvtfc.ocp.dpip.backward import Gains
from hvtfc.ocp.dpip.evaluation import Derivatives, Evaluator, Reject
from hvtfc.ocp.dpip.iterate import Point, al_terms

__all__ = ["Filter", "LineSearch", "line_search", "merit", "predicted_step_bound", "tracking_controls", "trial"]

Array = NDArray[np.float64]


def merit(pt: Point, mu: float, infeasible: bool, tol: float) -> tuple[float, float]:
    """(barrier merit ``J_AL - mu sum log y``, infeasibility ``max(tol, ||c + y||_1)``).

    Args:
        pt: the current primal-dual point.
        mu: barrier parameter.
        infeasible: the infeasible (slack) variant.
        tol: the KKT tolerance (floor of the infeasibility).
    """
    if pt.c.shape[1] == 0:
        return pt.cost + pt.al, 0.0
    if infeasible:
        return (pt.cost + pt.al - mu * float(np.sum(np.log(pt.y))),
                max(tol, float(np.sum(np.abs(pt.c + pt.y)))))
    return pt.cost + pt.al - mu * float(np.sum(np.log(-pt.c))), 0.0


@dataclass
class Filter:
    """The filter of (merit, infeasibility) pairs of accepted iterates."""

    entries: list[tuple[float, float]] = field(default_factory=list)

    def dominates(self, pair: tuple[float, float]) -> bool:
        """Some entry is at least as good in both (merit with a ``1e-12`` relative allowance).

        Args:
            pair: a (merit, infeasibility) pair.
        """
        return any(pair[0] > f0 + 1e-12 * (1.0 + abs(f0)) and pair[1] >= f1
                   for f0, f1 in self.entries)

    def add(self, pair: tuple[float, float]) -> None:
        """Insert ``pair``, dropping the entries it dominates."""
        self.entries = [f for f in self.entries if not (pair[0] <= f[0] and pair[1] <= f[1])]
        self.entries.append(pair)


def trial(ev: Evaluator, pt: Point, g: Gains, step: float, tau: float, infeasible: bool,
          lam_h: Array, lam_f: Array, rho: float, dual_step: bool = False) -> Point:
    """Roll out one line-search trial; raises :class:`Reject` if it is unusable.

    Args:
        ev: the :class:`~hvtfc.ocp.dpip.evaluation.Evaluator`.
        pt: the current primal-dual point.
        g: the backward pass's gains.
        step: the effective step ``a * alpha``.
        tau: fraction-to-boundary parameter.
        infeasible: the infeasible (slack) variant.
        lam_h: stage equality multipliers.
        lam_f: terminal equality multipliers.
        rho: augmented-Lagrangian penalty.
        dual_step: ``separate`` or ``joint`` dual step length.
    """
    Xn, Un = _rollout(ev, pt.X, pt.U, g.ku, g.Ku, step)
    dX = Xn[:-1] - pt.X[:-1]
    if pt.c.shape[1]:
        cn, sn, yn = _duals_and_slacks(ev, pt, g, step, tau, infeasible, Xn, Un, dX, dual_step)
    else:
        cn = pt.c
        sn, yn = pt.s, pt.y
    try:
        J = float(np.sum(ev.stage_cost(Xn[:-1], Un)) + ev.terminal_cost(Xn[-1]))
        hn = ev.eq(Xn[:-1], Un)
        hfn = ev.terminal_eq(Xn[-1])
    except DomainError as exc:
        raise Reject("domain", str(exc)) from exc
    if not (math.isfinite(J) and np.isfinite(hn).all() and np.isfinite(hfn).all()):
        raise Reject("numerical", "non-finite cost or equality")
    return Point(Xn, Un, sn, yn, cn, hn, hfn, J, al_terms(hn, hfn, lam_h, lam_f, rho))


def tracking_controls(ev: Evaluator, X_ref: Array, U: Array, K: Array) -> tuple[Array, Array] | None:
    """``(X, U)``: the controls ``u_k = U_k + K_k (x_k - X_ref_k)`` flown from the problem's ``x0``, and
    that flight (None: unusable).

    The warm start of a re-solve from a state off the previous solution's: its
    controls corrected by its feedback gains ``K`` ``(N-1, m, n)`` for where the
    rollout really is, so the trajectory stays near the previous one (the
    open-loop controls drift away from it). None when that rollout leaves the
    domain or turns non-finite.

    Args:
        ev: the :class:`~hvtfc.ocp.dpip.evaluation.Evaluator`.
        X_ref: the previous solution's states ``(N, n)`` (its row 0 need not be ``x0``).
        U: its controls ``(N-1, m)``.
        K: its feedback gains ``(N-1, m, n)``.
    """
    X = np.array(X_ref, dtype=float)
    x0 = np.asarray(ev.pb.x0, dtype=float)
    ku = np.zeros_like(U)
    ku[0] = K[0] @ (x0 - X[0])  # node 0's correction as a feed-forward: the rollout starts at X[0]
    X[0] = x0
    try:
        return _rollout(ev, X, U, ku, K, 1.0)
    except Reject:
        return None


def _rollout(ev: Evaluator, X: Array, U: Array, ku: Array, Ku: Array, step: float) -> tuple[Array, Array]:
    """``u+ = u + step k + K (x+ - x)``, ``x+_{k+1} = f(x+_k, u+_k, k)`` from ``X[0]``, domain-checked.

    The problem's ``feedback_rollout`` (a compiled loop) does the nodes it can
    first; this loop does the rest, one node at a time.
    """
    Xn = np.empty_like(X)
    Un = np.empty_like(U)
    Xn[0] = X[0]
    fast = ev.pb.feedback_rollout
    start = 0 if fast is None else int(fast(X, U, ku, Ku, step, Xn, Un))
    try:
        with np.errstate(over="ignore", invalid="ignore"):
            for k in range(start, ev.K):
                un = U[k] + step * ku[k] + Ku[k] @ (Xn[k] - X[k])
                Un[k] = un
                if not np.all(np.isfinite(un)):
                    raise Reject("numerical", f"non-finite control at node {k}")
                xn = ev.trial_step(Xn[k], un, k)
                if not np.all(np.isfinite(xn)):
                    raise Reject("domain", f"non-finite state at node {k + 1}")
                Xn[k + 1] = xn
    except DomainError as exc:
        raise Reject("domain", str(exc)) from exc
    if not ev.in_domain(Xn, Un):
        raise Reject("domain", "domain check failed")
    return Xn, Un


def _duals_and_slacks(ev: Evaluator, pt: Point, g: Gains, step: float, tau: float,
                      infeasible: bool, Xn: Array, Un: Array, dX: Array,
                      dual_step: bool) -> tuple[Array, Array, Array]:
    """Constraints, duals and slacks of a trial, with the fraction-to-boundary rule.

    With ``dual_step`` a dual change that breaks the rule is shortened
    (one factor for all duals) instead of rejecting the trial.
    """
    try:
        cn = ev.ineq(Xn[:-1], Un)
    except DomainError as exc:
        raise Reject("domain", str(exc)) from exc
    if not np.isfinite(cn).all():
        raise Reject("numerical", "non-finite constraint")
    sn = pt.s + step * g.ks + np.einsum("kpi,ki->kp", g.Ks, dX)
    low = sn < (1.0 - tau) * pt.s
    if low.any():
        if not dual_step:
            raise Reject("boundary")
        # IPOPT's separate dual step: the longest fraction of the dual change
        # that keeps s+ >= (1 - tau) s (the duals do not enter the merit)
        ds = sn - pt.s
        frac = float(np.min(tau * pt.s[low] / -ds[low]))
        sn = pt.s + frac * ds
    if infeasible:
        yn = pt.y + step * g.ky + np.einsum("kpi,ki->kp", g.Ky, dX)
        if (yn < (1.0 - tau) * pt.y).any():
            raise Reject("boundary")
    else:
        if (cn > (1.0 - tau) * pt.c).any():
            raise Reject("boundary")
        yn = -cn
    return cn, sn, yn


def predicted_step_bound(d: Derivatives, pt: Point, g: Gains, tau: float, infeasible: bool,
                         dual_step: bool) -> float:
    """The longest step the linearised step keeps inside the fraction-to-boundary rule (``inf``: no bound).

    The backward pass's step on the linearised dynamics
    (:func:`~hvtfc.kernels.riccati.linear_rollout_k`) changes the
    constraints by ``dc = c_x dx + c_u du``, the duals by ``ds = k_s + K_s dx``
    and the slacks by ``dy = k_y + K_y dx``, all linear in the step ``t``.
    The bound is IPOPT's largest ``t`` with ``c + t dc <= (1 - tau) c``
    (feasible variant) or ``y + t dy >= (1 - tau) y`` (infeasible variant),
    and ``s + t ds >= (1 - tau) s`` unless the duals take their own step.
    It predicts which trials :func:`trial` will reject at the boundary.

    Args:
        d: the derivatives at ``pt``.
        pt: the current primal-dual point.
        g: the backward pass's gains.
        tau: fraction-to-boundary parameter.
        infeasible: the infeasible (slack) variant.
        dual_step: the duals take their own step (they set no bound).
    """
    K, n = d.fx.shape[0], d.fx.shape[1]
    dx, du = np.empty((K + 1, n)), np.empty((K, d.fu.shape[2]))
    c = np.ascontiguousarray
    linear_rollout_k(c(d.fx), c(d.fu), c(g.ku), c(g.Ku), dx, du)
    pairs = []  # (value that must keep (1 - tau) of itself, its change per unit step), both signed as y, s
    if infeasible:
        pairs.append((pt.y, g.ky + np.einsum("kpi,ki->kp", g.Ky, dx[:-1])))
    else:
        pairs.append((-pt.c, -(np.einsum("kpi,ki->kp", d.cx, dx[:-1]) + np.einsum("kpi,ki->kp", d.cu, du))))
    if not dual_step:
        pairs.append((pt.s, g.ks + np.einsum("kpi,ki->kp", g.Ks, dx[:-1])))
    bound = math.inf
    for value, change in pairs:
        shrinking = change < 0.0
        if shrinking.any():
            bound = min(bound, float(np.min(tau * value[shrinking] / -change[shrinking])))
    return math.inf if math.isnan(bound) else bound  # a NaN prediction bounds nothing


@dataclass(frozen=True)
class LineSearch:
    """Outcome of :func:`line_search`: the accepted point (``None`` if every trial
    failed), its ``alpha`` (0 on failure) and the reason of the last rejection."""

    point: Point | None
    alpha: float
    last_rejection: str


def line_search(ev: Evaluator, pt: Point, gains: Gains, filt: Filter, *, step_scale: float,
                mu: float, infeasible: bool, tol: float, max_backtracks: int,
                lam_h: Array, lam_f: Array, rho: float, dual_step: bool = False,
                predicted: Derivatives | None = None) -> LineSearch:
    """Try ``alpha = 1, 1/2, ..`` (step ``step_scale * alpha``); the first the filter accepts wins.

    The accepted pair is added to ``filt``. With ``predicted`` (the
    derivatives at ``pt``) the trials whose step is longer than
    :func:`predicted_step_bound` are not rolled out: they start at the
    first ``alpha`` the linearised step keeps inside the boundary rule (at
    the latest the last trial), and are checked as always.

    Args:
        ev: the :class:`~hvtfc.ocp.dpip.evaluation.Evaluator`.
        pt: the current primal-dual point.
        gains: the backward pass's gains.
        filt: the :class:`Filter`.
        step_scale: the thesis's step scaling a.
        mu: barrier parameter.
        infeasible: the infeasible (slack) variant.
        tol: the KKT tolerance.
        max_backtracks: the most step halvings.
        lam_h: stage equality multipliers.
        lam_f: terminal equality multipliers.
        rho: augmented-Lagrangian penalty.
        dual_step: ``separate`` or ``joint``.
        predicted: the derivatives at ``pt`` to skip the trials the linearised step rejects, or None.
    """
    tau = max(0.99, 1.0 - mu)
    reasons: list[str] = []
    first = 0
    if predicted is not None and pt.c.shape[1]:
        bound = predicted_step_bound(predicted, pt, gains, tau, infeasible, dual_step)
        while first < max_backtracks - 1 and step_scale * 0.5 ** first > bound:
            first += 1
    for j in range(first, max_backtracks):
        alpha = 0.5 ** j
        try:
            cand = trial(ev, pt, gains, step_scale * alpha, tau, infeasible, lam_h, lam_f, rho,
                         dual_step)
        except Reject as exc:
            reasons.append(exc.reason)
            continue
        pair = merit(cand, mu, infeasible, tol)
        if filt.dominates(pair):
            reasons.append("filter")
            continue
        filt.add(pair)
        return LineSearch(cand, alpha, "")
    return LineSearch(None, 0.0, reasons[-1] if reasons else "")
