"""The thesis's trajectory scenarios (docs/model.md §9; Tables 2.4, 3.5/3.6, Figures 2.10–2.13, 3.8/3.9).

Every parameter comes from the config's ``[simulation]`` section:
:func:`verification` (Table 2.4, Figures 2.10–2.13, the panel method),
:func:`method_error` (Tables 3.5/3.6, Figures 3.8/3.9: each aerodynamic
model against the panel method) and :func:`dispersion` (start-state
dispersions in batch mode); :func:`run_scenarios` runs one or all of them.

The scenarios receive aerodynamic models already built (a mapping from the
method's name to its model, or a callable ``aero(method) -> AeroModel``);
loading surrogates from artifacts is the pipeline's job
(:func:`hvtfc.pipeline.aero_loading.aero_model`). The panel method is built
here from the config when it is not given.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from hvtfc._memory import check_fits
from hvtfc.aero import AeroModel, DirectAero, registry
from hvtfc.dynamics import IALPHA, IX, IZ, dynamics_from_config
from hvtfc.errors import ArtifactError, InputError
from hvtfc.simulate import (
    AlphaFeedback,
    NodeControl,
    Progress,
    TimeControl,
    Trajectory,
    TrajectoryBatch,
    constant_control,
    cosine_control,
    simulate,
)

#: aerodynamic methods flown by the method-error scenario, per model (Table 3.6): every
#: method of the registry that has the model
METHODS = {model: registry.names(model) for model in registry.MODELS}

AeroSource = Mapping[str, AeroModel] | Callable[[str], AeroModel]
"""Aerodynamic models by method name: a mapping, or ``aero(method)`` (which may raise
ArtifactError or InputError for a model it cannot build: the method is then skipped)."""


def no_progress(*_a, **_k) -> None:
    """A progress callback that shows nothing."""


def _part(progress: Progress, lo: float, hi: float) -> Progress:
    """A progress callback mapping a sub-task's fraction [0, 1] into [lo, hi] of the whole."""

    def update(desc=None, fraction=None):
        progress(desc, None if fraction is None else lo + (hi - lo) * fraction)

    return update


# =============================================================================
# Config-driven setup
# =============================================================================


def q_profile(cfg, zero: bool = False) -> TimeControl:
    """Q(t) = q_amplitude cos(π t / q_period) [rad/s] (eq. 2.25), or Q ≡ 0.

    Args:
        cfg: the loaded config.
        zero: Q ≡ 0 instead of the cosine.
    """
    if zero:
        return constant_control(0.0, "Q = 0")
    s = cfg.simulation
    return cosine_control(
        0.0, s.q_amplitude, s.q_period, f"Q = {s.q_amplitude:g} cos(pi t/{s.q_period:g})"
    )


def elevon_profile(cfg) -> TimeControl:
    """δe(t) = elevon_mean + elevon_amplitude cos(π t / elevon_period) [rad] (eq. 3.8).

    Args:
        cfg: the loaded config.
    """
    s = cfg.simulation
    return cosine_control(
        s.elevon_mean, s.elevon_amplitude, s.elevon_period,
        f"de = {s.elevon_mean:g} + {s.elevon_amplitude:g} cos(pi t/{s.elevon_period:g})",
    )


def model_dt(cfg, model: str) -> float:
    """The RK4 step [s] of a model's runs.

    Full state: ``simulation.rk4_dt``. Zero moment: ``simulation.zero_moment_dt``
    (the zero-moment dynamics has no short-period mode; RK4 at 0.5 s is within
    0.01 ft of a converged solution over the 120 s runs, at a fraction of the cost).

    Args:
        cfg: the loaded config.
        model: ``full-state`` or ``zero-moment``.
    """
    s = cfg.simulation
    if model == "full-state":
        return float(s.rk4_dt)
    return float(s.zero_moment_dt)


def panel_aero(cfg, vehicle: str | None = None) -> DirectAero:
    """The panel method for a vehicle variant (default: the config's).

    Args:
        cfg: the loaded config.
        vehicle: a variant name (``stable``, ``unstable``).
    """
    from hvtfc.physics import atmosphere_from_config, vehicle_from_config

    return DirectAero(vehicle_from_config(cfg, vehicle), atmosphere_from_config(cfg), cfg.constants.gamma)


