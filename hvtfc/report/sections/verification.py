"""§2.5 of the report: the zero-moment model's verification (Figures 2.10–2.13) from the simulate stage."""

from __future__ import annotations

from hvtfc.report.catalogue import FigureSet
from hvtfc.report.document import Col, NotRun, Section, Table

PREFIXES = ("fig_2_10_", "fig_2_11_", "fig_2_12_", "fig_2_13_")


def section_verification(sim, trajectories, figs: FigureSet, missing: dict, gain: float | None = None) -> Section:
    """The verification table and Figures 2.10–2.13 (``gain``: the α feedback gain K [rad/rad]).

    Args:
        sim: the simulate artifact's data.
        trajectories: the stored trajectories by name.
        figs: the :class:`~hvtfc.report.catalogue.FigureSet` of the page.
        missing: ``{stage: why}`` of the inputs that are missing.
        gain: the α feedback gain K [rad/rad].
    """
    from hvtfc.report.figures_simulate import FIGURES, verification_figures

    s = Section("verification", "2.5 Zero-moment model verification")
    if sim is None:
        s.items.append(NotRun("Figures 2.10–2.13", missing.get("simulate", "stage `simulate` not run")))
        return s
    if trajectories is not None and trajectories.verification:
        figs.draw("simulate", FIGURES["verification"],
                  lambda: verification_figures(trajectories, figs.folder, gain))
    rows = sim.meta.get("verification_rows") or []
    if not rows:
        s.items.append(NotRun("Figures 2.10–2.13", "the simulate stage ran without the verification scenario"))
        return s
    s.items.append(Table(
        "table-verification", "Extra", "Full-state runs against their zero-moment runs",
        "Each full-state run replays the trimmed elevon of a zero-moment run (open loop, or with the α "
        "feedback of eq. 2.26 on the unstable vehicle); the error is the distance between their positions. "
        "The thesis shows these as Figures 2.10–2.13 without a table.",
        [Col("vehicle", "vehicle"), Col("Q(t)", "profile"), Col("run", "run"),
         Col("max position error [ft]", "max_position_error_ft", "num", "ours"),
         Col("final position error [ft]", "final_position_error_ft", "num", "ours"),
         Col("flown to [s]", "t_final_s", ".4g"), Col("reference to [s]", "reference_t_final_s", ".4g"),
         Col("status", lambda r: r.get("message") or r.get("status"))],
        rows,
    ))
    s.items += figs.many(f for f in figs.listed if f.startswith(PREFIXES))
    return s
