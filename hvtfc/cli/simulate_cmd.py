"""``hvtfc simulate``: the thesis's trajectory scenarios, or one trajectory as a tool.

Scenario mode (the ``simulate`` pipeline stage, cached in
``<artifacts>/trajectories.h5``, figures in ``<artifacts>/figures/``)::

    hvtfc simulate [--scenario verification|method-error|dispersion|all] [--samples N] [--json]

Tool mode (one run, written to a table)::

    hvtfc simulate --model zero-moment|full-state --aero METHOD --control FILE|EXPR
                   --tf T [--start x,z,θ,α,v[,Q]] --output FILE
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer

from hvtfc.aero import registry
from hvtfc.cli.app import app
from hvtfc.cli.common import (
    SCHEDULER_HELP,
    WORKERS_HELP,
    config,
    console,
    err_console,
    info,
    parse_list,
    print_json,
    progress_bar,
    run_stage_cli,
    show_table,
    state,
    use_executor,
    write_json_output,
)
from hvtfc.errors import DomainError, InputError

SCENARIO_HELP = "Scenario mode: which of the thesis's scenarios to run."


def _suffix_units(rows: list[dict]) -> dict[str, str]:
    """Units of the scenario tables' keys, which end in theirs (``max_position_error_ft``, ``time_s``)."""
    suffixes = {"_ft": "ft", "_s": "s", "_R": "R", "_rad": "rad", "_fps": "ft/s"}
    return {k: u for r in rows for k in r for suf, u in suffixes.items() if k.endswith(suf)}


def _fmt(v, spec="{:.4g}"):
    return "—" if v is None else spec.format(v)


def _scenarios(scenario: str, samples: int | None, json_out: bool):
    from hvtfc.pipeline.stages_simulate import load_results
    from hvtfc.thesis.reference import TABLE_3_6
    from hvtfc.thesis.scenarios import SCENARIOS

    if scenario not in SCENARIOS:
        raise InputError(f"--scenario {scenario!r} is unknown; allowed: {', '.join(SCENARIOS)}")
    if samples is not None and samples < 1:
        raise InputError(f"--samples {samples} must be at least 1")
    cfg = config()
    options = {"scenario": scenario}
    if samples is not None:
        options["samples"] = int(samples)
    rr = run_stage_cli("simulate", options)
    res = load_results(rr.artifact)
    for note in res.notes:
        info(f"note: {note}")
    from hvtfc.report.figures_simulate import write_figures  # stages return data; the report draws

    figures = Path(state().artifacts) / "figures"
    write_figures(res, figures, cfg.simulation.feedback_gain)
    info(f"figures in {figures}")
    method_rows = [
        {**{k: r[k] for k in ("model", "method", "max_position_error_ft", "time_s", "status")},
         **dict(zip(("thesis_max_position_error_ft", "thesis_time_s"),
                    TABLE_3_6.get((r["model"], r["method"]), (None, None))))}
        for r in res.method_rows
    ]
    if json_out:
        units = _suffix_units([*method_rows, *res.verification_rows, res.dispersion_summary or {}])
        if scenario == "method-error":
            print_json({"method_error": method_rows}, units=units)
        else:
            print_json({
                "method_error": method_rows,
                "verification": res.verification_rows,
                "dispersion": res.dispersion_summary,
                "notes": res.notes,
            }, units=units)
        return
    if res.verification_rows:
        cols = ["vehicle", "Q profile", "full-state run", "max error [ft]", "final error [ft]",
                "reached [s]", "status"]
        rows = [[r["vehicle"], r["profile"], r["run"], r["max_position_error_ft"],
                 r["final_position_error_ft"], r["t_final_s"], r["status"]]
                for r in res.verification_rows]
        show_table(
            "Table 2.4 runs: full-state replay of δe_trim vs the zero-moment run (panel method)",
            cols, rows, "{:.4g}", keys=2,
        )
        for r in res.verification_rows:
            if r["status"] != "completed":
                console.print(f"  {r['vehicle']} {r['profile']} {r['run']}: {r['message']}")
    if res.method_rows:
        cols = ["model", "method", "max error [ft]", "thesis [ft]", "time [s]", "thesis [s]",
                "status"]
        rows = []
        for r in res.method_rows:
            th_err, th_time = TABLE_3_6.get((r["model"], r["method"]), (None, None))
            rows.append([r["model"], r["method"], r["max_position_error_ft"], th_err,
                         r["time_s"], th_time, r["status"]])
        show_table(
            "Table 3.6: maximum position error against the panel method and computation time",
            cols, rows, "{:.4g}", keys=2,
        )
    if res.dispersion_summary:
        d = res.dispersion_summary
        cols = ["samples", "completed", "final x mean [ft]", "final x std [ft]",
                "final z mean [ft]", "final z std [ft]", "max deviation [ft]", "time [s]"]
        rows = [[d["samples"], d["completed"], d["final_x_mean_ft"], d["final_x_std_ft"],
                 d["final_z_mean_ft"], d["final_z_std_ft"], d["max_deviation_ft"], d["time_s"]]]
        show_table("Dispersion: zero-moment runs from dispersed starts (batch RK4)",
                            cols, rows, "{:.5g}", keys=2)
        if d.get("first_stop"):
            console.print(f"  first stopped run: {d['first_stop']}")


