"""``solve-ocp``'s user problems (a thesis preset changed by options) and its table exports.

A user problem never touches the pipeline's artifact: it is solved directly
(:func:`hvtfc.thesis.spec.solve_problem`), printed, and written to ``--output``.
"""

from __future__ import annotations

import math
from pathlib import Path

from hvtfc.cli.common import config, console, info, print_json, state, table, write_json_output
from hvtfc.errors import InputError

#: the solve-ocp options that make a user problem
USER_OPTIONS = ("--start", "--tf", "--nodes", "--target", "--bound", "--set", "--guess")


def _pairs(text: str | None, option: str) -> dict[str, str]:
    """``"a=1,b=2"`` -> ``{"a": "1", "b": "2"}`` (one-line error naming the option otherwise)."""
    if text is None:
        return {}
    out = {}
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        name, eq, value = part.partition("=")
        if not eq or not name.strip() or not value.strip():
            raise InputError(f"{option} {text!r}: give name=value pairs separated by commas")
        out[name.strip()] = value.strip()
    return out


def _number(text: str, option: str, name: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"{option} {name}={text!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{option} {name}={text!r} must be finite")
    return v


def _bounds(text: str | None) -> dict[str, tuple[float | None, float | None]]:
    out = {}
    for name, value in _pairs(text, "--bound").items():
        lo, colon, hi = value.partition(":")
        if not colon:
            raise InputError(f"--bound {name}={value!r}: give LO:HI (either may be empty)")
        out[name] = (_number(lo, "--bound", name) if lo.strip() else None,
                     _number(hi, "--bound", name) if hi.strip() else None)
    return out


def build_spec(preset: int, start, tf, nodes, target, bound, settings, guess):
    """The :class:`~hvtfc.thesis.spec.ProblemSpec` the options describe.

    Args:
        preset: the thesis problem it starts from, 1, 2 or 3.
        start: ``--start``, the start state ``x,z,θ,α,v[,Q]`` [ft, ft, rad, rad, ft/s, rad/s]
            (None: the config's simulation start).
        tf: ``--tf``, the horizon [s] (None: the preset's).
        nodes: ``--nodes``, the node count (None: the preset's).
        target: ``--target``, final-state targets ``name=value,...`` in the states' units
            (z [ft], v [ft/s], alpha [rad], ...).
        bound: ``--bound``, path limits ``name=LO:HI,...`` in the states' units (or mach [-]).
        settings: ``--set``, keys of the preset's config section ``name=value,...``.
        guess: ``--guess``, a CSV or HDF5 table of initial controls (None: the preset's guess).
    """
    from hvtfc.cli.simulate_cmd import _start
    from hvtfc.thesis.spec import ProblemSpec, configured

    model = "full-state" if preset == 1 else "zero-moment"
    x0 = tuple(_start(config(), model, start)) if start is not None else None
    if guess is not None and not Path(guess).is_file():
        raise InputError(f"--guess {guess} does not exist (a CSV or HDF5 table of controls)")
    spec = ProblemSpec(
        preset=preset, start=x0, tf=tf, nodes=nodes,
        settings={k: _number(v, "--set", k) for k, v in _pairs(settings, "--set").items()},
        targets={k: _number(v, "--target", k) for k, v in _pairs(target, "--target").items()},
        bounds=_bounds(bound), initial_guess=guess,
    )
    configured(spec, config())  # unknown --set keys fail here, before any model is loaded
    return spec


