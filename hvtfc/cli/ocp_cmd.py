"""``hvtfc solve-ocp``: the thesis's three optimal control problems with DPIP."""

from __future__ import annotations

from pathlib import Path

import typer

from hvtfc.cli.app import app
from hvtfc.cli.common import (
    config,
    console,
    info,
    print_json,
    run_stage_cli,
    show_table,
    state,
    warn,
)
from hvtfc.errors import InputError
from hvtfc.io import check_table_path
from hvtfc.pipeline.stages_ocp import variant_prefix
from hvtfc.thesis.flyable import VARIANTS
from hvtfc.thesis.refly import BETWEEN_NODES


def _problems(text: str) -> list[int]:
    if text == "all":
        return [1, 2, 3]
    try:
        p = int(text)
    except ValueError:
        p = None
    if p not in (1, 2, 3):
        raise InputError(f"--problem {text!r} is invalid; allowed: 1, 2, 3 or all")
    return [p]


def _aeros(text: str | None) -> list[str] | None:
    if text is None:
        return None
    vals = [t.strip() for t in text.split(",") if t.strip()]
    bad = [v for v in vals if v not in ("tfc", "direct")]
    if bad or not vals:
        raise InputError(f"--aero {text!r} is invalid; allowed: tfc, direct (comma-separated)")
    return vals


#: ``hvtfc solve-ocp --help``: what the problems are, the user-problem mode, examples.
SOLVE_OCP_HELP = """Solve OCPs 1–3 (Table 4.2) and re-fly every solution through the panel model.

\b
The problems (configs' [ocp1], [ocp2], [ocp3] sections):
  1  full-state model, control elevon δe in [-0.21, 0.21] rad, 10 s on 51 nodes:
     track α_ref (cost ½∫(α − α_ref)² dt) with α kept in [-0.21, 0.21] rad
  2  zero-moment model, control pitch rate Q [rad/s], 120 s on 121 nodes:
     fly over the first no-fly zone (z ≥ 70,000 ft) and under the second
     (z ≤ 50,000 ft) at least control effort (½∫Q² dt), inside the trimmed domain
  3  as 2, with the forward temperature T_max ≤ T_limit [R] instead of the zones

Writes <artifacts>/ocp.h5 and the figures 4.1–4.5; needs fit-xi for the TFC model.
With --start, --tf, --nodes, --target, --bound, --set or --guess it solves one user problem
instead (the --problem preset changed by them), prints it and writes --output; the pipeline's
artifact is left alone. Exits 1 when a solve stops unconverged (the table still prints).

\b
Examples:
  hvtfc solve-ocp                       # all three, the config's models
  hvtfc solve-ocp -p 2 --aero direct    # OCP 2 on the panel model
  hvtfc solve-ocp -p 1 --json > ocp1.json
  hvtfc solve-ocp -p 2 --tf 100 --target z=61000 -o mine.csv
"""


