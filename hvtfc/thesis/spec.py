"""User problems: a thesis problem as a preset, with the start, horizon, nodes, targets and limits changed.

A :class:`ProblemSpec` names a preset (OCP 1, 2 or 3: its equations of motion,
cost and constraints, :mod:`hvtfc.thesis.problems`) and what the user changes:

- ``start``: the initial state, in the model's state order (x, z [ft], θ, α
  [rad], v [ft/s] and, for OCP 1, Q [rad/s]); a zero-moment problem ignores a
  sixth entry;
- ``tf`` [s] and ``nodes``: the horizon and the node count;
- ``settings``: keys of the preset's config section (``alpha_ref``,
  ``weight``, ``t_limit``, ``above_z``, ...), checked against that section;
- ``targets``: terminal equalities on states, ``{state: value}`` (held by
  DPIP's augmented Lagrangian);
- ``bounds``: path limits ``{state or "mach": (lo, hi)}`` (None for no
  limit) at every node after the first, added to the preset's own;
- ``initial_guess``: the initial controls, an array ``(nodes − 1,)`` or a
  CSV/HDF5 file with a control column (``elevon`` for OCP 1, ``q`` or
  ``q_control`` otherwise, or ``control``, or the only column beside ``t``),
  resampled at the node times when it has a ``t`` column (held values).

:func:`build_problem` builds the preset from a config with those changes
(the preset's builder is not touched) and then adds the targets and bounds to
its :class:`~hvtfc.ocp.problem.Problem`; :func:`solve_problem` solves it
(OCP 2 re-solves until its zone node sets settle, as the thesis's solve does).
The thesis's own problems are ``ProblemSpec(1)``, ``ProblemSpec(2)``, ``ProblemSpec(3)``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hvtfc.dynamics import FULL_STATE_NAMES, IV, IX, IZ
from hvtfc.errors import DomainError, InputError
from hvtfc.ocp.dpip import solve
from hvtfc.ocp.problem import next_state_constraint, rollout, stack_constraints
from hvtfc.thesis.export import limit_columns, solution_table
from hvtfc.thesis.problems import OCP, OCPSolution, build_ocp, constraint_violations
from hvtfc.thesis.zones import zone_masks

__all__ = ["ProblemSpec", "build_problem", "read_guess", "solve_problem", "spec_table"]

#: the scales the added constraints are divided by (order one, as the presets' own)
_SCALES = {"x": 1e4, "z": 1e4, "theta": 0.1, "alpha": 0.1, "v": 1e3, "q": 0.1, "mach": 1.0}
_SECTIONS = {1: "ocp1", 2: "ocp2", 3: "ocp3"}


@dataclass(frozen=True)
class ProblemSpec:
    """One optimal control problem: a thesis preset and what changes (see the module docstring)."""

    preset: int = 1
    start: tuple[float, ...] | None = None
    tf: float | None = None
    nodes: int | None = None
    settings: dict[str, float] = field(default_factory=dict)
    targets: dict[str, float] = field(default_factory=dict)
    bounds: dict[str, tuple[float | None, float | None]] = field(default_factory=dict)
    initial_guess: str | Path | np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.preset not in _SECTIONS:
            raise InputError(f"preset {self.preset!r} is unknown; allowed: 1, 2, 3")
        n = 6 if self.preset == 1 else 5
        names = FULL_STATE_NAMES[:n]
        for col in self.targets:
            if col not in names:
                raise InputError(f"target {col!r} is not a state of OCP {self.preset}; allowed: {', '.join(names)}")
        for col, (lo, hi) in self.bounds.items():
            if col not in (*names, "mach"):
                raise InputError(f"bound on {col!r}: not a state of OCP {self.preset} or mach; "
                                 f"allowed: {', '.join(names)}, mach")
            if lo is not None and hi is not None and lo > hi:
                raise InputError(f"bound on {col!r}: lower {lo:g} > upper {hi:g}")
        if self.start is not None and len(self.start) not in (5, 6):
            raise InputError(f"start has {len(self.start)} entries; give x, z, theta, alpha, v[, q]")
        if self.tf is not None and not (math.isfinite(self.tf) and self.tf > 0):
            raise InputError(f"tf {self.tf!r} must be a positive time [s]")
        if self.nodes is not None and (not isinstance(self.nodes, (int, np.integer)) or self.nodes < 3):
            raise InputError(f"nodes {self.nodes!r} must be an integer >= 3")

    @property
    def section(self) -> str:
        """The preset's config section (``ocp1``, ``ocp2``, ``ocp3``)."""
        return _SECTIONS[self.preset]


