"""Input validation shared by the physics and the surrogates.

Each check raises a one-line error naming the argument, the first offending
value, its index in the array and what is allowed.
"""

from __future__ import annotations

import numpy as np

from hvtfc.errors import DomainError, InputError


def _where(mask: np.ndarray) -> str:
    idx = np.argwhere(mask)[0]
    return "" if mask.ndim == 0 else f" at index {tuple(int(i) for i in idx) if len(idx) > 1 else int(idx[0])}"


def as_finite_array(value, name: str) -> np.ndarray:
    """Convert to a float array and reject NaN or infinite entries."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numeric, got {value!r}") from exc
    bad = ~np.isfinite(arr)
    if bad.any():
        raise InputError(f"{name} must be finite, got {arr[bad].flat[0]}{_where(bad)}")
    return arr


def check_range(arr: np.ndarray, name: str, lo: float, hi: float, unit: str = "") -> None:
    """Raise DomainError when any entry lies outside [lo, hi]."""
    bad = (arr < lo) | (arr > hi)
    if np.any(bad):
        u = f" {unit}" if unit else ""
        raise DomainError(
            f"{name} = {np.asarray(arr)[bad].flat[0]:g}{u}{_where(np.asarray(bad))} is outside "
            f"the allowed range [{lo:g}, {hi:g}]{u}"
        )


def broadcast(name_values: dict[str, np.ndarray]) -> list[np.ndarray]:
    """Broadcast arrays together, naming the shapes when they do not fit."""
    try:
        return list(np.broadcast_arrays(*name_values.values()))
    except ValueError as exc:
        shapes = ", ".join(f"{k} {np.shape(v)}" for k, v in name_values.items())
        raise InputError(f"array shapes do not broadcast together: {shapes}") from exc
