"""Surrogate stages: build-mesh, fit-xi, build-lookup, compare (thesis §3)."""

from __future__ import annotations

import time

import numpy as np

from hvtfc.errors import InputError
from hvtfc.physics import vehicle_from_config
from hvtfc.pipeline.base import StageOutput
from hvtfc.pipeline.store import Columns
from hvtfc.surrogates import meshes
from hvtfc.surrogates.lookup import LookupTable
from hvtfc.surrogates.tfc import TFCSurrogate


# ----------------------------------------------------------------- build-mesh
def build_mesh(cfg, inputs, options, progress, artifacts=None):
    """Stage ``build-mesh``: the panel-method values on the Chebyshev-Gauss-Lobatto meshes.

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    m = cfg.mesh
    built = meshes.build_all(
        cfg, meshes.cgl_axes, {"full": m.full_state, "trimmed": m.trimmed, "four": m.four_input}, progress
    )
    data, units = meshes.flatten(built)
    meta = {k: [len(a) for a in v["axes"].values()] for k, v in built.items()}
    return StageOutput(data, units, {"mesh_sizes": meta})



# --------------------------------------------------------------------- fit-xi
def _basis(cfg_basis, override):
    return tuple(cfg_basis) if override is None else tuple([int(override)] * len(cfg_basis))


#: entries of a stored surrogate stacked over its outputs (axis 0)
PER_OUTPUT = ("xi", "values", "fit_residual_max", "fit_residual_rms")

#: where each fit's forces and moments hold (the full-state and trimmed fits are at sea level)
VALUES_AT = {"full": "sea-level pressure", "trimmed": "sea-level pressure", "sweep": "sea-level pressure",
             "temperature": "ratios T/T_inf", "four": "the altitude's own pressure"}


def _store(data, units, prefix, surrogate):
    """A surrogate's arrays, one unit per dataset: stacks over outputs or inputs as named columns."""
    outputs, inputs = tuple(surrogate.output_names), tuple(surrogate.input_names)
    for k, v in surrogate.to_arrays().items():
        name = f"{prefix}/{k}"
        if k in PER_OUTPUT:
            data[name] = Columns(v, outputs, tuple(meshes.OUTPUT_UNITS[o] for o in outputs), axis=0)
        elif k == "domains":  # (low, high) per input, in the input's unit
            data[name] = Columns(v, inputs, tuple(meshes.AXIS_UNITS[i] for i in inputs), axis=0)
        else:  # basis sizes, format version, kind and names
            data[name], units[name] = v, "1"


FULL_OUT = ("lift", "drag", "moment")
TEMP_OUT = ("t_ratio_upper", "t_ratio_lower", "t_ratio")
TRIMMED_OUT = ("lift", "drag", "trimmed_elevon", "t_ratio_upper", "t_ratio_lower", "t_ratio")


def _fit(axes, vals, outputs, basis, input_names, what) -> TFCSurrogate:
    """One TFC fit of the named mesh outputs (the domains are the mesh's end nodes)."""
    basis = tuple(basis) if not isinstance(basis, int) else (basis,) * len(axes)
    _check_basis(basis, axes, what)
    return TFCSurrogate.fit_tensor(axes, np.stack([vals[k] for k in outputs]), basis,
                                   [(a[0], a[-1]) for a in axes], output_names=outputs,
                                   input_names=input_names)