def _aero_for(aero: AeroSource | None, cfg, method: str) -> AeroModel:
    """The model of ``method`` from ``aero``; the panel method from the config when not given.

    Raises:
        ArtifactError, InputError: ``aero`` cannot give the model.
    """
    if isinstance(aero, Mapping):
        if method in aero:
            return aero[method]
    elif aero is not None:
        return aero(method)
    if method == "direct":
        return panel_aero(cfg)
    raise InputError(f"no {method!r} aerodynamic model was given")


def start_state(cfg, model: str) -> np.ndarray:
    """The config's start state (``simulation.start``), cut to the model's states.

    Args:
        cfg: the loaded config.
        model: ``full-state`` or ``zero-moment``.
    """
    x0 = np.array(cfg.simulation.start, dtype=float)
    return x0 if model == "full-state" else x0[:5]


def run_model(
    cfg,
    model: str,
    aero: AeroModel,
    control,
    tf: float,
    x0=None,
    integrator: str = "rk4",
    progress: Progress | None = None,
    label: str = "",
) -> Trajectory | TrajectoryBatch:
    """One run of ``model`` with ``aero``, every setting from the config (start, step, tolerances).

    Args:
        cfg: the loaded config.
        model: ``full-state`` or ``zero-moment``.
        aero: the :class:`~hvtfc.aero.AeroModel`.
        control: the control law (see :func:`hvtfc.simulate.simulate`).
        tf: final time [s].
        x0: start state ``(n,)`` [ft, ft, rad, rad, ft/s(, rad/s)] (default: the config's).
        integrator: ``rk4`` or an adaptive stepper (``RK45``, ``DOP853``, ``RK23``).
        progress: optional ``progress(description, fraction)`` callback.
        label: a short description stored in the result.
    """
    s = cfg.simulation
    dyn = dynamics_from_config(cfg, model, aero)
    x0 = start_state(cfg, model) if x0 is None else x0
    return simulate(
        dyn, x0, control, tf, model_dt(cfg, model), integrator, s.rtol, s.atol, s.max_step,
        progress, label,
    )


# =============================================================================
# Comparisons
# =============================================================================


