"""Warm starts for :func:`hvtfc.ocp.dpip.solve`: :class:`WarmStart` (controls,
duals, slacks, equality multipliers and barrier of a previous solve) and
:func:`shift`, which moves one along the horizon by ``k`` nodes, as a
receding-horizon controller does between two solves.

Usage::

    res = solve(problem, U0, options)
    again = solve(problem, None, options, warm=WarmStart.from_result(res))
    # one step later: the problem starts at res.X[k]
    nxt = solve(shifted_problem, None, options, warm=shift(res, k))
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from hvtfc.errors import InputError
from hvtfc.ocp.dpip.result import Result

__all__ = ["WarmStart", "shift"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class WarmStart:
    """A starting point for :func:`~hvtfc.ocp.dpip.solve` beyond the controls.

    Attributes
    ----------
    U:
        Controls ``(N-1, m)``.
    s, y:
        Inequality duals and slacks ``(N-1, p)`` (positive), or ``None`` for
        the cold-start rule (``y = max(-c, y_0)``, ``s = mu / y``).  The slacks
        are used by the infeasible variant only; the feasible variant takes
        ``y = -g`` at the warm controls.
    eq_multipliers, terminal_multipliers:
        Multipliers of the stage ``(N-1, q)`` and terminal ``(r,)`` equalities,
        or ``None`` (zero).
    mu:
        Initial barrier, or ``None`` for ``Options.initial_barrier`` / its rule
        (then the duals are raised to at least ``mu / y``, the cold-start
        value, so inactive constraints start near the new central path).
    penalty:
        Initial augmented-Lagrangian penalty, or ``None`` for
        ``Options.initial_penalty``.
    X, K:
        The previous solution's states ``(N, n)`` and control feedback gains
        ``(N-1, m, n)`` (its ``Result.feedback``), or ``None``. With both (and
        ``U0=None``: the controls are these ``U``), the solve starts from
        ``U_k + K_k (x_k - X_k)`` along that rollout from the problem's ``x0``: from a state off the previous trajectory the start
        follows it instead of drifting away under the open-loop ``U`` (if that
        rollout leaves the domain, ``U`` itself).
    """

    U: Array
    s: Array | None = None
    y: Array | None = None
    eq_multipliers: Array | None = None
    terminal_multipliers: Array | None = None
    mu: float | None = None
    penalty: float | None = None
    X: Array | None = None
    K: Array | None = None

    @classmethod
    def from_result(cls, res: Result) -> WarmStart:
        """Everything ``res`` ended with: a re-solve from it starts at that point."""
        return cls(U=res.U.copy(), s=res.s.copy(), y=res.y.copy(),
                   eq_multipliers=res.eq_multipliers.copy(),
                   terminal_multipliers=res.terminal_multipliers.copy(),
                   mu=float(res.mu) if res.mu > 0 else None, penalty=res.penalty or None)


def _shift_rows(a: Array | None, k: int) -> Array | None:
    """Drop the first ``k`` rows and repeat the last row ``k`` times at the end."""
    if a is None:
        return None
    a = np.asarray(a, dtype=float)
    if a.shape[0] == 0 or k == 0:
        return a.copy()
    return np.concatenate([a[k:], np.repeat(a[-1:], k, axis=0)], axis=0)


def shift(start: Result | WarmStart, k: int, *, pad: ArrayLike | None = None,
          keep_barrier: bool = True) -> WarmStart:
    """``start`` moved ``k`` nodes along the horizon (same number of nodes).

    Node ``j`` of the result is node ``j + k`` of ``start``.  The last ``k``
    duals, slacks and stage multipliers repeat ``start``'s last ones (the
    constraints taken as active as at the end); the last ``k`` controls
    repeat the last control (held), or are ``pad`` (shape ``(m,)``) when
    given, e.g. a neutral control when holding the last one would leave the
    model's domain.  The terminal multipliers are kept, and a tracking
    reference ``X``, ``K`` (if any) moves with the controls (no feedback on
    the padded nodes).  The barrier starts
    at ``start``'s final one (``keep_barrier``, the default: a receding-horizon
    re-solve from a nearly optimal shifted solution then takes one or two
    iterations), or by the options' rule (``keep_barrier=False``: slower from
    a nearly optimal start, but robust when the shifted start violates
    constraints far from the solution, where a tiny barrier makes the
    interior point crawl).  The shifted problem is the caller's: the same
    problem started from ``start.X[k]``.
    """
    ws = WarmStart.from_result(start) if isinstance(start, Result) else start
    K = ws.U.shape[0]
    if not isinstance(k, (int, np.integer)) or not 0 <= k < K:
        raise InputError(f"shift: k must be an integer in [0, {K}), got {k!r}")
    U = _shift_rows(ws.U, k)
    if pad is not None and k:
        fill = np.asarray(pad, dtype=float).reshape(-1)
        if fill.shape != (U.shape[1],) or not np.all(np.isfinite(fill)):
            raise InputError(f"shift: pad must be {U.shape[1]} finite values, got {pad!r}")
        U[K - k:] = fill
    return dataclasses.replace(
        ws, U=U, s=_shift_rows(ws.s, k), y=_shift_rows(ws.y, k),
        eq_multipliers=_shift_rows(ws.eq_multipliers, k),
        terminal_multipliers=None if ws.terminal_multipliers is None
        else np.array(ws.terminal_multipliers, dtype=float),
        mu=ws.mu if keep_barrier else None, X=_shift_rows(ws.X, k), K=_held_gains(ws.K, k),
    )


def _held_gains(K: Array | None, k: int) -> Array | None:
    """Feedback gains shifted ``k`` nodes, zero on the ``k`` padded nodes (they fly the padded controls)."""
    out = _shift_rows(K, k)
    if out is not None and k:
        out[out.shape[0] - k:] = 0.0
    return out