def fit_xi(cfg, inputs, options, progress, artifacts=None):
    """Stage ``fit-xi``: the TFC weights ξ of every mesh output (option ``basis`` overrides the config).

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    mesh = inputs["build-mesh"]
    override = options.get("basis")
    t = cfg.tfc
    data, units, meta = {}, {}, {"values_at": VALUES_AT}
    progress("full-state TFC", 0.0)
    axes, vals = meshes.unflatten(mesh, "full")
    full = _fit(axes, vals, FULL_OUT, _basis(t.basis, override), meshes.FULL_AXES, "full-state")
    _store(data, units, "full", full)
    temp = _fit(axes[:2], vals, TEMP_OUT, _basis(t.basis_temperature, override), meshes.FULL_AXES[:2],
                "temperature")
    _store(data, units, "temperature", temp)
    progress("trimmed TFC", 0.2)
    taxes, tvals = meshes.unflatten(mesh, "trimmed")
    trimmed = _fit(taxes, tvals, TRIMMED_OUT, _basis(t.basis_trimmed, override), meshes.TRIMMED_AXES,
                   "trimmed")
    _store(data, units, "trimmed", trimmed)
    progress("four-input TFC", 0.4)
    axes4, vals4 = meshes.unflatten(mesh, "four")
    t0 = time.perf_counter()
    four = _fit(axes4, vals4, FULL_OUT, _basis(t.basis_four_input, override), meshes.FOUR_AXES,
                "four-input")
    meta["four_input_fit_s"] = time.perf_counter() - t0
    _store(data, units, "four", four)
    progress("basis sweep (Table 3.3)", 0.6)
    for i, n in enumerate(t.basis_sweep):
        s = _fit(axes, vals, FULL_OUT, n, meshes.FULL_AXES, "tfc.basis_sweep")
        _store(data, units, f"sweep/{n}", s)
        progress(None, 0.6 + 0.4 * (i + 1) / len(t.basis_sweep))
    for name, s in (("full", full), ("temperature", temp), ("trimmed", trimmed), ("four", four)):
        meta[name] = {"basis": list(s.basis), "manifolds": s.n_manifolds, "bytes": s.nbytes,
                      "residual_max": dict(zip(s.output_names, map(float, s.fit_residual_max))),
                      "residual_rms": dict(zip(s.output_names, map(float, s.fit_residual_rms)))}
    return StageOutput(data, units, meta)


def _check_basis(basis, axes, what):
    for n, a in zip(basis, axes):
        if n > len(a):
            raise InputError(f"{what} basis {n} exceeds the {len(a)} mesh points of its input; "
                             "lower --basis or raise the mesh size")


# --------------------------------------------------------------- build-lookup
def build_lookup(cfg, inputs, options, progress, artifacts=None):
    """Stage ``build-lookup``: the evenly spaced multilinear lookup tables.

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    n = cfg.lookup.nodes
    vehicle = vehicle_from_config(cfg)
    data, units = {}, {}
    progress("Mach lookup", 0.0)
    ax = meshes.even_axes(cfg, "full", n)
    v = meshes.full_state_values(cfg, vehicle, ax)
    mach_vals = np.stack([v["lift"], v["drag"], v["moment"],
                          np.broadcast_to(v["t_ratio"][:, :, None], v["lift"].shape)])
    tables = {"mach": LookupTable(domains=np.array([(a[0], a[-1]) for a in ax]), values=mach_vals,
                                  input_names=meshes.FULL_AXES, output_names=("lift", "drag", "moment", "t_ratio"))}
    progress("trimmed lookup", 0.1)
    ax = meshes.even_axes(cfg, "trimmed", n)
    v = meshes.trimmed_values(cfg, vehicle, ax)
    tables["trimmed"] = LookupTable(domains=np.array([(a[0], a[-1]) for a in ax]),
                                    values=np.stack([v["lift"], v["drag"], v["trimmed_elevon"], v["t_ratio"]]),
                                    input_names=meshes.TRIMMED_AXES,
                                    output_names=("lift", "drag", "trimmed_elevon", "t_ratio"))
    ax = meshes.even_axes(cfg, "four", n)
    v = meshes.four_input_values(cfg, vehicle, ax, lambda d, f: progress("four-input lookup", 0.2 + 0.8 * f))
    tables["four"] = LookupTable(domains=np.array([(a[0], a[-1]) for a in ax]),
                                 values=np.stack([v["lift"], v["drag"], v["moment"], v["t_max"]]),
                                 input_names=meshes.FOUR_AXES, output_names=("lift", "drag", "moment", "t_max"))
    for name, tab in tables.items():
        _store(data, units, name, tab)
    return StageOutput(data, units, {"nodes": n, "values_at": {"mach": VALUES_AT["full"],
                                                               "trimmed": VALUES_AT["trimmed"],
                                                               "four": VALUES_AT["four"]}})



# -------------------------------------------------------------------- compare
def compare(cfg, inputs, options, progress, artifacts=None):
    """Stage ``compare``: accuracy and speed of every aerodynamic method (Tables 3.3, 3.4).

    Args:
        cfg: the loaded config.
        inputs: ``{stage name: artifact}`` of the stages it reads.
        options: its options (see the stage's ``defaults`` in :data:`hvtfc.pipeline.stages.STAGES`).
        progress: ``progress(description, fraction)`` callback.
        artifacts: the artifacts folder (default ``artifacts``).
    """
    from hvtfc.thesis.compare import run_comparison

    return StageOutput(*run_comparison(cfg, inputs, progress))

