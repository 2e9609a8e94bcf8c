"""Panel-method values on the surrogates' meshes (docs/model.md §8).

Three Chebyshev–Gauss–Lobatto meshes feed the TFC fits and three evenly
spaced grids feed the lookup tables; both are built here by one vectorised
panel evaluation per mesh (the four-input one in slabs of constant altitude,
so progress can be shown and memory stays bounded).

- full state: (M, α, δe) at sea level → lift, drag, moment; on its (M, α)
  plane also the two forward panels' temperature ratios T_u/T∞, T_l/T∞;
- trimmed: (M, α) on the trimmed domain at sea level → trimmed lift and
  drag, δe_trim and the temperature ratios;
- four input: (z, v, α, δe) at the real altitude → lift, drag, moment, T_max.
"""

from __future__ import annotations

import numpy as np

from hvtfc.physics import atmosphere_from_config, vehicle_from_config
from hvtfc.physics.panel import forward_temperatures, panel_method
from hvtfc.physics.trim import trim
from hvtfc.surrogates.legendre import cgl_nodes

FULL_AXES = ("mach", "alpha", "elevon")
TRIMMED_AXES = ("mach", "alpha")
FOUR_AXES = ("altitude", "velocity", "alpha", "elevon")
AXIS_UNITS = {"mach": "1", "alpha": "rad", "elevon": "rad", "altitude": "ft", "velocity": "ft/s"}
OUTPUT_UNITS = {
    "lift": "lbf/ft", "drag": "lbf/ft", "moment": "ft*lbf/ft", "trimmed_elevon": "rad",
    "t_ratio_upper": "1", "t_ratio_lower": "1", "t_ratio": "1", "t_max": "R",
}


def domains(cfg, kind: str) -> list[tuple[float, float]]:
    """The (low, high) interval of every input of a mesh kind.

    Args:
        cfg: the loaded config.
        kind: the mesh kind (``full``, ``trimmed``, ``four``).
    """
    d = cfg.domains
    return {
        "full": [d.mach, d.alpha, d.elevon],
        "trimmed": [d.mach, d.trimmed_alpha],
        "four": [d.altitude, d.velocity, d.alpha, d.elevon],
    }[kind]


def full_state_values(cfg, vehicle, axes):
    """Sea-level lift, drag, moment on the (M, α, δe) grid and temperature ratios on (M, α).

    Args:
        cfg: the loaded config.
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        axes: the node arrays of (M, α [rad], δe [rad]).
    """
    c = cfg.constants
    m, a, e = np.meshgrid(*axes, indexing="ij")
    r = panel_method(vehicle, m, a, e, c.p_sl, c.t_sl, c.gamma)
    mm, aa = np.meshgrid(axes[0], axes[1], indexing="ij")
    tu, tl = forward_temperatures(vehicle, mm, aa, c.gamma)
    return {
        "lift": r.lift, "drag": r.drag, "moment": r.moment,
        "t_ratio_upper": tu, "t_ratio_lower": tl, "t_ratio": np.maximum(tu, tl),
    }


def trimmed_values(cfg, vehicle, axes):
    """Trimmed sea-level lift, drag, δe_trim and temperature ratios on the (M, α) grid.

    Args:
        cfg: the loaded config.
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        axes: the node arrays of (M, α [rad]).
    """
    c = cfg.constants
    m, a = np.meshgrid(*axes, indexing="ij")
    t = trim(vehicle, m, a, c.p_sl, c.t_sl, c.gamma, strict=True)
    return {
        "lift": t.lift, "drag": t.drag, "trimmed_elevon": t.elevon,
        "t_ratio_upper": t.t_ratio_upper, "t_ratio_lower": t.t_ratio_lower,
        "t_ratio": np.maximum(t.t_ratio_upper, t.t_ratio_lower),
    }


