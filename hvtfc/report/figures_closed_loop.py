"""The closed-loop Monte Carlo's figures: the fan of flights, the error histograms, the re-plan times.

Drawn from the closed-loop stage's data: ``nominal/{times,states}`` (the
open-loop plan), per case ``cases/NNNNN/{closed,open}/{times,states}`` (the
truth plant's flights, every plant step) and ``cases/NNNNN/solve_times`` [s];
the per-case terminal errors and margins from its meta.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hvtfc.report.figures import plt, save
from hvtfc.thesis.zones import zones_from_config

FAN = "fig_closed_loop_fan.png"
HISTOGRAMS = "fig_closed_loop_histograms.png"
SOLVE_TIMES = "fig_closed_loop_solve_times.png"
FIGURES = (FAN, HISTOGRAMS, SOLVE_TIMES)


def _case_ids(art) -> list[str]:
    return sorted({k.split("/")[1] for k in art.data if k.startswith("cases/")})


def _has(art, name: str) -> bool:
    """Whether the artifact holds ``name``: one dataset, or a state history stored column by column."""
    return name in art.data or name in art.stacks


def fan_figure(cfg, art, path) -> Path | None:
    """Altitude over downrange (OCP 2, 3; with the zones and the terminal target) or α(t) (OCP 1).

    Args:
        cfg: the loaded config (the zones, OCP 1's α_ref [rad]).
        art: the closed-loop stage's artifact.
        path: the PNG to write.
    """
    if not _has(art, "nominal/states"):
        return None
    number = art.meta.get("problem", 2)
    fig, ax = plt.subplots(figsize=(10, 5.5))
    nom = art["nominal/states"]

    def xy(times, states):
        return (times, states[:, 3]) if number == 1 else (states[:, 0] / 1e3, states[:, 1] / 1e3)

    for cid in _case_ids(art):
        for kind, color in (("open", "tab:orange"), ("closed", "tab:blue")):
            key = f"cases/{cid}/{kind}"
            if _has(art, f"{key}/states"):
                ax.plot(*xy(art.data[f"{key}/times"], art[f"{key}/states"]), color=color, lw=0.7,
                        alpha=0.6)
    ax.plot(*xy(art.data["nominal/times"], nom), color="black", lw=2.0, label="nominal plan (TFC)")
    ax.plot([], [], color="tab:blue", label="closed loop (re-planned, panel-model truth)")
    ax.plot([], [], color="tab:orange", label="open loop (nominal plan flown)")
    tg = art.meta.get("targets", {})
    if number == 1:
        ax.axhline(tg.get("alpha_rad", cfg.ocp1.alpha_ref), color="red", ls=":", label="α_ref (target)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("α [rad]")
    else:
        if number == 2:
            for zone in zones_from_config(cfg):
                lo, hi = (0.0, zone.z) if zone.side == "floor" else (zone.z, 1e5)
                ax.fill_between([zone.x_lo / 1e3, zone.x_hi / 1e3], lo / 1e3, hi / 1e3, color="red",
                                alpha=0.15, lw=0)
            ax.fill_between([], [], [], color="red", alpha=0.15, label="no-fly zones")
        if "altitude_ft" in tg:
            ax.plot([nom[-1, 0] / 1e3], [tg["altitude_ft"] / 1e3], marker="*", ms=14, color="red", ls="",
                    label=f"target z = {tg['altitude_ft']:.0f} ft, v = {tg.get('velocity_fps', 0):.0f} ft/s")
        ax.set_xlabel("downrange x [kft]")
        ax.set_ylabel("altitude z [kft]")
        ax.set_ylim(min(25.0, ax.get_ylim()[0]), max(80.0, ax.get_ylim()[1]) if number == 2 else None)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"OCP {number}: {len(_case_ids(art))} dispersed cases, closed and open loop")
    return save(fig, path)


def _panel(ax, closed, opened, label: str) -> None:
    c = np.abs(np.asarray([v for v in closed if v is not None and np.isfinite(v)], dtype=float))
    o = np.abs(np.asarray([v for v in opened if v is not None and np.isfinite(v)], dtype=float))
    both = np.concatenate([c, o]) if c.size + o.size else np.zeros(1)
    hi = max(float(both.max()), 1e-9)
    bins = np.linspace(0.0, hi, 25)
    if c.size:
        ax.hist(c, bins=bins, color="tab:blue", alpha=0.7, label="closed loop")
    if o.size:
        ax.hist(o, bins=bins, color="tab:orange", alpha=0.5, label="open loop")
    ax.set_xlabel(label)
    ax.set_ylabel("cases")
    ax.grid(alpha=0.3)


def histogram_figure(art, path) -> Path | None:
    """|terminal errors|, the worst zone incursion and the worst T_max excess, closed beside open loop.

    Args:
        art: the closed-loop stage's artifact.
        path: the PNG to write.
    """
    cases = art.meta.get("cases") or []
    if not cases:
        return None
    names = sorted({k for c in cases for k in ((c.get("closed") or {}).get("terminal_errors") or {})})
    panels = [(n, f"|terminal {n.replace('_', ' [').replace('ft', 'ft]').replace('fps', 'ft/s]')}"
                  .replace("rad", "rad]")) for n in names]
    fig, axes = plt.subplots(1, len(panels) + 2, figsize=(4.2 * (len(panels) + 2), 4.0))
    for ax, (name, label) in zip(axes, panels):
        _panel(ax, [((c["closed"] or {}).get("terminal_errors") or {}).get(name) for c in cases],
               [((c["open"] or {}).get("terminal_errors") or {}).get(name) for c in cases], label)
    _panel(axes[-2], [c["closed"].get("zone_ft") for c in cases], [c["open"].get("zone_ft") for c in cases],
           "worst zone incursion [ft] (between nodes too)")
    _panel(axes[-1], [c["closed"].get("temperature_excess_R") for c in cases],
           [c["open"].get("temperature_excess_R") for c in cases], "worst T_max − T_limit [R]")
    axes[0].legend(fontsize=8)
    fig.suptitle("Terminal errors against the targets and constraint margins, per case")
    fig.tight_layout()
    return save(fig, path)


def solve_time_figure(art, path) -> Path | None:
    """Each re-plan's solve time against its time of flight, one line per case.

    Args:
        art: the closed-loop stage's artifact.
        path: the PNG to write.
    """
    ids = [cid for cid in _case_ids(art) if f"cases/{cid}/solve_times" in art.data]
    if not ids:
        return None
    fig, ax = plt.subplots(figsize=(9, 4.5))
    allt = []
    for cid in ids:
        t = np.asarray(art.data[f"cases/{cid}/solve_times"], dtype=float) * 1e3
        allt.append(t)
        ax.semilogy(np.arange(t.size), t, lw=0.7, alpha=0.6)
    allt = np.concatenate(allt)
    p95 = float(np.percentile(allt, 95))
    ax.axhline(p95, color="black", ls="--", lw=1, label=f"p95 {p95:.1f} ms")
    ax.axhline(20.0, color="red", ls=":", lw=1, label="target 20 ms")
    ax.set_xlabel("re-plan number (one per re-plan period)")
    ax.set_ylabel("DPIP solve time [ms]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("Solve time of every warm-started re-plan")
    return save(fig, path)


def closed_loop_figures(cfg, art, folder: Path) -> list:
    """The three closed-loop figures (:data:`FIGURES`) in ``folder``; None for one with no data.

    Args:
        cfg: the loaded config.
        art: the closed-loop stage's artifact.
        folder: the folder the PNGs are written to.
    """
    folder = Path(folder)
    return [fan_figure(cfg, art, folder / FAN), histogram_figure(art, folder / HISTOGRAMS),
            solve_time_figure(art, folder / SOLVE_TIMES)]
