"""Adaptive Runge–Kutta integration with scipy's steppers, reported on a node grid.

scipy's ``OdeSolver`` classes behind ``solve_ivp`` (``RK45``, ``DOP853``,
``RK23``) are stepped here one accepted step at a time, so that a
:class:`~hvtfc.errors.DomainError` raised by the aero model ends the run at
the last accepted step instead of discarding it; α limits are terminal
events located on the dense output, as ``solve_ivp`` would.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from collections.abc import Callable

import numpy as np

from hvtfc.dynamics import IALPHA, Dynamics
from hvtfc.errors import DomainError, InputError
from hvtfc.kernels import KernelFallback
from hvtfc.kernels.dynamics import rates_at
from hvtfc.simulate._common import Progress, aero_name, no_progress, safe_eval, start_states
from hvtfc.simulate.controls import Control
from hvtfc.simulate.trajectory import Trajectory

#: every integrator :func:`hvtfc.simulate.simulate` knows: fixed-step RK4 and the adaptive ones
INTEGRATORS = ("rk4", "RK45", "DOP853", "RK23")
ADAPTIVE = ("RK45", "DOP853", "RK23")

Piece = tuple[float, float, Callable]
"""An accepted step: (t_old, t_new, dense output)."""


class _Stop(Exception):
    def __init__(self, reason: str, t: float):
        super().__init__(reason)
        self.reason, self.t = reason, t


def _alpha_event(solver, dense, lim) -> tuple[float, str] | None:
    """Where α reached its limit within the last accepted step (t, message), or None."""
    a_new = solver.y[IALPHA]
    lo, hi = lim.alpha
    if not (a_new > hi or a_new < lo):
        return None
    from scipy.optimize import brentq

    edge = hi if a_new > hi else lo
    te = brentq(lambda s: dense(s)[IALPHA] - edge, solver.t_old, solver.t, xtol=1e-12)
    return te, f"stopped at t = {te:.6g} s: alpha reached its limit {edge:g} rad (domain [{lo:g}, {hi:g}] rad)"


def _march(solver, lim, pieces: list[Piece], progress: Progress, t0: float, tf: float) -> str:
    """Step ``solver`` to its end, appending the accepted steps; the stop reason or ``""``."""
    while solver.status == "running":
        try:
            msg = solver.step()
        except _Stop as exc:
            return (
                f"stopped at t = {exc.t:.6g} s: {exc.reason}; kept the solution to the "
                f"last accepted step, t = {solver.t:.6g} s"
            )
        except DomainError as exc:
            return f"stopped near t = {solver.t:.6g} s: {exc}"
        if solver.status == "failed":
            return f"stopped at t = {solver.t:.6g} s: the integrator failed ({msg})"
        dense = solver.dense_output()
        event = _alpha_event(solver, dense, lim) if lim is not None else None
        if event is not None:
            pieces.append((solver.t_old, event[0], dense))
            return event[1]
        pieces.append((solver.t_old, solver.t, dense))
        progress(None, (solver.t - t0) / (tf - t0))
    return ""


def _rates_inside(dyn: Dynamics, rates, x: np.ndarray, u: np.ndarray) -> np.ndarray | None:
    """ẋ ``(n,)`` at one state inside the limits by the single-point kernel ``rates``
    (:meth:`~hvtfc.dynamics.Dynamics.point_rates`); None where the state is outside, the kernel
    falls back (:func:`~hvtfc.kernels.dynamics.rates_at`) or its rates are not finite (the caller
    asks the array path, whose reason or error stands).

    The scipy steppers call the right-hand side one state at a time: the kernel takes microseconds
    where the array path's batch of one (a trim by Newton on numpy arrays, for the panel model) takes
    milliseconds, with the same numbers to rounding (the kernel tests hold them to the array path).
    """
    if not dyn.inside_one(x, u):
        return None
    try:
        xdot, _ = rates_at(lambda _stage, xs: rates(xs, float(u[0])), x.tolist())
    except KernelFallback:
        return None
    out = np.asarray(xdot, dtype=float)
    return out if np.all(np.isfinite(out)) else None


def _integrate(rhs_dyn, lim, control, y, cuts, rtol, atol, max_step, integrator, progress):
    """Each control interval between ``cuts`` in turn: (accepted pieces, stop reason or ``""``).

    ``rhs_dyn`` is the dynamics without α limits, ``lim`` the limits whose α range is the event.
    """
    import scipy.integrate as si

    t0, tf = float(cuts[0]), float(cuts[-1])
    pieces: list[Piece] = []
    rates = rhs_dyn.point_rates() if rhs_dyn.has_kernel else None
    for a, bnd in itertools.pairwise(cuts):
        th = 0.5 * (a + bnd)

        def fun(tt, yy, th=th):
            u = np.asarray(control(tt, yy[None, :], t_hold=th), dtype=float)
            if rates is not None and (xdot := _rates_inside(rhs_dyn, rates, yy, u[0])) is not None:
                return xdot
            ok, ev, why = safe_eval(rhs_dyn, yy[None, :], u)  # outside, or the kernel fell back: the array path decides
            if not ok[0]:
                raise _Stop(why.get(0, "left the domain"), tt)
            return ev.xdot[0]

        solver = getattr(si, integrator)(fun, a, y, bnd, rtol=rtol, atol=atol, max_step=max_step)
        reason = _march(solver, lim, pieces, progress, t0, tf)
        if reason:
            return pieces, reason
        y = solver.y
    return pieces, ""


def _on_nodes(t, pieces: list[Piece], x0, reason: str, n: int):
    """The kept node times (plus the stop time) and the states there from the dense outputs."""
    t0 = float(t[0])
    t_end = pieces[-1][1] if pieces else t0
    keep = t[t <= t_end + 1e-9 * max(1.0, abs(t_end))]
    if reason and (keep.size == 0 or t_end - keep[-1] > 1e-9):
        keep = np.append(keep, t_end)
    states = np.empty((keep.size, n))
    ends = np.array([p[1] for p in pieces]) if pieces else np.empty(0)
    for i, ti in enumerate(keep):
        if not pieces or ti <= t0:
            states[i] = x0
            continue
        j = min(int(np.searchsorted(ends, ti, side="left")), len(pieces) - 1)
        states[i] = pieces[j][2](ti)
    return keep, states


def integrate_adaptive(
    dyn: Dynamics,
    x0,
    control: Control,
    t: np.ndarray,
    rtol: float,
    atol: float,
    max_step: float,
    integrator: str = "RK45",
    progress: Progress | None = None,
    label: str = "",
) -> Trajectory:
    """Adaptive Runge–Kutta (scipy ``RK45``, ``DOP853`` or ``RK23``) reported on the nodes ``t``.

    The α limits are terminal events: the run ends where α reaches its limit
    (located on the dense output); a DomainError from the aero model (or a
    state outside the other limits) ends it at the last accepted step.
    A held control history restarts the stepper at each of its nodes.

    Args:
        dyn: the dynamics (its aero model and limits).
        x0: start state ``(n,)`` (one trajectory).
        control: the control law (a :class:`~hvtfc.simulate.Control`).
        t: output node times ``(N,)`` [s].
        rtol, atol: scipy's relative and absolute tolerances (state units).
        max_step: largest step [s].
        integrator: ``RK45``, ``DOP853`` or ``RK23``.
        progress: optional ``progress(description, fraction)`` callback.
        label: a short description stored in the result.
    """
    if integrator not in ADAPTIVE:
        raise InputError(f"integrator {integrator!r} is unknown; allowed: {', '.join(INTEGRATORS)}")
    progress = progress or no_progress
    t = np.asarray(t, dtype=float)
    x, single = start_states(dyn, x0)
    if not single:
        raise InputError("the adaptive integrator runs one trajectory; use rk4 for a batch")
    wall0 = time.perf_counter()
    lim = dyn.limits
    # α is handled by events here, so the right-hand side may step slightly past it
    rhs_dyn = dyn
    if lim is not None:
        rhs_dyn = dataclasses.replace(dyn, limits=dataclasses.replace(lim, alpha=(-np.inf, np.inf)))
    t0, tf = float(t[0]), float(t[-1])
    cuts = np.concatenate([[t0], control.breakpoints(t0, tf), [tf]])
    pieces, reason = _integrate(rhs_dyn, lim, control, x[0], cuts, rtol, atol, max_step, integrator, progress)
    keep, states = _on_nodes(t, pieces, x[0], reason, dyn.n)
    ctrl = np.vstack([
        np.asarray(control(ti, states[i : i + 1], t_hold=_hold_time(cuts, ti)), dtype=float)
        for i, ti in enumerate(keep)
    ])
    ok, ev, _ = safe_eval(rhs_dyn, states, ctrl)
    out = {k: np.full(keep.size, np.nan) for k in ("elevon", "t_max", "mach")}
    if ev is not None:
        o = dyn.outputs_from(states[ok], ctrl[ok], ev.aero)
        for k, arr in out.items():
            arr[ok] = o[k]
    progress(None, 1.0)
    return Trajectory(
        t=keep, states=states, controls=ctrl, elevon=out["elevon"], t_max=out["t_max"],
        mach=out["mach"], model=dyn.name, method=aero_name(dyn),
        integrator=integrator, status="stopped" if reason else "completed",
        message=reason or f"completed to t = {tf:.6g} s",
        wall_time=time.perf_counter() - wall0, state_names=dyn.state_names,
        state_units=dyn.state_units, control_names=dyn.control_names,
        control_units=dyn.control_units, label=label,
    )


def _hold_time(cuts: np.ndarray, ti: float) -> float:
    """The midpoint of the control interval holding time ``ti`` (the last one for the end)."""
    j = int(np.clip(np.searchsorted(cuts, ti, side="right") - 1, 0, cuts.size - 2))
    return 0.5 * (cuts[j] + cuts[j + 1])


__all__ = ["ADAPTIVE", "INTEGRATORS", "integrate_adaptive"]
