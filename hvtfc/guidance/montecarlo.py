"""Monte Carlo cases as tasks on ``dask.distributed``.

:func:`run_cases` sends one task per case, ``func(payload, case)``, to a Dask
cluster and gathers every result back to the calling process (the only one
that writes anything). The cluster is

- an embedded :class:`~distributed.LocalCluster` with one single-threaded
  worker process per core (or ``workers``), started and closed here; or
- an existing one at ``scheduler`` (``tcp://HOST:PORT``), which is left running.

The payload is one task the cases depend on (computed once, fetched by the
workers, recomputed if every copy of it is lost with its workers). A case's
exception is its result (``{"case": i, "error": "..."}``), never the run's; a worker that dies loses only its running cases, which the scheduler
runs again elsewhere (``retries`` more times for a task that raised in a
dying worker). Results come back in case order, so a run's output does not
depend on the number of workers or on which finished first.

The cluster handling and the task loop are the package's one executor,
:mod:`hvtfc._executor` (which also runs ``simulate``'s dispersion batch and
``build-mesh``); this module adds the per-case error results.
"""

from __future__ import annotations

import functools
import traceback
from collections.abc import Callable, Sequence

from hvtfc._executor import CONNECT_TIMEOUT_S, Executor, connect, map_chunks, single_threaded_env


def run_case(func: Callable, payload, case: int) -> dict:
    """``func(payload, case)``, or ``{"case", "error"}`` when it raises (the worker's task).

    Args:
        func: the case function, an importable module-level function.
        payload: what every case shares (sent to each worker once).
        case: the case number.
    """
    single_threaded_env()
    try:
        return func(payload, case)
    except Exception as exc:  # noqa: BLE001  a case's failure is its result, never the run's
        msg = " ".join(str(exc).split()) or type(exc).__name__
        return {"case": int(case), "error": f"{type(exc).__name__}: {msg}",
                "traceback": traceback.format_exc(limit=4)}


def run_cases(func: Callable, payload, cases: Sequence[int], *, scheduler: str | None = None,
              workers: int | None = None, retries: int = 2,
              progress: Callable[[int, int], None] | None = None, client=None) -> list[dict]:
    """Run ``func(payload, case)`` for every case on Dask; results in the order of ``cases``.

    Args:
        func: an importable module-level function (the workers import it).
        payload: anything picklable, sent to each worker once.
        scheduler: ``tcp://HOST:PORT`` of an existing cluster, else an embedded one.
        workers: worker processes of the embedded cluster (default: one per core).
        retries: extra attempts of a task whose worker failed.
        progress: ``progress(finished, total)`` after each finished case.
        client: an already connected ``distributed.Client`` (then nothing is started or closed).
    """
    return map_chunks(functools.partial(run_case, func), payload, [int(c) for c in cases],
                      Executor(dask=True, workers=workers, scheduler=scheduler, retries=retries),
                      progress=progress, client=client, label="case", on_failure=_lost)


def _lost(case: int, exc: BaseException) -> dict:
    """The result of a case whose task was lost (its workers kept dying)."""
    return {"case": int(case), "error": f"{type(exc).__name__}: {exc}"}


__all__ = ["CONNECT_TIMEOUT_S", "connect", "run_case", "run_cases"]