def configured(spec: ProblemSpec, cfg):
    """The config with the spec's start, horizon, nodes and settings in the preset's places.

    Args:
        spec: the user problem.
        cfg: the loaded config.
    """
    sec = getattr(cfg, spec.section)
    changes = dict(spec.settings)
    known = {f.name for f in dataclasses.fields(sec)}
    bad = sorted(set(changes) - known)
    if bad:
        raise InputError(f"setting {', '.join(bad)} is not a key of [{spec.section}]; "
                         f"allowed: {', '.join(sorted(known))}")
    if spec.tf is not None:
        changes["tf"] = float(spec.tf)
    if spec.nodes is not None:
        changes["nodes"] = int(spec.nodes)
    cfg = dataclasses.replace(cfg, **{spec.section: dataclasses.replace(sec, **changes)})
    if spec.start is not None:
        start = [float(v) for v in spec.start]
        full = start + list(cfg.simulation.start[len(start):])
        cfg = dataclasses.replace(cfg, simulation=dataclasses.replace(cfg.simulation, start=tuple(full)))
    return cfg


def read_guess(source, times: np.ndarray, preset: int) -> np.ndarray:
    """Initial controls ``(N − 1, 1)`` at the node times ``times (N,)`` from an array or a CSV/HDF5 file.

    Args:
        source: the controls ``(N − 1,)``, or a CSV/HDF5 table with a control column
            (``elevon`` [rad] for OCP 1, ``q_control`` or ``q`` [rad/s] otherwise) and
            optionally ``t`` [s] (then resampled, held, at the stage starts).
        times: the problem's node times ``(N,)`` [s].
        preset: the thesis problem, 1, 2 or 3 (which column is the control).
    """
    n_ctrl = times.size - 1
    if not isinstance(source, (str, Path)):
        u = np.asarray(source, dtype=float).reshape(-1)
        if u.size != n_ctrl:
            raise InputError(f"initial guess has {u.size} controls; the problem has {n_ctrl} (nodes - 1)")
        return u.reshape(-1, 1)
    from hvtfc.io import read_columns

    cols = read_columns(source)
    wanted = ("elevon",) if preset == 1 else ("q_control", "q")
    name = next((c for c in (*wanted, "control") if c in cols), None)
    others = [c for c in cols if c != "t"]
    if name is None and len(others) == 1:
        name = others[0]
    if name is None:
        raise InputError(f"initial guess {source}: no control column; give one of "
                         f"{', '.join((*wanted, 'control'))} (columns: {', '.join(cols)})")
    u = cols[name]
    if "t" in cols:
        t = cols["t"]
        ok = np.isfinite(u)
        if ok.sum() == 0 or np.any(np.diff(t[ok]) <= 0):
            raise InputError(f"initial guess {source}: column t must increase")
        idx = np.clip(np.searchsorted(t[ok], times[:-1], side="right") - 1, 0, ok.sum() - 1)
        u = u[ok][idx]  # held values at the stage starts
    else:
        u = u[np.isfinite(u)]
    if u.size != n_ctrl:
        raise InputError(f"initial guess {source}: {u.size} controls without a t column; "
                         f"the problem has {n_ctrl} (nodes - 1)")
    return np.asarray(u, dtype=float).reshape(-1, 1)


