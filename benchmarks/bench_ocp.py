"""OCP benchmarks: OCPs 1-3 solved by DPIP with TFC and with direct aerodynamics, and a peer.

Each TFC row's baseline is the same problem solved with the direct panel
model in the same run (the thesis's comparison, Table 4.2), timed with the
same repeats and warm-up; the thesis's own times and iteration counts are
carried as extra fields. "met" needs the solve to have converged.

- ``ocp2-tfc-warm``: OCP 2 re-solved from its own solution shifted by one
  node (the receding-horizon step), when DPIP has a warm start.
- ``ocp2-ipopt``, ``ocp3-ipopt``: CasADi + IPOPT on the same discrete
  problem (:mod:`benchmarks.casadi_nlp`), OCP 2 on DPIP's settled zone node
  sets; ratio = IPOPT end to end (setup + solve) ÷ DPIP, with both costs.
  The DPIP time of the ratio is timed interleaved with the IPOPT runs
  (``DPIP_PER_IPOPT`` DPIP solves after each one), so both see the same
  phase of a machine whose speed drifts; the OCP row's own time is kept
  beside it (``dpip_row_s``). Without the ``bench`` extra these rows say
  "casadi not installed".
"""

from __future__ import annotations

import dataclasses
import statistics
import time

import numpy as np

from benchmarks.common import default_cfg, ensure_stages, median_time, row
from hvtfc.dynamics import IX
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.thesis.problems import build_ocp, solve_ocp
from hvtfc.thesis.reference import TABLE_4_2
from hvtfc.thesis.zones import zone_masks

#: issue 12's targets (compiled kernels): each TFC solve, zone re-solves included, <= 100 ms; direct <= 1.5 s
TARGETS = {(1, "tfc"): 0.100, (2, "tfc"): 0.100, (3, "tfc"): 0.100,
           (1, "direct"): 1.5, (2, "direct"): 1.5, (3, "direct"): 1.5}
WARM_TARGET_S = 0.020
IPOPT_TARGET_RATIO = 50.0
COST_REL_TARGET = 1e-3  # the peer's cost within 0.1 %
DPIP_PER_IPOPT = 5  # DPIP solves timed after each IPOPT run (the ratio's DPIP time)


def _stopped(sol) -> str:
    rule = getattr(sol, "stop_rule", None)
    return ("converged" if sol.converged else "NOT converged") + (f" by the {rule} rule" if rule else "")


def _ocp_rows(cfg, p, tfc, direct, repeats):
    sols = {}

    def solve(model):
        sols[model.name] = solve_ocp(p, cfg, model)

    t_tfc = median_time(lambda: solve(tfc), repeats=repeats)
    t_dir = median_time(lambda: solve(direct), repeats=repeats)
    rows = []
    for name, t in (("tfc", t_tfc), ("direct", t_dir)):
        sol = sols[name]
        th = TABLE_4_2[(p, name)]
        total = len(sol.history["cost"]) if sol.history else sol.result.iterations  # every solve's
        rows.append(row(
            f"OCP {p}, {name} aerodynamics ({_stopped(sol)}, {total} iterations"
            + (f" over {sol.outer_iterations} solves)" if sol.outer_iterations > 1 else ")"),
            t, "same OCP, direct model, same repeats" if name == "tfc" else None,
            t_dir if name == "tfc" else None, TARGETS[(p, name)], id=f"ocp{p}-{name}",
            iterations=total, last_solve_iterations=sol.result.iterations,
            thesis_iterations=th[2], thesis_time_s=th[0],
            cost=sol.result.cost, converged=sol.converged, outer_iterations=sol.outer_iterations,
            kkt_error=_finite(getattr(sol, "kkt_error", None)),
        ))
    return rows, sols["tfc"], t_tfc


def _finite(x):
    return None if x is None or not np.isfinite(x) else float(x)


def warm_row(cfg, tfc, sol, repeats) -> dict:
    """OCP 2 from its solution's second node, warm started from the solution shifted by one node."""
    rid, name = "ocp2-tfc-warm", "OCP 2, TFC, warm re-solve shifted by one node"
    try:
        from hvtfc.ocp.dpip import shift, solve
    except ImportError:
        return row(name + ": not run (DPIP has no warm start on this branch)", None, None, None,
                   WARM_TARGET_S, id=rid, note="DPIP has no warm start (hvtfc.ocp.dpip.shift) here")
    X = sol.result.X
    start = list(cfg.simulation.start)
    start[:X.shape[1]] = X[1].tolist()
    shifted = dataclasses.replace(cfg, simulation=dataclasses.replace(cfg.simulation, start=start))
    zones = zone_masks(cfg, np.vstack([X[1:], X[-1:]])[:, IX])
    ocp = build_ocp(2, shifted, tfc, zones=zones)
    out = {}

    def run():
        out["res"] = solve(ocp.problem, None, ocp.options, warm=shift(sol.result, 1))

    t = median_time(run, repeats=max(repeats, 5))
    res = out["res"]
    return row(f"{name} ({'converged' if res.converged else 'NOT converged'}, {res.iterations} iterations)",
               t, None, None, WARM_TARGET_S, id=rid, iterations=res.iterations, cost=res.cost,
               converged=bool(res.converged))


