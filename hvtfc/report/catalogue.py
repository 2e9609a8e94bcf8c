"""The report's figures: the catalogue of numbers and captions, and the set drawn for one page.

:class:`FigureSet` lists the figures of ``<artifacts>/figures`` by the stage
whose data they show; each section asks it for the catalogue entries it
places. The report draws every figure itself (from the stages' data and the
config), so the page and its figures always match.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable
from pathlib import Path

from hvtfc.report.document import Figure, NotRun

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"

#: file -> (id, number, caption); the order here is the order in the report
CATALOGUE = {
    # §2 (drawn by the report)
    "fig_2_6_lift.png": ("fig-2-6", "Figure 2.6",
                         ("Lift against angle of attack at Mach 3, 5 and 7 at sea level. Solid: body only, "
                         "the panel method the thesis compares with CFD; dashed: the whole vehicle with "
                         "the elevon at zero. The thesis's CFD forces are only plotted, not tabulated, so "
                         "they cannot be overlaid here.")),
    "fig_2_7_drag.png": ("fig-2-7", "Figure 2.7", "Drag against angle of attack, as Figure 2.6."),
    "fig_2_8_moment.png": ("fig-2-8", "Figure 2.8",
                           "Pitching moment about the centre of mass against angle of attack, as Figure 2.6."),
    "fig_2_9_temperature.png": ("fig-2-9", "Figure 2.9",
                                ("Maximum forward-panel temperature against angle of attack at Mach 3–7, "
                                "sea level: our panel method (lines) beside the thesis's MATLAB (circles) "
                                "and CFD (crosses) values of Table 2.3.")),
    # §2.5 (simulate, verification)
    "fig_2_10_stable_zero_moment.png": ("fig-2-10", "Figure 2.10",
                                        ("Stable vehicle: zero-moment trajectory and the full-state model "
                                        "replaying its δe_trim(t) open loop, for Q(t) = 0 and "
                                        "Q(t) = 0.01 cos(πt/30); flight paths (top) and α(t) (bottom).")),
    "fig_2_11_unstable_open_loop.png": ("fig-2-11", "Figure 2.11",
                                        ("Unstable vehicle: the open-loop δe_trim replay departs from the "
                                        "zero-moment run and stops at the α limit.")),
    "fig_2_12_unstable_feedback.png": ("fig-2-12", "Figure 2.12",
                                       ("Unstable vehicle with the α feedback of eq. 2.26: the full-state "
                                       "run follows the zero-moment run.")),
    "fig_2_13_zero_moment_error.png": ("fig-2-13", "Figure 2.13",
                                       "Position error of the full-state runs against their zero-moment runs."),
    # §3 (compare)
    "fig_3_1_lookup4_histograms.png": ("fig-3-1", "Figure 3.1",
                                       ("Top: test-set lift, drag and moment of the panel method, with a bar "
                                       "as wide as ± the four-input lookup's largest error (at least 1 % of the "
                                       "axis, so it shows; its share of the range in the legend). Bottom: the "
                                       "lookup's |error| at its own scale, mean and maximum marked.")),
    "fig_3_2_lookup_mach_histograms.png": ("fig-3-2", "Figure 3.2",
                                           ("As Figure 3.1 for the Mach lookup (sea-level table, scaled by "
                                           "pressure).")),
    "fig_3_3_mean_errors.png": ("fig-3-3", "Figure 3.3",
                                ("Mean absolute error of each surrogate against the panel method on the "
                                "test set (log scale).")),
    "fig_3_4_mean_errors_vs_thesis.png": ("fig-3-4", "Figure 3.4",
                                          "The errors of Figure 3.3 beside the thesis's Table 3.4."),
    "fig_tfc_basis_sweep.png": ("fig-tfc-sweep", "Extra",
                                ("Table 3.3 as a plot: mean lift error of the Mach TFC against the number "
                                "of Legendre polynomials per input, beside the thesis.")),
    "fig_extra_tfc4_histograms.png": ("fig-tfc4", "Extra",
                                      ("As Figure 3.1 for the four-input TFC (z, v, α, δe), which the thesis "
                                      "called infeasible (8 GB at its basis size) and we fit on a small basis.")),
    "fig_extra_temperature_kink.png": ("fig-kink", "Extra",
                                       ("T_max through the kink where the hotter forward panel switches: "
                                       "the panel method, the maximum of two separate panel fits, and one "
                                       "smooth fit of T_max (60,000 ft, 5,000 ft/s).")),
    "fig_3_5_trim_map.png": ("fig-3-5", "Figure 3.5",
                             ("Elevon deflection to trim over Mach × α at sea level; hatched where trim would "
                             "need more than the elevon limit.")),
    "fig_3_6_trimmed_forces.png": ("fig-3-6", "Figure 3.6",
                                   "Trimmed lift and drag at sea level from the trimmed TFC."),
    "fig_3_7_temperature_elevon.png": ("fig-3-7", "Figure 3.7",
                                       "T_max/T∞ and δe_trim of the trimmed vehicle from the trimmed TFC."),
    # §3.3 (simulate, method error)
    "fig_3_8_method_paths.png": ("fig-3-8", "Figure 3.8",
                                 ("Flight paths of the method-error runs: full state with δe(t) of eq. 3.8 and "
                                 "zero moment with Q(t) of eq. 2.25, each aerodynamics method beside the "
                                 "panel method.")),
    "fig_3_9_method_error.png": ("fig-3-9", "Figure 3.9",
                                 "Position error of each surrogate's trajectory against the panel method's."),
    "fig_dispersion.png": ("fig-dispersion", "Extra",
                           ("Zero-moment runs from dispersed start states (batch RK4): flight paths and final "
                           "positions.")),
    # §4 (solve-ocp)
    "fig_4_1_ocp1.png": ("fig-4-1", "Figure 4.1",
                         ("OCP 1, angle-of-attack tracking with the full-state model: flight path, α(t) and "
                         "δe(t); the thin black line re-flies the TFC solution's controls through the panel "
                         "model.")),
    "fig_4_2_ocp2.png": ("fig-4-2", "Figure 4.2",
                         ("OCP 2, flight between two no-fly zones (zero-moment model): flight path with the "
                         "zones and the re-flown TFC controls; α(t) and θ(t).")),
    "fig_4_3_ocp2_controls.png": ("fig-4-3", "Figure 4.3",
                                  ("OCP 2: pseudo-control Q(t) (top) and the trimmed elevon recovered along the "
                                   "solution (bottom), one panel each.")),
    "fig_4_4_ocp3.png": ("fig-4-4", "Figure 4.4",
                         ("OCP 3, temperature-limited flight (zero-moment model): flight path and the re-flown "
                         "TFC controls.")),
    "fig_4_5_ocp3_temperature.png": ("fig-4-5", "Figure 4.5",
                                     "OCP 3: leading-surface T_max along the solution against its limit."),
    "fig_ocp_convergence.png": ("fig-ocp-convergence", "Extra",
                                ("DPIP convergence of every solve: cost and largest control change per "
                                "iteration.")),
    # closed loop (beyond the thesis)
    "fig_closed_loop_fan.png": ("fig-closed-loop-fan", "Extra",
                                ("Closed-loop guidance under dispersions: the truth plant's flights closed loop "
                                "(re-planned) and open loop (the nominal plan flown), with the nominal plan, the "
                                "no-fly zones and the terminal target.")),
    "fig_closed_loop_histograms.png": ("fig-closed-loop-hist", "Extra",
                                       ("Histograms over the cases of the terminal errors, the worst zone "
                                       "incursion and the worst T_max excess, closed beside open loop.")),
    "fig_closed_loop_solve_times.png": ("fig-closed-loop-times", "Extra",
                                        "Solve time of every warm-started re-plan, one line per case."),
    # appendix and benchmarks
    "fig_a_carleman.png": ("fig-a-carleman", "Figure A",
                           ("Appendix: eq. A.7 solved by DPIP on the original system and on its three truncated "
                           "Carleman embeddings; states, controls and their errors against the original.")),
    "fig_extra_benchmarks.png": ("fig-benchmarks", "Extra",
                                 ("Benchmark medians (circles) against their targets (red) and baselines "
                                 "(squares), from bench.json.")),
}

#: the figures the report draws itself (Figures 2.6–2.9)
PHYSICS_FIGURES = ("fig_2_6_lift.png", "fig_2_7_drag.png", "fig_2_8_moment.png", "fig_2_9_temperature.png")


class FigureSet:
    """The figures available in ``<artifacts>/figures``, by the stage whose data they show.

    ``folder`` is that figures folder. ``drawing=False`` lists the figures a
    section would draw without drawing them (the files already on disk are used).
    """

    def __init__(self, folder: Path, drawing: bool = True):
        self.folder = Path(folder)
        self.drawing = drawing
        self.listed: dict[str, str] = {}   # file -> stage
        self.used: list[str] = []
        self.missing: list[tuple[str, str]] = []

    def add(self, stage: str, paths):
        """Record the figure files ``paths`` drawn from the data of ``stage``."""
        for p in paths or ():
            self.listed.setdefault(Path(str(p)).name, stage)

    def draw(self, stage: str, names: Iterable[str], fn: Callable[[], Iterable]) -> None:
        """List the figures ``fn()`` draws (it returns their paths, None for one not drawn) for ``stage``.

        Without drawing, ``names`` (file names) are listed instead.
        """
        paths = [p for p in fn() if p is not None] if self.drawing else list(names)
        self.add(stage, paths)

    def figure(self, file: str) -> Figure | NotRun | None:
        """The catalogue entry of ``file`` if its stage listed it (None if not listed)."""
        if file not in self.listed:
            return None
        fid, number, caption = CATALOGUE.get(file, (slug(file), "Extra", file))
        path = self.folder / file
        if not is_png(path):
            self.missing.append((file, f"{path} is missing or not a PNG"))
            return NotRun(f"{number}: {file}", f"listed by stage `{self.listed[file]}` but {path} is "
                          "missing or not a PNG; re-run the stage with --force")
        self.used.append(file)
        return Figure(fid, number, file, caption, png_size(path))

    def many(self, files) -> list:
        """The figures among ``files`` that exist (file names inside the folder)."""
        return [f for f in (self.figure(x) for x in files) if f is not None]

    def leftovers(self) -> list[str]:
        return [f for f in self.listed if f not in self.used and f not in (m[0] for m in self.missing)]


def is_png(path: Path) -> bool:
    """Whether the file ``path`` starts with the PNG signature."""
    try:
        with open(path, "rb") as fh:
            return fh.read(8) == PNG_MAGIC and path.stat().st_size > 100
    except OSError:
        return False


def png_size(path: Path) -> tuple[int, int]:
    """Width and height [px] from a PNG's IHDR chunk ((0, 0) if unreadable).

    Args:
        path: the PNG file.
    """
    try:
        with open(path, "rb") as fh:
            head = fh.read(24)
        return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    except OSError:
        return 0, 0


def slug(text: str) -> str:
    """``text`` (a file name: its stem) as a lower-case HTML id (letters, digits and dashes)."""
    return re.sub(r"[^a-z0-9]+", "-", Path(text).stem.lower()).strip("-")