def four_input_values(cfg, vehicle, axes, progress=None):
    """Lift, drag, moment and T_max at the real altitude on the (z, v, α, δe) grid.

    Args:
        cfg: the loaded config.
        vehicle: the :class:`~hvtfc.physics.vehicle.Vehicle`.
        axes: the node arrays of (z [ft], v [ft/s], α [rad], δe [rad]).
        progress: optional ``progress(description, fraction)`` callback.
    """
    c = cfg.constants
    atm = atmosphere_from_config(cfg)
    z_axis, v_axis, a_axis, e_axis = axes
    shape = tuple(len(x) for x in axes)
    out = {k: np.empty(shape) for k in ("lift", "drag", "moment", "t_max")}
    v, a, e = np.meshgrid(v_axis, a_axis, e_axis, indexing="ij")
    for i, z in enumerate(z_axis):
        fs = atm.freestream(z, v)
        r = panel_method(vehicle, fs.mach, a, e, fs.pressure, fs.temperature, c.gamma)
        for k, arr in out.items():
            arr[i] = getattr(r, k)
        if progress:
            progress(None, (i + 1) / len(z_axis))
    return out


def cgl_axes(cfg, kind: str, n: int) -> list[np.ndarray]:
    """The Chebyshev-Gauss-Lobatto nodes, ``n`` per input, of the mesh ``kind`` on the domains of ``cfg``."""
    return [cgl_nodes(n, lo, hi) for lo, hi in domains(cfg, kind)]


def even_axes(cfg, kind: str, n: int) -> list[np.ndarray]:
    """Evenly spaced nodes, ``n`` per input, of the table ``kind`` on the domains of ``cfg``."""
    return [np.linspace(lo, hi, n) for lo, hi in domains(cfg, kind)]


def build_all(cfg, axes_fn, sizes: dict[str, int], progress=None) -> dict[str, dict]:
    """Values of the three meshes; ``axes_fn`` is :func:`cgl_axes` or :func:`even_axes`.

    Args:
        cfg: the loaded config.
        axes_fn: the node rule.
        sizes: ``{kind: nodes per input}``.
        progress: optional ``progress(description, fraction)`` callback.
    """
    vehicle = vehicle_from_config(cfg)
    out = {}
    report = progress or (lambda *a, **k: None)
    report("full-state mesh", 0.0)
    ax = axes_fn(cfg, "full", sizes["full"])
    out["full"] = {"axes": dict(zip(FULL_AXES, ax)), "values": full_state_values(cfg, vehicle, ax)}
    report("trimmed mesh", 0.05)
    ax = axes_fn(cfg, "trimmed", sizes["trimmed"])
    out["trimmed"] = {"axes": dict(zip(TRIMMED_AXES, ax)), "values": trimmed_values(cfg, vehicle, ax)}
    ax = axes_fn(cfg, "four", sizes["four"])

    def sub(desc, frac):
        report("four-input mesh", 0.1 + 0.9 * frac)

    out["four"] = {"axes": dict(zip(FOUR_AXES, ax)), "values": four_input_values(cfg, vehicle, ax, sub)}
    return out


def flatten(meshes: dict[str, dict]) -> tuple[dict, dict]:
    """Datasets and units for the artifact store (``full/axes/mach``, ``full/lift``, …).

    Args:
        meshes: the result of :func:`build_all`.
    """
    data, units = {}, {}
    for kind, m in meshes.items():
        for name, arr in m["axes"].items():
            data[f"{kind}/axes/{name}"] = arr
            units[f"{kind}/axes/{name}"] = AXIS_UNITS[name]
        for name, arr in m["values"].items():
            data[f"{kind}/{name}"] = arr
            units[f"{kind}/{name}"] = OUTPUT_UNITS[name]
    return data, units


def unflatten(artifact, kind: str) -> tuple[list[np.ndarray], dict[str, np.ndarray]]:
    """Axes (in order) and values of one mesh kind from an artifact.

    Args:
        artifact: the ``build-mesh`` (or lookup) artifact.
        kind: the mesh kind.
    """
    names = {"full": FULL_AXES, "trimmed": TRIMMED_AXES, "four": FOUR_AXES}[kind]
    axes = [artifact[f"{kind}/axes/{n}"] for n in names]
    values = {k: v for k, v in artifact.group(kind).items() if not k.startswith("axes/")}
    return axes, values
