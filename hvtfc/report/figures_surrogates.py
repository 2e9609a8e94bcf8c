"""Figures of the surrogate comparison: 3.1–3.7 and our extras (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hvtfc.report.figures import plt, save, trim_map_figure

LABELS = {"lift": "lift [lbf/ft]", "drag": "drag [lbf/ft]", "moment": "moment [ft·lbf/ft]"}
NAMES = {"lookup4": "4-input lookup", "lookup-mach": "Mach lookup", "tfc": "TFC (Mach)", "tfc4": "4-input TFC"}


def error_histograms(ref, errors, method: str, title: str, path) -> Path:
    """Histograms of the panel method's outputs (top) and of the method's |error| at its own scale (bottom).

    The thesis draws the error bound as a bar on the outputs' axis; against an
    output range of ~1e6 that bar is a hairline, so the error gets its own row:
    its histogram from 0 to the maximum, the mean and maximum marked, and the
    maximum as a share of the output range. The top row keeps the thesis's bar
    (drawn at least 1 % of the axis wide, its true width in the legend).

    Args:
        ref: the panel method's outputs on the test set.
        errors: the method's errors there (output units).
        method: the method's name.
        title: the figure title.
        path: the image file to write (PNG, or SVG/PDF by extension).
    """
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.4), layout="constrained", height_ratios=(3, 2))
    for j, o in enumerate(("lift", "drag", "moment")):
        top, bottom = axes[0, j], axes[1, j]
        vals = np.asarray(ref[o], dtype=float)
        err = np.abs(np.asarray(errors[(method, o)], dtype=float))
        counts, _, _ = top.hist(vals, bins=50, color="tab:blue", alpha=0.7, label="panel method (test set)")
        emax, emean = float(err.max()), float(err.mean())
        span = float(vals.max() - vals.min()) or 1.0
        centre = float(np.median(vals))
        top.bar(centre, counts.max() * 1.05, width=max(2 * emax, 0.01 * span), color="tab:red", alpha=0.5,
                label=f"± max |error| = {emax:.3g} ({100 * emax / span:.2g} % of range)")
        top.set_xlabel(LABELS[o])
        top.set_ylabel("conditions")
        top.legend(fontsize=7)
        bottom.hist(err, bins=40, range=(0.0, emax if emax > 0 else 1.0), color="tab:red", alpha=0.7)
        bottom.axvline(emean, color="k", ls="--", lw=1, label=f"mean {emean:.3g}")
        bottom.axvline(emax, color="k", lw=1.2, label=f"max {emax:.3g}")
        bottom.set_xlabel(f"|{NAMES.get(method, method)} − panel| {LABELS[o].split(' ', 1)[1]}")
        bottom.set_ylabel("conditions")
        bottom.legend(fontsize=7)
        for ax in (top, bottom):  # wide ranges as a ×10^k offset, never run-together tick labels
            ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
    fig.suptitle(title)
    return save(fig, path)


def mae_bars(table_3_4, path, with_thesis: bool) -> Path:
    """Mean absolute errors of lift, drag and moment per method (log scale).

    Args:
        table_3_4: the rows of Table 3.4.
        path: the image file to write (PNG, or SVG/PDF by extension).
        with_thesis: also draw the thesis's values.
    """
    methods = [r for r in table_3_4 if r["method"] != "panel"]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), layout="constrained")
    x = np.arange(len(methods))
    for ax, o in zip(axes, ("lift", "drag", "moment")):
        ours = [r[f"{o}_mae"] for r in methods]
        w = 0.4 if with_thesis else 0.7
        ax.bar(x - (w / 2 if with_thesis else 0), ours, width=w, label="hvtfc", color="tab:blue")
        if with_thesis:
            th = [r[f"thesis_{o}_mae"] or np.nan for r in methods]
            ax.bar(x + w / 2, th, width=w, label="thesis", color="tab:orange")
        ax.set_xticks(x, [NAMES[r["method"]] for r in methods], rotation=20, fontsize=8)
        ax.set_yscale("log")
        ax.set_ylabel("mean |error| " + LABELS[o].split(" ", 1)[1])
        ax.set_title(o)
        ax.legend(fontsize=7)
    fig.suptitle("Mean absolute error against the panel method" + (" (beside the thesis's Table 3.4)" if with_thesis else ""))
    return save(fig, path)


def trimmed_surfaces(grid: dict, path_forces, path_temp) -> list[Path]:
    """Figures 3.6 and 3.7: trimmed lift and drag, T_max/T∞ and δe_trim over (M, α).

    ``grid``: the compare stage's ``trimmed_map`` group, ``mach`` [1] and ``alpha``
    [rad] axes with ``lift``, ``drag`` [lbf/ft], ``t_ratio`` [1] and ``trimmed_elevon``
    [rad] of the trimmed TFC on them.

    Args:
        grid: the trimmed values over (M, α).
        path_forces: the image file to write (PNG, or SVG/PDF by extension).
        path_temp: the image file to write (PNG, or SVG/PDF by extension).
    """
    mm, aa = np.meshgrid(grid["mach"], grid["alpha"], indexing="ij")
    out = []
    for path, keys, title in (
        (path_forces, ("lift", "drag"), "Figure 3.6: trimmed lift and drag at sea level (TFC)"),
        (path_temp, ("t_ratio", "trimmed_elevon"), "Figure 3.7: T_max/T∞ and δe_trim of the trimmed vehicle (TFC)"),
    ):
        fig, axes = plt.subplots(1, 2, figsize=(12.5, 4.4), layout="constrained")
        for ax, k in zip(axes, keys):
            cs = ax.contourf(mm, aa, grid[k], levels=21, cmap="viridis")
            label = {"lift": "trimmed lift [lbf/ft]", "drag": "trimmed drag [lbf/ft]",
                     "t_ratio": "T_max / T∞ [-]", "trimmed_elevon": "δe_trim [rad]"}[k]
            fig.colorbar(cs, ax=ax, label=label)
            ax.set_xlabel("Mach number [-]")
            ax.set_ylabel("α [rad]")
            ax.set_title(label.split(" [")[0])
        fig.suptitle(title)
        out.append(save(fig, path))
    return out


def sweep_figure(table_3_3, path) -> Path:
    """Table 3.3 as a plot: mean lift error against N_L, ours beside the thesis.

    Args:
        table_3_3: the rows of Table 3.3.
        path: the image file to write (PNG, or SVG/PDF by extension).
    """
    n = [r["basis"] for r in table_3_3]
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.semilogy(n, [r["lift_mae"] for r in table_3_3], "o-", label="hvtfc")
    ax.semilogy(n, [r["thesis_lift_mae"] or np.nan for r in table_3_3], "s--", label="thesis")
    ax.set_xlabel("Legendre polynomials per input N_L")
    ax.set_ylabel("mean |lift error| [lbf/ft]")
    ax.set_title("Table 3.3: TFC accuracy against basis size")
    ax.legend()
    return save(fig, path)


def kink_figure(temperature, path) -> Path:
    """T_max through the forward-panel kink: direct, separate fits, one smooth fit.

    Args:
        temperature: T_max [R] through the kink, per approach.
        path: the image file to write (PNG, or SVG/PDF by extension).
    """
    a = np.array(temperature["kink_alpha"])
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.plot(a, temperature["kink_direct"], "k-", lw=2, label="panel method")
    ax.plot(a, temperature["kink_separate"], "b--", label="TFC, separate panel fits (max)")
    ax.plot(a, temperature["kink_smooth"], "r:", label="TFC, one smooth fit")
    ax.set_xlabel("α [rad]")
    ax.set_ylabel("T_max [R]")
    ax.set_title("T_max near the kink (60,000 ft, 5,000 ft/s)")
    ax.legend(fontsize=8)
    return save(fig, path)


#: the figures of :func:`comparison_figures`, in drawing order
COMPARISON_FIGURES = (
    "fig_3_1_lookup4_histograms.png", "fig_3_2_lookup_mach_histograms.png", "fig_3_3_mean_errors.png",
    "fig_3_4_mean_errors_vs_thesis.png", "fig_3_5_trim_map.png", "fig_3_6_trimmed_forces.png",
    "fig_3_7_temperature_elevon.png", "fig_tfc_basis_sweep.png", "fig_extra_tfc4_histograms.png",
)


def comparison_figures(cfg, comp, folder) -> list[Path]:
    """Figures 3.1–3.7 and the extras from the compare stage's data; Figure 3.5 from the config.

    ``comp`` holds ``panel/<output>`` and ``abs_error/<method>/<output>`` (the
    test set's panel-method outputs and each surrogate's |error|, lbf/ft or
    ft·lbf/ft), the ``trimmed_map`` group and the tables ``table_3_3`` and
    ``table_3_4`` in its meta.

    Args:
        cfg: the loaded config.
        comp: the compare stage's data.
        folder: the folder the figures go into.
    """
    from hvtfc.physics import vehicle_from_config

    folder = Path(folder)
    ref = comp.group("panel")
    errors = {tuple(k.split("/")): v for k, v in comp.group("abs_error").items()}
    table_3_3, table_3_4 = comp.meta.get("table_3_3") or [], comp.meta.get("table_3_4") or []
    f = dict(zip(("h1", "h2", "mae", "mae_thesis", "trim_map", "forces", "temp", "sweep", "h4"),
                 (folder / n for n in COMPARISON_FIGURES)))
    grid = comp.group("trimmed_map")
    return [
        error_histograms(ref, errors, "lookup4", "Figure 3.1: test-set outputs with 4-input lookup error bounds",
                         f["h1"]),
        error_histograms(ref, errors, "lookup-mach", "Figure 3.2: test-set outputs with Mach lookup error bounds",
                         f["h2"]),
        mae_bars(table_3_4, f["mae"], with_thesis=False),
        mae_bars(table_3_4, f["mae_thesis"], with_thesis=True),
        trim_map_figure(cfg, vehicle_from_config(cfg), f["trim_map"], 81),
        *(trimmed_surfaces(grid, f["forces"], f["temp"]) if grid else []),
        sweep_figure(table_3_3, f["sweep"]),
        error_histograms(ref, errors, "tfc4", "Extra: test-set outputs with 4-input TFC error bounds", f["h4"]),
    ]
