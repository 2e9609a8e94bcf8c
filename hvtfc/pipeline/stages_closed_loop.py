"""The closed-loop stage: receding-horizon guidance of OCP 1, 2 or 3 under dispersions, on Dask.

The nominal open-loop plan is solved here with the TFC surrogate; every case
flies the dispersed panel model closed loop (re-planning every
``closed_loop.replan_s``) and open loop (the nominal plan, no re-planning)
as a task on a Dask cluster (:func:`hvtfc.guidance.run_cases`: embedded
LocalCluster, or ``closed_loop.scheduler`` / option ``scheduler``). Results
are gathered here, the one process that writes ``closed_loop.h5``.

Options (part of the key): ``problem``, ``cases``, ``seed``, ``workers``, ``scheduler``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hvtfc.dynamics import FULL_STATE_NAMES, FULL_STATE_UNITS
from hvtfc.errors import InputError
from hvtfc.pipeline.base import StageOutput
from hvtfc.pipeline.store import Columns

SECTIONS = ("constants", "atmosphere", "vehicle", "domains", "simulation", "ocp1", "ocp2", "ocp3",
            "closed_loop")


def _states(arr) -> Columns:
    """A state history ``(T, n)`` stored one state per dataset, each with its one unit (x, z [ft], ...)."""
    arr = np.asarray(arr, dtype=float)
    n = arr.shape[1]
    return Columns(arr, tuple(FULL_STATE_NAMES[:n]), tuple(FULL_STATE_UNITS[:n]))


def _config(cfg, options: dict):
    c = cfg.closed_loop
    number = int(options.get("problem") or c.problem)
    if number not in (1, 2, 3):
        raise InputError(f"problem {number!r} is unknown; allowed: 1, 2, 3")
    cases = int(options.get("cases") or c.cases)
    if cases < 1:
        raise InputError(f"cases must be >= 1, got {cases}")
    seed = int(options["seed"]) if options.get("seed") is not None else c.seed
    c = dataclasses.replace(c, seed=seed, cases=cases, problem=number)
    return dataclasses.replace(cfg, closed_loop=c)


def _case_data(r: dict) -> tuple[dict, dict]:
    prefix = f"cases/{int(r['case']):05d}"
    data, units = {}, {}
    for kind in ("closed", "open"):
        f = r.get(kind)
        if not f:
            continue
        data[f"{prefix}/{kind}/states"] = _states(f["states"])
        for name, unit in (("times", "s"), ("t_max", "R")):
            data[f"{prefix}/{kind}/{name}"] = np.asarray(f[name], dtype=float)
            units[f"{prefix}/{kind}/{name}"] = unit
    if "solve_times" in r:
        data[f"{prefix}/solve_times"] = np.asarray(r["solve_times"], dtype=float)
        units[f"{prefix}/solve_times"] = "s"
        data[f"{prefix}/iterations"] = np.asarray(r["iterations"], dtype=float)
        units[f"{prefix}/iterations"] = "1"
    return data, units


def _case_meta(r: dict) -> dict:
    """The small per-case record kept in the artifact's metadata."""
    out = {"case": int(r["case"]), "success": bool(r.get("success", False)), "error": r.get("error"),
           "dispersion": r.get("dispersion"), "replan_failures": r.get("replan_failures"),
           "replan_fallbacks": r.get("replan_fallbacks")}
    for kind in ("closed", "open"):
        f = r.get(kind) or {}
        out[kind] = {k: f.get(k) for k in ("terminal_errors", "zone_ft", "temperature_excess_R", "cost",
                                            "completed", "error")}
        fs = f.get("final_state")
        out[kind]["final_state"] = None if fs is None else [float(v) for v in fs]
    return out


def closed_loop(cfg, inputs, options, progress, artifacts=None):
    """Stage ``closed-loop``: the nominal plan, then every case flown closed and open loop on Dask.

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    from hvtfc.aero import DirectAero
    from hvtfc.guidance import run_cases
    from hvtfc.physics import atmosphere_from_config, vehicle_from_config
    from hvtfc.pipeline.aero_loading import load_aero
    from hvtfc.thesis.closed_loop import Payload, fly_case, nominal_plan
    from hvtfc.thesis.closed_loop_summary import summary

    cfg = _config(cfg, options)
    c = cfg.closed_loop
    number = c.problem
    progress(f"closed-loop: nominal OCP {number}", 0.0)
    tfc = load_aero("tfc", cfg, Path(artifacts or "artifacts"), outside="extrapolate")
    nominal, zones = nominal_plan(number, cfg, tfc)
    direct = DirectAero(vehicle_from_config(cfg), atmosphere_from_config(cfg), cfg.constants.gamma)
    payload = Payload(cfg, number, tfc, direct, nominal, zones)

    def prog(done, total):
        progress(f"closed-loop: {done}/{total} cases", done / total)

    scheduler = options.get("scheduler") or c.scheduler or None
    workers = options.get("workers") or c.workers or None
    results = run_cases(fly_case, payload, range(c.cases), scheduler=scheduler, workers=workers,
                        retries=c.retries, progress=prog)
    data = {"nominal/states": _states(nominal.X), "nominal/controls": nominal.U[:, 0],
            "nominal/times": np.linspace(0.0, float(getattr(cfg, f"ocp{number}").tf), nominal.X.shape[0])}
    units = {"nominal/controls": "rad" if number == 1 else "rad/s", "nominal/times": "s"}
    for r in results:
        d, u = _case_data(r)
        data.update(d)
        units.update(u)
    meta = {"summary": summary(number, results, c.seed), "cases": [_case_meta(r) for r in results],
            "targets": payload.targets, "problem": number}
    return StageOutput(data, units, meta)