def solve_user(spec, aero_name: str, hessian, output: Path | None, json_out: bool) -> None:
    """Solve one user problem, print its summary (or JSON), write ``--output``.

    Args:
        spec: the problem (:func:`build_spec`).
        aero_name: the aerodynamic model it is solved with (``"tfc"``, ``"lookup"``, ...).
        hessian: ``"full"``, ``"gauss-newton"`` or None (the config's per problem).
        output: the table of its nodes to write (None: none).
        json_out: print one JSON object instead of the table.
    """
    from hvtfc.cli.common import progress_bar
    from hvtfc.io import write_table
    from hvtfc.pipeline.aero_loading import load_aero
    from hvtfc.thesis.spec import solve_problem, spec_table

    cfg = config()
    aero = load_aero(aero_name, cfg, state().artifacts, outside="extrapolate")
    with progress_bar(f"user problem (OCP {spec.preset} preset, {aero_name})") as update:
        update("solving", 0.0)
        sol = solve_problem(spec, cfg, aero, hessian=hessian)
        update("done", 1.0)
    rows, units = spec_table(spec, cfg, sol, aero)
    summary = {"preset": spec.preset, "aero": aero_name, "converged": sol.converged,
               "stop_reason": sol.stop_reason, "iterations": sol.result.iterations,
               "time_s": sol.time_s, "cost": sol.result.cost, "violations": sol.violations}
    doc = {**summary, "units": units, "nodes": rows}
    if output is not None:  # .json: the document --json prints; .csv, .h5: the unit-labelled table
        if output.suffix.lower() == ".json":
            write_json_output(output, doc)
        else:
            write_table(rows, output, units)
        info(f"wrote {len(rows)} nodes to {output}")
    if json_out:
        print_json(doc)
        return
    if not state().quiet:
        worst = ", ".join(f"{k} {v:.3g}" for k, v in sol.violations.items() if v > 0) or "none"
        console.print(table(f"User problem (OCP {spec.preset} preset)",
                            ["aero", "converged", "iterations", "time [s]", "cost J", "violation", "stop reason"],
                            [[aero_name, "yes" if sol.converged else "NO", sol.result.iterations, sol.time_s,
                              sol.result.cost, worst, sol.stop_reason]], "{:.4g}"))


def _solve_rows(cfg, artifact, p: int, a: str, prefix: str | None = None):
    import numpy as np

    from hvtfc.physics import atmosphere_from_config
    from hvtfc.thesis.export import limit_columns, solution_table

    g = artifact.group(prefix or f"ocp{p}/{a}")
    X = np.asarray(g["states"], dtype=float)
    mach = atmosphere_from_config(cfg).freestream(X[:, 1], X[:, 4]).mach
    return solution_table(p, g["times"], X, g["controls"], g["elevon"], g["t_max"], mach,
                          limit_columns(cfg, p, X))


def artifact_columns(artifact, solve: str | None) -> tuple[dict, str]:
    """Columns of one solve (``ocp<p>/<aero>``, default the first) of a solve-ocp artifact, and its label.

    Args:
        artifact: the solve-ocp artifact.
        solve: ``--solve``, the solve's label ``ocp<p>/<aero>`` (None: the first).
    """
    import numpy as np

    solves = [f"ocp{r['problem']}/{r['aero']}" for r in artifact.meta.get("table_4_2") or []]
    if not solves:
        raise InputError("the solve-ocp artifact holds no solution")
    pick = solve or solves[0]
    if pick not in solves:
        raise InputError(f"--solve {pick!r} is not in the file; it holds {', '.join(solves)}")
    p, a = int(pick[3]), pick.split("/")[1]
    rows, _ = _solve_rows(config(), artifact, p, a)
    cols = {k: np.array([np.nan if r[k] is None else r[k] for r in rows], dtype=float) for k in rows[0]}
    return cols, pick


def export_solves(artifact, rows_4_2: list[dict], output: Path) -> list[Path]:
    """The pipeline's solutions as tables: one file, or one per solve (``NAME.ocp<p>-<aero>.csv``) when several.

    A ``.json`` file is one ``hvtfc.solve-ocp/1`` document as a user problem's
    ``--json``: the solve's Table 4.2 identity and verdict, ``units`` and the
    ``nodes`` (the CSV's rows).

    Args:
        artifact: the solve-ocp artifact.
        rows_4_2: its Table 4.2 rows (each with ``problem``, ``aero`` and ``variant``).
        output: the table to write (CSV, HDF5 or JSON by its suffix).
    """
    from hvtfc.io import write_table

    written = []
    for row in rows_4_2:
        p, a, v = row["problem"], row["aero"], row.get("variant", "thesis")
        prefix = f"ocp{p}/{a}" if v == "thesis" else f"{v}/ocp{p}/{a}"  # the solve-ocp stage's layout
        rows, units = _solve_rows(config(), artifact, p, a, prefix)
        path = output if len(rows_4_2) == 1 else output.with_name(f"{output.stem}.ocp{p}-{a}{output.suffix}")
        if path.suffix.lower() == ".json":
            doc = {"problem": p, "aero": a, "variant": v, "converged": row.get("converged"),
                   "stop_reason": row.get("stop_reason"), "units": units, "nodes": rows}
            written.append(write_json_output(path, doc, schema="solve-ocp"))
        else:
            written.append(write_table(rows, path, units))
    return written
