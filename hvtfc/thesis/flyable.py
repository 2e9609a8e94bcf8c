"""The "flyable" variant of the thesis's OCPs (issue 13): path constraints between the nodes, elevon rate.

The thesis imposes its path constraints (no-fly zones, T_max, α and Mach
bounds) at the nodes only, 1 s (about 5,000 ft) apart for OCP 2 and 3; the
flight between two nodes may break them. The flyable variant also imposes
every path constraint at points *between* the nodes of each interval:

- ``between = "stages"``: the arguments of RK4 stages 2-4 of the interval's
  step (``x + dt/2 k1``, ``x + dt/2 k2``, ``x + dt k3``,
  :func:`hvtfc.dynamics.rk4.stage_states`);
- ``between = "samples"``: the states at ``t_k + j dt/S`` (``j = 1 .. S-1``)
  of the interval's own RK4 step, by its continuous extension (order 3,
  :func:`hvtfc.dynamics.rk4.dense_states`: the step's four stage rates
  weighted for the sub-time, no further model evaluations);
- ``between = "nodes"``: none (the nodes only).

Their Jacobians are exact (the chain rule through the RK4 stages), so the
between-node constraint ``c(z(x_k, u_k))`` has ``c_x(z) ∂z/∂x`` and
``c_x(z) ∂z/∂u``.

No-fly zones are bands in x. Which points a zone constrains is fixed per
solve from a reference trajectory (as for the nodes, :mod:`hvtfc.thesis.problems`);
the flyable variant takes every point of the time-ordered sequence (nodes
and between-node points) whose segment to a neighbour overlaps the band,
so the two points around each band edge are both held on the allowed side
and the path cannot cross the edge inside the zone by more than its
curvature between two neighbouring points.

OCP 1's elevon rate ``|δe,k − δe,k−1| / Δt ≤ rate_max`` couples two
controls; it is imposed by carrying the previous control as a seventh
state (``x̃ = (x, δe_prev)``, ``x̃⁺ = (f(x, δe), δe)``, started at the trimmed
elevon), which makes it an ordinary stage constraint. The optional rate
penalty adds ``w_r ½ ((δe − δe_prev)/Δt)² Δt`` to every stage cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hvtfc.dynamics import IX
from hvtfc.dynamics.rk4 import step_and_points
from hvtfc.ocp.problem import LastBatchMemo
from hvtfc.thesis.zones import zones_from_config

#: the variants every problem is solved in: the thesis's own problem, and the flyable one
VARIANTS = ("thesis", "flyable")
SCALE_RATE = 1.0  # elevon-rate constraint [rad/s] -> O(1)
INACTIVE = -1.0  # value of a switched-off constraint (DPIP convention, as in hvtfc.thesis.problems)


def variant_settings(cfg, number: int, variant: str):
    """The ``[ocpN.flyable]`` section for the flyable variant, None for the thesis variant.

    Args:
        cfg: the loaded config.
        number: the problem, 1, 2 or 3.
        variant: ``"thesis"`` or ``"flyable"``.
    """
    if variant not in VARIANTS:
        from hvtfc.errors import InputError

        raise InputError(f"variant {variant!r} is unknown; allowed: {', '.join(VARIANTS)}")
    if variant == "thesis":
        return None
    return {1: cfg.ocp1, 2: cfg.ocp2, 3: cfg.ocp3}[number].flyable


class _Memo2:
    """:class:`~hvtfc.ocp.problem.LastBatchMemo` remembering the last two batches: the nodes' own
    batch survives the differenced Hessian's stacked batch between the dynamics and the constraints."""

    def __init__(self, fn):
        self._memos = (LastBatchMemo(fn), LastBatchMemo(fn))
        self._next = 0

    def __call__(self, X, U):
        for m in self._memos:
            last = m._last
            if last is not None and np.array_equal(last[0], X) and np.array_equal(last[1], U):
                return m(X, U)
        m = self._memos[self._next]
        self._next = 1 - self._next
        return m(X, U)