TABLE_SUFFIXES = (".csv", ".h5", ".hdf5")


def _is_control_file(spec: str) -> bool:
    """Whether ``--control`` names a table file rather than an expression of t.

    A table extension means a file; a string that cannot be a path (a NUL, a
    name longer than 255 bytes, as a long expression is) is an expression
    without asking the file system; otherwise an existing file is a file.
    """
    path = Path(spec)
    if path.suffix.lower() in TABLE_SUFFIXES:
        return True
    if "\0" in spec or any(len(part.encode("utf-8", "surrogateescape")) > 255 for part in path.parts):
        return False
    try:
        return path.is_file()
    except (OSError, ValueError):  # not a name this file system can hold: an expression
        return False


def _control(spec: str | None, control_file: Path | None, hold: bool, hold_last: bool, model: str, tf: float):
    from hvtfc.io import read_columns
    from hvtfc.simulate import TimeControl, control_from_columns, parse_expression

    if spec is not None and control_file is not None:
        raise InputError("give --control or --control-file, not both")
    if control_file is None and not _is_control_file(spec):
        unit = "rad" if model == "full-state" else "rad/s"
        return TimeControl(parse_expression(spec), f"{spec} [{unit}]")
    path = Path(control_file if control_file is not None else spec)
    ctrl = control_from_columns(read_columns(path), "hold" if hold else "linear", str(path))
    t0, t1 = float(ctrl.t[0]), float(ctrl.t[-1])
    if t0 > 0.0:
        raise InputError(f"control table {path} starts at t = {t0:g} s, after the start (t = 0 s)")
    if t1 < tf and not hold_last:
        raise InputError(
            f"control table {path} ends at t = {t1:g} s, before --tf {tf:g} s: extend it, or give "
            "--hold-last to hold its last value to the end"
        )
    return ctrl


#: longest --tf [s] of one tool-mode run (the config's simulation.*_tf range).
TF_MAX = 1e5
#: --start limits beside the atmosphere's altitude range: ``|θ|`` [rad], ``|α|`` [rad], ``|Q|`` [rad/s], highest Mach.
START_LIMITS = {"theta": 3.2, "alpha": 1.5, "q": 10.0}
START_MACH_MAX = 50.0


def _start(cfg, model: str, start: str | None) -> list[float]:
    """The start state: the config's, or ``--start`` checked against the physical limits."""
    from hvtfc.physics import atmosphere_from_config
    from hvtfc.thesis.scenarios import start_state

    x0 = start_state(cfg, model)
    if start is None:
        return x0
    vals = parse_list(start, "start")
    n = len(x0)
    if len(vals) == 5 and n == 6:
        vals = vals + [0.0]
    if len(vals) == 6 and n == 5:
        raise InputError("--start: the zero-moment model has 5 states (x,z,theta,alpha,v); "
                         "Q is its control")
    if len(vals) != n:
        raise InputError(f"--start needs {n} values for the {model} model, got {len(vals)}")
    names = ("x", "z", "theta", "alpha", "v", "q")[:n]
    x = dict(zip(names, vals))
    if not all(math.isfinite(v) for v in vals):
        raise InputError(f"--start {start!r}: every value must be finite")
    atm = atmosphere_from_config(cfg)
    if not atm.z_min_ft <= x["z"] <= atm.z_max_ft:
        raise DomainError(f"--start z = {x['z']:g} ft is outside the atmosphere's range "
                          f"[{atm.z_min_ft:g}, {atm.z_max_ft:g}] ft")
    for name, lim in START_LIMITS.items():
        if name in x and abs(x[name]) > lim:
            unit = "rad/s" if name == "q" else "rad"
            hint = "; angles are radians" if name != "q" else ""
            raise DomainError(f"--start {name} = {x[name]:g} {unit} is outside [{-lim:g}, {lim:g}] {unit}{hint}")
    mach = float(x["v"] / atm.speed_of_sound(x["z"]))  # (no dynamic pressure: v² may overflow)
    if not 0 < x["v"] or mach > START_MACH_MAX:
        raise DomainError(f"--start v = {x['v']:g} ft/s must be > 0 and at most Mach {START_MACH_MAX:g} "
                          f"(Mach {mach:.4g} at z = {x['z']:g} ft)")
    return vals


