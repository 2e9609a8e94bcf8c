"""§4 of the report: Table 4.2, the re-flown solutions and Figures 4.1–4.5 from the solve-ocp stage."""

from __future__ import annotations

from hvtfc.report import formatting as fm
from hvtfc.report.catalogue import FigureSet
from hvtfc.report.document import Col, NotRun, Section, Table
from hvtfc.report.formatting import big_pct, isnum, num, pct, pct_diff, ratio, ratio_of, seconds
from hvtfc.report.sections.trajectories import with_thesis
from hvtfc.thesis import reference as tt
from hvtfc.thesis.refly import BETWEEN_NODES, NODES_ONLY, TOLERANCES

FIGURES = ("fig_4_1_ocp1.png", "fig_4_2_ocp2.png", "fig_4_3_ocp2_controls.png", "fig_4_4_ocp3.png",
           "fig_4_5_ocp3_temperature.png", "fig_ocp_convergence.png")


def _violations(v: dict | None) -> str:
    if not v:
        return "—"
    return "; ".join(f"{k} {num(x, 3) if isnum(x) else x}" for k, x in v.items())


def _rows_4_2(ocp, cfg) -> list[dict]:
    """Our solves, plus a 'not run' row for each of the thesis's we did not solve, with the thesis's numbers."""
    rows = [dict(r) for r in ocp.meta.get("table_4_2") or []]
    for r in rows:
        r.setdefault("variant", "thesis")
    rows = with_thesis(rows, tt.TABLE_4_2, lambda r: (r["problem"], r["aero"]),
                       lambda k: {"problem": k[0], "aero": k[1], "variant": "thesis",
                                  "stop_reason": f"not run (solve.aero = {list(cfg.solve.aero)})"
                                  if k[1] not in cfg.solve.aero else "not run (solve.problems)"})
    rows.sort(key=lambda r: (r["problem"], r["aero"] != "tfc", r["variant"] != "thesis"))
    for r in rows:
        th = tt.TABLE_4_2.get((r["problem"], r["aero"]), (None, None, None))
        if r["variant"] != "thesis":  # the thesis solved its own problem only: no thesis numbers here
            r["thesis_time_s"] = r["thesis_cost"] = r["thesis_iterations"] = None
        r.setdefault("thesis_time_s", th[0])
        r.setdefault("thesis_cost", th[1])
        r.setdefault("thesis_iterations", th[2])
        r["variant_cost_pct"] = pct_diff(r.get("cost"), r.get("thesis_variant_cost"))
        r["verdict"] = _verdict(r)
        r["time_ratio"] = ratio_of(r.get("time_s"), r["thesis_time_s"])
        r["cost_pct"] = pct_diff(r.get("cost"), r["thesis_cost"])
        its, th_its = r.get("iterations"), r["thesis_iterations"]
        r["iterations_diff"] = its - th_its if isnum(its) and isnum(th_its) else None
        if "violations" in r:
            r["violations_text"] = _violations({k: v for k, v in r["violations"].items() if v > 0}) \
                if any(v > 0 for v in r["violations"].values()) else "none"
    return rows


def _verdict(r: dict) -> str:
    """One verdict per solution from its continuous re-flight checks (issue 13)."""
    if "refly_status" not in r:
        return "—"
    if r.get("refly_status") != "completed":
        return "re-flight failed"
    if r.get("meets_constraints"):
        return "meets its constraints continuously"
    at_nodes = not any(v > 0 for k, v in (r.get("refly_violations") or {}).items() if k != BETWEEN_NODES)
    return NODES_ONLY if at_nodes else "violates its constraints at the nodes"


def _table_4_2(rows: list[dict], ran: set) -> Table:
    notes = [("The thesis could not solve OCP 3 with direct aerodynamics; that row has no thesis numbers. "
             "Its direct solves of OCPs 1 and 2 took about two hours each."),
             "Marked: more iterations (Δ = ours − thesis above 0) or a longer time than the thesis's."]
    if (3, "direct") in ran:
        notes.append("Our direct OCP 3 is an extra: the thesis did not get a solution.")
    return Table(
        "table-4-2", "Table 4.2", "DPIP solves of the three OCPs",
        "Each OCP solved by DPIP with TFC or direct panel-method aerodynamics, in two variants: "
        "thesis (the problem as the thesis states it, constraints at the nodes) and flyable (every "
        "path constraint also between the nodes; OCP 1's elevon rate bounded). Iterations: DPIP "
        "iterations over all barrier steps; cost: the objective at the solution; Δ variant: the cost "
        "the flyable variant pays over the thesis variant; violations: each "
        "constraint's worst violation at the nodes in its own unit (alpha_rad, mach, no_fly_ft, "
        "temperature_R; none when feasible); verdict: from the re-flight through the panel model "
        "checked continuously (20 samples per interval; within "
        f"{TOLERANCES['zone_incursion_ft']:g} ft, {TOLERANCES['temperature_excess_R']:g} R, "
        f"{TOLERANCES['alpha_excess_rad']:g} rad; the flyable OCP 1 also its elevon-rate bound).",
        [Col("OCP", "problem"), Col("aero", "aero"), Col("variant", "variant"), Col("converged", "converged"),
         Col("stop", "stop_reason"),
         Col("ours", "iterations", "num", "ours", "iterations"),
         Col("thesis", "thesis_iterations", "num", "thesis", "iterations"),
         Col("Δ", "iterations_diff", fm.count_diff, "diff", "iterations", fm.more_than_thesis),
         Col("ours", "time_s", seconds, "ours", "time"),
         Col("thesis", "thesis_time_s", seconds, "thesis", "time"),
         Col("ours / thesis", "time_ratio", ratio, "diff", "time", fm.worse_than_thesis),
         Col("ours", "cost", "num", "ours", "cost J"),
         Col("thesis", "thesis_cost", "num", "thesis", "cost J"),
         Col("Δ", "cost_pct", pct, "diff", "cost J", big_pct(10.0)),
         Col("Δ variant", "variant_cost_pct", pct, "diff", "cost J"),
         Col("violations", "violations_text"),
         Col("verdict", "verdict")],
        rows, notes,
    )