class Sampler:
    """The between-node points of every interval of one problem: ``(R, S, n)`` and their Jacobians.

    Attributes:
        fractions: each point's time within its interval as a fraction of ``dt`` ``(S,)``.

    Args:
        dyn: the problem's :class:`~hvtfc.dynamics.Dynamics`.
        dt: the node spacing [s].
        between: ``"stages"``, ``"samples"`` or ``"nodes"`` (see the module docstring).
        samples: S for ``"samples"``: points at ``j dt/S``, ``j = 1 .. S-1``.
    """

    def __init__(self, dyn, dt: float, between: str, samples: int):
        self.dyn, self.dt, self.between = dyn, float(dt), between
        if between == "stages":
            self.fractions = np.array([0.5, 0.5, 1.0])
        elif between == "samples":
            self.fractions = np.arange(1, samples) / samples
        else:
            self.fractions = np.zeros(0)
        theta = None if between == "stages" else self.fractions
        # the interval's step and its points from the same stages, each batch computed once
        self._plain = _Memo2(lambda X, U: step_and_points(dyn.field, X, U, self.dt, theta))
        self._jac = _Memo2(lambda X, U: step_and_points(dyn.field, X, U, self.dt, theta, jacobian=True))

    @property
    def size(self) -> int:
        return int(self.fractions.size)

    def states(self, X, U):
        """The points ``Z (R, S, n)`` of the intervals starting at ``X (R, n)`` with controls ``U``."""
        return self._plain(X, U)[1]

    def jacobians(self, X, U):
        """``(Z, Zx (R, S, n, n), Zu (R, S, n, m))``.

        Args:
            X: the intervals' start states ``(R, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            U: their held controls ``(R, m)`` [rad or rad/s].
        """
        return self._jac(X, U)[3:]

    def step(self, X, U):
        """The RK4 step ``x⁺`` (the discrete dynamics; the same numbers as :meth:`Dynamics.rk4_step`).

        Args:
            X: the intervals' start states ``(R, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            U: their held controls ``(R, m)`` [rad or rad/s].
        """
        return self._plain(X, U)[0]

    def step_jacobians(self, X, U):
        """``(Fx, Fu)`` of the step.

        Args:
            X: the intervals' start states ``(R, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
            U: their held controls ``(R, m)`` [rad or rad/s].
        """
        return self._jac(X, U)[1:3]


def between_constraint(c, c_jac, sampler: Sampler):
    """A path constraint at the between-node points of each interval, as a stage pair.

    ``c(Z (R, n), k (R,), s) -> (R, p)`` is the constraint at point ``s`` of
    interval ``k`` and ``c_jac`` its state Jacobian ``(R, p, n)``. The stage
    rows may carry more states than the dynamics (OCP 1's previous elevon);
    the points depend on the first ``n`` only.

    Args:
        c: the constraint at the points.
        c_jac: its state Jacobian.
        sampler: the problem's :class:`Sampler`.
    """
    n = sampler.dyn.n

    def g(X, U, k):
        Z = sampler.states(X[:, :n], U)
        return np.concatenate([c(Z[:, s], k, s) for s in range(sampler.size)], axis=1)

    def g_jac(X, U, k):
        Z, Zx, Zu = sampler.jacobians(X[:, :n], U)
        gx, gu = [], []
        for s in range(sampler.size):
            cx = np.asarray(c_jac(Z[:, s], k, s), dtype=float)
            gx.append(np.matmul(cx, Zx[:, s]))
            gu.append(np.matmul(cx, Zu[:, s]))
        gx = np.concatenate(gx, axis=1)
        if X.shape[1] > n:
            gx = np.concatenate([gx, np.zeros(gx.shape[:2] + (X.shape[1] - n,))], axis=2)
        return gx, np.concatenate(gu, axis=1)

    return g, g_jac


