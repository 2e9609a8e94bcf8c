"""Trajectory simulation (docs/model.md §9): controls, integrators, results and one driver.

- :mod:`~hvtfc.simulate.controls`: control laws ``control(t, x, t_hold=None) -> (B, m)``
  (:class:`TimeControl`, :class:`NodeControl`, :class:`AlphaFeedback`) and
  :func:`parse_expression`, a safe expression of t.
- :mod:`~hvtfc.simulate.fixed_step`: :func:`integrate_rk4`, classical fixed-step
  RK4 on a node grid, vectorised across a batch of trajectories.
- :mod:`~hvtfc.simulate.adaptive`: :func:`integrate_adaptive`, scipy's adaptive
  Runge–Kutta steppers with α-limit events.
- :mod:`~hvtfc.simulate.trajectory`: the results, :class:`Trajectory` (one run)
  and :class:`TrajectoryBatch` (many runs on one time grid).

Both integrators stop where a model's domain ends and keep what they
computed. :func:`simulate` picks one by name. The thesis's scenarios
(verification, method error, dispersion) are :mod:`hvtfc.thesis.scenarios`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hvtfc.dynamics import Dynamics
from hvtfc.simulate._common import Progress, time_grid
from hvtfc.simulate.adaptive import INTEGRATORS, integrate_adaptive
from hvtfc.simulate.controls import (
    AlphaFeedback,
    Control,
    NodeControl,
    TimeControl,
    as_control,
    constant_control,
    control_from_columns,
    cosine_control,
    parse_expression,
)
from hvtfc.simulate.fixed_step import integrate_rk4
from hvtfc.simulate.trajectory import Trajectory, TrajectoryBatch, stack_batches


def simulate(
    dyn: Dynamics,
    x0,
    control: Control | Callable[[float], float] | float,
    tf: float,
    dt: float,
    integrator: str = "rk4",
    rtol: float = 1e-9,
    atol: float = 1e-9,
    max_step: float = np.inf,
    progress: Progress | None = None,
    label: str = "",
) -> Trajectory | TrajectoryBatch:
    """Fly ``dyn`` from ``x0`` under ``control`` for ``tf`` [s].

    Args:
        dyn: dynamics (see :func:`hvtfc.dynamics.dynamics_from_config`).
        x0: start ``(n,)`` or a batch ``(B, n)`` (RK4 only).
        control: a :class:`Control`, a function of t [s], or a constant.
        tf: final time [s].
        dt: RK4 step, or the adaptive integrator's output spacing [s].
        integrator: ``rk4`` (fixed step) or ``RK45``, ``DOP853``, ``RK23`` (adaptive).
        rtol, atol, max_step: the adaptive integrator's tolerances and largest step [s].
        progress: optional ``progress(description, fraction)`` callback.
        label: a short description stored in the result (vehicle, control).
    """
    control = as_control(control)
    grid = time_grid(tf, dt)
    if integrator == "rk4":
        return integrate_rk4(dyn, x0, control, grid, progress, label)
    return integrate_adaptive(dyn, x0, control, grid, rtol, atol, max_step, integrator, progress, label)


__all__ = [
    "INTEGRATORS",
    "AlphaFeedback",
    "Control",
    "NodeControl",
    "Progress",
    "TimeControl",
    "Trajectory",
    "TrajectoryBatch",
    "as_control",
    "constant_control",
    "control_from_columns",
    "cosine_control",
    "integrate_adaptive",
    "integrate_rk4",
    "parse_expression",
    "simulate",
    "stack_batches",
    "time_grid",
]
