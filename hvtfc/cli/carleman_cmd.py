"""``hvtfc carleman``: the appendix's Carleman linearisation study."""

from __future__ import annotations

import typer

from hvtfc.cli.app import app
from hvtfc.cli.common import console, print_json, run_stage_cli, state, table
from hvtfc.errors import InputError

COLUMNS = ["approach", "eq.", "n", "m", "iterations", "time [s]", "× original", "cost [-]",
           "terminal error", "model term. err.", "max |Δx|", "max |Δu|", "converged"]


SHORT = {"original": "original", "bilinear": "1 bilinear", "lifted_controls": "2 lifted u",
         "feedback": "3 gain k'", "feedback_literal": "3, A.8 as printed"}


def _cells(r: dict) -> list:
    return [SHORT.get(r["approach"], r["approach"]), r["equation"], r["states"], r["controls"], r["iterations"], r["time_s"],
            r["time_ratio"], r["cost"], r["terminal_error"], r["model_terminal_error"],
            r["max_state_error"], r["max_control_error"], "yes" if r["converged"] else r["stop_reason"]]


def verdict(nr: dict) -> str:
    """The negative result in words: reproduced or not, and which approaches break it.

    Args:
        nr: the carleman artifact's negative-result record (``reproduced``, and
            ``slower``/``less_accurate`` mapping each approach to a bool).
    """
    def which(key: str, word: str) -> str:
        names = [SHORT.get(k, k) for k, v in nr[key].items() if not v]
        return f"{', '.join(names)} not {word}" if names else ""

    if nr["reproduced"]:
        return "reproduced: every Carleman approach is slower and less accurate than the original"
    why = "; ".join(w for w in (which("slower", "slower"), which("less_accurate", "less accurate")) if w)
    return f"NOT reproduced ({why})"


@app.command()
def carleman(
    json_out: bool = typer.Option(False, "--json", help="Print the table as JSON."),
    repeats: int = typer.Option(None, "--repeats", help="Solves per problem, a count in [1, 100]; the fastest "
                                "time is reported [default: 3]."),
):
    """The appendix: the scalar OCP (A.7) by DPIP, original and Carleman-embedded (A.3, A.4, A.6)."""
    options = {}
    if repeats is not None:
        if not 1 <= repeats <= 100:
            raise InputError(f"--repeats {repeats} must lie in [1, 100]")
        options["repeats"] = repeats
    r = run_stage_cli("carleman", options)
    meta = r.artifact.meta
    from hvtfc.report.figures_carleman import FIGURE, carleman_figure

    figure = carleman_figure(r.artifact, state().artifacts / "figures" / FIGURE)
    if json_out:
        print_json({"spec": meta["spec"], "rows": meta["rows"], "a8_literal": meta["a8_literal"],
                    "negative_result": meta["negative_result"], "verdict": verdict(meta["negative_result"])},
                   units={"time_s": "s", "time_ratio": "1", "cost": "1", "cost_replay": "1", "terminal_error": "1",
                          "model_terminal_error": "1", "max_state_error": "1", "max_control_error": "1",
                          "kkt_error": "1"})
        return
    if state().quiet:
        return
    s = meta["spec"]
    title = (f"Appendix: x' = x + εx² + u, ε = {s['epsilon']:g}, order {s['order']}, "
             f"{s['nodes']} nodes (errors against the original solution)")
    t = table(title, COLUMNS, [_cells(row) for row in meta["rows"]])
    t.add_section()
    t.add_row(*[c if isinstance(c, str) else (f"{c:.5g}" if isinstance(c, float) else str(c))
                for c in _cells(meta["a8_literal"])])
    console.print(t)
    nr = meta["negative_result"]
    console.print(
        "terminal error: |x(tf) − xf| of the original system driven by the approach's control; "
        "model term. err.: |y1(tf) − xf| in the approach's own model; last row (not part of the "
        "study): Approach 3 with eq. A.8's penalty as printed, (k'−1)², instead of u² = (k'−1)²x².\n"
        f"negative result (every lifted system slower and less accurate): {verdict(nr)}"
    )
    if figure is not None:
        console.print(f"figure: {figure}")