@app.command("solve-ocp", help=SOLVE_OCP_HELP)
def solve_ocp(
    problem: str = typer.Option("all", "--problem", "-p", metavar="1|2|3|all",
                                help="Which problem (see above); all solves the three; with a user-problem "
                                "option, the preset it changes."),
    aero: str = typer.Option(None, "--aero", metavar="tfc|direct|tfc,direct",
                             help="Aerodynamic model inside the solver; both comma-separated "
                             "[default: the config's solve.aero]."),
    hessian: str = typer.Option(None, "--hessian", metavar="full|gauss-newton",
                                help="Hessian of the DPIP backward pass [default: the config's per problem]."),
    variant: str = typer.Option("thesis", "--variant", metavar="thesis|flyable",
                                help="thesis (the problems as the thesis states them) or flyable (path "
                                "constraints between the nodes, OCP 1's elevon rate)."),
    json_out: bool = typer.Option(False, "--json", help="Print one JSON object (schema hvtfc.solve-ocp/1): "
                                  "every solved problem with its re-flown checks and named state columns."),
    output: Path = typer.Option(None, "--output", "-o", help="Also write the solutions: .csv or .json tables "
                                "(one per solve, NAME.ocp<p>-<aero>.csv, when several) or .h5 (the stage's "
                                "artifact; a user problem's table)."),
    start: str = typer.Option(None, "--start", help="User problem: start state x,z,θ,α,v[,Q] [ft, ft, rad, rad, "
                              "ft/s, rad/s] [default: the config's simulation.start]."),
    tf: float = typer.Option(None, "--tf", help="User problem: horizon [s], > 0 [default: the preset's]."),
    nodes: int = typer.Option(None, "--nodes", help="User problem: number of nodes, ≥ 3 [default: the preset's]."),
    target: str = typer.Option(None, "--target", help="User problem: final-state targets, e.g. z=61000,v=4800 "
                               "(states x, z [ft], theta, alpha [rad], v [ft/s], q [rad/s])."),
    bound: str = typer.Option(None, "--bound", help="User problem: path limits at every node after the first, "
                              "e.g. alpha=-0.05:0.1,z=55000: (LO:HI, either empty; states or mach)."),
    settings: str = typer.Option(None, "--set", help="User problem: keys of the preset's config section, e.g. "
                                 "alpha_ref=0.03 (OCP 1) or t_limit=480 (OCP 3)."),
    guess: Path = typer.Option(None, "--guess", help="User problem: initial controls from a CSV or HDF5 table "
                               "(column elevon [rad] for OCP 1, q [rad/s] otherwise; resampled by its t [s])."),
):
    """Solve OCPs 1–3 (Table 4.2); the help text is :data:`SOLVE_OCP_HELP`."""
    from hvtfc.cli.ocp_user import build_spec, solve_user

    if hessian is not None and hessian not in ("full", "gauss-newton"):
        raise InputError(f"--hessian {hessian!r} is invalid; allowed: full, gauss-newton")
    if output is not None:
        check_table_path(output)
    if variant not in VARIANTS:
        raise InputError(f"--variant {variant!r} is invalid; allowed: {', '.join(VARIANTS)}")
    options = {}
    probs = _problems(problem)
    aeros = _aeros(aero)
    if any(v is not None for v in (start, tf, nodes, target, bound, settings, guess)):
        if len(probs) != 1 or (aeros is not None and len(aeros) != 1):
            raise InputError("a user problem (--start, --tf, --nodes, --target, --bound, --set, --guess) needs "
                             "one --problem (1, 2 or 3: the preset) and at most one --aero")
        spec = build_spec(probs[0], start, tf, nodes, target, bound, settings, guess)
        solve_user(spec, (aeros or list(config().solve.aero))[0], hessian, output, json_out)
        return
    if probs != [1, 2, 3]:
        options["problems"] = probs
    if aeros is not None:
        options["aero"] = aeros
    if hessian is not None:
        options["hessian"] = hessian
    r = run_stage_cli("solve-ocp", options)
    # the stage solves every variant of solve.variants (so make reproduce has both); show the one asked for
    every = r.artifact.meta.get("table_4_2") or []
    rows = [row for row in every if row.get("variant", "thesis") == variant]
    if every and not rows:
        raise InputError(f"--variant {variant}: the solve-ocp artifact has no such rows (solve.variants in the config)")
    from hvtfc.report.figures_ocp import ocp_figures  # stages return data; the report draws

    ocp_figures(config(), r.artifact, state().artifacts / "figures")
    if output is not None:
        _write_output(output, r, rows)
    if json_out:
        print_json({"problems": [_json_row(row, r.artifact, variant) for row in rows]}, units=OCP_UNITS)
    elif not state().quiet:
        _print_rows(rows, variant)
    if not all(row["converged"] for row in rows):  # ran, but a result failed its check: exit code 1
        bad = ", ".join(f"OCP {row['problem']} ({row['aero']}): {row['stop_reason']}"
                        for row in rows if not row["converged"])
        warn(f"not converged: {bad}")
        raise typer.Exit(1)


def _write_output(output: Path, r, rows: list[dict]) -> None:
    """--output: .h5 is a copy of the stage's artifact (every solve, one unit per column); .csv/.json tables."""
    from hvtfc.cli.ocp_user import export_solves

    if output.suffix.lower() in (".h5", ".hdf5"):
        import shutil

        from hvtfc.io import atomic_write

        atomic_write(output, lambda tmp: shutil.copyfile(r.path, tmp), mode="path")
        info(f"wrote {output}")
        return
    for path in export_solves(r.artifact, rows, output):
        info(f"wrote {path}")