def _tool(model, method, control, tf, start, output, vehicle, integrator, hold, json_out,
          control_file=None, hold_last=False):
    from hvtfc.dynamics import MODELS
    from hvtfc.io import write_table
    from hvtfc.pipeline.aero_loading import aero_model
    from hvtfc.simulate import INTEGRATORS
    from hvtfc.thesis.scenarios import run_model

    if model not in MODELS:
        raise InputError(f"--model {model!r} is unknown; allowed: {', '.join(MODELS)}")
    if method in registry.METHODS and not registry.method(method).serves(model):
        raise InputError(f"--aero {method} has no {model} model; use "
                         f"{', '.join(registry.names(model))}")
    if integrator not in INTEGRATORS:
        raise InputError(f"--integrator {integrator!r} is unknown; allowed: {', '.join(INTEGRATORS)}")
    if control is None and control_file is None:
        raise InputError("--control is required with --model (a CSV/HDF5 file or an expression of t)")
    if tf is None:
        raise InputError("--tf (final time, seconds, > 0) is required with --model")
    if not 0 < tf <= TF_MAX:  # also NaN and inf
        raise InputError(f"--tf {tf:g} must be a final time > 0 and at most {TF_MAX:g} s")
    if output is None and not json_out:
        raise InputError("give --output FILE (.csv, .h5 or .json) or --json")
    cfg = config()
    if vehicle not in cfg.vehicle.s_cg:
        raise InputError(f"--vehicle {vehicle!r} is unknown; allowed: {', '.join(cfg.vehicle.s_cg)}")
    x0 = _start(cfg, model, start)
    from hvtfc._memory import check_fits
    from hvtfc.thesis.scenarios import model_dt

    steps = tf / model_dt(cfg, model) + 1  # one output row (~1.2 KB with its arrays) per RK4 step
    check_fits(f"--tf {tf:g}", 1.2e3 * steps, "shorten --tf")
    ctrl = _control(control, control_file, hold, hold_last, model, tf)
    aero = aero_model(cfg, method, vehicle, state().artifacts)
    with progress_bar(f"{model} ({method})") as update:
        run = run_model(cfg, model, aero, ctrl, tf, x0=x0, integrator=integrator, progress=update)
    if run.t.size == 0:
        raise DomainError(f"{model} run: the start state is outside the domain ({run.message})")
    rows = []
    for i, t in enumerate(run.t):
        row = {"t": float(t)}
        row.update({name: float(run.states[i, j]) for j, name in enumerate(run.state_names)})
        row.update({name: float(run.controls[i, j]) for j, name in enumerate(run.control_names)})
        if model == "zero-moment":
            row["trimmed_elevon"] = float(run.elevon[i])
        row["t_max"] = float(run.t_max[i])
        row["mach"] = float(run.mach[i])
        rows.append(row)
    units = {"t": "s", "trimmed_elevon": "rad", "t_max": "R", "mach": "1",
             **dict(zip(run.state_names, run.state_units)),
             **dict(zip(run.control_names, run.control_units))}
    doc = {"completed": bool(run.completed), "message": run.message, "integrator": run.integrator,
           "state_names": list(run.state_names), "control_names": list(run.control_names), "rows": rows}
    if output is not None:  # .json: the document --json prints; .csv, .h5: the unit-labelled table
        if output.suffix.lower() == ".json":
            write_json_output(output, doc, units=units)
        else:
            write_table(rows, output, units)
        info(f"wrote {len(rows)} nodes to {output} ({run.integrator}, {run.wall_time:.2f} s)")
    if json_out:
        print_json(doc, units=units)
    if not run.completed:
        err_console.print(f"warning: {model} run {run.message}", markup=False, highlight=False, soft_wrap=True)


Opt = typer.Option


