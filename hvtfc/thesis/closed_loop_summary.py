"""Statistics of a closed-loop Monte Carlo: what closing the loop buys over the open-loop plan.

:func:`summary` turns the per-case results of
:func:`hvtfc.thesis.closed_loop.fly_case` into the JSON-ready object of
``hvtfc closed-loop --json``: the success rate, the re-plans' solve times,
per flight kind (closed and open loop) the terminal-error statistics and the
worst zone incursion and temperature excess, and one line per case.
"""

from __future__ import annotations

import numpy as np


def _stats(values) -> dict:
    v = np.abs(np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float))
    if v.size == 0:
        return {"count": 0, "median": None, "p95": None, "max": None, "mean": None}
    return {"count": int(v.size), "median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
            "max": float(v.max()), "mean": float(v.mean())}


def _worst(values) -> float | None:
    v = [float(x) for x in values if x is not None and np.isfinite(x)]
    return max(v) if v else None


def flight_stats(results: list[dict], kind: str) -> dict:
    """Terminal-error statistics (of |error|) and worst margins of the ``closed`` or ``open`` flights.

    Args:
        results: the cases' :func:`~hvtfc.thesis.closed_loop.fly_case` results.
        kind: ``"closed"`` or ``"open"``.
    """
    flights = [r[kind] for r in results if kind in r]
    names = sorted({k for f in flights if f.get("terminal_errors") for k in f["terminal_errors"]})
    errors = {n: _stats([(f.get("terminal_errors") or {}).get(n) for f in flights]) for n in names}
    return {
        "completed": int(sum(bool(f.get("completed")) for f in flights)),
        "terminal_error": errors,
        "worst_zone_incursion_ft": _worst(f.get("zone_ft") for f in flights),
        "worst_temperature_excess_R": _worst(f.get("temperature_excess_R") for f in flights),
    }


def replan_times(results: list[dict]) -> dict:
    """p50, p95 and max [s] of every re-plan's solve time over all cases.

    Args:
        results: the cases' :func:`~hvtfc.thesis.closed_loop.fly_case` results (``solve_times`` [s]).
    """
    t = np.concatenate([np.asarray(r["solve_times"], dtype=float) for r in results if "solve_times" in r]
                       or [np.zeros(0)])
    if t.size == 0:
        return {"p50": None, "p95": None, "max": None, "count": 0}
    return {"p50": float(np.percentile(t, 50)), "p95": float(np.percentile(t, 95)), "max": float(t.max()),
            "count": int(t.size)}


def per_case(r: dict, seed: int) -> dict:
    """The case's line: seed, success, final state (closed loop), error and the re-plans that failed.

    Args:
        r: the case's :func:`~hvtfc.thesis.closed_loop.fly_case` result.
        seed: the Monte Carlo's seed (the case's seed is ``[seed, case]``).

    ``replan_failures`` counts the re-plans that did not converge (even after their fallback
    attempt; the vehicle flew the last good plan on), ``replan_fallbacks`` those that needed the
    fallback attempt; None for a case that raised before flying.
    """
    closed = r.get("closed") or {}
    final = closed.get("final_state")
    return {"case": int(r["case"]), "seed": [int(seed), int(r["case"])], "success": bool(r.get("success", False)),
            "final_state": None if final is None else [float(v) for v in final],
            "error": r.get("error"), "replan_failures": r.get("replan_failures"),
            "replan_fallbacks": r.get("replan_fallbacks")}


def summary(number: int, results: list[dict], seed: int) -> dict:
    """The whole run's statistics (JSON-ready: floats, ints, None, lists, dicts).

    Args:
        number: the problem, 1, 2 or 3.
        results: the cases' :func:`~hvtfc.thesis.closed_loop.fly_case` results, in case order.
        seed: the Monte Carlo's seed.
    """
    n = len(results)
    ok = sum(bool(r.get("success")) for r in results)
    return {
        "problem": int(number),
        "cases": n,
        "success_rate": ok / n if n else 0.0,
        "failed_cases": [int(r["case"]) for r in results if r.get("error")],
        "replan_failures": int(sum(r.get("replan_failures") or 0 for r in results)),
        "replan_fallbacks": int(sum(r.get("replan_fallbacks") or 0 for r in results)),
        "replan_time_s": replan_times(results),
        "closed_loop": flight_stats(results, "closed"),
        "open_loop": flight_stats(results, "open"),
        "per_case": [per_case(r, seed) for r in results],
    }
