"""Figures as PNG files (matplotlib, no display needed).

Every figure has a title, axis labels with units and a legend or colour bar;
files are written atomically.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hvtfc.io import atomic_write

#: formats every PNG figure is also written in, next to it (see :func:`also_write`)
_EXTRA_FORMATS: list[str] = []
EXTRA_FORMATS = ("svg", "pdf")


@contextlib.contextmanager
def also_write(*formats: str):
    """While active, :func:`save` writes each PNG figure also as ``.svg`` / ``.pdf`` beside it."""
    bad = [f for f in formats if f not in EXTRA_FORMATS]
    if bad:
        raise ValueError(f"figure formats {bad} unknown; allowed: {', '.join(EXTRA_FORMATS)}")
    before = list(_EXTRA_FORMATS)
    _EXTRA_FORMATS[:] = [f for f in formats]
    try:
        yield
    finally:
        _EXTRA_FORMATS[:] = before


def extra_formats() -> tuple[str, ...]:
    """The formats :func:`save` currently writes beside each PNG."""
    return tuple(_EXTRA_FORMATS)


def save(fig, path: str | Path) -> Path:
    """Save a figure atomically (PNG, or SVG/PDF by the path's extension) and close it.

    A PNG is also written in each format of :func:`also_write` (same name, that extension).

    Args:
        fig: the matplotlib figure.
        path: the image file to write (PNG, or SVG/PDF by extension).
    """
    path = Path(path)
    fmt = {".svg": "svg", ".pdf": "pdf"}.get(path.suffix.lower(), "png")
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=110, bbox_inches="tight"), mode="path")
    if fmt == "png":
        for extra in _EXTRA_FORMATS:
            atomic_write(path.with_suffix(f".{extra}"),
                         lambda tmp, e=extra: fig.savefig(tmp, format=e, bbox_inches="tight"), mode="path")
    plt.close(fig)
    return path


def trim_map_figure(cfg, vehicle, path, points: int = 121) -> Path:
    """Figure 3.5: δe_trim [rad] over Mach × α at sea level; untrimmable points hatched.

    Args:
        cfg: the loaded config.
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        path: the image file to write (PNG, or SVG/PDF by extension).
        points: grid points per axis.
    """
    from hvtfc.physics.trim import trim

    m = np.linspace(*cfg.domains.mach, points)
    a = np.linspace(*cfg.domains.alpha, points)
    mm, aa = np.meshgrid(m, a, indexing="ij")
    t = trim(vehicle, mm, aa, cfg.constants.p_sl, cfg.constants.t_sl, cfg.constants.gamma)
    fig, ax = plt.subplots(figsize=(8, 5.2), layout="constrained")
    cs = ax.contourf(mm, aa, t.elevon, levels=21, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="δe_trim [rad]")
    ax.contourf(mm, aa, (~t.trimmable).astype(float), levels=[0.5, 1.5], colors="none", hatches=["///"])
    ax.contour(mm, aa, t.trimmable.astype(float), levels=[0.5], colors="red", linewidths=1.5)
    lo = cfg.domains.trimmed_alpha[0]
    ax.axhline(lo, color="magenta", ls="--", lw=1.2, label=f"trimmed domain α ≥ {lo:g} rad")
    ax.plot([], [], color="red", label=f"trim limit |δe| = {vehicle.elevon_limit:.2f} rad (hatched: untrimmable)")
    ax.set_xlabel("Mach number [-]")
    ax.set_ylabel("angle of attack α [rad]")
    ax.set_title(f"Figure 3.5: elevon deflection to trim ({vehicle.name} vehicle)")
    fig.legend(loc="outside lower center", ncols=2, fontsize=8)
    return save(fig, path)
