"""Monte Carlo cases as tasks on ``dask.distributed``.

:func:`run_cases` sends one task per case, ``func(payload, case)``, to a Dask
cluster and gathers every result back to the calling process (the only one
that writes anything). The cluster is

- an embedded :class:`~distributed.LocalCluster` with one single-threaded
  worker process per core (or ``workers``), started and closed here; or
- an existing one at ``scheduler`` (``tcp://HOST:PORT``), which is left running.

The payload is sent to the workers once (scattered), the cases reference
it. A case's exception is its result (``{"case": i, "error": "..."}``), never the
run's; a worker that dies loses only its running cases, which the scheduler
runs again elsewhere (``retries`` more times for a task that raised in a
dying worker). Results come back in case order, so a run's output does not
depend on the number of workers or on which finished first.
"""

from __future__ import annotations

import logging
import os
import time
import traceback
from collections.abc import Callable, Sequence

from hvtfc.errors import InputError

#: seconds to wait for an existing scheduler before saying it is unreachable
CONNECT_TIMEOUT_S = 5.0


def _single_threaded_env() -> None:
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def run_case(func: Callable, payload, case: int) -> dict:
    """``func(payload, case)``, or ``{"case", "error"}`` when it raises (the worker's task).

    Args:
        func: the case function, an importable module-level function.
        payload: what every case shares (scattered to the workers once).
        case: the case number.
    """
    _single_threaded_env()
    try:
        return func(payload, case)
    except Exception as exc:  # noqa: BLE001  a case's failure is its result, never the run's
        msg = " ".join(str(exc).split()) or type(exc).__name__
        return {"case": int(case), "error": f"{type(exc).__name__}: {msg}",
                "traceback": traceback.format_exc(limit=4)}


def connect(scheduler: str | None = None, workers: int | None = None):
    """A ``(client, cluster)`` pair: the embedded cluster (``cluster`` set) or the one at ``scheduler``.

    Args:
        scheduler: ``tcp://HOST:PORT`` of an existing cluster (None: start an embedded LocalCluster).
        workers: worker processes of the embedded cluster (None: one per core).

    Raises:
        InputError: ``scheduler`` is not a ``tcp://HOST:PORT`` address, or nothing answers there
            within :data:`CONNECT_TIMEOUT_S`.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        if not scheduler.startswith(("tcp://", "tls://", "inproc://")) or ":" not in scheduler[6:]:
            raise InputError(f"scheduler address {scheduler!r} is invalid; expected tcp://HOST:PORT")
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False), None
        except (OSError, TimeoutError) as exc:
            reason = " ".join(str(exc).split()).split(":")[0] or type(exc).__name__
            raise InputError(f"cannot reach the Dask scheduler at {scheduler} within "
                             f"{CONNECT_TIMEOUT_S:g} s ({reason})") from None
    _single_threaded_env()
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster, set_as_default=False), cluster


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
    from distributed import as_completed

    own = client is None
    cluster = None
    if own:
        client, cluster = connect(scheduler, workers)
    try:
        handle = client.scatter(payload, broadcast=True, hash=False)
        token = f"{time.time_ns():x}"
        futures = [client.submit(run_case, func, handle, int(c), key=f"hvtfc-case-{token}-{int(c)}",
                                 retries=retries, pure=False) for c in cases]
        results: dict[str, dict] = {}
        for done, fut in enumerate(as_completed(futures, loop=client.loop), start=1):
            try:
                results[fut.key] = fut.result()
            except Exception as exc:  # noqa: BLE001  the task itself was lost (its workers kept dying)
                case = int(str(fut.key).rsplit("-", 1)[1])
                results[fut.key] = {"case": case, "error": f"{type(exc).__name__}: {exc}"}
            if progress is not None:
                progress(done, len(futures))
        return [results[f.key] for f in futures]
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()
