"""The solve-ocp stage: the thesis's three OCPs with TFC and direct aerodynamics (§4).

Each problem is solved in the variants of ``solve.variants``: ``thesis`` (the
problem as docs/model.md §10 states it; its arrays under ``ocpP/AERO`` as always)
and ``flyable`` (path constraints between the nodes, OCP 1's elevon rate;
under ``flyable/ocpP/AERO``). Each solution is checked after solving: its
control history is flown again through the direct panel model with the
adaptive integrator and checked continuously (:mod:`hvtfc.thesis.refly`);
the checks, their verdict and the cost the flyable variant pays are stored
in its Table 4.2 row.
The report draws Figures 4.1–4.5 from the stored solutions (see :func:`figure_data`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hvtfc.dynamics import IALPHA, IZ
from hvtfc.errors import InputError
from hvtfc.pipeline.base import StageOutput
from hvtfc.pipeline.store import Columns
from hvtfc.thesis import reference as tt
from hvtfc.thesis.problems import solve_ocp
from hvtfc.thesis.refly import refly

#: the states of OCP 1 (full-state model); OCPs 2 and 3 fly the first five (zero-moment model)
STATE_NAMES = ("x", "z", "theta", "alpha", "v", "q")
STATE_UNITS = ("ft", "ft", "rad", "rad", "ft/s", "rad/s")


def solve_all(cfg, inputs, options, progress, artifacts=None):
    """Stage ``solve-ocp``: each problem of ``solve.problems`` with each aero model and variant, re-flown.

    Options (part of the key): ``problems``, ``aero``, ``variants``, ``hessian``.

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    from hvtfc.pipeline.aero_loading import load_aero

    problems = tuple(options.get("problems") or cfg.solve.problems)
    aeros = tuple(options.get("aero") or cfg.solve.aero)
    variants = tuple(options.get("variants") or cfg.solve.variants)
    hessian = options.get("hessian")
    for p in problems:
        if p not in (1, 2, 3):
            raise InputError(f"problem {p!r} is unknown; allowed: 1, 2, 3")
    art = Path(artifacts or "artifacts")
    data, units, rows = {}, {}, []
    runs = [(v, p, a) for v in variants for p in problems for a in aeros]
    for i, (v, p, a) in enumerate(runs):
        frac0 = i / len(runs)

        def prog(desc, frac, f0=frac0, k=i + 1):  # the bar counts finished solves, the text names the phase
            progress(f"solve {k} of {len(runs)}: {desc}", f0)

        # Surrogates extrapolate past their boxes (finite differences and
        # line-search trials may step there); the problem's own domain check
        # keeps every accepted trajectory inside.
        aero = load_aero(a, cfg, art, outside="extrapolate")
        sol = solve_ocp(p, cfg, aero, hessian=hessian, progress=prog, variant=v)
        prog(f"OCP {p} ({a}) re-flight through the panel model", 0.0)
        check = refly(cfg, sol)
        prefix = variant_prefix(v, p, a)
        d, u = solution_data(cfg, p, sol, check)
        data.update({f"{prefix}/{k}": x for k, x in d.items()})
        units.update({f"{prefix}/{k}": x for k, x in u.items()})
        rows.append(table_row(cfg, p, a, sol, check))
    _cost_differences(rows)
    meta = {"table_4_2": rows}
    return StageOutput(data, units, meta)


def variant_prefix(variant: str, p: int, a: str) -> str:
    """Where a solution's arrays live: ``ocpP/AERO`` (thesis, as before) or ``flyable/ocpP/AERO``.

    Args:
        variant: ``"thesis"`` or ``"flyable"``.
        p: the problem, 1, 2 or 3.
        a: the aero model's name (``"tfc"``, ``"direct"``).
    """
    return f"ocp{p}/{a}" if variant == "thesis" else f"{variant}/ocp{p}/{a}"


def solution_data(cfg, p: int, sol, check: dict) -> tuple[dict, dict]:
    """The arrays (and units) stored for one solution; state histories one state per dataset.

    Args:
        cfg: the loaded config.
        p: the problem, 1, 2 or 3.
        sol: its :class:`~hvtfc.thesis.problems.OCPSolution`.
        check: its re-flight (:func:`hvtfc.thesis.refly.refly`).
    """
    r = sol.result
    ns = 6 if p == 1 else 5
    data, units = {}, {}
    for name, arr in (("states", r.X), ("uncontrolled", sol.uncontrolled), ("refly_states", check["states"])):
        data[name] = _states(arr, ns)
    for name, arr, unit in (
        ("times", sol.times, "s"), ("controls", r.U[:, 0], "rad" if p == 1 else "rad/s"),
        ("elevon", sol.elevon, "rad"), ("t_max", sol.t_max, "R"),
        ("history/cost", sol.history["cost"], "1"),
        ("history/du", sol.history["du"], "rad" if p == 1 else "rad/s"),
        ("history/kkt_error", sol.history["kkt_error"], "1"), ("history/mu", sol.history["mu"], "1"),
    ):
        data[name] = np.asarray(arr, dtype=float)
        units[name] = unit
    data.update(constraint_data(sol))
    extra, extra_units = figure_data(cfg, p, sol, check, ns)
    data.update(extra)
    units.update(extra_units)
    return data, units


def _per(unit: str) -> str:
    """The unit of a multiplier of a constraint in ``unit`` (the cost J is dimensionless): ``1/unit``."""
    if unit == "1":
        return "1"
    num, slash, den = unit.partition("/")
    return f"{den}/{num}" if slash else f"1/{unit}"


