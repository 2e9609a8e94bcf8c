"""One executor for the batch work: a pure function mapped over chunks, here or on Dask.

:func:`map_chunks` calls ``func(payload, chunk)`` for every chunk and returns
the results in chunk order, gathered in the calling process (the only one
that writes anything). Where the chunks run is an :class:`Executor`:

- in this process, one after the other (no Dask: tiny jobs, tests);
- an embedded :class:`~distributed.LocalCluster` with one single-threaded
  worker process per core (or ``workers``), started and closed here;
- an existing cluster at ``scheduler`` (``tcp://HOST:PORT``), left running.

On Dask the payload is one task (computed once, fetched by each worker that
needs it, recomputed if every copy is lost) and each chunk is one task; a chunk that raises, or whose worker dies, is run again
(``retries`` more times), and a chunk that fails on every attempt is one
:class:`ChunkError` naming it. The results depend only on the chunks, never
on where they ran or in which order they finished, so they are the same to
the bit whatever the worker count (as long as the caller cuts the same chunks).

The closed-loop Monte Carlo (:mod:`hvtfc.guidance.montecarlo`) runs on the
same :func:`connect`; ``simulate``'s dispersion batch and ``build-mesh`` on
:func:`map_chunks` (config section ``[executor]``).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from hvtfc.errors import HvtfcError, InputError

#: seconds to wait for an existing scheduler before saying it is unreachable
CONNECT_TIMEOUT_S = 5.0


class ChunkError(HvtfcError):
    """A chunk of a batch failed on every attempt (the message names it and its error)."""


def single_threaded_env() -> None:
    """One BLAS/OpenMP thread per process (a worker is one process per core)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")


def check_address(scheduler: str) -> str:
    """``scheduler`` if it looks like ``tcp://HOST:PORT`` (or tls://, inproc://), else InputError.

    Args:
        scheduler: the address of a Dask scheduler.
    """
    if not scheduler.startswith(("tcp://", "tls://", "inproc://")) or ":" not in scheduler[6:]:
        raise InputError(f"scheduler address {scheduler!r} is invalid; expected tcp://HOST:PORT")
    return scheduler


def connect(scheduler: str | None = None, workers: int | None = None):
    """A ``(client, cluster)`` pair: the embedded cluster (``cluster`` set) or the one at ``scheduler``.

    Args:
        scheduler: ``tcp://HOST:PORT`` of an existing cluster, else an embedded one is started.
        workers: worker processes of the embedded cluster (default: one per core).

    Raises:
        InputError: ``scheduler`` is not a ``tcp://HOST:PORT`` address, or nothing answers there
            within :data:`CONNECT_TIMEOUT_S`.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        check_address(scheduler)
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False), None
        except (OSError, TimeoutError) as exc:
            reason = " ".join(str(exc).split()).split(":")[0] or type(exc).__name__
            raise InputError(f"cannot reach the Dask scheduler at {scheduler} within "
                             f"{CONNECT_TIMEOUT_S:g} s ({reason})") from None
    single_threaded_env()
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster, set_as_default=False), cluster


def probe(scheduler: str) -> None:
    """InputError within :data:`CONNECT_TIMEOUT_S` unless a Dask scheduler answers at ``scheduler``.

    Args:
        scheduler: ``tcp://HOST:PORT``.
    """
    client, _ = connect(scheduler)
    client.close()


@dataclass(frozen=True)
class Executor:
    """Where :func:`map_chunks` runs: here (``dask`` false) or on Dask.

    Attributes:
        dask: run the chunks as Dask tasks (else one after the other in this process).
        workers: worker processes of the embedded cluster (None: one per core).
        scheduler: ``tcp://HOST:PORT`` of an existing cluster (None: the embedded one).
        retries: extra attempts of a chunk that raised or whose worker died (Dask only).
    """

    dask: bool = False
    workers: int | None = None
    scheduler: str | None = None
    retries: int = 2

    def describe(self) -> str:
        """``in-process``, ``embedded LocalCluster (2 workers)`` or ``Dask scheduler at tcp://...``."""
        if not self.dask:
            return "in-process"
        if self.scheduler:
            return f"Dask scheduler at {self.scheduler}"
        n = self.workers or os.cpu_count() or 1
        return f"embedded LocalCluster ({n} worker{'s' if n != 1 else ''})"


IN_PROCESS = Executor()


def from_config(cfg, big: bool) -> Executor:
    """The executor the config's ``[executor]`` section gives a job (``big``: it pays for a cluster).

    Dask when asked (``executor.scheduler`` set, or ``executor.workers`` > 0,
    as ``--scheduler``/``--workers`` set them) or when the job is ``big``;
    otherwise in this process.

    Args:
        cfg: the loaded config.
        big: the job is large enough to pay for starting a cluster (the caller's threshold).
    """
    e = cfg.executor
    asked = bool(e.scheduler) or e.workers > 0
    return Executor(dask=asked or big, workers=e.workers or None, scheduler=e.scheduler or None,
                    retries=e.retries)


