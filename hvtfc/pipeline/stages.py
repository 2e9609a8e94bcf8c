"""The pipeline: one ordered tuple of stages with their static inputs.

The order is the order ``hvtfc run`` and ``hvtfc status`` follow (and make's
targets); every stage comes after the stages it reads. Nothing depends on
which module is imported first: the stage functions live in the
``stages_*`` modules and are only referenced here.

Per stage: its command name, output file, the config sections its key covers,
the stages it reads, its function, its options with their defaults (None: the
config's value), and the other files it reads.
"""

from __future__ import annotations

from hvtfc.pipeline import (
    stages_carleman,
    stages_closed_loop,
    stages_ocp,
    stages_report,
    stages_simulate,
    stages_surrogates,
)
from hvtfc.pipeline.base import FILES, Stage

#: what the panel-method values depend on
MESH_SECTIONS = ("constants", "atmosphere", "vehicle", "domains", "mesh")

#: the surrogates' own settings reach simulate's key through their artifacts' keys (the inputs)
SIMULATE_SECTIONS = ("constants", "atmosphere", "vehicle", "domains", "simulation")

OCP_SECTIONS = ("constants", "atmosphere", "vehicle", "domains", "simulation",
                "ocp1", "ocp2", "ocp3", "solve")


def _fit_xi_options(cfg) -> dict:
    return {"basis": None}


def _simulate_options(cfg) -> dict:
    return {"scenario": "all", "samples": cfg.simulation.dispersion.samples}


def _solve_options(cfg) -> dict:
    return {"problems": list(cfg.solve.problems), "aero": list(cfg.solve.aero), "hessian": None,
            "variants": list(cfg.solve.variants)}


def _carleman_options(cfg) -> dict:
    return {"repeats": stages_carleman.DEFAULT_REPEATS}


def _closed_loop_options(cfg) -> dict:
    c = cfg.closed_loop
    # where the cases run changes nothing in the results; a non-default value still
    # writes a variant artifact (closed_loop.workers-2.h5), never the pipeline's own
    return {"problem": c.problem, "cases": c.cases, "seed": c.seed, "workers": None, "scheduler": None}


def _report_files(artifacts) -> dict:
    digest = stages_report.bench_digest(artifacts)
    return {"bench.json": digest} if digest else {}


STAGES: tuple[Stage, ...] = (
    Stage("build-mesh", FILES["build-mesh"], MESH_SECTIONS, (), stages_surrogates.build_mesh,
          "panel-method values on the Chebyshev-Gauss-Lobatto meshes"),
    Stage("fit-xi", FILES["fit-xi"], ("tfc",), ("build-mesh",), stages_surrogates.fit_xi,
          "TFC weights xi for every mesh output", defaults=_fit_xi_options),
    Stage("build-lookup", FILES["build-lookup"], MESH_SECTIONS[:-1] + ("lookup",), (),
          stages_surrogates.build_lookup, "evenly spaced multilinear lookup tables"),
    Stage("compare", FILES["compare"], MESH_SECTIONS + ("tfc", "lookup", "test_set", "compare"),
          ("fit-xi", "build-lookup"), stages_surrogates.compare,
          "Tables 3.3 and 3.4: accuracy and speed of every method"),
    Stage("simulate", FILES["simulate"], SIMULATE_SECTIONS, ("fit-xi", "build-lookup"),
          stages_simulate.simulate_stage,
          "Trajectories: zero-moment verification, method error, dispersions",
          defaults=_simulate_options),
    Stage("solve-ocp", FILES["solve-ocp"], OCP_SECTIONS, ("fit-xi",), stages_ocp.solve_all,
          "the thesis's OCPs 1-3 solved by DPIP with TFC and direct aerodynamics",
          defaults=_solve_options, layout=2),  # 2: multipliers and violation history per constraint row
    Stage("carleman", FILES["carleman"], ("carleman",), (), stages_carleman.run_carleman,
          "Carleman linearisation study (appendix)", defaults=_carleman_options),
    Stage("closed-loop", FILES["closed-loop"], stages_closed_loop.SECTIONS, ("fit-xi",),
          stages_closed_loop.closed_loop,
          "receding-horizon guidance of an OCP against the dispersed panel model, Monte Carlo on Dask",
          defaults=_closed_loop_options, layout=2),  # 2: states one dataset per state
    Stage("report", FILES["report"], stages_report.SECTIONS, ("compare", "simulate", "solve-ocp", "carleman",
                                                               "closed-loop"),
          stages_report.make_report,
          "report/index.html and index.md: every table and figure beside the thesis's",
          files=_report_files),
)

#: the stage names in pipeline order
ORDER: tuple[str, ...] = tuple(s.name for s in STAGES)
assert ORDER == tuple(FILES), "base.FILES lists the stages in another order"