def at_points(c, c_jac, sampler: Sampler, x0):
    """A node constraint ``c(X, j)`` (and ``c_jac``) also at the between-node points, as a stage pair.

    A row the fixed start ``x0`` violates (OCP 3's start is above T_limit) is
    left out of the first interval: the flight cannot meet it before the
    first node, where the thesis's constraints begin.

    Args:
        c: the node constraint ``c(X (R, n), j (R,)) -> (R, p)``.
        c_jac: its state Jacobian ``(R, p, n)``.
        sampler: the problem's :class:`Sampler`.
        x0: the fixed start state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
    """
    x0 = np.asarray(x0, dtype=float)[:sampler.dyn.n]
    late = np.asarray(c(x0[None, :], np.array([0])), dtype=float)[0] > 0.0  # (p,)

    def cb(Z, k, s):
        out = np.asarray(c(Z, k + 1), dtype=float)
        return np.where((np.asarray(k) == 0)[:, None] & late, INACTIVE, out)

    def cb_jac(Z, k, s):
        out = np.asarray(c_jac(Z, k + 1), dtype=float)
        return np.where(((np.asarray(k) == 0)[:, None] & late)[:, :, None], 0.0, out)

    return between_constraint(cb, cb_jac, sampler)


def time_ordered(X, Z) -> np.ndarray:
    """Node states ``(N, n)`` and between-node points ``(N−1, S, n)`` as one sequence in time order.

    Args:
        X: the node states ``(N, n)``.
        Z: the between-node points ``(N−1, S, n)``.
    """
    K, S = Z.shape[0], Z.shape[1]
    seq = np.concatenate([X[:-1, None, :], Z], axis=1).reshape(K * (S + 1), -1)
    return np.vstack([seq, X[-1:]])


def widened_masks(zones, x_points, S: int) -> tuple[np.ndarray, np.ndarray]:
    """Masks of ``zones`` (:class:`~hvtfc.thesis.zones.Zone`) over the time-ordered points' x [ft]:
    node masks ``(Z, N)`` and between-node masks ``(Z, N−1, S)``.

    A point is in a zone's set when the segment to its predecessor or to its
    successor overlaps the zone's band (so the points on both sides of a band
    edge are constrained).

    Args:
        zones: the no-fly zones.
        x_points: the time-ordered points' downrange x ``(N + (N−1) S,)`` [ft] (:func:`time_ordered`).
        S: the number of between-node points per interval.
    """
    x = np.asarray(x_points, dtype=float)
    lo_seg, hi_seg = np.minimum(x[:-1], x[1:]), np.maximum(x[:-1], x[1:])
    masks = []
    for zone in zones:
        seg = (hi_seg >= zone.x_lo) & (lo_seg <= zone.x_hi)
        m = zone.inside_x(x)
        m[:-1] |= seg
        m[1:] |= seg
        masks.append(m)
    m = np.stack(masks)
    K = (x.size - 1) // (S + 1)
    body = m[:, :-1].reshape(m.shape[0], K, S + 1)
    nodes = np.concatenate([body[:, :, 0], m[:, -1:]], axis=1)
    return nodes, body[:, :, 1:]


def flyable_masks(cfg, sampler: Sampler, X, U) -> tuple[np.ndarray, np.ndarray]:
    """The widened zone masks (:func:`widened_masks`) of the trajectory ``X``, ``U`` and its between-node points.

    Args:
        cfg: the loaded config (its zones).
        sampler: the problem's :class:`Sampler`.
        X: the node states ``(N, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        U: the held controls ``(N−1, m)`` [rad or rad/s].
    """
    Z = sampler.states(X[:-1, :sampler.dyn.n], U) if sampler.size else np.zeros((X.shape[0] - 1, 0, X.shape[1]))
    return widened_masks(zones_from_config(cfg), time_ordered(X, Z)[:, IX], sampler.size)


@dataclass(frozen=True)
class RateSetup:
    """OCP 1's dynamics with the previous elevon as a seventh state, and the rate constraint and penalty."""

    x0: np.ndarray
    f: object
    f_jac: object
    f_point: object
    g: object
    g_jac: object