def ipopt_row(cfg, number, tfc, sol, t_dpip, repeats) -> dict:
    """CasADi + IPOPT on OCP ``number`` (2 or 3): ratio = IPOPT end to end ÷ DPIP, both costs.

    ``t_dpip`` is the OCP row's DPIP time (reported as ``dpip_row_s``); the ratio's DPIP time
    is re-measured interleaved with the IPOPT runs."""
    from benchmarks import ocp_formulation as form

    rid = f"ocp{number}-ipopt"
    name = f"OCP {number}, TFC: DPIP against CasADi + IPOPT on the same discrete problem"
    if not form.casadi_available():
        return row(f"{name}: not run, casadi not installed (pip install 'hvtfc[bench]')", t_dpip,
                   "casadi not installed", None, None, id=rid, note="casadi not installed",
                   cost_dpip=sol.result.cost)
    from benchmarks.casadi_nlp import build_nlp, solve_nlp
    from hvtfc.ocp.problem import rollout

    zones = zone_masks(cfg, sol.result.X[:, IX]) if number == 2 else None
    ocp = build_ocp(number, cfg, tfc, zones=zones)
    spec = form.ZeroMomentSpec.from_dynamics(ocp.dynamics)
    guess = rollout(ocp.problem, ocp.u0)
    bounds = form.node_bounds(number, cfg, ocp.dynamics, ocp.problem.N, zones)
    weight = (cfg.ocp2 if number == 2 else cfg.ocp3).weight
    setups, solves, dpip = [], [], []
    for i in range(repeats + 1):  # the first (warm-up) run is not counted, as for DPIP
        nlp = build_nlp(spec, ocp.problem.x0, ocp.dt, ocp.problem.N, weight, bounds, guess[1:], ocp.u0)
        res = solve_nlp(nlp, ocp.problem.x0)
        setups.append(nlp.setup_s)
        solves.append(res.solve_s)
        for _ in range(DPIP_PER_IPOPT):
            t0 = time.perf_counter()
            solve_ocp(number, cfg, tfc)
            if i:
                dpip.append(time.perf_counter() - t0)
    total = statistics.median(a + b for a, b in zip(setups[1:], solves[1:], strict=True))
    t_row, t_dpip = t_dpip, statistics.median(dpip)
    rel = (sol.result.cost - res.cost) / abs(res.cost)  # DPIP above IPOPT: positive
    extra = {}
    if number == 2:
        extra["ipopt_zones_match"] = bool(np.array_equal(zone_masks(cfg, res.X[:, IX]), zones))
    return row(
        f"{name} (IPOPT {res.status}, {res.iterations} iterations; DPIP {len(sol.history['cost'])})",
        t_dpip, "CasADi + IPOPT end to end (setup + solve)", total, None, id=rid,
        target_ratio=IPOPT_TARGET_RATIO, cost_dpip=sol.result.cost, cost_ipopt=res.cost,
        cost_rel_diff=abs(rel), cost_dpip_minus_ipopt_rel=rel, target_cost_rel=COST_REL_TARGET,
        ipopt_setup_s=statistics.median(setups[1:]), ipopt_solve_s=statistics.median(solves[1:]),
        ipopt_iterations=res.iterations, ipopt_status=res.status,
        converged=bool(res.success and sol.converged), ipopt_success=bool(res.success),
        dpip_converged=sol.converged, dpip_iterations=len(sol.history["cost"]), dpip_row_s=t_row, **extra,
    )


def run(cfg=None, quick: bool = False, artifacts=None) -> list[dict]:
    cfg = cfg or default_cfg()
    art = ensure_stages(cfg, artifacts, "build-mesh", "fit-xi")
    tfc = load_aero("tfc", cfg, art, outside="extrapolate")
    direct = load_aero("direct", cfg, art)
    repeats = 1 if quick else 3
    rows, peer = [], []
    for p in (1, 2, 3):
        more, sol, t_tfc = _ocp_rows(cfg, p, tfc, direct, repeats)
        rows += more
        if p == 2:
            rows.append(warm_row(cfg, tfc, sol, repeats))
        if p in (2, 3):
            peer.append(ipopt_row(cfg, p, tfc, sol, t_tfc, repeats))
    return rows + peer