def constraint_data(sol) -> dict:
    """Each inequality row of the solve in its own unit: ``multipliers/<row>`` and ``history/violation/<row>``.

    A row (:class:`~hvtfc.thesis.problems.IneqRow`) is one side of one
    constraint, named as the solution tables' limit columns (``alpha_max``,
    ``no_fly_zone1_z_min``, ``t_max_max``, ``..._between2`` at the second
    between-node point). ``multipliers`` ``(N − 1, p)`` are DPIP's inequality
    duals per stage in the constraint's own unit (the solver's dual of the
    scaled row divided by its scale: ``1/ft``, ``1/rad``, ``1/R``, ``s/rad``,
    ``1`` for Mach); ``history/violation`` ``(iterations, p)`` is each row's
    worst excess over its limit at the stages after each iteration, in the
    constraint's unit (ft, rad, R, rad/s, 1; 0 where met), over every solve.

    Args:
        sol: the :class:`~hvtfc.thesis.problems.OCPSolution` (with its ``ineq_rows``).
    """
    rows = sol.ineq_rows
    s, hist = np.asarray(sol.result.s, dtype=float), np.asarray(sol.history["ineq_violation"], dtype=float)
    if len(rows) != s.shape[1] or hist.shape[1:] != (len(rows),):
        raise ValueError(f"OCP {sol.number}: {len(rows)} named inequality rows for duals of shape {s.shape} "
                         f"and a violation history of shape {hist.shape}")
    names = tuple(r.name for r in rows)
    scale = np.array([r.scale for r in rows], dtype=float)
    return {"multipliers": Columns(s / scale, names, tuple(_per(r.unit) for r in rows), axis=1),
            "history/violation": Columns(hist * scale, names, tuple(r.unit for r in rows), axis=1)}


def table_row(cfg, p: int, a: str, sol, check: dict) -> dict:
    """One row of Table 4.2: the solve, its re-flight (continuous checks, verdict) and the thesis's numbers.

    Args:
        cfg: the loaded config.
        p: the problem, 1, 2 or 3.
        a: the aero model's name.
        sol: its :class:`~hvtfc.thesis.problems.OCPSolution`.
        check: its re-flight (:func:`hvtfc.thesis.refly.refly`).
    """
    r = sol.result
    th = tt.TABLE_4_2[(p, a)]
    return {
        "problem": p, "aero": a, "variant": sol.variant, "converged": sol.converged,
        "stop_reason": sol.stop_reason, "iterations": r.iterations, "outer_iterations": sol.outer_iterations,
        "time_s": sol.time_s, "cost": r.cost, "violations": sol.violations, "kkt_error": r.kkt_error,
        "kkt_tol": getattr(cfg, f"ocp{p}").kkt_tol, "stop_rule": r.stop_rule,
        "total_iterations": int(sol.history["cost"].size),  # over OCP 2's zone re-solves too
        "hessian": r.hessian, "nodes": sol.times.size,
        "refly_status": check["status"], "refly_cost": check["cost"], "refly_violations": check["violations"],
        "refly_terminal_error": check.get("terminal_error"), "refly_checks": check.get("checks", {}),
        "meets_constraints": bool(check.get("meets_constraints", False)),
        "thesis_time_s": th[0], "thesis_cost": th[1], "thesis_iterations": th[2],
    }


def _cost_differences(rows: list[dict]) -> None:
    """Each flyable row gets the thesis variant's cost and time and the relative cost it pays."""
    base = {(r["problem"], r["aero"]): r for r in rows if r["variant"] == "thesis"}
    for r in rows:
        b = base.get((r["problem"], r["aero"]))
        if r["variant"] == "thesis" or b is None:
            continue
        r["thesis_variant_cost"], r["thesis_variant_time_s"] = b["cost"], b["time_s"]
        r["cost_increase"] = (r["cost"] - b["cost"]) / abs(b["cost"]) if b["cost"] else None


def _states(arr, ns: int) -> Columns:
    """A state history stored one state per dataset, each with its unit."""
    return Columns(np.asarray(arr, dtype=float), STATE_NAMES[:ns], STATE_UNITS[:ns])


def figure_data(cfg, p: int, sol, check: dict, ns: int) -> tuple[dict, dict]:
    """What Figures 4.1–4.5 need beyond the solution: the re-flight sampled
    :data:`~hvtfc.thesis.refly.SAMPLES` times per node interval (when it completed)
    and, for OCP 3, T_max [R] along the uncontrolled path.

    Args:
        cfg: the loaded config.
        p: the problem, 1, 2 or 3.
        sol: its :class:`~hvtfc.thesis.problems.OCPSolution`.
        check: its re-flight (:func:`hvtfc.thesis.refly.refly`).
        ns: the number of states stored (6 for OCP 1, else 5).
    """
    data, units = {}, {}
    if check.get("fine_states") is not None:
        data["refly_fine_states"] = _states(check["fine_states"], ns)
    if p == 3:
        from hvtfc.aero import DirectAero
        from hvtfc.physics import atmosphere_from_config, vehicle_from_config

        direct = DirectAero(vehicle_from_config(cfg), atmosphere_from_config(cfg))
        un = sol.uncontrolled
        data["uncontrolled_t_max"] = np.asarray(direct.trimmed(un[:, IZ], un[:, 4], un[:, IALPHA])["t_max"], float)
        units["uncontrolled_t_max"] = "R"
    return data, units
