"""Warm starts of a re-plan: the previous plan shifted along the (shrinking) horizon.

A re-plan at node ``j`` of a plan that started at node ``j0`` keeps the
previous plan's controls, inequality duals and slacks from its row ``j − j0``
on (the horizon shrinks towards the fixed final time, so nothing is padded)
and starts the barrier where the previous solve ended.

DPIP's own warm start (``solve(..., warm=WarmStart)``) is used when the
solver has it; otherwise the same numbers go in as the initial controls,
``s0``/``y0`` and ``Options.initial_barrier``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hvtfc.ocp import dpip


@dataclass(frozen=True)
class Plan:
    """A solved plan over nodes ``start .. N − 1`` of the full horizon.

    Attributes:
        start: index of its first node in the full horizon.
        X: states ``(N − start, n)``; U: controls ``(N − start − 1, m)``.
        s, y: inequality duals and slacks per stage (``(N − start − 1, p)``).
        mu: the barrier it ended with.
        origin: the node it was solved at (kept by :meth:`shifted`; -1: unknown), so a planner can
            compare the flown state with what the plan predicted since then.
        K: the solve's control feedback gains ``(N − start − 1, m, n)`` (``None``: unknown), with
            which a re-plan from a state off ``X`` can start tracking it (:func:`warm_solve`).
    """

    start: int
    X: np.ndarray
    U: np.ndarray
    s: np.ndarray
    y: np.ndarray
    mu: float
    origin: int = -1
    K: np.ndarray | None = None

    @classmethod
    def from_result(cls, res, start: int = 0) -> Plan:
        """The plan a DPIP solve returned.

        Args:
            res: the :class:`~hvtfc.ocp.dpip.result.Result` of the solve.
            start: the full-horizon index of its first node.
        """
        K = getattr(res, "feedback", None)
        return cls(start, np.asarray(res.X), np.asarray(res.U), np.asarray(res.s), np.asarray(res.y),
                   float(res.mu), start, None if K is None else np.asarray(K))

    def shifted(self, node: int) -> Plan:
        """The plan from full-horizon node ``node`` on (rows dropped, nothing padded)."""
        k = node - self.start
        if not 0 <= k < self.U.shape[0]:
            raise ValueError(f"node {node} is outside the plan's stages {self.start} .. "
                             f"{self.start + self.U.shape[0] - 1}")
        return Plan(node, self.X[k:], self.U[k:], self.s[k:], self.y[k:], self.mu, self.origin,
                    None if self.K is None else self.K[k:])


def warm_solve(problem, options, guess: Plan, barrier_floor: float = 0.0, track: bool = False):
    """Solve ``problem`` warm-started from ``guess`` (already shifted to the problem's first node).

    Args:
        problem: the re-plan's :class:`~hvtfc.ocp.problem.Problem`.
        options: its DPIP :class:`~hvtfc.ocp.dpip.options.Options`.
        guess: the previous plan, shifted (:meth:`Plan.shifted`).
        barrier_floor: the smallest barrier μ the solve starts from [-].
        track: start from ``guess``'s controls corrected by its feedback gains for the state the
            vehicle is really in (``U + K (x − X)`` along the rollout from ``problem.x0``), when
            ``guess`` has gains; else from its controls as they are.
    """
    mu = max(guess.mu, barrier_floor, options.kkt_tol)
    warm_cls = getattr(dpip, "WarmStart", None)
    if warm_cls is not None:  # DPIP's own warm start
        ref = {"X": guess.X, "K": guess.K} if track and guess.K is not None else {}
        ws = warm_cls(U=guess.U.copy(), s=guess.s.copy(), y=guess.y.copy(), mu=mu, **ref)
        return dpip.solve(problem, None, options, warm=ws)
    opts = dataclasses.replace(options, initial_barrier=mu)
    return dpip.solve(problem, guess.U.copy(), opts, s0=guess.s.copy(), y0=guess.y.copy())
