"""``hvtfc aero``, ``hvtfc panels`` and ``hvtfc trim-map``: the direct model from the shell."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from hvtfc.aero import METHODS, DirectAero
from hvtfc.cli.aero_inputs import (
    ANGLE_MAX,
    MACH_MAX,
    PRESSURES,
    Conditions,
    checked_mach,
    from_file,
    outside_domain,
)
from hvtfc.cli.app import app
from hvtfc.cli.common import (
    config,
    info,
    parse_list,
    print_json,
    show_table,
    state,
    unit_header,
    warn,
    write_json_output,
)
from hvtfc.errors import DomainError, InputError
from hvtfc.io import check_table_path, write_table
from hvtfc.physics import vehicle_from_config

AERO_UNITS = {
    "altitude_ft": "ft", "mach": "1", "alpha": "rad", "elevon": "rad",
    "p_upper": "psf", "p_lower": "psf", "p_nacelle": "psf", "p_aft": "psf",
    "p_elevon_upper": "psf", "p_elevon_lower": "psf", "t_max": "R",
    "lift": "lbf/ft", "drag": "lbf/ft", "moment": "ft*lbf/ft", "trimmed_elevon": "rad",
    "extrapolated": "1",
}

#: figure formats ``trim-map --output`` writes, by extension.
FIGURE_EXTENSIONS = (".png", ".svg", ".pdf")


def _conditions(mach, altitude, velocity, alpha, elevon, trimmed, input_file, atmosphere) -> Conditions:
    """The conditions to evaluate, one entry per row (a grid of the options, or the file's rows)."""
    if input_file is not None:
        if any(v is not None for v in (mach, altitude, velocity, alpha, elevon)):
            raise InputError("give conditions either with --input or on the command line, not both")
        return from_file(input_file, trimmed, atmosphere)
    m = parse_list(mach, "mach")
    z = parse_list(altitude, "altitude") or [0.0]
    v = parse_list(velocity, "velocity")
    a = parse_list(alpha, "alpha")
    e = parse_list(elevon, "elevon")
    if a is None:
        raise InputError("--alpha is required (radians, comma-separated for several)")
    if (m is None) == (v is None):
        raise InputError("give exactly one of --mach or --velocity")
    if trimmed and e is not None:
        raise InputError("--trimmed computes the elevon; do not give --elevon with it")
    if not trimmed and e is None:
        raise InputError("give --elevon (radians) or --trimmed")
    speed = m if m is not None else v
    grids = np.meshgrid(np.array(z), np.array(speed), np.array(a), np.array(e if e else [0.0]), indexing="ij")
    zz, ss, aa, ee = (g.ravel() for g in grids)
    return Conditions(zz, ss if m is not None else None, ss if v is not None else None, aa,
                      None if trimmed else ee)


def _pressures(model, z, mach, alpha, elevon) -> dict[str, np.ndarray]:
    """Panel pressures [psf]: the direct model's internals (no surrogate models them: NaN)."""
    if not isinstance(model, DirectAero):
        return {p: np.full(len(z), np.nan) for p in PRESSURES}
    from hvtfc.physics.panel import panel_method

    atm = model.atmosphere
    delta, phi = atm.ratios(z)
    r = panel_method(model.vehicle, mach, alpha, elevon, delta * atm.p_sl, phi * atm.t_sl, model.gamma)
    return {p: getattr(r, p) for p in PRESSURES}


def evaluate_rows(cfg, model, cond: Conditions, trimmed: bool) -> list[dict]:
    """Rows of ``model`` (any :class:`hvtfc.aero.AeroModel`) at the conditions.

    Every method goes through the model's ``full``/``trimmed``; with ``trimmed``
    the moment is the full model's residual at δe_trim. Rows of the direct
    model outside the validated domain (config ``[domains]``) are evaluated,
    flagged ``extrapolated = 1`` and warned about; surrogates raise outside their
    boxes (a Mach surrogate above 100,000 ft is flagged like the direct model).

    Args:
        cfg: the loaded config.
        model: the aero model.
        cond: the conditions.
        trimmed: the trimmed evaluation (elevon solved for zero pitching moment).
    """
    atm = model.atmosphere
    z, alpha = cond.altitude_ft, cond.alpha
    mach = checked_mach(cond, atm)
    v = cond.velocity_fps if cond.velocity_fps is not None else mach * atm.speed_of_sound(z)
    extra = {}
    if trimmed:
        r = model.trimmed(z, v, alpha)
        elevon = r["elevon"]
        full = model.full(z, v, alpha, elevon)
        forces = {"t_max": r["t_max"], "lift": r["lift"], "drag": r["drag"], "moment": full["moment"]}
        extra["trimmed_elevon"] = elevon
    else:
        elevon = cond.elevon
        full = model.full(z, v, alpha, elevon)
        forces = {k: full[k] for k in ("t_max", "lift", "drag", "moment")}
    out = {"altitude_ft": z, "mach": mach, "alpha": alpha, "elevon": elevon,
           **_pressures(model, z, mach, alpha, elevon), **forces, **extra}
    # a model that evaluated rows outside the validated domain extrapolated there (the direct
    # model; the surrogates raise outside their boxes): warn and flag them
    mask, phrases = outside_domain(cfg, trimmed, z, mach, alpha, None if trimmed else elevon)
    if phrases:
        out["extrapolated"] = mask.astype(int)
        warn(f"warning: {int(mask.sum())} of {len(z)} row(s) outside the validated domain, "
             f"extrapolated by the {model.name} model (flagged extrapolated = 1): {'; '.join(phrases)}")
    return [{k: np.asarray(val)[i].item() for k, val in out.items()} for i in range(len(z))]


def _check_rows_fit(n: int, table_out: bool) -> None:
    """Refuse a grid or file whose rows would not fit in memory: ~1 KB a row, ~6 KB more printed as a table."""
    from hvtfc._memory import check_fits

    check_fits(f"{n} aero condition(s) (the grid of the options' values, or the --input rows)",
               (7e3 if table_out else 2.5e3) * n,
               "give fewer values" + (", or --output FILE instead of a terminal table" if table_out else ""))


@app.command()
def aero(
    mach: str = typer.Option(None, help=f"Mach number(s), comma-separated; 1 < M ≤ {MACH_MAX:g} "
                             "(validated domain: config domains.mach, [3, 7] by default)."),
    altitude: str = typer.Option(None, help="Geometric altitude(s) [ft], inside the atmosphere's range; "
                                 "default sea level (validated domain [0, 100000] ft)."),
    velocity: str = typer.Option(None, help="Airspeed(s) [ft/s] (instead of --mach), > 0, giving 1 < M ≤ "
                                 f"{MACH_MAX:g}."),
    alpha: str = typer.Option(None, help=f"Angle(s) of attack [rad], |α| ≤ {ANGLE_MAX:g} "
                              "(validated domain [-0.21, 0.21] rad)."),
    elevon: str = typer.Option(None, help=f"Elevon deflection(s) [rad], trailing-edge down positive, "
                               f"|δe| ≤ {ANGLE_MAX:g} (validated domain: the ±0.21 rad limits)."),
    trimmed: bool = typer.Option(False, "--trimmed", help="Solve the elevon for zero pitching moment "
                                 "instead of taking --elevon."),
    input: Path = typer.Option(None, "--input", "-i", help="CSV or HDF5 with columns altitude_ft (or altitude, z), "
                               "mach or velocity_fps (or velocity, v), alpha, elevon (or trimmed_elevon); "
                               "hvtfc's own aero and simulate outputs are accepted."),
    output: Path = typer.Option(None, "--output", "-o", help="Write results to .csv (unit-labelled header, "
                                "'lift [lbf/ft]'), .h5 (a units attribute per column) or .json (the --json document)."),
    json_out: bool = typer.Option(False, "--json", help="Print results as JSON on stdout."),
    vehicle: str = typer.Option("stable", metavar="stable|unstable", help="Centre-of-mass variant."),
    method: str = typer.Option("direct", metavar="|".join(METHODS),
                               help="Aerodynamic model (the surrogates need their artifacts)."),
):
    """Evaluate the aerodynamic model: panel pressures, T_max, lift, drag and moment.

    Several comma-separated values per option are combined as a grid. The direct model
    extrapolates outside the validated domain with a warning and an 'extrapolated' column
    (1 on those rows); the surrogates refuse inputs outside theirs.

    \b
    Examples:
      hvtfc aero --mach 5 --alpha 0.05 --elevon 0.1
      hvtfc aero --altitude 80000 --velocity 6000 --alpha 0,0.05,0.1 --trimmed --json
      hvtfc aero --input conditions.csv --output forces.csv
    """
    from hvtfc.pipeline.aero_loading import load_aero

    if method not in METHODS:
        raise InputError(f"--method {method!r} is unknown; allowed: {', '.join(METHODS)}")
    cfg = config()
    if vehicle not in cfg.vehicle.s_cg:
        raise InputError(f"--vehicle {vehicle!r} is unknown; allowed: {', '.join(cfg.vehicle.s_cg)}")
    if output is not None:
        check_table_path(output)
    model = load_aero(method, cfg, state().artifacts, vehicle_from_config(cfg, vehicle))
    cond = _conditions(mach, altitude, velocity, alpha, elevon, trimmed, input, model.atmosphere)
    _check_rows_fit(len(cond.alpha), table_out=output is None and not json_out)
    try:
        rows = evaluate_rows(cfg, model, cond, trimmed)
    except DomainError as exc:  # e.g. a detached shock at an angle given in degrees
        angles = [cond.alpha] + ([] if cond.elevon is None else [cond.elevon])
        if max(float(np.abs(a).max()) for a in angles) > 1 and "radians" not in str(exc):
            raise DomainError(f"{exc}; angles are radians") from None
        raise
    units = {k: u for k, u in AERO_UNITS.items() if rows and k in rows[0]}
    if output is not None:  # .json: the document --json prints; .csv, .h5: the unit-labelled table
        if output.suffix.lower() == ".json":
            write_json_output(output, rows, units=units)
        else:
            write_table(rows, output, units)
        info(f"wrote {len(rows)} rows to {output}")
    if json_out:
        print_json(rows, units=units)
    elif output is None:
        cols = ["altitude_ft", "mach", "alpha", "elevon", "t_max", "lift", "drag", "moment"]
        cols += ["extrapolated"] if rows and "extrapolated" in rows[0] else []
        title = f"{method} aerodynamics ({vehicle} vehicle{', trimmed' if trimmed else ''})"
        show_table(title, [unit_header(c, AERO_UNITS) for c in cols], [[r.get(c) for c in cols] for r in rows], keys=1)


@app.command()
def panels(
    json_out: bool = typer.Option(False, "--json", help="Print the raw numbers as JSON."),
):
    """Tables 2.2 and 2.3: panel pressures and T_max beside the thesis's MATLAB and CFD values."""
    from hvtfc.thesis.panels import PANELS, table_2_2, table_2_3

    cfg = config()
    veh = vehicle_from_config(cfg, "stable")
    c = cfg.constants
    t22 = table_2_2(veh, c.p_sl, c.t_sl, c.gamma)
    t23 = table_2_3(veh, c.p_sl, c.t_sl, c.gamma)
    if json_out:
        units = {"mach": "1", "alpha": "rad", **{k: "psf" for k in t22[0] if k.startswith("p_")},
                 **{k: "%" for k in t22[0] if "_pct_" in k},
                 **{k: "R" for k in t23[0] if k.startswith(("t_max", "diff"))}, "pct_cfd": "%"}
        print_json({"table_2_2": t22, "table_2_3": t23}, units=units)
        return
    cols = ["M [-]", "alpha [rad]"]
    for p in PANELS:
        cols += [f"{p} [psf]", "MATLAB [psf]", "%", "CFD [psf]", "%"]
    rows = []
    for r in t22:
        row = [r["mach"], r["alpha"]]
        for p in PANELS:
            row += [r[p], r[p + "_matlab"], r[p + "_pct_matlab"], r[p + "_cfd"], r[p + "_pct_cfd"]]
        rows.append(row)
    show_table("Table 2.2: body panel pressures at sea level [psf]", cols, rows, "{:.4g}", keys=2)
    cols = ["M [-]", "alpha [rad]", "T_max ours [R]", "MATLAB [R]", "ours−MATLAB [R]", "CFD [R]", "% vs CFD"]
    rows = [[r["mach"], r["alpha"], r["t_max"], r["t_max_matlab"], r["diff_matlab"], r["t_max_cfd"], r["pct_cfd"]] for r in t23]
    show_table("Table 2.3: maximum forward temperature at sea level [R]", cols, rows, "{:.4g}", keys=2)


@app.command("trim-map")
def trim_map(
    output: Path = typer.Option(None, "--output", "-o", help="Figure file, .png, .svg or .pdf by its extension "
                                "[default: <artifacts>/figures/fig_3_5_trim_map.png]."),
    points: int = typer.Option(121, help="Grid points per axis, in [2, 2000]."),
    vehicle: str = typer.Option("stable", metavar="stable|unstable", help="Centre-of-mass variant."),
):
    """Figure 3.5: δe_trim over Mach × α, with the untrimmable region marked."""
    from hvtfc.report.figures import trim_map_figure

    if points < 2 or points > 2000:
        raise InputError(f"--points {points} must lie in [2, 2000]")
    if output is not None and output.suffix.lower() not in FIGURE_EXTENSIONS:
        raise InputError(f"--output {output} has extension {output.suffix or '(none)'!r}; "
                         f"allowed: {', '.join(FIGURE_EXTENSIONS)}")
    cfg = config()
    out = output or state().artifacts / "figures" / "fig_3_5_trim_map.png"
    trim_map_figure(cfg, vehicle_from_config(cfg, vehicle), out, points)
    info(f"wrote {out}")