def position_error(run: Trajectory, reference: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """√(Δx² + Δz²) [ft] over time: the reference interpolated to ``run``'s times.

    Only times both runs reached count (a run that stopped early is compared
    up to its end). Returns (t [s], error [ft]).

    Args:
        run: the trajectory compared.
        reference: the reference trajectory.
    """
    t_end = min(run.t_final, reference.t_final)
    sel = run.t <= t_end + 1e-9
    t = run.t[sel]
    xr = np.interp(t, reference.t, reference.states[:, IX])
    zr = np.interp(t, reference.t, reference.states[:, IZ])
    return t, np.hypot(run.states[sel, IX] - xr, run.states[sel, IZ] - zr)


def max_position_error(run: Trajectory, reference: Trajectory) -> float:
    """Largest √(Δx² + Δz²) [ft] over the common times.

    Args:
        run: the trajectory compared.
        reference: the reference trajectory.
    """
    _, e = position_error(run, reference)
    return float(e.max()) if e.size else float("nan")


# =============================================================================
# Scenarios
# =============================================================================

#: verification runs: profile key -> human label
PROFILES = {"q-zero": "Q = 0", "q-cos": "Q = q_amplitude cos(pi t/q_period)"}


def verification(
    cfg, integrator: str = "rk4", progress: Progress | None = None, profiles=("q-zero", "q-cos"),
) -> dict[str, Trajectory]:
    """Table 2.4 / Figures 2.10–2.13 with the panel method.

    For each pseudo-control profile (Q = 0 and Q = q_amplitude cos(π t/q_period)):
    the zero-moment run of the stable and of the unstable vehicle for
    ``zero_moment_tf``, then the full-state model flying the recovered
    δe_trim history open loop (stable and unstable) and the unstable vehicle
    with the α feedback of eq. 2.26 (gain ``simulation.feedback_gain``).

    Returns ``{"<vehicle>/<profile>/<run>": Trajectory}`` with run in
    ``zero-moment``, ``open-loop``, ``feedback``.

    Args:
        cfg: the loaded config.
        integrator: ``rk4`` or an adaptive stepper (``RK45``, ``DOP853``, ``RK23``).
        progress: optional ``progress(description, fraction)`` callback.
        profiles: the Q profiles flown (``q-zero``, ``q-cos``).
    """
    progress = progress or no_progress
    s = cfg.simulation
    runs: dict[str, Trajectory] = {}
    jobs = [(p, v) for p in profiles for v in ("stable", "unstable")]
    total = len(jobs) * 2 + len(profiles)
    done = 0

    def step(desc):
        nonlocal done
        progress(desc, done / total)
        done += 1
        return _part(progress, (done - 1) / total, done / total)

    for prof, veh in jobs:
        aero = panel_aero(cfg, veh)
        ctrl = q_profile(cfg, zero=prof == "q-zero")
        part = step(f"{veh} {prof}: zero moment")
        zm = run_model(cfg, "zero-moment", aero, ctrl, s.zero_moment_tf, integrator=integrator,
                       progress=part, label=f"{veh} vehicle, zero moment, {ctrl.label}")
        runs[f"{veh}/{prof}/zero-moment"] = zm
        replay = NodeControl(zm.t, zm.elevon, kind="linear", label="zero-moment de_trim history")
        x0 = start_state(cfg, "full-state")
        part = step(f"{veh} {prof}: full state, open loop")
        runs[f"{veh}/{prof}/open-loop"] = run_model(
            cfg, "full-state", aero, replay, zm.t_final, x0=x0, integrator=integrator,
            progress=part, label=f"{veh} vehicle, full state, open-loop de_trim replay ({ctrl.label})",
        )
        if veh == "unstable":
            fb = AlphaFeedback(zm.t, zm.elevon, zm.states[:, IALPHA], s.feedback_gain,
                               aero.vehicle.elevon_limit)
            part = step(f"{veh} {prof}: full state, feedback K = {s.feedback_gain:g}")
            runs[f"{veh}/{prof}/feedback"] = run_model(
                cfg, "full-state", aero, fb, zm.t_final, x0=x0, integrator=integrator,
                progress=part, label=f"{veh} vehicle, full state, de_trim replay + alpha feedback "
                f"K = {s.feedback_gain:g} ({ctrl.label})",
            )
    progress("verification done", 1.0)
    return runs


def verification_rows(runs: dict[str, Trajectory]) -> list[dict]:
    """One row per full-state replay: its deviation from its zero-moment run.

    Args:
        runs: the runs of :func:`verification`.
    """
    rows = []
    for key, run in runs.items():
        veh, prof, kind = key.split("/")
        if kind == "zero-moment":
            continue
        ref = runs[f"{veh}/{prof}/zero-moment"]
        _, e = position_error(run, ref)
        rows.append({
            "vehicle": veh, "profile": prof, "run": kind,
            "max_position_error_ft": float(e.max()) if e.size else float("nan"),
            "final_position_error_ft": float(e[-1]) if e.size else float("nan"),
            "t_final_s": run.t_final, "reference_t_final_s": ref.t_final,
            "status": run.status, "message": run.message, "time_s": run.wall_time,
        })
    return rows


def method_error(
    cfg,
    aero: AeroSource | None = None,
    methods: dict[str, Sequence[str]] | None = None,
    integrator: str = "rk4",
    progress: Progress | None = None,
) -> tuple[list[dict], dict[str, Trajectory], list[str]]:
    """Tables 3.5/3.6, Figures 3.8/3.9: each aero method against the panel method.

    Full state for ``full_state_tf`` with δe(t) of eq. 3.8, zero moment for
    ``zero_moment_tf`` with Q(t) of eq. 2.25, stable vehicle, one run per
    method, the config's vehicle variant. ``aero`` gives the models by
    method name (the panel method is built from the config when it does not
    give it); methods it cannot give are skipped with a note.

    Returns (rows ``{"model", "method", "max_position_error_ft", "time_s",
    "status", "message"}``, ``{"<model>/<method>": Trajectory}``, notes).

    Args:
        cfg: the loaded config.
        aero: where the surrogates come from (default: the artifacts).
        methods: ``{model: [method, ...]}`` to fly (default: every registered method).
        integrator: ``rk4`` or an adaptive stepper (``RK45``, ``DOP853``, ``RK23``).
        progress: optional ``progress(description, fraction)`` callback.
    """
    progress = progress or no_progress
    s = cfg.simulation
    methods = methods or METHODS
    jobs = [(mdl, meth) for mdl in ("full-state", "zero-moment") for meth in methods.get(mdl, ())]
    rows, runs, notes = [], {}, []
    refs: dict[str, Trajectory] = {}
    for i, (mdl, meth) in enumerate(jobs):
        n_jobs = max(1, len(jobs))
        progress(f"method error: {mdl}, {meth}", i / n_jobs)
        try:
            model = _aero_for(aero, cfg, meth)
        except (ArtifactError, InputError) as exc:
            notes.append(f"{mdl} {meth}: skipped ({exc})")
            continue
        ctrl = elevon_profile(cfg) if mdl == "full-state" else q_profile(cfg)
        tf = s.full_state_tf if mdl == "full-state" else s.zero_moment_tf
        run = run_model(cfg, mdl, model, ctrl, tf, integrator=integrator,
                        progress=_part(progress, i / n_jobs, (i + 1) / n_jobs),
                        label=f"{mdl}, {meth}, {ctrl.label}")
        runs[f"{mdl}/{meth}"] = run
        if meth == "direct":
            refs[mdl] = run
        err = max_position_error(run, refs[mdl]) if mdl in refs and meth != "direct" else None
        rows.append({
            "model": mdl, "method": meth, "max_position_error_ft": err, "time_s": run.wall_time,
            "status": run.status, "message": run.message,
        })
    progress("method error done", 1.0)
    return rows, runs, notes


def dispersion(
    cfg,
    samples: int | None = None,
    aero: AeroModel | None = None,
    progress: Progress | None = None,
) -> tuple[TrajectoryBatch, dict]:
    """Zero-moment runs from dispersed start states, all at once (batch RK4).

    Start states: ``simulation.start`` plus normal perturbations with the
    standard deviations ``simulation.dispersion.sigma`` (state units; the
    zero-moment model uses the first five), seed ``dispersion.seed``; the
    first sample is the undispersed start. Control: Q(t) of eq. 2.25 for
    ``zero_moment_tf``. Returns the batch and a summary (completed count,
    final downrange and altitude mean and standard deviation [ft], largest
    deviation from the nominal run [ft]).

    Args:
        cfg: the loaded config.
        samples: number of dispersed cases (default: the config's).
        aero: the aero model (default: the panel method).
        progress: optional ``progress(description, fraction)`` callback.
    """
    s = cfg.simulation
    d = s.dispersion
    n = int(samples if samples is not None else d.samples)
    if n < 1:
        raise InputError(f"--samples {n} must be at least 1")
    steps = int(s.zero_moment_tf / s.zero_moment_dt) + 1  # states, controls, outputs, deviations: ~120 B a node
    what = f"--samples {n}" if samples is not None else f"config simulation.dispersion.samples = {n}"
    check_fits(what, 120.0 * n * steps, "use fewer samples")
    aero = aero or panel_aero(cfg)
    x0 = start_state(cfg, "zero-moment")
    rng = np.random.default_rng(d.seed)
    sig = np.array(d.sigma[:5], dtype=float)
    starts = x0 + rng.standard_normal((n, 5)) * sig
    starts[0] = x0
    batch = run_model(cfg, "zero-moment", aero, q_profile(cfg), s.zero_moment_tf, x0=starts,
                      progress=progress, label="dispersed start, zero moment")
    ok = batch.completed
    fin = batch.states[ok, -1]
    nominal = batch.states[0]
    dev = np.hypot(batch.states[:, :, IX] - nominal[:, IX], batch.states[:, :, IZ] - nominal[:, IZ])
    summary = {
        "samples": n, "completed": int(ok.sum()), "stopped": int((~ok).sum()),
        "final_x_mean_ft": float(fin[:, IX].mean()) if ok.any() else None,
        "final_x_std_ft": float(fin[:, IX].std()) if ok.any() else None,
        "final_z_mean_ft": float(fin[:, IZ].mean()) if ok.any() else None,
        "final_z_std_ft": float(fin[:, IZ].std()) if ok.any() else None,
        "max_deviation_ft": float(np.nanmax(dev)) if np.isfinite(dev).any() else None,
        "time_s": batch.wall_time,
        "first_stop": next((batch.messages[i] for i in np.flatnonzero(~ok)), ""),
    }
    return batch, summary


# =============================================================================
# Storage helpers
# =============================================================================


def trajectory_datasets(prefix: str, run: Trajectory) -> tuple[dict, dict, dict]:
    """(data, units, meta) of one trajectory under ``prefix/`` for an artifact.

    Args:
        prefix: the group the datasets go under.
        run: the trajectory.
    """
    data = {
        f"{prefix}/t": run.t, f"{prefix}/states": run.states, f"{prefix}/controls": run.controls,
        f"{prefix}/elevon": run.elevon, f"{prefix}/t_max": run.t_max, f"{prefix}/mach": run.mach,
    }
    units = {
        f"{prefix}/t": "s", f"{prefix}/states": ",".join(run.state_units),
        f"{prefix}/controls": ",".join(run.control_units), f"{prefix}/elevon": "rad",
        f"{prefix}/t_max": "R", f"{prefix}/mach": "1",
    }
    meta = {
        "model": run.model, "method": run.method, "integrator": run.integrator,
        "status": run.status, "message": run.message, "wall_time_s": run.wall_time,
        "state_names": list(run.state_names), "control_names": list(run.control_names),
        "label": run.label,
    }
    return data, units, meta


@dataclass(frozen=True)
class ScenarioResults:
    """Everything a ``simulate`` run produced (for the stage, the CLI and the figures)."""

    verification: dict[str, Trajectory] = field(default_factory=dict)
    verification_rows: list[dict] = field(default_factory=list)
    method_runs: dict[str, Trajectory] = field(default_factory=dict)
    method_rows: list[dict] = field(default_factory=list)
    dispersion: TrajectoryBatch | None = None
    dispersion_summary: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


SCENARIOS = ("verification", "method-error", "dispersion", "all")


def run_scenarios(
    cfg,
    scenario: str = "all",
    samples: int | None = None,
    aero: AeroSource | None = None,
    progress: Progress | None = None,
) -> ScenarioResults:
    """Run one scenario (or all) with the config's settings; ``aero`` as in :func:`method_error`.

    Args:
        cfg: the loaded config.
        scenario: ``verification``, ``method-error``, ``dispersion`` or ``all``.
        samples: dispersion cases (default: the config's).
        aero: as in :func:`method_error`.
        progress: optional ``progress(description, fraction)`` callback.
    """
    if scenario not in SCENARIOS:
        raise InputError(f"scenario {scenario!r} is unknown; allowed: {', '.join(SCENARIOS)}")
    progress = progress or no_progress
    # shares of the progress bar (rough cost with the panel method)
    weights = {"verification": 0.6, "method-error": 0.15, "dispersion": 0.25}
    todo = [k for k in weights if scenario in (k, "all")]
    total = sum(weights[k] for k in todo)
    bounds, lo = {}, 0.0
    for k in todo:
        bounds[k] = (lo / total, (lo + weights[k]) / total)
        lo += weights[k]
    out: dict = {"notes": []}
    if "verification" in bounds:
        v = verification(cfg, progress=_part(progress, *bounds["verification"]))
        out["verification"] = v
        out["verification_rows"] = verification_rows(v)
    if "method-error" in bounds:
        rows, runs, notes = method_error(
            cfg, aero, progress=_part(progress, *bounds["method-error"])
        )
        out.update(method_rows=rows, method_runs=runs)
        out["notes"] += notes
    if "dispersion" in bounds:
        part = _part(progress, *bounds["dispersion"])
        part("dispersion (batch RK4)", 0.0)
        batch, summary = dispersion(cfg, samples, progress=part)
        out.update(dispersion=batch, dispersion_summary=summary)
    return ScenarioResults(**out)


__all__ = [
    "METHODS",
    "PROFILES",
    "SCENARIOS",
    "AeroSource",
    "ScenarioResults",
    "dispersion",
    "elevon_profile",
    "max_position_error",
    "method_error",
    "model_dt",
    "panel_aero",
    "position_error",
    "q_profile",
    "run_model",
    "run_scenarios",
    "start_state",
    "trajectory_datasets",
    "verification",
    "verification_rows",
]