def _terminal_text(err) -> str:
    if not err:
        return "—"
    names = ("x ft", "z ft", "θ rad", "α rad", "v ft/s", "Q rad/s")
    return "; ".join(f"{n.split()[0]} {num(e, 2)} {n.split()[1]}" for n, e in zip(names, err, strict=False))


def _refly_table(checks: list[dict]) -> Table:
    for r in checks:
        # the re-flown cost is a check for OCP 1 only (OCP 2 and 3's cost is the controls' alone)
        r["refly_pct"] = pct_diff(r.get("refly_cost"), r.get("cost")) if r["problem"] == 1 else None
        viol = dict(r.get("refly_violations") or {})
        viol.pop(BETWEEN_NODES, None)
        r["viol_text"] = _violations(viol) if viol else "—"
        c = r.get("refly_checks") or {}
        for k in ("zone_incursion_ft", "temperature_excess_R", "alpha_excess_rad", "elevon_rate_max_rad_s"):
            r[k] = c.get(k)
        r["terminal_text"] = _terminal_text(r.get("refly_terminal_error")) if r["problem"] != 1 else "—"
    return Table(
        "table-refly", "Extra", "Solutions re-flown through the panel model, checked continuously",
        "Each solution's controls flown again through the direct panel model with the adaptive "
        "integrator (zero-order hold between nodes) and sampled 20 times per node interval. "
        "Violations at the nodes are in the units their names end with (ft, rad, R; mach is "
        "dimensionless), as the thesis defines its constraints (docs/model.md §10). The continuous "
        "checks: the deepest no-fly incursion [ft], the largest T_max excess over its limit [R] and "
        "α excess over its bounds [rad] anywhere on the sampled flight, and the largest elevon rate "
        "[rad/s] (OCP 1: node to node of the held commands; OCP 2 and 3: of the trimmed elevon along "
        "the flight). The re-flown cost is a check for OCP 1 only (the cost of OCP 2 and 3 depends "
        "on the controls alone, so it equals DPIP's by construction); for OCP 2 and 3 the re-flown "
        "terminal state's difference from DPIP's is shown instead.",
        [Col("OCP", "problem"), Col("aero", "aero"), Col("variant", "variant"), Col("re-flight", "refly_status"),
         Col("DPIP", "cost", "num", "ours", "cost J"), Col("re-flown", "refly_cost", "num", "ours", "cost J"),
         Col("Δ", "refly_pct", pct, "diff", "cost J", big_pct(5.0)),
         Col("terminal state re-flown − DPIP", "terminal_text"),
         Col("worst violations at the nodes", "viol_text"),
         Col("zone incursion [ft]", "zone_incursion_ft", "num"),
         Col("T excess [R]", "temperature_excess_R", "num"),
         Col("α excess [rad]", "alpha_excess_rad", "num"),
         Col("elevon rate [rad/s]", "elevon_rate_max_rad_s", "num"),
         Col("verdict", "verdict")],
        checks,
    )


def section_ocp(ocp, cfg, figs: FigureSet, missing: dict) -> Section:
    """Table 4.2 (our solves beside the thesis's), the re-flight table and Figures 4.1–4.5.

    Args:
        ocp: the solve-ocp artifact's data.
        cfg: the loaded config.
        figs: the :class:`~hvtfc.report.catalogue.FigureSet` of the page.
        missing: ``{stage: why}`` of the inputs that are missing.
    """
    from hvtfc.report.figures_ocp import figure_names, ocp_figures

    s = Section("ocp", "4. Optimal control by DPIP")
    if ocp is None:
        s.items.append(NotRun("Table 4.2, Figures 4.1–4.5", missing.get("solve-ocp", "stage `solve-ocp` not run")))
        return s
    figs.draw("solve-ocp", figure_names(ocp), lambda: ocp_figures(cfg, ocp, figs.folder))
    ran = {(r["problem"], r["aero"]) for r in ocp.meta.get("table_4_2") or []}
    rows = _rows_4_2(ocp, cfg)
    s.items.append(_table_4_2(rows, ran))
    checks = [r for r in rows if "refly_status" in r]
    if checks:
        s.items.append(_refly_table(checks))
    s.items += figs.many(FIGURES)
    return s
