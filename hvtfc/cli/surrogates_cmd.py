"""Surrogate stages from the shell: build-mesh, fit-xi, build-lookup, compare."""

from __future__ import annotations

import typer

from hvtfc.cli.aero_cmd import AERO_UNITS
from hvtfc.cli.app import app
from hvtfc.cli.common import console, print_json, run_stage_cli, show_table, state
from hvtfc.errors import InputError

#: units of compare's JSON keys (the thesis_* columns share their column's unit).
COMPARE_UNITS = {
    "samples": "1", "basis": "1", "manifolds": "1", "bytes": "B", "time_s": "s", "thesis_time_s": "s",
    **{f"{p}{k}_mae": u for k, u in (("lift", "lbf/ft"), ("drag", "lbf/ft"), ("moment", "ft*lbf/ft"))
       for p in ("", "thesis_")},
}


@app.command("build-mesh")
def build_mesh():
    """Panel-method values on the Chebyshev–Gauss–Lobatto meshes (full state, trimmed, four input)."""
    run_stage_cli("build-mesh")


@app.command("fit-xi")
def fit_xi(
    basis: int = typer.Option(None, "--basis", help="N_L (basis functions, a count in [1, 30]) for every input "
                              "of every fit [default: the config's per-input values]."),
):
    """TFC weights ξ for every output of every mesh (needs build-mesh)."""
    if basis is not None and not 1 <= basis <= 30:
        raise InputError(f"--basis {basis} must lie in [1, 30]")
    r = run_stage_cli("fit-xi", {"basis": basis} if basis is not None else {})
    rows = []
    for name in ("full", "temperature", "trimmed", "four"):
        m = r.artifact.meta[name]
        for out, rmax in m["residual_max"].items():
            unit = AERO_UNITS.get(out, "-")
            rows.append([name, "×".join(map(str, m["basis"])), m["manifolds"], out, unit, rmax, m["residual_rms"][out]])
    if not state().quiet:
        show_table("fit residuals at the collocation points (in the output's unit)",
                            ["fit", "basis", "manifolds", "output", "unit", "max", "RMS"], rows, keys=1)


@app.command("build-lookup")
def build_lookup():
    """Evenly spaced lookup tables: four-input, Mach, and trimmed."""
    run_stage_cli("build-lookup")


@app.command()
def compare(json_out: bool = typer.Option(False, "--json", help="Print Tables 3.3 and 3.4 as JSON.")):
    """Tables 3.3 and 3.4: accuracy and speed of every method on the test set (needs fit-xi, build-lookup)."""
    r = run_stage_cli("compare")
    meta = r.artifact.meta
    if json_out:
        t33 = ("basis", "manifolds", "bytes", "lift_mae", "thesis_lift_mae", "time_s", "thesis_time_s")
        t34 = ("method", "time_s", "thesis_time_s", "lift_mae", "thesis_lift_mae", "drag_mae", "thesis_drag_mae",
               "moment_mae", "thesis_moment_mae")
        print_json({
            "samples": meta["samples"],
            "table_3_3": [{k: row[k] for k in t33} for row in meta["table_3_3"]],
            "table_3_4": [{k: row[k] for k in t34} for row in meta["table_3_4"]],
            "temperature": meta["temperature"],
        }, units=COMPARE_UNITS)
        return
    rows = [[r_["basis"], r_["manifolds"], r_["bytes"], r_["lift_mae"], r_["thesis_lift_mae"], r_["time_s"], r_["thesis_time_s"]]
            for r_ in meta["table_3_3"]]
    show_table("Table 3.3: three-input TFC against N_L (thesis beside)",
                        ["N_L", "manifolds", "bytes [B]", "lift MAE [lbf/ft]", "thesis [lbf/ft]", "time [s]",
                         "thesis [s]"], rows, keys=1)
    cols = ["method", "time [s]", "thesis [s]", "lift MAE [lbf/ft]", "thesis [lbf/ft]", "drag MAE [lbf/ft]",
            "thesis [lbf/ft]", "moment MAE [ft*lbf/ft]", "thesis [ft*lbf/ft]"]
    rows = [[r_["method"], r_["time_s"], r_["thesis_time_s"], r_["lift_mae"], r_["thesis_lift_mae"],
             r_["drag_mae"], r_["thesis_drag_mae"], r_["moment_mae"], r_["thesis_moment_mae"]] for r_ in meta["table_3_4"]]
    show_table(f"Table 3.4: methods on {meta['samples']} test conditions (thesis beside)", cols, rows, keys=1)
    t = meta["temperature"]
    console.print(
        f"T_max error [R]: separate forward-panel fits MAE {t['separate_mae_R']:.3g}, max {t['separate_max_R']:.3g}; "
        f"one smooth fit MAE {t['smooth_mae_R']:.3g}, max {t['smooth_max_R']:.3g}; "
        f"near the kink: {t['kink_separate_max_R']:.3g} vs {t['kink_smooth_max_R']:.3g}"
    )
