"""What :func:`hvtfc.ocp.dpip.solve` returns and reports: :class:`Result`, its
:class:`History`, the per-iteration :class:`IterationInfo` of the callback, and
the stop reasons with their integer status codes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "STATUS",
    "STOP_CALLBACK",
    "STOP_CONVERGED",
    "STOP_DOMAIN",
    "STOP_DU_RULE",
    "STOP_ITER",
    "STOP_LINESEARCH",
    "STOP_NUMERICAL",
    "History",
    "IterationInfo",
    "Result",
]

Array = NDArray[np.float64]

STOP_CONVERGED = "converged"
STOP_ITER = "iteration limit"
STOP_LINESEARCH = "line-search failure"
STOP_DOMAIN = "left model domain"
STOP_NUMERICAL = "numerical failure"
STOP_CALLBACK = "stopped by callback"
STOP_DU_RULE = "stopped by the |du| rule"

#: ``Result.status`` of each ``Result.stop_reason`` (see :class:`Result`).
STATUS: dict[str, int] = {
    STOP_CONVERGED: 0,
    STOP_ITER: 1,
    STOP_LINESEARCH: 2,
    STOP_DOMAIN: 3,
    STOP_NUMERICAL: 4,
    STOP_CALLBACK: 5,
    STOP_DU_RULE: 6,
}


@dataclass(frozen=True)
class IterationInfo:
    """What the progress callback receives after each iteration."""

    iteration: int
    X: Array
    U: Array
    cost: float
    violation: float
    du: float
    kkt_error: float
    mu: float
    step: float
    reg: float


@dataclass(frozen=True)
class History:
    """Per-iteration records (one entry per iteration, in order).

    ``cost`` and ``violation`` are at the iterate after the iteration;
    ``kkt_error`` is at the iterate the iteration started from; ``du`` is the
    applied ``max |U_new - U_old|`` (0 on a failed line search); ``step`` the
    accepted line-search ``alpha`` (0 on failure); ``mu`` and ``reg`` the
    barrier and regularisation the iteration used. ``violation`` is the one
    number the solver tests, ``max(max g, max |h|, 0)`` over every row in the
    problem's own (scaled) units; ``ineq_violation`` ``(iterations, p)`` keeps
    each inequality row apart: its worst ``max(g, 0)`` over the stages, at the
    iterate after the iteration, in that row's unit.
    """

    cost: Array
    violation: Array
    du: Array
    kkt_error: Array
    mu: Array
    step: Array
    reg: Array
    ineq_violation: Array = field(default_factory=lambda: np.zeros((0, 0)))


@dataclass(frozen=True, repr=False)
class Result:
    """Outcome of :func:`~hvtfc.ocp.dpip.solve`.

    It follows the conventions of :class:`scipy.optimize.OptimizeResult`
    (``x``, ``fun``, ``success``, ``status``, ``message``, ``nit``, read-only
    properties over the fields below) and keeps the solver's own names.

    ======  ==============================  ===========================================
    status  ``stop_reason``                 meaning
    ======  ==============================  ===========================================
    0       ``"converged"``                 the KKT error of the returned point is
                                            ``<= kkt_tol`` and ``max |h| <= tol_h``
                                            (so ``max g <= kkt_tol``): a KKT point
    1       ``"iteration limit"``           ``Options.max_iter`` iterations done
    2       ``"line-search failure"``       ``max_linesearch_failures`` failed searches
    3       ``"left model domain"``         every trial, or a finite difference, left
                                            the model's domain
    4       ``"numerical failure"``         non-finite values, or ``Q_uu`` not positive
                                            definite up to ``reg_max``
    5       ``"stopped by callback"``       the callback returned ``True``
    6       ``"stopped by the |du| rule"``  the thesis's rule (``|du| <= tol_u``,
                                            constraints met) ended the run at a point
                                            whose KKT error exceeds ``kkt_tol``
    ======  ==============================  ===========================================

    Attributes
    ----------
    x, fun, success, status, nit:
        scipy names of ``U``, ``cost``, ``converged``, the code of
        ``stop_reason`` (table above) and ``iterations``.
    X, U:
        Final states ``(N, n)`` and controls ``(N-1, m)`` (always a rolled-out,
        in-domain trajectory).
    s, y:
        Inequality duals and slacks ``(N-1, p)`` (``y = -g`` in the feasible
        variant).
    eq_multipliers, terminal_multipliers:
        Multiplier estimates ``lambda + rho_al h`` of the stage ``(N-1, q)``
        and terminal ``(r,)`` equalities.
    cost:
        ``J`` (without barrier or augmented-Lagrangian terms).
    max_violation:
        ``max(max g, max |h|, max |hf|, 0)``.
    eq_violation:
        ``max |h|, |hf|`` (0 without equalities).
    kkt_error:
        KKT error of the returned point (see :mod:`hvtfc.ocp.dpip`).
    converged, stop_reason, stop_rule:
        ``stop_reason`` is one of the strings of the table above;
        ``converged`` is True iff it is ``"converged"``.  ``stop_rule`` names
        the rule that ended the run: ``"kkt"`` or ``"thesis"`` (the ``|du|``
        rule; the run is ``converged`` only if the KKT test also holds at the
        returned point, else status 6), ``None`` for the other endings.
    message:
        Human-readable detail.
    iterations, wall_time:
        Number of iterations and elapsed seconds.
    hessian:
        ``"full"`` or ``"gauss-newton"``.
    variant:
        ``"feasible"``, ``"infeasible"`` or ``"unconstrained"``.
    mu:
        Final barrier parameter.
    penalty:
        Final augmented-Lagrangian penalty ``rho_al`` (0 without equalities).
    history:
        :class:`History`.
    feedback:
        The control feedback gains ``K`` ``(N-1, m, n)`` of the last backward pass
        (a warm start's own ``K`` when it stopped before any; ``None`` without
        either): ``u ≈ U + K (x - X)`` near the solution, the policy a warm start
        from another state can follow (give it as
        :class:`~hvtfc.ocp.dpip.warm.WarmStart`'s ``X`` and ``K``;
        ``WarmStart.from_result`` does not, since it restarts from the same state).

    A re-solve can start where this one ended:
    ``solve(problem, None, options, warm=WarmStart.from_result(res))``, or
    ``warm=shift(res, k)`` one or more nodes later (:mod:`hvtfc.ocp.dpip.warm`).
    """

    X: Array
    U: Array
    s: Array
    y: Array
    eq_multipliers: Array
    terminal_multipliers: Array
    cost: float
    max_violation: float
    eq_violation: float
    kkt_error: float
    converged: bool
    stop_reason: str
    stop_rule: str | None
    message: str
    iterations: int
    wall_time: float
    hessian: str
    variant: str
    mu: float
    history: History = field(repr=False)
    penalty: float = 0.0
    feedback: Array | None = field(default=None, repr=False)

    @property
    def x(self) -> Array:
        """The controls ``U`` (scipy's name for the solution)."""
        return self.U

    @property
    def fun(self) -> float:
        """The cost ``J`` (scipy's name for the objective value)."""
        return self.cost

    @property
    def success(self) -> bool:
        """``converged`` (scipy's name)."""
        return self.converged

    @property
    def status(self) -> int:
        """Integer code of ``stop_reason`` (table in the class docstring)."""
        return STATUS[self.stop_reason]

    @property
    def nit(self) -> int:
        """``iterations`` (scipy's name)."""
        return self.iterations

    def __repr__(self) -> str:
        rule = f" ({self.stop_rule} rule)" if self.stop_rule else ""
        return (f"Result(status={self.status} {self.stop_reason!r}{rule}, fun={self.cost:.10g}, "
                f"nit={self.iterations}, kkt_error={self.kkt_error:.3g}, "
                f"max_violation={self.max_violation:.3g}, {self.variant}, {self.hessian}, "
                f"U {self.U.shape}, X {self.X.shape})")
