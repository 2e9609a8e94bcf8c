"""Compiled single-point kernels against the numpy array path on one point.

Rows (ratio = array path on one point / compiled kernel, both called from Python):

- ``tfc-point-grad``: TFC value + gradient at one point, 3 inputs, N_L = 6
  per input, 3 outputs (the full-state fit's shape; the built fit when the
  artifacts hold it, a synthetic one otherwise); baseline
  ``TFCSurrogate.evaluate(..., derivatives=1)`` on one-element arrays.
  Timed: :func:`hvtfc.kernels.tfc.point_into_k` on a :func:`~hvtfc.kernels.tfc.point_pack`
  (the point and the outputs live in the one array it takes); ``tuple_kernel_s`` is
  ``derivatives_k``, which takes six arguments and returns three new arrays.
  Target 1 µs. The row also reports the kernel's time inside compiled code
  (``in_compiled_s``: a compiled loop calling it, no Python call overhead).
- ``panel-point``: the panel method at one condition (lift, drag, moment,
  T_max); baseline ``panel_method`` on one-element arrays. Target 5 µs.
- ``kernels-compile-cold`` / ``kernels-compile-warm``: every kernel's first
  call (:func:`hvtfc.kernels.warmup.compile_all`) in a fresh process with an
  empty numba cache, then again with that cache warm (what a CI machine or a
  new install pays for everything; no target: the 30 s of a user's first call
  is the ``cold-start`` row of :mod:`benchmarks.bench_scaling`).
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numba
import numpy as np

from benchmarks.common import ROOT, default_cfg, median_time, row
from hvtfc.kernels import panel as kpanel
from hvtfc.kernels import tfc as ktfc
from hvtfc.physics import vehicle_from_config
from hvtfc.physics.panel import panel_method
from hvtfc.surrogates.tfc import DOMAIN_SLACK, TFCSurrogate

CALLS = 20_000


def _per_call(fn, calls: int, repeats: int) -> float:
    """Median over ``repeats`` of the mean time [s] of one of ``calls`` calls of ``fn()``."""
    def batch():
        for _ in range(calls):
            fn()
    return median_time(batch, repeats, warmup=1) / calls


@numba.njit(cache=False)
def _in_compiled(axes, xi_t, x, n):
    acc = 0.0
    for i in range(n):
        x[0] = 5.0 + 1e-9 * i
        res = ktfc.derivatives_k(axes, xi_t, x, True, 1)
        acc += res[2][0, 0]
    return acc


def _tfc(artifacts) -> TFCSurrogate:
    from hvtfc.errors import ArtifactError, InputError
    from hvtfc.pipeline.aero_loading import load_aero

    try:
        full = load_aero("tfc", default_cfg(), artifacts).full_tfc
    except (ArtifactError, InputError, OSError):  # no artifacts: a synthetic fit of the same shape
        full = None
    if full is not None and full.basis == (6, 6, 6):
        return full
    return TFCSurrogate.fit_function(
        lambda m, a, e: np.stack([np.sin(m) * a + e, np.exp(0.3 * m) - a * e, m * a * e]),
        domains=[(3.0, 7.0), (-0.2, 0.2), (-0.2, 0.2)], basis=(6, 6, 6), n_points=10)


def _tfc_row(artifacts, repeats):
    s = _tfc(artifacts)
    axes = ktfc.point_axes(s.domains, s.basis, DOMAIN_SLACK)
    xi_t = np.ascontiguousarray(s._xi_t)
    x = np.array([5.0, 0.05, -0.05])
    pack = ktfc.point_pack(axes, xi_t, True, 1)
    px = ktfc.pack_views(pack)[0]
    px[:] = x  # the point stays in the pack: each call reads it there and writes the outputs beside it
    ours = _per_call(functools.partial(ktfc.point_into_k, pack), CALLS, repeats)
    tuple_call = _per_call(lambda: ktfc.derivatives_k(axes, xi_t, x, True, 1), CALLS, repeats)
    one = [np.array([5.0]), np.array([0.05]), np.array([-0.05])]
    base = _per_call(lambda: s.evaluate(*one, derivatives=1), 500, repeats)
    _in_compiled(axes, xi_t, x.copy(), 10)
    inside = median_time(lambda: _in_compiled(axes, xi_t, x.copy(), CALLS), repeats, warmup=0) / CALLS
    return row("TFC value + gradient, one point, 3 inputs N_L = 6, 3 outputs (compiled, one-array entry)", ours,
               "TFCSurrogate.evaluate on one point (numpy array path)", base, 1e-6, id="tfc-point-grad",
               in_compiled_s=inside, tuple_kernel_s=tuple_call)


def _panel_row(cfg, repeats):
    v = vehicle_from_config(cfg)
    geom = kpanel.geometry(v)
    ours = _per_call(lambda: kpanel.panel_k(geom, 6.0, 0.05, 0.1, 100.0, 400.0, 1.4), CALLS, repeats)
    one = [np.array([q]) for q in (6.0, 0.05, 0.1)]
    base = _per_call(lambda: panel_method(v, *one, 100.0, 400.0), 300, repeats)
    return row("panel method, one condition (L, D, M, T_max; compiled kernel)", ours,
               "panel_method on one condition (numpy array path)", base, 5e-6, id="panel-point")


_COMPILE = ("import json, time; from hvtfc.kernels.warmup import compile_all; t0 = time.perf_counter(); "
            "r = compile_all(); print(json.dumps({'total': time.perf_counter() - t0, 'kernels': r}))")


def _compile_rows():
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(ROOT))
        for label in ("cold", "warm"):
            proc = subprocess.run([sys.executable, "-c", _COMPILE], env=env, capture_output=True, text=True,
                                  check=True, timeout=900)
            res = json.loads(proc.stdout)
            slowest = max(res["kernels"], key=res["kernels"].get)
            out.append(row(f"first call of every kernel, {label} numba cache (slowest: {slowest})",
                           res["total"], None, None, None if label == "cold" else 5.0,
                           id=f"kernels-compile-{label}", kernels=res["kernels"]))
    return out


def run(cfg=None, quick: bool = False, artifacts=None) -> list[dict]:
    cfg = cfg or default_cfg()
    repeats = 3 if quick else 7
    return [_tfc_row(Path(artifacts or ROOT / "artifacts"), repeats), _panel_row(cfg, repeats), *_compile_rows()]