def rate_augmented(f, f_jac, f_point, x0, trimmed_elevon0: float, dt: float, rate_max: float) -> RateSetup:
    """The augmented step ``x̃⁺ = (f(x, u), u)`` and the rate bound ``±(u − x̃_n)/dt ≤ rate_max``.

    ``rate_max`` 0 leaves the bound out (the rows are INACTIVE, −1).

    Args:
        f: the discrete dynamics ``f(X, U, k)``.
        f_jac: its Jacobians ``(fx, fu)``.
        f_point: the one-state dynamics ``f(x, u, k)``.
        x0: the start state ``(n,)`` [ft, ft, rad, rad, ft/s, rad/s].
        trimmed_elevon0: the previous elevon at the start (the trimmed elevon) [rad].
        dt: the node spacing [s].
        rate_max: the elevon-rate bound [rad/s] (0: none).
    """
    def fa(X, U, k):
        return np.concatenate([f(X[:, :-1], U, k), U], axis=1)

    def fa_jac(X, U, k):
        fx, fu = f_jac(X[:, :-1], U, k)
        r, n = fx.shape[:2]
        Fx = np.zeros((r, n + 1, n + 1))
        Fx[:, :n, :n] = fx
        Fu = np.concatenate([fu, np.ones((r, 1, 1))], axis=1)
        return Fx, Fu

    def fa_point(x, u, k):
        return np.concatenate([f_point(x[:-1], u, k), np.asarray(u, float).reshape(1)])

    def g(X, U, k):
        rate = (U[:, 0] - X[:, -1]) / dt
        if rate_max <= 0.0:
            return np.full((X.shape[0], 2), -1.0)
        return np.stack([rate - rate_max, -rate - rate_max], axis=1) / SCALE_RATE

    def g_jac(X, U, k):
        gx = np.zeros((X.shape[0], 2, X.shape[1]))
        gu = np.zeros((X.shape[0], 2, 1))
        if rate_max > 0.0:
            gx[:, 0, -1], gx[:, 1, -1] = -1.0 / (dt * SCALE_RATE), 1.0 / (dt * SCALE_RATE)
            gu[:, 0, 0], gu[:, 1, 0] = 1.0 / (dt * SCALE_RATE), -1.0 / (dt * SCALE_RATE)
        return gx, gu

    return RateSetup(np.append(x0, trimmed_elevon0), fa, fa_jac, fa_point, g, g_jac)


def with_rate_penalty(cost: dict, weight: float, dt: float) -> dict:
    """The cost terms plus ``w ½ ((u − x̃_n)/dt)² dt`` per stage (unchanged for ``weight`` 0).

    Args:
        cost: the problem's ``stage_cost``, ``stage_cost_grad`` and ``stage_cost_hess``.
        weight: the rate penalty's weight w [s/rad²] (the cost is unitless).
        dt: the node spacing [s].
    """
    if weight == 0.0:
        return cost
    w = weight / dt
    l0, g0, h0 = cost["stage_cost"], cost["stage_cost_grad"], cost["stage_cost_hess"]

    def l(X, U, k):
        return l0(X, U, k) + 0.5 * w * (U[:, 0] - X[:, -1]) ** 2

    def l_grad(X, U, k):
        lx, lu = g0(X, U, k)
        d = w * (U[:, 0] - X[:, -1])
        lx, lu = lx.copy(), lu.copy()
        lx[:, -1] -= d
        lu[:, 0] += d
        return lx, lu

    def l_hess(X, U, k):
        lxx, lxu, luu = (a.copy() for a in h0(X, U, k))
        lxx[:, -1, -1] += w
        lxu[:, -1, 0] -= w
        luu[:, 0, 0] += w
        return lxx, lxu, luu

    return {**cost, "stage_cost": l, "stage_cost_grad": l_grad, "stage_cost_hess": l_hess}


def elevon_rate_max(U, dt: float, start: float | None = None) -> float:
    """The largest ``|δe,k − δe,k−1| / Δt`` [rad/s] of held elevon controls (from ``start`` when given).

    Args:
        U: the held elevon controls ``(N−1,)`` or ``(N−1, 1)`` [rad].
        dt: the node spacing Δt [s].
        start: the elevon before the first control [rad] (None: none).
    """
    u = np.asarray(U, dtype=float).reshape(-1)
    if start is not None:
        u = np.concatenate([[start], u])
    return float(np.max(np.abs(np.diff(u))) / dt) if u.size > 1 else 0.0
