"""Closed-loop guidance benchmarks (issue 14), each row with a stable ``id``.

- ``closed_loop.replan_p95``: one warm re-plan (TFC, DPIP), p95 over the
  re-plans of one closed-loop OCP 2 flight (case 0, default dispersions);
  target 20 ms.
- ``closed_loop.monte_carlo_200``: 200 closed-loop OCP 2 cases with the default
  dispersions on the embedded LocalCluster (one worker process per core);
  target 2 min and a success rate of at least 95 %.
- ``closed_loop.scaling_1_to_2``: the same 200 cases on 1 and on 2 worker
  processes (the 2-worker run is the Monte Carlo row's on a 2-core machine);
  target at least 1.6x faster, and the results identical to the bit. (On 16
  cases, as measured before, the embedded cluster's start and one long
  failing flight weigh too much: 1.4x where the 200 give the real figure.)
  ``busy_workers_2`` / ``busy_workers_1``: the cases' re-plan solve seconds
  (nearly all of their work) per second of each run's wall time, i.e. how
  many workers were solving on average. On a shared VM whose speed changes
  between the two runs the wall ratio swings; this says whether the two
  workers were kept busy.
- ``closed_loop.vs_open_loop``: median |terminal altitude| and |velocity| error
  of the open loop over the closed loop's on the 200 cases; target at least 10x.

The surrogates are those of ``configs/smoke.toml`` (built in seconds; the
trimmed TFC has the default config's basis), every other setting is the
default config's.
"""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from benchmarks.common import ROOT, ensure_stages, row

CASES = 200


def setup(artifacts=None):
    """(cfg, payload): the default config with the smoke surrogates, and OCP 2's nominal plan."""
    from hvtfc.config import load_config
    from hvtfc.pipeline.aero_loading import aero_model, load_aero
    from hvtfc.thesis.closed_loop import Payload, nominal_plan

    default = load_config(ROOT / "configs" / "default.toml")
    smoke = load_config(ROOT / "configs" / "smoke.toml")
    art = ensure_stages(smoke, Path(artifacts or ROOT / "artifacts") / "smoke", "build-mesh", "fit-xi")
    cfg = dataclasses.replace(smoke, closed_loop=default.closed_loop)
    tfc = load_aero("tfc", cfg, art, outside="extrapolate")
    nominal, zones = nominal_plan(2, cfg, tfc)
    return cfg, Payload(cfg, 2, tfc, aero_model(cfg, "direct"), nominal, zones)


def replan_row(payload) -> dict:
    from hvtfc.thesis.closed_loop import fly_case

    r = fly_case(payload, 0)
    t = np.asarray(r["solve_times"])
    return row("one warm re-plan (TFC, DPIP), p95 over a closed-loop OCP 2 flight", float(np.percentile(t, 95)),
               target_s=0.020, id="closed_loop.replan_p95", p50_s=float(np.median(t)), max_s=float(t.max()),
               replans=int(t.size), iterations_median=float(np.median(r["iterations"])))


def _monte_carlo(payload, cases: int, workers: int | None):
    from hvtfc.guidance import run_cases
    from hvtfc.thesis.closed_loop import fly_case

    t0 = time.perf_counter()
    out = run_cases(fly_case, payload, range(cases), workers=workers)
    return time.perf_counter() - t0, out


def scaling_row(payload, cases: int, two: tuple | None = None) -> dict:
    """The cases on 1 worker process against 2 (``two``: an earlier 2-worker run's (wall, results))."""
    t2, r2 = two if two is not None else _monte_carlo(payload, cases, 2)
    t1, r1 = _monte_carlo(payload, cases, 1)
    same = len(r1) == len(r2) and all(
        np.array_equal(a["closed"]["states"], b["closed"]["states"]) if "closed" in a and "closed" in b
        else a.get("error") == b.get("error") for a, b in zip(r1, r2))
    return row(f"{cases} closed-loop OCP 2 cases, 2 worker processes (baseline: 1)", t2, "1 worker process", t1,
               None, id="closed_loop.scaling_1_to_2", target_ratio=1.6, cases=cases, identical=bool(same),
               busy_workers_2=_busy(r2, t2), busy_workers_1=_busy(r1, t1))


def _busy(results, wall: float) -> float:
    """Seconds of re-plan solves (most of a case's work) summed over the cases, per second of the run's wall time."""
    return float(sum(float(np.sum(r["solve_times"])) for r in results if "solve_times" in r) / wall)


def monte_carlo_rows(payload, cases: int = CASES, mc: tuple | None = None) -> list[dict]:
    """The Monte Carlo's rows from its run ``mc`` = (wall, results) on the embedded cluster (None: run it)."""
    from hvtfc.thesis.closed_loop_summary import summary

    wall, out = mc if mc is not None else _monte_carlo(payload, cases, None)
    s = summary(2, out, payload.cfg.closed_loop.seed)
    rows = [row(f"{cases} closed-loop OCP 2 cases, default dispersions, embedded LocalCluster "
                f"({os.cpu_count()} workers); success {100 * s['success_rate']:.1f} %", wall, target_s=120.0,
                id="closed_loop.monte_carlo_200", success_rate=s["success_rate"], cases=cases,
                target_success_rate=0.95, replan_time_s=s["replan_time_s"])]
    ratios = {}
    for name in ("altitude_ft", "velocity_fps"):
        c = s["closed_loop"]["terminal_error"].get(name, {}).get("median")
        o = s["open_loop"]["terminal_error"].get(name, {}).get("median")
        ratios[name] = (o / c) if c and o else None
    worst = min((v for v in ratios.values() if v is not None), default=None)
    vs = row("closed vs open loop: median |terminal error| ratio (open / closed, worst of z and v)",
             None, id="closed_loop.vs_open_loop", ratios=ratios, closed_loop=s["closed_loop"],
             open_loop=s["open_loop"])
    vs["ratio"], vs["target_ratio"] = worst, 10.0
    rows.append(vs)
    return rows


def run(cfg=None, quick: bool = False, artifacts=None) -> list[dict]:
    _, payload = setup(artifacts)
    cases = 20 if quick else CASES
    first = replan_row(payload)  # (its flight also compiles any stale kernel before the timed runs)
    mc = _monte_carlo(payload, cases, None)  # one worker per core: the scaling row's 2 on this machine
    return [first, scaling_row(payload, cases, mc if os.cpu_count() == 2 else None),
            *monte_carlo_rows(payload, cases, mc)]