def _state_index(col: str) -> int:
    return FULL_STATE_NAMES.index(col)


def _added_constraints(spec: ProblemSpec, ocp: OCP):
    """The bounds as next-state constraints (scaled) and their names; (None, None, ()) when there are none."""
    dyn, pb = ocp.dynamics, ocp.problem
    rows, names = [], []
    for col, (lo, hi) in spec.bounds.items():
        for sign, lim in ((1.0, hi), (-1.0, lo)):
            if lim is not None and math.isfinite(lim):
                rows.append((col, sign, float(lim)))
                names.append(f"{col} {'<=' if sign > 0 else '>='} {lim:g} [{_SCALES[col]:g}]")
    if not rows:
        return None, None, ()
    n = dyn.n

    def c(X, j):
        out = []
        for col, sign, lim in rows:
            val = (dyn.aero.atmosphere.freestream(X[:, IZ], X[:, IV]).mach if col == "mach"
                   else X[:, _state_index(col)])
            out.append(sign * (val - lim) / _SCALES[col])
        return np.stack(out, axis=1)

    def c_jac(X, j):
        out = np.zeros((X.shape[0], len(rows), n))
        for r, (col, sign, _) in enumerate(rows):
            if col == "mach":
                fs = dyn.aero.atmosphere.freestream(X[:, IZ], X[:, IV], derivatives=True)
                out[:, r, IZ], out[:, r, IV] = sign * fs.dmach_dz, sign * fs.dmach_dv
            else:
                out[:, r, _state_index(col)] = sign / _SCALES[col]
        return out

    g, g_jac = next_state_constraint(c, pb.dynamics, c_jac, pb.dynamics_jac)
    return g, g_jac, tuple(names)


def _with_additions(spec: ProblemSpec, ocp: OCP) -> OCP:
    """The preset's problem with the spec's bounds stacked on its inequalities and its targets as terminal equalities."""
    pb = ocp.problem
    changes: dict = {"name": f"{pb.name} (user problem)"}
    g, g_jac, names = _added_constraints(spec, ocp)
    if g is not None:
        old = (pb.ineq, pb.ineq_jac)
        changes["ineq"], changes["ineq_jac"] = stack_constraints(old, (g, g_jac)) if pb.ineq else (g, g_jac)
        changes["ineq_names"] = (*(pb.ineq_names or ()), *names) if pb.ineq_names else None
        ocp = dataclasses.replace(ocp, ineq_rows=())  # the added rows have no IneqRow
    if spec.targets:
        idx = np.array([_state_index(c) for c in spec.targets])
        val = np.array(list(spec.targets.values()), dtype=float)
        scale = np.array([_SCALES[c] for c in spec.targets])
        jac = np.zeros((idx.size, pb.n))
        jac[np.arange(idx.size), idx] = 1.0 / scale
        changes["terminal_eq"] = lambda x: (np.asarray(x)[idx] - val) / scale
        changes["terminal_eq_jac"] = lambda x: jac.copy()
        changes["terminal_eq_names"] = tuple(f"{c} = {v:g} at tf [{s:g}]" for c, v, s in zip(spec.targets, val, scale))
    return dataclasses.replace(ocp, problem=dataclasses.replace(pb, **changes))


def build_problem(spec: ProblemSpec, cfg, aero, *, zones=None, hessian: str | None = None,
                  max_iter: int | None = None) -> tuple[OCP, object]:
    """The spec's problem ready for DPIP, and the config it was built from (start, horizon, settings applied).

    Args:
        spec: the user problem.
        cfg: the loaded config.
        aero: the aero model it is solved with.
        zones: the no-fly zone masks to impose (None: from the initial guess's flight).
        hessian: ``"full"``, ``"gauss-newton"`` or None (the config's per problem).
        max_iter: DPIP's iteration limit (None: the config's).
    """
    cfg2 = configured(spec, cfg)
    ocp = build_ocp(spec.preset, cfg2, aero, zones=zones, hessian=hessian, max_iter=max_iter)
    ocp = _with_additions(spec, ocp)
    if spec.initial_guess is not None:
        ocp = dataclasses.replace(ocp, u0=read_guess(spec.initial_guess, ocp.times, spec.preset))
    return ocp, cfg2


