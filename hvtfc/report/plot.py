"""One trajectory or OCP solution table drawn as a figure (``hvtfc plot``).

The table is what ``hvtfc simulate --output`` or ``hvtfc solve-ocp --output``
writes (columns ``t`` [s], states, controls, ``t_max``, ``mach``, ...). The
figure has the flight path (z over x) and one panel per other quantity over
time. A column ``c`` with ``c_min`` / ``c_max`` columns (a solution's
constraints) has the forbidden side of each limit shaded red where the limit
is active; ``c_target`` is marked at its node.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hvtfc.errors import InputError
from hvtfc.report.figures import plt, save

__all__ = ["PANELS", "plot_table"]

#: the quantities drawn over time, in order, with their axis labels
PANELS = {
    "z": "altitude z [ft]", "alpha": "angle of attack α [rad]", "theta": "pitch angle θ [rad]",
    "v": "speed v [ft/s]", "q": "pitch rate Q [rad/s]", "elevon": "elevon δe [rad]",
    "q_control": "pseudo-control Q [rad/s]", "trimmed_elevon": "recovered elevon δe_trim [rad]",
    "t_max": "leading-surface T_max [R]", "mach": "Mach number [-]",
}
_LIMIT = {"color": "tab:red", "alpha": 0.18, "lw": 0}


def _shade(ax, t, cols: dict, name: str) -> bool:
    """Shade the forbidden side of ``name``'s limits over ``t``; True if any limit was drawn."""
    drawn = False
    lo, hi = ax.get_ylim()
    for suffix, below in (("_min", True), ("_max", False)):
        lim = cols.get(name + suffix)
        if lim is None or not np.isfinite(lim).any():
            continue
        ok = np.isfinite(lim)
        edge = np.where(ok, lim, np.nan)
        if below:
            ax.fill_between(t, lo, edge, where=ok, step="mid", **_LIMIT)
        else:
            ax.fill_between(t, edge, hi, where=ok, step="mid", **_LIMIT)
        ax.plot(t, edge, color="tab:red", lw=0.8, ls="--")
        drawn = True
    ax.set_ylim(lo, hi)
    target = cols.get(name + "_target")
    if target is not None and np.isfinite(target).any():
        k = np.flatnonzero(np.isfinite(target))
        ax.plot(t[k], target[k], "rx", ms=8, mew=2, label="target")
        drawn = True
    return drawn


def _limits_view(ax, values, cols: dict, name: str) -> None:
    """Y range that shows the data and the nearby limits (a limit far off would flatten the curve)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return
    lo, hi = float(finite.min()), float(finite.max())
    span = max(hi - lo, 1e-12 * max(1.0, abs(hi)))
    reach = max(2 * span, 0.5 * float(np.max(np.abs(finite))))  # limits this close are shown
    for suffix in ("_min", "_max", "_target"):
        lim = cols.get(name + suffix)
        if lim is not None and np.isfinite(lim).any():
            la, lb = float(np.nanmin(lim)), float(np.nanmax(lim))
            if la > lo - reach:
                lo = min(lo, la)
            if lb < hi + reach:
                hi = max(hi, lb)
    span = max(hi - lo, span)
    pad = 0.08 * max(hi - lo, span)
    ax.set_ylim(lo - pad, hi + pad)


def _path_panel(ax, cols: dict) -> None:
    x, z = cols["x"] / 1e3, cols["z"] / 1e3
    ax.plot(x, z, color="tab:blue")
    _limits_view(ax, cols["z"] / 1e3, {k: v / 1e3 for k, v in cols.items() if k.startswith("z_")}, "z")
    lo, hi = ax.get_ylim()
    for suffix, below in (("_min", True), ("_max", False)):
        lim = cols.get("z" + suffix)
        if lim is not None and np.isfinite(lim).any():
            ok = np.isfinite(lim)
            edge = np.where(ok, lim / 1e3, np.nan)
            ax.fill_between(x, lo if below else edge, edge if below else hi, where=ok, **_LIMIT)
    ax.set_ylim(lo, hi)
    target = cols.get("z_target")
    if target is not None and np.isfinite(target).any():
        k = np.flatnonzero(np.isfinite(target))
        ax.plot(x[k], target[k] / 1e3, "rx", ms=8, mew=2)
    ax.set_xlabel("downrange x [1000 ft]")
    ax.set_ylabel("altitude z [1000 ft]")
    ax.set_title("flight path")
    ax.grid(alpha=0.3)


def plot_table(cols: dict[str, np.ndarray], path: str | Path, title: str | None = None) -> Path:
    """Draw a trajectory or solution table ``cols`` to ``path`` (.png, .svg or .pdf); returns the path.

    Args:
        cols: the table's columns by name (``t`` [s] required; ``x``, ``z`` [ft], ``alpha`` [rad], ...).
        path: the figure to write.
        title: the figure's title (None: none).
    """
    if "t" not in cols:
        raise InputError(f"nothing to plot: the table has no t column (columns: {', '.join(cols)})")
    t = np.asarray(cols["t"], dtype=float)
    names = [n for n in PANELS if n in cols and (n != "z" or "x" not in cols)]
    with_path = "x" in cols and "z" in cols
    count = len(names) + with_path
    if count == 0:
        raise InputError(f"nothing to plot: no known quantity among the columns {', '.join(cols)}; "
                         f"known: {', '.join(PANELS)}")
    ncols = min(3, count)
    nrows = math.ceil(count / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, 3.3 * nrows), layout="constrained",
                             squeeze=False)
    flat = list(axes.flat)
    if with_path:
        _path_panel(flat.pop(0), cols)
    shaded = False
    for ax, name in zip(flat, names):
        vals = np.asarray(cols[name], dtype=float)
        if name in ("elevon", "q_control") and np.isnan(vals[-1]):  # a held control: steps
            ax.step(t[:-1], vals[:-1], where="post", color="tab:blue")
        else:
            ax.plot(t, vals, color="tab:blue")
        _limits_view(ax, vals, cols, name)
        shaded |= _shade(ax, t, cols, name)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(PANELS[name])
        ax.grid(alpha=0.3)
    for ax in flat[len(names):]:
        ax.set_visible(False)
    if shaded:
        fig.legend(handles=[plt.Rectangle((0, 0), 1, 1, **_LIMIT)], labels=["outside a constraint"],
                   loc="outside lower center", fontsize=8)
    fig.suptitle(title or "trajectory")
    return save(fig, path)
