"""The method comparison (thesis §3.2.3, §3.3): Tables 3.3 and 3.4 and the data of Figures 3.1–3.7.

Every method evaluates lift, drag and moment on the same test set (docs/model.md
§8) through the one aerodynamics interface; times are the best of several
runs in one process, errors are mean absolute errors against the panel
method at the real altitude.
"""

from __future__ import annotations

import time

import numpy as np

from hvtfc.aero import registry
from hvtfc.aero.surrogate import MachTFCAero
from hvtfc.physics import atmosphere_from_config, vehicle_from_config
from hvtfc.surrogates.tfc import TFCSurrogate
from hvtfc.thesis import reference as tt
from hvtfc.thesis.testset import test_set

OUTPUTS = ("lift", "drag", "moment")


def best_time(fn, repeats: int) -> tuple[float, object]:
    """Best wall time [s] of ``fn()`` over ``repeats`` runs, and its last result."""
    best, out = np.inf, None
    for _ in range(max(repeats, 1)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def models_from_inputs(cfg, xi, lookup):
    """Every method of the registry, built from the fit-xi and build-lookup artifacts.

    The direct model is listed as ``panel`` (the reference of Table 3.4).

    Args:
        cfg: the loaded config.
        xi: the fit-xi artifact.
        lookup: the build-lookup artifact.
    """
    veh, atm = vehicle_from_config(cfg), atmosphere_from_config(cfg)
    arrays = {"fit-xi": xi, "build-lookup": lookup}

    def source(stage, group):
        return arrays[stage].group(group)

    return {("panel" if name == "direct" else name): registry.build(name, veh, atm, cfg.constants, source)
            for name in registry.METHODS}


def run_comparison(cfg, inputs, progress) -> tuple[dict, dict, dict]:
    """Tables 3.3 and 3.4 on the test set: returns the stage's (datasets, units, meta).

    Args:
        cfg: the loaded config.
        inputs: ``{stage: artifact}`` of fit-xi and build-lookup.
        progress: optional ``progress(description, fraction)`` callback.
    """
    xi, lookup = inputs["fit-xi"], inputs["build-lookup"]
    ts = test_set(cfg)
    z, v, a, e = ts["altitude"], ts["velocity"], ts["alpha"], ts["elevon"]
    reps = cfg.compare.repeats
    models = models_from_inputs(cfg, xi, lookup)
    results, times = {}, {}
    for i, (name, model) in enumerate(models.items()):
        progress(f"timing {name}", i / (len(models) + 1))
        times[name], r = best_time(lambda m=model: m.full(z, v, a, e), reps)
        results[name] = r.values
    ref = results["panel"]
    table_3_4 = []
    errors = {}
    for name in models:
        row = {"method": name, "time_s": times[name]}
        for o in OUTPUTS:
            err = np.abs(results[name][o] - ref[o])
            errors[(name, o)] = err
            row[f"{o}_mae"] = None if name == "panel" else float(err.mean())
            row[f"{o}_max"] = None if name == "panel" else float(err.max())
        th = tt.TABLE_3_4[name]
        row.update(thesis_time_s=th[0], thesis_lift_mae=th[1], thesis_drag_mae=th[2], thesis_moment_mae=th[3])
        table_3_4.append(row)
    # Table 3.3: the basis sweep of the three-input TFC
    progress("basis sweep", len(models) / (len(models) + 1))
    veh, atm = models["tfc"].vehicle, models["tfc"].atmosphere
    tfc = models["tfc"]
    table_3_3 = []
    for n in cfg.tfc.basis_sweep:
        s = TFCSurrogate.from_arrays(xi.group(f"sweep/{n}"))
        m = MachTFCAero(veh, atm, s, tfc.temperature_tfc, tfc.trimmed_tfc, cfg.constants.t_sl)
        t_s, r = best_time(lambda m=m: m.full(z, v, a, e), reps)
        th = tt.TABLE_3_3.get(n, (None, None, None, None))
        table_3_3.append({
            "basis": n, "manifolds": s.n_manifolds, "bytes": s.nbytes // s.n_outputs,
            "lift_mae": float(np.abs(r.values["lift"] - ref["lift"]).mean()),
            "drag_mae": float(np.abs(r.values["drag"] - ref["drag"]).mean()),
            "moment_mae": float(np.abs(r.values["moment"] - ref["moment"]).mean()),
            "time_s": t_s, "thesis_lift_mae": th[2], "thesis_time_s": th[3],
        })
    temperature = temperature_errors(cfg, models["panel"], tfc, ts)
    data = {"test_set/" + k: ts[k] for k in ("altitude", "velocity", "alpha", "elevon", "mach")}
    units = {"test_set/altitude": "ft", "test_set/velocity": "ft/s", "test_set/alpha": "rad",
             "test_set/elevon": "rad", "test_set/mach": "1"}
    for (name, o), err in errors.items():
        if name != "panel":
            data[f"abs_error/{name}/{o}"] = err
            units[f"abs_error/{name}/{o}"] = "ft*lbf/ft" if o == "moment" else "lbf/ft"
    for o in OUTPUTS:
        data[f"panel/{o}"] = ref[o]
        units[f"panel/{o}"] = "ft*lbf/ft" if o == "moment" else "lbf/ft"
    meta = {"table_3_3": table_3_3, "table_3_4": table_3_4, "temperature": temperature,
            "samples": len(z)}
    map_data, map_units = trimmed_map(cfg, tfc)
    data.update(map_data)
    units.update(map_units)
    return data, units, meta


def trimmed_map(cfg, tfc: MachTFCAero, points: int = 81) -> tuple[dict, dict]:
    """The trimmed TFC on a Mach × α grid at sea level (the data of Figures 3.6 and 3.7).

    ``trimmed_map/mach`` [1] and ``trimmed_map/alpha`` [rad] (the trimmed domain)
    are the axes; ``lift``, ``drag`` [lbf/ft], ``t_ratio`` [1] and
    ``trimmed_elevon`` [rad] are ``(points, points)`` arrays over them.

    Args:
        cfg: the loaded config.
        tfc: the :class:`~hvtfc.aero.MachTFCAero`.
        points: grid points per axis.
    """
    m = np.linspace(*cfg.domains.mach, points)
    a = np.linspace(*cfg.domains.trimmed_alpha, points)
    mm, aa = np.meshgrid(m, a, indexing="ij")
    r = tfc.trimmed_tfc.evaluate(mm, aa)
    names = tfc.trimmed_tfc.output_names
    data = {"trimmed_map/mach": m, "trimmed_map/alpha": a}
    units = {"trimmed_map/mach": "1", "trimmed_map/alpha": "rad"}
    for k, unit in (("lift", "lbf/ft"), ("drag", "lbf/ft"), ("t_ratio", "1"), ("trimmed_elevon", "rad")):
        data[f"trimmed_map/{k}"] = np.asarray(r[names.index(k)], dtype=float)
        units[f"trimmed_map/{k}"] = unit
    return data, units


def temperature_errors(cfg, direct, tfc: MachTFCAero, ts) -> dict:
    """T_max errors [R] of the separate forward-panel fits and of one smooth fit.

    On the test set's (z, v, α), and on a fine α sweep through the kink
    where the two forward panels are equally hot.

    Args:
        cfg: the loaded config.
        direct: the panel model.
        tfc: the :class:`~hvtfc.aero.MachTFCAero`.
        ts: the test set (:func:`hvtfc.thesis.testset.test_set`).
    """
    smooth = MachTFCAero(tfc.vehicle, tfc.atmosphere, tfc.full_tfc, tfc.temperature_tfc,
                         tfc.trimmed_tfc, tfc.t_sl, smooth_temperature=True)
    z, v, a = ts["altitude"], ts["velocity"], ts["alpha"]
    ref = direct.full(z, v, a, 0.0).values["t_max"]
    sep = tfc.full(z, v, a, 0.0).values["t_max"]
    smo = smooth.full(z, v, a, 0.0).values["t_max"]
    zk = np.full(401, 60000.0)
    vk = np.full(401, 5000.0)
    ak = np.linspace(-0.06, 0.0, 401)
    smo_k = smooth.full(zk, vk, ak, 0.0).values["t_max"]
    ref_k = direct.full(zk, vk, ak, 0.0).values["t_max"]
    sep_k = tfc.full(zk, vk, ak, 0.0).values["t_max"]
    return {
        "separate_mae_R": float(np.abs(sep - ref).mean()), "separate_max_R": float(np.abs(sep - ref).max()),
        "smooth_mae_R": float(np.abs(smo - ref).mean()), "smooth_max_R": float(np.abs(smo - ref).max()),
        "kink_separate_max_R": float(np.abs(sep_k - ref_k).max()),
        "kink_smooth_max_R": float(np.abs(smo_k - ref_k).max()),
        "kink_alpha": ak.tolist(), "kink_direct": ref_k.tolist(), "kink_separate": sep_k.tolist(),
        "kink_smooth": smo_k.tolist(),
    }
