"""The report's closed-loop section: guidance under dispersions, closed loop beside open loop."""

from __future__ import annotations

from hvtfc.report.catalogue import FigureSet
from hvtfc.report.document import Col, NotRun, Para, Section, Table


def _rows(s: dict) -> list[dict]:
    rows = []
    for kind, label in (("closed_loop", "closed loop"), ("open_loop", "open loop")):
        f = s.get(kind) or {}
        for name, st in (f.get("terminal_error") or {}).items():
            rows.append({"flight": label, "error": name, **st, "completed": f.get("completed"),
                         "zone": f.get("worst_zone_incursion_ft"), "temp": f.get("worst_temperature_excess_R")})
    return rows


def section_closed_loop(art, cfg, figs: FigureSet, missing: dict) -> Section:
    """The Monte Carlo's summary table and its three figures.

    Args:
        art: the closed-loop stage's artifact (None: not run).
        cfg: the loaded config.
        figs: the :class:`~hvtfc.report.catalogue.FigureSet` of the page.
        missing: ``{stage: why}`` of the inputs that are missing.
    """
    from hvtfc.report.figures_closed_loop import FIGURES, closed_loop_figures

    s = Section("closed-loop", "Closed-loop guidance under dispersions (beyond the thesis)")
    if art is None:
        s.items.append(NotRun("the closed-loop Monte Carlo", missing.get("closed-loop", "stage `closed-loop` not run")))
        return s
    m = art.meta
    sm = m.get("summary") or {}
    c = cfg.closed_loop
    t = sm.get("replan_time_s") or {}
    s.items.append(Para(
        f"OCP {sm.get('problem')} re-planned every {c.replan_s:g} s with the TFC surrogate over the remaining "
        f"horizon (warm-started from the previous plan shifted in time) while the direct panel model, "
        f"dispersed per case, flies ({c.plant} plant). {sm.get('cases')} cases, success rate "
        f"{100 * sm.get('success_rate', 0):.1f} %; re-plan solve time p50 "
        f"{1e3 * (t.get('p50') or 0):.1f} ms, p95 {1e3 * (t.get('p95') or 0):.1f} ms, max "
        f"{1e3 * (t.get('max') or 0):.1f} ms over {t.get('count', 0)} re-plans; "
        f"{sm.get('replan_fallbacks', 0)} re-plans needed their fallback attempt, "
        f"{sm.get('replan_failures', 0)} failed (the vehicle flew the last good plan on; "
        f"a case with a failed re-plan counts as failed)."))
    s.items.append(Table(
        "table-closed-loop", "Extra", "Terminal errors and margins, closed loop beside open loop",
        "Statistics of |error| against the targets (the nominal plan's final altitude and velocity; OCP 1: "
        "α_ref) over the cases whose flight completed; the worst zone incursion is sampled at every plant "
        "step (between the nodes too); the T_max excess is over ocp3.t_limit.",
        [Col("flight", "flight"), Col("error", "error"), Col("median", "median", "num", "ours"),
         Col("p95", "p95", "num", "ours"), Col("max", "max", "num", "ours"),
         Col("completed", "completed"), Col("worst zone incursion [ft]", "zone", "num", "ours"),
         Col("worst T_max excess [R]", "temp", "num", "ours")],
        _rows(sm),
        [f"case {p['case']}: {p['error']}" for p in sm.get("per_case", []) if p.get("error")][:20],
    ))
    figs.draw("closed-loop", FIGURES, lambda: closed_loop_figures(cfg, art, figs.folder))
    s.items += figs.many(list(FIGURES))
    return s
