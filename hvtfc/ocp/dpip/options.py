"""The settings of :func:`hvtfc.ocp.dpip.solve` (one frozen dataclass, validated on creation).

Every field name says what it sets; where the thesis or the IPDDP paper has a
symbol for it, the symbol is given in the field's description.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from hvtfc.errors import InputError

if TYPE_CHECKING:
    from hvtfc.ocp.dpip.result import IterationInfo

__all__ = ["Options"]


@dataclass(frozen=True)
class Options:
    """Settings of :func:`~hvtfc.ocp.dpip.solve`.

    Parameters
    ----------
    max_iter:
        Maximum number of iterations (backward + forward pass).
    step_scale:
        The thesis's step scaling ``a`` in ``(0, 1]``: every feed-forward
        correction is applied as ``a * alpha * k`` with ``alpha`` the
        line-search step.
    kkt_tol:
        KKT optimality tolerance ``tol`` (absolute, infinity norm); the barrier
        floor is ``kkt_tol / 10``.
    control_change_tol:
        Thesis rule: bound ``tol_u`` on ``max |U_new - U_old|`` (max-abs norm).
    equality_tol:
        Bound ``tol_h`` on ``max |h|`` over stage and terminal equalities (both
        rules).
    inequality_tol:
        Thesis rule: bound ``tol_g`` on ``max g`` (0 means "constraints met").
    stop_rule:
        Which rule may end the run: ``"kkt"`` (default; the KKT error),
        ``"thesis"`` (the thesis's ``|du|`` rule) or ``"either"``.  Only the
        KKT test grants ``converged``: a run ended by the ``|du|`` rule at a
        point whose KKT error exceeds ``kkt_tol`` reports ``"stopped by the
        |du| rule"`` (see :class:`~hvtfc.ocp.dpip.result.Result`).
    full_step_barrier, full_step_kkt:
        The end-game: once ``mu <= full_step_barrier`` and the KKT error is
        ``<= full_step_kkt`` the step scaling ``a`` is replaced by 1 (full
        Newton-like steps, superlinear convergence near the solution).
        ``None`` (either) keeps ``a`` throughout: the thesis's rule.
    initial_barrier:
        Initial barrier ``mu_0``; ``None`` picks ``max(|J0| / (K p), 1e-2)``
        clipped to ``[10 kkt_tol, 1e2]``.
    subproblem_tol_factor:
        ``kappa_eps``: the barrier (and augmented-Lagrangian) subproblem counts
        as solved when its error is ``<= max(kkt_tol, kappa_eps mu)``.
    barrier_factor, barrier_power:
        ``kappa`` and ``theta`` of the barrier update
        ``mu <- max(kkt_tol / 10, min(kappa mu, mu**theta))`` (``theta > 1``
        makes it superlinear).
    infeasibility_tol_factor:
        ``kappa_f`` (infeasible variant): the barrier drops only while the
        infeasibility ``||c + y||_inf`` is also ``<= max(kkt_tol, kappa_f mu)``,
        so a loose ``kappa_eps`` cannot shrink the barrier before the slacks
        have reached their constraints (``None``: no separate test).
    max_barrier_updates:
        Barrier updates allowed in one iteration: after an update the
        subproblem error is measured again with the new ``mu`` and, if still
        small enough, ``mu`` drops again (1 is the IPDDP reference rule).
    hessian:
        ``"full"`` (with the ``V_x . f_xx`` terms and any supplied constraint
        second partials) or ``"gauss-newton"`` (without them).
    initial_reg, reg_min, reg_max, reg_factor:
        Initial value ``rho_0``, smallest nonzero value, upper bound and factor
        of the ``Q_uu`` regularisation ``rho``; exceeding ``reg_max`` ends the
        run.
    infeasible:
        ``True`` infeasible-start variant with slacks, ``False`` feasible
        variant (initial controls must satisfy ``g < 0`` strictly), ``None``
        chooses the feasible variant iff the start is strictly feasible.
    initial_slack_floor:
        Floor ``y_0`` of the initial slacks ``y = max(-c, y_0)`` (infeasible
        variant).
    dual_step:
        Separate step length for the duals (as in IPOPT): a trial whose dual
        change would break the fraction-to-boundary rule ``s+ >= (1 - tau) s``
        takes the longest admissible fraction of it instead of being rejected
        (False: rejected, the IPDDP reference rule).
    predicted_boundary:
        Skip the line-search trials that the step on the linearised dynamics
        already takes past the fraction-to-boundary rule (IPOPT's largest
        admissible step, :func:`~hvtfc.ocp.dpip.linesearch.predicted_step_bound`):
        the search starts at the first ``alpha`` inside that bound, saving
        the rollouts of trials that would be rejected (False: every trial
        from ``alpha = 1`` is rolled out).
    max_backtracks:
        Line-search trials per iteration (``alpha = 1 .. 2**-(max_backtracks-1)``).
    max_linesearch_failures:
        Consecutive failed line searches tolerated before stopping.
    initial_penalty, penalty_growth, penalty_max:
        Augmented-Lagrangian penalty ``rho_al``: initial value, growth factor,
        bound.
    finite_differences:
        Allow central finite differences for missing derivatives; if False a
        missing derivative callable is an :class:`~hvtfc.errors.InputError`.
    fd_rel_step, fd_rel_step_hess:
        Relative steps of first differences and of differences of Jacobians
        (``None``: ``eps**(1/3)``, and ``eps**(1/3)`` from an analytic Jacobian
        or ``eps**(1/4)`` from a differenced one).
    check_problem:
        Check the shapes of what the problem's functions return (called once
        at ``x0`` with the first controls) before the first iteration, so a
        wrong one gets a one-line error instead of a failure deep inside the
        solver. A caller whose functions are already known to return the
        right shapes may turn it off (the built-in OCPs'
        :func:`~hvtfc.thesis.problems.build_ocp` options do: the tests hold
        their shapes); the numbers are the same.
    verbose:
        Print one line per iteration.
    callback:
        ``callback(IterationInfo)`` after each iteration; returning ``True``
        stops the run (``stop_reason = "stopped by callback"``).
    """

    max_iter: int = 200
    step_scale: float = 1.0
    kkt_tol: float = 1e-8
    control_change_tol: float = 1e-8
    equality_tol: float = 1e-8
    inequality_tol: float = 0.0
    stop_rule: str = "kkt"
    full_step_barrier: float | None = None
    full_step_kkt: float | None = None
    initial_barrier: float | None = None
    subproblem_tol_factor: float = 0.2
    barrier_factor: float = 0.2
    barrier_power: float = 1.2
    infeasibility_tol_factor: float | None = None
    max_barrier_updates: int = 1
    hessian: str = "full"
    initial_reg: float = 0.0
    reg_min: float = 1e-8
    reg_max: float = 1e10
    reg_factor: float = 10.0
    infeasible: bool | None = None
    initial_slack_floor: float = 1.0
    dual_step: bool = False
    predicted_boundary: bool = False
    max_backtracks: int = 12
    max_linesearch_failures: int = 12
    initial_penalty: float = 10.0
    penalty_growth: float = 10.0
    penalty_max: float = 1e10
    finite_differences: bool = True
    fd_rel_step: float | None = None
    fd_rel_step_hess: float | None = None
    check_problem: bool = True
    verbose: bool = False
    callback: Callable[[IterationInfo], Any] | None = None

    def __post_init__(self) -> None:
        def bad(msg: str) -> InputError:
            return InputError(f"Options: {msg}")

        if not isinstance(self.max_iter, (int, np.integer)) or self.max_iter < 0:
            raise bad(f"max_iter must be a non-negative integer, got {self.max_iter!r}")
        if not (0.0 < self.step_scale <= 1.0):
            raise bad(f"step_scale must lie in (0, 1], got {self.step_scale!r}")
        for name in ("kkt_tol", "control_change_tol", "equality_tol", "subproblem_tol_factor",
                     "reg_min", "reg_max", "initial_slack_floor", "initial_penalty", "penalty_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise bad(f"{name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.inequality_tol) and self.inequality_tol >= 0.0):
            raise bad(f"inequality_tol must be finite and >= 0, got {self.inequality_tol!r}")
        if not (math.isfinite(self.initial_reg) and self.initial_reg >= 0.0):
            raise bad(f"initial_reg must be finite and >= 0, got {self.initial_reg!r}")
        for name in ("full_step_barrier", "full_step_kkt", "infeasibility_tol_factor"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v >= 0.0):
                raise bad(f"{name} must be None or finite and >= 0, got {v!r}")
        if not (0.0 < self.barrier_factor < 1.0):
            raise bad(f"barrier_factor must lie in (0, 1), got {self.barrier_factor!r}")
        if not (math.isfinite(self.barrier_power) and self.barrier_power >= 1.0):
            raise bad(f"barrier_power must be finite and >= 1, got {self.barrier_power!r}")
        if not isinstance(self.max_barrier_updates, (int, np.integer)) or self.max_barrier_updates < 1:
            raise bad(f"max_barrier_updates must be an integer >= 1, got {self.max_barrier_updates!r}")
        if self.reg_factor <= 1.0 or self.penalty_growth < 1.0:
            raise bad("reg_factor must be > 1 and penalty_growth >= 1")
        if self.initial_barrier is not None and not (math.isfinite(self.initial_barrier)
                                                     and self.initial_barrier > 0.0):
            raise bad(f"initial_barrier must be None or finite > 0, got {self.initial_barrier!r}")
        if self.hessian not in ("full", "gauss-newton"):
            raise bad(f"hessian must be 'full' or 'gauss-newton', got {self.hessian!r}")
        if self.stop_rule not in ("either", "kkt", "thesis"):
            raise bad(f"stop_rule must be 'either', 'kkt' or 'thesis', got {self.stop_rule!r}")
        if self.max_backtracks < 1 or self.max_linesearch_failures < 1:
            raise bad("max_backtracks and max_linesearch_failures must be >= 1")
        if self.callback is not None and not callable(self.callback):
            raise bad("callback must be callable or None")
