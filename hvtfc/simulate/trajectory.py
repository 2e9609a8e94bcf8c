"""Simulation results: :class:`Trajectory` (one run) and :class:`TrajectoryBatch` (many on one grid)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from hvtfc.errors import InputError


@dataclass(frozen=True)
class Trajectory:
    """One simulated trajectory.

    Attributes:
        t: node times ``(N,)`` [s].
        states: ``(N, n)`` states in the model's units (see ``state_names``,
            ``state_units``: x [ft], z [ft], θ [rad], α [rad], v [ft/s], Q [rad/s]).
        controls: ``(N, m)`` control at the nodes (δe [rad] or Q [rad/s]; a
            held history's interval value, the last node repeating the last one).
        elevon: ``(N,)`` elevon deflection [rad] (the command, or δe_trim).
        t_max: ``(N,)`` hotter forward panel temperature [R].
        mach: ``(N,)`` freestream Mach number [-].
        model: ``full-state`` or ``zero-moment``.
        method: the aero model's name (``direct``, ``tfc``, ...).
        integrator: ``rk4`` or the scipy stepper's name.
        status: ``completed`` or ``stopped`` (left the domain).
        message: what happened (where and why it stopped).
        wall_time: computation time [s].
        label: a short description (vehicle, control).
    """

    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    elevon: np.ndarray
    t_max: np.ndarray
    mach: np.ndarray
    model: str
    method: str
    integrator: str
    status: str
    message: str
    wall_time: float
    state_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    control_units: tuple[str, ...] = ()
    label: str = ""

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @property
    def t_final(self) -> float:
        """Last time reached [s]."""
        return float(self.t[-1]) if self.t.size else 0.0

    def state(self, name: str) -> np.ndarray:
        """One state's history by ``name`` (``x``, ``z``, ``theta``, ``alpha``, ``v``, ``q``)."""
        try:
            return self.states[:, self.state_names.index(name)]
        except ValueError:
            raise InputError(
                f"state {name!r} is unknown; states: {', '.join(self.state_names)}"
            ) from None


@dataclass(frozen=True)
class TrajectoryBatch:
    """Many trajectories of one model on one time grid (NaN after a run stops).

    Attributes:
        t: ``(N,)`` [s]; states ``(B, N, n)``; controls ``(B, N, m)``;
        elevon, t_max, mach: ``(B, N)``; last: ``(B,)`` index of each run's
        last node; status ``(B,)`` and messages per run; the rest as in
        :class:`Trajectory`.
    """

    t: np.ndarray
    states: np.ndarray
    controls: np.ndarray
    elevon: np.ndarray
    t_max: np.ndarray
    mach: np.ndarray
    last: np.ndarray
    status: np.ndarray
    messages: list[str]
    model: str
    method: str
    integrator: str
    wall_time: float
    state_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = ()
    control_names: tuple[str, ...] = ()
    control_units: tuple[str, ...] = ()
    label: str = ""

    def __len__(self) -> int:
        return self.states.shape[0]

    @property
    def completed(self) -> np.ndarray:
        return self.status == "completed"

    def trajectory(self, i: int) -> Trajectory:
        """Run ``i`` as a :class:`Trajectory` (cut at its last node)."""
        n = int(self.last[i]) + 1
        return Trajectory(
            t=self.t[:n].copy(), states=self.states[i, :n].copy(),
            controls=self.controls[i, :n].copy(), elevon=self.elevon[i, :n].copy(),
            t_max=self.t_max[i, :n].copy(), mach=self.mach[i, :n].copy(),
            model=self.model, method=self.method, integrator=self.integrator,
            status=str(self.status[i]), message=self.messages[i], wall_time=self.wall_time,
            state_names=self.state_names, state_units=self.state_units,
            control_names=self.control_names, control_units=self.control_units,
            label=self.label,
        )


def stack_batches(parts: list[TrajectoryBatch], wall_time: float | None = None) -> TrajectoryBatch:
    """Batches of one model on one time grid as one, rows in the order of ``parts``.

    Args:
        parts: the batches (the chunks of one batch run), at least one.
        wall_time: the whole run's wall time [s] (default: the parts' sum).
    """
    if not parts:
        raise InputError("stack_batches needs at least one batch")
    first = parts[0]
    for p in parts[1:]:
        if p.t.shape != first.t.shape or not np.array_equal(p.t, first.t):
            raise InputError("stack_batches: the batches have different time grids; expected one grid")
    cat = {name: np.concatenate([getattr(p, name) for p in parts])
           for name in ("states", "controls", "elevon", "t_max", "mach", "last", "status")}
    return dataclasses.replace(
        first, **cat, messages=[m for p in parts for m in p.messages],
        wall_time=float(sum(p.wall_time for p in parts) if wall_time is None else wall_time),
    )


__all__ = ["Trajectory", "TrajectoryBatch", "stack_batches"]