def _one_line(exc: BaseException) -> str:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    return f"{type(exc).__name__}: {msg}"


def _identity(x):
    return x


def _in_process(func, payload, chunks, progress, describe) -> list:
    out = []
    for i, chunk in enumerate(chunks):
        try:
            out.append(func(payload, chunk))
        except Exception as exc:
            raise ChunkError(f"{describe(i, chunk)} failed: {_one_line(exc)}") from exc
        if progress is not None:
            progress(i + 1, len(chunks))
    return out


def _on_dask(client, func, payload, chunks, retries, progress, describe, label, on_failure) -> list:
    from distributed import as_completed

    token = f"{time.time_ns():x}"
    # the payload as a task (not scattered data): if every worker holding it dies, the
    # scheduler runs it again from its spec instead of forgetting the chunks that need it
    handle = client.submit(_identity, payload, key=f"hvtfc-{label}-payload-{token}", pure=False)
    futures = [client.submit(func, handle, chunk, key=f"hvtfc-{label}-{token}-{i}", retries=retries,
                             pure=False) for i, chunk in enumerate(chunks)]
    index = {f.key: i for i, f in enumerate(futures)}
    results: dict[int, object] = {}
    try:
        for done, fut in enumerate(as_completed(futures, loop=client.loop), start=1):
            i = index[fut.key]
            try:
                results[i] = fut.result()
            except Exception as exc:  # noqa: BLE001  every attempt failed (it raised, or its workers died)
                if on_failure is None:
                    raise ChunkError(f"{describe(i, chunks[i])} failed after {retries + 1} attempt"
                                     f"{'s' if retries else ''}: {_one_line(exc)}") from None
                results[i] = on_failure(chunks[i], exc)
            if progress is not None:
                progress(done, len(futures))
    except BaseException:
        client.cancel(futures)
        raise
    return [results[i] for i in range(len(futures))]


def map_chunks(func: Callable, payload, chunks: Sequence, executor: Executor = IN_PROCESS, *,
               progress: Callable[[int, int], None] | None = None, client=None, label: str = "chunk",
               describe: Callable[[int, object], str] | None = None,
               on_failure: Callable[[object, BaseException], object] | None = None) -> list:
    """``[func(payload, c) for c in chunks]``, run where ``executor`` says; results in chunk order.

    Args:
        func: an importable module-level function (Dask workers import it), pure: its
            result depends only on ``payload`` and the chunk.
        payload: anything picklable the chunks share, sent to each worker once.
        chunks: the chunks (small and picklable: each is sent with its task).
        executor: in-process, the embedded cluster or an existing scheduler.
        progress: ``progress(finished, total)`` after each finished chunk.
        client: an already connected ``distributed.Client`` (then nothing is started or closed).
        label: what a chunk is called in task keys and errors (``chunk``, ``case``).
        describe: ``describe(index, chunk)`` for an error message (default ``chunk 3 of 8``).
        on_failure: ``on_failure(chunk, exc)`` gives the result of a chunk that failed on every
            attempt (default: :class:`ChunkError` for the whole run).

    Raises:
        ChunkError: a chunk failed on every attempt (one line naming it).
        InputError: the scheduler is unreachable or its address malformed.
    """
    chunks = list(chunks)
    describe = describe or (lambda i, c: f"{label} {i + 1} of {len(chunks)}")
    if not chunks:
        return []
    if not executor.dask and client is None:
        return _in_process(func, payload, chunks, progress, describe)
    own = client is None
    cluster = None
    if own:
        client, cluster = connect(executor.scheduler, executor.workers)
    try:
        return _on_dask(client, func, payload, chunks, executor.retries, progress, describe, label,
                        on_failure)
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()


def split(n: int, size: int) -> list[tuple[int, int]]:
    """``[lo, hi)`` bounds of ``ceil(n / size)`` chunks of ``n`` items, sizes within one of each other.

    Args:
        n: number of items (>= 0).
        size: the most items in one chunk (>= 1).
    """
    if size < 1:
        raise InputError(f"chunk size {size} is invalid; expected an integer >= 1")
    k = max(1, -(-n // size)) if n else 0
    edges = [n * j // k for j in range(k + 1)] if k else [0]
    return [(edges[j], edges[j + 1]) for j in range(k)]


__all__ = [
    "CONNECT_TIMEOUT_S",
    "IN_PROCESS",
    "ChunkError",
    "Executor",
    "check_address",
    "connect",
    "from_config",
    "map_chunks",
    "probe",
    "single_threaded_env",
    "split",
]
