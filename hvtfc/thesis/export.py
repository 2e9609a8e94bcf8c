"""One OCP solution as a flat table: named columns with units, and its constraints as limit columns.

The table has one row per node: ``problem`` (1, 2 or 3: the preset), ``t`` [s], the states
(``x``, ``z`` [ft], ``theta``, ``alpha`` [rad], ``v`` [ft/s] and, for the
full-state model, ``q`` [rad/s]), the control (``elevon`` [rad] for OCP 1, ``q_control``
[rad/s] otherwise; empty at the last node, which has none), the recovered
``trimmed_elevon`` [rad] (zero-moment), ``t_max`` [R] and ``mach``.

Each constraint the problem imposes appears as a column ``<column>_min`` or
``<column>_max`` with the limit at that node (empty where it is inactive,
e.g. outside a no-fly zone's band), so a table says what it had to satisfy
and :mod:`hvtfc.report.plot` can shade the forbidden side. Targets on the
last state are ``<column>_target`` (empty except at the last node).
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.dynamics import FULL_STATE_NAMES, FULL_STATE_UNITS, IX
from hvtfc.thesis.zones import zones_from_config

__all__ = ["UNITS", "limit_columns", "solution_table"]

#: Unit of every column a solution table can have (limit columns take their quantity's unit).
UNITS = {"problem": "1", "t": "s", **dict(zip(FULL_STATE_NAMES, FULL_STATE_UNITS)),
         "elevon": "rad", "q_control": "rad/s", "trimmed_elevon": "rad", "t_max": "R", "mach": "1"}


def _unit(column: str) -> str:
    if column in UNITS:
        return UNITS[column]
    for suffix in ("_min", "_max", "_target"):
        if column.endswith(suffix):
            return UNITS.get(column[: -len(suffix)], "")
    return UNITS.get(column, "")


def limit_columns(cfg, number: int, X: np.ndarray, bounds=None, targets=None) -> dict[str, np.ndarray]:
    """The problem's constraints at the nodes of states ``X (N, n)``: ``{column_min|max|target: (N,)}``.

    Node 0 is fixed, so path limits start at node 1 (NaN at node 0), as the
    problems impose them. ``bounds`` ({column: (lo, hi)}) and ``targets``
    ({column: value}) are a user problem's additions (see :mod:`hvtfc.thesis.spec`).

    Args:
        cfg: the loaded config.
        number: the problem, 1, 2 or 3.
        X: the node states ``(N, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        bounds: ``{column: (lo, hi)}`` in the column's unit (None: none).
        targets: ``{column: value}`` in the column's unit (None: none).
    """
    n_nodes = X.shape[0]
    nan = np.full(n_nodes, np.nan)
    out: dict[str, np.ndarray] = {}

    def put(col: str, value) -> None:
        arr = np.where(np.isfinite(np.broadcast_to(value, (n_nodes,))), value, np.nan).astype(float)
        arr[0] = np.nan
        prev = out.get(col)
        if prev is None:
            out[col] = arr
        else:  # the tighter of two limits on one column
            pick = np.fmin if col.endswith("_max") else np.fmax
            out[col] = pick(prev, arr)

    if number == 1:
        put("alpha_min", cfg.domains.alpha[0])
        put("alpha_max", cfg.domains.alpha[1])
        lo, hi = cfg.domains.elevon
        out["elevon_min"], out["elevon_max"] = np.full(n_nodes, float(lo)), np.full(n_nodes, float(hi))
    else:
        put("alpha_min", cfg.domains.trimmed_alpha[0])
        put("alpha_max", cfg.domains.trimmed_alpha[1])
        put("mach_min", cfg.domains.mach[0])
        put("mach_max", cfg.domains.mach[1])
    if number == 2:
        floor, ceiling = zones_from_config(cfg)
        put("z_min", np.where(floor.inside_x(X[:, IX]), floor.z, nan))
        put("z_max", np.where(ceiling.inside_x(X[:, IX]), ceiling.z, nan))
    if number == 3:
        put("t_max_max", cfg.ocp3.t_limit)
    for col, (lo, hi) in (bounds or {}).items():
        if lo is not None and math.isfinite(lo):
            put(f"{col}_min", lo)
        if hi is not None and math.isfinite(hi):
            put(f"{col}_max", hi)
    for col, value in (targets or {}).items():
        t = np.full(n_nodes, np.nan)
        t[-1] = value
        out[f"{col}_target"] = t
    return out


def solution_table(number: int, times, X, U, elevon, t_max, mach=None,
                   limits: dict[str, np.ndarray] | None = None) -> tuple[list[dict], dict[str, str]]:
    """Rows (one per node) and units of one solution; see the module docstring for the columns.

    Args:
        number: the problem, 1, 2 or 3.
        times: the node times ``(N,)`` [s].
        X: the node states ``(N, n)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        U: the held controls ``(N−1,)`` (elevon [rad] for OCP 1, pitch rate [rad/s] otherwise).
        elevon: the trim elevon at the nodes ``(N,)`` [rad] (OCP 2 and 3; unused for OCP 1).
        t_max: the hottest wall temperature at the nodes ``(N,)`` [R].
        mach: the Mach number at the nodes ``(N,)`` [-] (None: no column).
        limits: :func:`limit_columns` (None: none).
    """
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float).reshape(-1)
    n_nodes, n = X.shape
    names = FULL_STATE_NAMES[:n]
    control = "elevon" if number == 1 else "q_control"
    cols: dict[str, np.ndarray] = {"t": np.asarray(times, dtype=float)}
    cols.update({name: X[:, j] for j, name in enumerate(names)})
    cols[control] = np.append(U, np.nan)
    if number != 1:
        cols["trimmed_elevon"] = np.asarray(elevon, dtype=float).reshape(-1)
    cols["t_max"] = np.asarray(t_max, dtype=float).reshape(-1)
    if mach is not None:
        cols["mach"] = np.asarray(mach, dtype=float).reshape(-1)
    cols.update(limits or {})
    rows = []
    for i in range(n_nodes):
        row: dict = {"problem": number}
        row.update({k: (None if not math.isfinite(float(v[i])) else float(v[i])) for k, v in cols.items()})
        rows.append(row)
    units = {k: _unit(k) for k in rows[0]} if rows else {}
    return rows, units
