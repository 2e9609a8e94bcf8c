"""The executor's benchmarks (hvtfc/_executor.py): simulate's dispersion batch on Dask.

Rows, each with a stable ``id`` (ratio = baseline time / ours):

- ``executor-localcluster-startup``: starting and closing the embedded
  LocalCluster with two worker processes and a first task on each (the
  workers import hvtfc); the cost a batch must pay back, which sets
  ``executor.dispersion_min_samples``.
- ``simulate-dispersion-dask-1-worker`` and ``simulate-dispersion-dask``:
  ``BATCH`` zero-moment trajectories from dispersed starts (panel method,
  chunks of ``simulation.dispersion.chunk_samples``) on an embedded cluster of
  one and of two worker processes, cluster start-up included; baseline: the
  same chunks in this process (the numpy batch path), measured in the same
  run. The two-worker row also carries its speed-up over one worker
  (``scaling_1_to_2``), the time of the same samples as one unchunked numpy
  batch (``one_batch_s``: what chunking costs in this process) and whether the
  three chunked batches are identical to the bit.

Best of two timings each, interleaved (the batches take tens of seconds and
the machine is shared: its load drifts between runs); one with ``--quick``.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from benchmarks.common import default_cfg, row

BATCH = 8000
QUICK_BATCH = 4000


def _warm(payload, chunk):
    """A first task: the worker imports the dispersion code and flies two short runs."""
    from hvtfc.thesis.scenarios import fly_dispersed

    return fly_dispersed(payload, chunk).states.shape


def startup_row(cfg, repeats: int) -> dict:
    from hvtfc import _executor
    from hvtfc.thesis.scenarios import panel_aero, start_state

    x0 = np.array([start_state(cfg, "zero-moment")] * 2)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _executor.map_chunks(_warm, (cfg, panel_aero(cfg)), [x0, x0], _executor.Executor(True, 2))
        times.append(time.perf_counter() - t0)
    return row("embedded LocalCluster, 2 worker processes: start, one first task each, close",
               min(times), id="executor-localcluster-startup", repeats=repeats)


def _timed(cfg, n, executor):
    from hvtfc.thesis.scenarios import dispersion

    t0 = time.perf_counter()
    batch, _ = dispersion(cfg, n, executor=executor)
    return time.perf_counter() - t0, batch


def dispersion_rows(cfg, n: int, repeats: int) -> list[dict]:
    from hvtfc._executor import IN_PROCESS, Executor
    from hvtfc.thesis.scenarios import dispersion

    dispersion(cfg, 10)  # warm this process (the workers warm up inside their timings)
    whole = dataclasses.replace(cfg, simulation=dataclasses.replace(cfg.simulation, dispersion=dataclasses.replace(
        cfg.simulation.dispersion, chunk_samples=n)))
    runs = {"here": (cfg, IN_PROCESS), "one": (cfg, Executor(True, 1)), "two": (cfg, Executor(True, 2)),
            "whole": (whole, IN_PROCESS)}  # whole: the samples as one numpy batch (no chunks)
    best, batches = {}, {}
    for _ in range(repeats):  # interleaved, best of: the machine's load drifts between the runs
        for k, (c, ex) in runs.items():
            t, batches[k] = _timed(c, n, ex)
            best[k] = min(t, best.get(k, t))
    t_here, t_one, t_two, t_whole = best["here"], best["one"], best["two"], best["whole"]
    here, one, two = batches["here"], batches["one"], batches["two"]
    same = all(np.array_equal(here.states, b.states, equal_nan=True) and np.array_equal(here.last, b.last)
               for b in (one, two))
    chunks = -(-n // cfg.simulation.dispersion.chunk_samples)
    name = (f"{n} dispersed zero-moment trajectories (panel method, {chunks} chunks), embedded LocalCluster")
    base = "the same chunks in this process (numpy batch)"
    return [
        row(f"{name}, 1 worker process", t_one, base, t_here, id="simulate-dispersion-dask-1-worker",
            samples=n, chunks=chunks, workers=1, repeats=repeats),
        row(f"{name}, 2 worker processes", t_two, base, t_here, id="simulate-dispersion-dask",
            samples=n, chunks=chunks, workers=2, one_worker_s=t_one, scaling_1_to_2=t_one / t_two,
            one_batch_s=t_whole, identical=bool(same), repeats=repeats),
    ]


def run(cfg=None, quick: bool = False, artifacts=None) -> list[dict]:
    cfg = cfg or default_cfg()
    repeats = 1 if quick else 2
    return [startup_row(cfg, repeats), *dispersion_rows(cfg, QUICK_BATCH if quick else BATCH, repeats)]


if __name__ == "__main__":
    for r in run(quick=False):
        print(r)