def solve_problem(spec: ProblemSpec, cfg, aero, *, hessian: str | None = None, max_iter: int | None = None,
                  max_outer: int = 6) -> OCPSolution:
    """Solve the spec's problem with DPIP (OCP 2: re-solved, warm, until its zone node sets settle).

    Args:
        spec: the user problem.
        cfg: the loaded config.
        aero: the aero model it is solved with.
        hessian: ``"full"``, ``"gauss-newton"`` or None (the config's per problem).
        max_iter: DPIP's iteration limit (None: the config's).
        max_outer: the most OCP 2 zone re-solves.
    """
    t0 = time.perf_counter()
    ocp, cfg2 = build_problem(spec, cfg, aero, hessian=hessian, max_iter=max_iter)
    try:
        uncontrolled = rollout(ocp.problem, ocp.u0)
    except DomainError as exc:
        raise DomainError(f"{ocp.problem.name}: the initial guess flies out of the model's domain: {exc}") from None
    u_start, outer, histories, settled = ocp.u0, 0, [], True
    while True:
        outer += 1
        res = solve(ocp.problem, u_start, ocp.options)
        histories.append(res.history)
        if spec.preset != 2 or not res.converged:
            break
        zones = zone_masks(cfg2, res.X[:, IX])
        if np.array_equal(zones, ocp.zones):
            break
        if outer >= max_outer:
            settled = False
            break
        ocp, _ = build_problem(spec, cfg, aero, zones=zones, hessian=hessian, max_iter=max_iter)
        u_start = res.U
    X, U = res.X, res.U
    outs = ocp.dynamics.outputs(X, np.vstack([U, U[-1:]]))
    viol = constraint_violations(cfg2, spec.preset, ocp.dynamics, X, U)
    for col, value in spec.targets.items():
        viol[f"target_{col}"] = float(abs(X[-1, _state_index(col)] - value))
    reason = res.stop_reason if settled else f"no-fly zone node sets did not settle in {max_outer} solves"
    if settled and res.message.startswith("infeasible"):
        reason = res.message
    hist = {k: np.concatenate([np.asarray(getattr(h, k)) for h in histories]) for k in
            ("cost", "violation", "du", "kkt_error", "mu", "step", "ineq_violation")}
    return OCPSolution(
        number=spec.preset, aero=aero.name, result=res, times=ocp.times,
        elevon=U[:, 0].copy() if spec.preset == 1 else outs["elevon"], t_max=outs["t_max"],
        uncontrolled=uncontrolled, time_s=time.perf_counter() - t0, outer_iterations=outer,
        converged=bool(res.converged and settled), stop_reason=reason, violations=viol, history=hist,
        stop_rule=res.stop_rule, kkt_error=float(res.kkt_error),
    )


def spec_table(spec: ProblemSpec, cfg, sol: OCPSolution, aero) -> tuple[list[dict], dict[str, str]]:
    """The solution as table rows and units (:func:`hvtfc.thesis.export.solution_table`), with the spec's limits.

    Args:
        spec: the user problem.
        cfg: the loaded config.
        sol: its :class:`~hvtfc.thesis.problems.OCPSolution`.
        aero: the aero model it was solved with (its atmosphere gives Mach).
    """
    cfg2 = configured(spec, cfg)
    X = sol.result.X
    mach = aero.atmosphere.freestream(X[:, IZ], X[:, IV]).mach
    limits = limit_columns(cfg2, spec.preset, X, spec.bounds, spec.targets)
    return solution_table(spec.preset, sol.times, X, sol.result.U, sol.elevon, sol.t_max, mach, limits)