@app.command()
def simulate(
    scenario: Annotated[str, Opt(metavar="verification|method-error|dispersion|all",
                                 help=SCENARIO_HELP)] = "all",
    samples: Annotated[
        int | None, Opt(help="Scenario mode: dispersion sample count, ≥ 1 [default: the config's].")
    ] = None,
    workers: Annotated[int | None, Opt("--workers", "-w", help="Scenario mode: " + WORKERS_HELP.replace(
        "the batch", "the dispersion batch"))] = None,
    scheduler: Annotated[str | None, Opt("--scheduler", help="Scenario mode: " + SCHEDULER_HELP.replace(
        "the batch", "the dispersion batch"))] = None,
    json_out: Annotated[bool, Opt("--json", help="Both modes: print one JSON object on stdout.")] = False,
    model: Annotated[
        str | None, Opt(metavar="zero-moment|full-state",
                        help="Tool mode (selects it): the equations of motion of one run.")
    ] = None,
    aero: Annotated[
        str, Opt(metavar="direct|lookup4|lookup-mach|tfc|tfc4", help="Tool mode: aerodynamic model.")
    ] = "direct",
    control: Annotated[str | None, Opt(
        help="Tool mode: CSV/HDF5 with columns t and the control, or an expression of t "
        "such as '0.01*cos(pi*t/30)' (δe [rad] for full-state, Q [rad/s] for zero-moment)."
    )] = None,
    tf: Annotated[float | None, Opt(help=f"Tool mode: final time [s], in (0, {TF_MAX:g}].")] = None,
    start: Annotated[str | None, Opt(
        help="Tool mode: start state x,z,theta,alpha,v[,Q] [ft, ft, rad, rad, ft/s, rad/s] "
        "[default: simulation.start]."
    )] = None,
    output: Annotated[
        Path | None, Opt("--output", "-o", help="Tool mode: .csv (unit-labelled header, 'z [ft]'), .h5 "
                                   "(a units attribute per column) or .json (the --json document).")
    ] = None,
    vehicle: Annotated[str, Opt(metavar="stable|unstable", help="Tool mode: centre-of-mass variant.")] = "stable",
    integrator: Annotated[
        str, Opt(metavar="rk4|RK45|DOP853|RK23", help="Tool mode: rk4 (fixed step) or RK45, DOP853, RK23 (adaptive).")
    ] = "rk4",
    hold: Annotated[bool, Opt(
        "--hold", help="Tool mode: hold tabulated controls over each interval (OCP "
        "convention) instead of interpolating linearly."
    )] = False,
    control_file: Annotated[Path | None, Opt(
        "--control-file", help="Tool mode: CSV/HDF5 control table (instead of --control), "
        "read as a file whatever its name."
    )] = None,
    hold_last: Annotated[bool, Opt(
        "--hold-last", help="Tool mode: a control table that ends before --tf holds its last "
        "value to the end (without it, that is an error)."
    )] = False,
):
    """Simulate trajectories: the thesis's scenarios (Tables 2.4, 3.5, 3.6) or one run.

    Two modes. Scenario mode (no --model; options --scenario, --samples, --workers, --scheduler):
    runs the 'simulate' stage (cached in trajectories.h5) and prints the tables beside the thesis's;
    a dispersion batch of executor.dispersion_min_samples or more runs on Dask, in chunks of
    simulation.dispersion.chunk_samples (the same results wherever it runs). Tool mode
    (--model and the options marked 'Tool mode'): flies one trajectory and writes it to
    --output. A run that leaves a model's domain (alpha limit, Mach range, untrimmable) stops
    there and keeps what it computed.

    \b
    Examples:
      hvtfc simulate --scenario method-error
      hvtfc simulate --model full-state --control '0.01*cos(pi*t/30)' --tf 60 -o run.csv
      hvtfc simulate --model zero-moment --aero tfc --control 0 --tf 30 --json
    """
    if model is not None:
        for name, val in (("--workers", workers), ("--scheduler", scheduler)):
            if val is not None:
                raise InputError(f"{name} belongs to scenario mode (the dispersion batch): drop --model")
        _tool(model, aero, control, tf, start, output, vehicle, integrator, hold, json_out,
              control_file, hold_last)
        return
    for name, val in (("--control", control), ("--control-file", control_file), ("--tf", tf),
                      ("--start", start), ("--output", output)):
        if val is not None:
            raise InputError(f"{name} belongs to tool mode: give --model too")
    use_executor(workers, scheduler)
    _scenarios(scenario, samples, json_out)