#: names and units of the solution's columns (OCP 1 is full state with δe; OCPs 2 and 3 zero moment with Q).
STATE_NAMES = {1: ["x", "z", "theta", "alpha", "v", "q"], 2: ["x", "z", "theta", "alpha", "v"]}
CONTROL_NAMES = {1: ["elevon"], 2: ["q"]}
OCP_UNITS = {"x": "ft", "z": "ft", "theta": "rad", "alpha": "rad", "v": "ft/s", "q": "rad/s", "elevon": "rad",
             "times": "s", "time_s": "s", "thesis_time_s": "s", "cost": "1", "thesis_cost": "1",
             "refly_cost": "1", "iterations": "1", "thesis_iterations": "1"}
# (violations and refly_violations name their unit in each key: alpha_rad, zone_ft, ...)


def _json_row(row: dict, artifact, variant: str = "thesis") -> dict:
    """One solved problem: the Table 4.2 row (thesis beside, re-flown checks) and its named columns."""
    prefix = variant_prefix(variant, row["problem"], row["aero"])
    checks = row.get("refly_checks") or {}
    kind = 1 if row["problem"] == 1 else 2
    keys = ("problem", "aero", "converged", "stop_reason", "iterations", "thesis_iterations", "time_s",
            "thesis_time_s", "cost", "thesis_cost", "violations", "refly_cost", "refly_violations",
            "refly_status")
    return {**{k: row.get(k) for k in keys}, "variant": variant,
            **{k: checks.get(k) for k in ("zone_incursion_ft", "temperature_excess_R", "alpha_excess_rad",
                                          "elevon_rate_max_rad_s")},
            "meets_constraints": row.get("meets_constraints"),
            "refly_terminal_error": row.get("refly_terminal_error"), "cost_increase": row.get("cost_increase"),
            "state_names": STATE_NAMES[kind], "control_names": CONTROL_NAMES[kind],
            "times": artifact[f"{prefix}/times"], "states": artifact[f"{prefix}/states"],
            "controls": artifact[f"{prefix}/controls"]}


def _print_rows(rows, variant: str) -> None:
    """Table 4.2 of one variant, with the continuous re-flight checks and the verdicts."""
    from hvtfc.thesis.refly import NODES_ONLY

    cols = ["OCP", "aero", "converged", "iterations", "thesis it.", "time [s]", "thesis [s]", "cost J [-]",
            "thesis J [-]", "re-flown J [-]", "re-flown violation at nodes", "zone incursion [ft]", "T excess [R]",
            "α excess [rad]", "elevon rate [rad/s]", "verdict", "stop reason"]
    if variant != "thesis":
        cols[6], cols[8] = "thesis-variant [s]", "thesis-variant J [-]"
    body = []
    for row in rows:
        viol = dict(row["refly_violations"] or {})
        viol.pop(BETWEEN_NODES, None)
        worst = ", ".join(f"{k} {v:.3g}" for k, v in viol.items() if v > 0) or "none"
        c = row.get("refly_checks") or {}
        met = row.get("meets_constraints")
        verdict = "continuously" if met else (NODES_ONLY if worst == "none" else "violated at nodes")
        ref_t, ref_j = ((row["thesis_time_s"], row["thesis_cost"]) if variant == "thesis"
                        else (row.get("thesis_variant_time_s"), row.get("thesis_variant_cost")))
        body.append([row["problem"], row["aero"], "yes" if row["converged"] else "NO", row["iterations"],
                     row["thesis_iterations"] if variant == "thesis" else None, row["time_s"], ref_t, row["cost"],
                     ref_j, row["refly_cost"], worst,
                     *("—" if c.get(k) is None else c[k] for k in ("zone_incursion_ft", "temperature_excess_R",
                                                                   "alpha_excess_rad", "elevon_rate_max_rad_s")),
                     verdict, row["stop_reason"]])
    show_table(f"Table 4.2 ({variant} variant): DPIP solutions; re-flown through the panel model",
               cols, body, "{:.4g}", keys=2)
    console.print("Re-flown through the panel model and sampled 20 times per node interval; the verdict is "
                  "continuous within 10 ft, 0.5 R and 1e-4 rad (and the flyable OCP 1's elevon-rate bound).")
