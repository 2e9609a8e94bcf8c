"""The one executor (hvtfc/_executor.py) and the batch work it runs: simulate's dispersion batch and
build-mesh's chunks give the same results to the bit in this process and on two Dask workers."""

from __future__ import annotations

import dataclasses
import socket
import time
from pathlib import Path

import numpy as np
import pytest

from hvtfc import _executor
from hvtfc._executor import ChunkError, Executor, map_chunks, split
from hvtfc.config import load_config
from hvtfc.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ROOT / "configs" / "smoke.toml"


def square(payload, chunk):
    """A pure task: the chunk's items squared plus the payload."""
    return [payload + x * x for x in chunk]


def flaky(payload, chunk):
    """Fails the first ``fails`` attempts of a chunk (counted in files), then returns the chunk."""
    folder, fails = payload
    mark = Path(folder) / f"attempts-{chunk}"
    with mark.open("a") as f:
        f.write("x")
    if len(mark.read_text()) <= fails.get(chunk, 0):
        raise RuntimeError(f"attempt {len(mark.read_text())} of chunk {chunk} failed\non purpose")
    return chunk


@pytest.fixture(scope="module")
def client():
    """One embedded cluster with two worker processes for the module's Dask runs."""
    c, cluster = _executor.connect(None, 2)
    c.wait_for_workers(2, timeout=60)
    yield c
    c.close()
    cluster.close()


def test_split_covers_every_item_once_in_nearly_equal_chunks():
    for n, size in ((0, 3), (1, 3), (7, 3), (10, 5), (1000, 2000), (4001, 2000)):
        b = split(n, size)
        assert len(b) == (-(-n // size) if n else 0)
        assert [i for lo, hi in b for i in range(lo, hi)] == list(range(n))
        sizes = [hi - lo for lo, hi in b]
        assert all(s <= size for s in sizes) and (not sizes or max(sizes) - min(sizes) <= 1)
    with pytest.raises(InputError, match="chunk size 0 is invalid"):
        split(5, 0)


def test_in_process_keeps_the_chunk_order_and_counts_finished_chunks():
    seen = []
    out = map_chunks(square, 1, [[1, 2], [3], [4, 5, 6]], progress=lambda d, t: seen.append((d, t)))
    assert out == [[2, 5], [10], [17, 26, 37]]
    assert seen == [(1, 3), (2, 3), (3, 3)]
    assert map_chunks(square, 0, []) == []


def test_a_failing_chunk_is_one_line_naming_it(tmp_path):
    with pytest.raises(ChunkError) as e:
        map_chunks(flaky, (str(tmp_path), {1: 5}), [0, 1, 2])
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("chunk 2 of 3 failed: RuntimeError: attempt 1 of chunk 1")


def test_the_config_decides_where_a_job_runs(smoke_cfg):
    e = smoke_cfg.executor
    assert e.scheduler == "" and e.workers == 0  # the shipped default: Dask only for big jobs
    assert not _executor.from_config(smoke_cfg, big=False).dask
    assert _executor.from_config(smoke_cfg, big=True) == Executor(True, None, None, e.retries)
    asked = dataclasses.replace(smoke_cfg, executor=dataclasses.replace(e, workers=3))
    assert _executor.from_config(asked, big=False) == Executor(True, 3, None, e.retries)
    remote = dataclasses.replace(smoke_cfg, executor=dataclasses.replace(e, scheduler="tcp://h:1"))
    assert _executor.from_config(remote, big=False).scheduler == "tcp://h:1"
    assert Executor().describe() == "in-process"
    assert Executor(True, 2).describe() == "embedded LocalCluster (2 workers)"


def test_dask_keeps_the_order_retries_a_failed_chunk_and_names_a_lost_one(client, tmp_path):
    chunks = [list(range(i, i + 3)) for i in range(0, 30, 3)]
    assert map_chunks(square, 2, chunks, Executor(dask=True), client=client) == map_chunks(square, 2, chunks)
    # chunk 1 fails twice, then succeeds on its third attempt (retries = 2)
    out = map_chunks(flaky, (str(tmp_path), {1: 2}), [0, 1, 2], Executor(dask=True, retries=2), client=client)
    assert out == [0, 1, 2] and (tmp_path / "attempts-1").read_text() == "xxx"
    (tmp_path / "x").mkdir()
    with pytest.raises(ChunkError) as e:
        map_chunks(flaky, (str(tmp_path / "x"), {4: 9}), [3, 4], Executor(dask=True, retries=1), client=client,
                   label="part", describe=lambda i, c: f"part {c} (index {i})")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("part 4 (index 1) failed after 2 attempts: RuntimeError: attempt 2")


# ------------------------------------------------------------------ the dispersion batch
def _short(cfg, chunk: int):
    """The smoke config with 20 s dispersion runs in chunks of ``chunk`` samples."""
    s = cfg.simulation
    return dataclasses.replace(cfg, simulation=dataclasses.replace(
        s, zero_moment_tf=20.0, dispersion=dataclasses.replace(s.dispersion, chunk_samples=chunk)))


def _same_batch(a, b):
    for name in ("t", "states", "controls", "elevon", "t_max", "mach", "last"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert list(a.status) == list(b.status) and a.messages == b.messages


def _count_clusters(monkeypatch) -> list:
    """The ``workers`` of every cluster the executor connects to from now on."""
    started = []

    def connect(scheduler=None, workers=None, _real=_executor.connect):
        started.append(workers)
        return _real(scheduler, workers)

    monkeypatch.setattr(_executor, "connect", connect)
    return started


def test_dispersion_on_two_workers_is_the_in_process_batch_bit_for_bit(smoke_cfg, monkeypatch):
    from hvtfc.thesis.scenarios import dispersion

    cfg = _short(smoke_cfg, 2)
    started = _count_clusters(monkeypatch)
    here, s_here = dispersion(cfg, 7)  # chunks of 3, 2, 2 (nearly equal) one after the other, here
    assert started == []
    # from executor.dispersion_min_samples samples on, the batch goes to an embedded cluster by itself
    big = dataclasses.replace(cfg, executor=dataclasses.replace(cfg.executor, dispersion_min_samples=7, workers=2))
    there, s_there = dispersion(big, 7)
    assert started == [2]
    assert here.states.shape[0] == 7 and here.completed.all()
    _same_batch(here, there)
    assert {k: v for k, v in s_here.items() if k != "time_s"} == {k: v for k, v in s_there.items() if k != "time_s"}
    np.testing.assert_array_equal(here.states[0, 0], np.array(cfg.simulation.start[:5]))  # the nominal first


def test_dispersion_samples_match_the_whole_batch_s_draws(smoke_cfg):
    """Chunking does not change which start each sample flies: chunk i's rows are samples lo..hi-1."""
    from hvtfc.thesis.scenarios import dispersion, fly_dispersed, panel_aero

    cfg = _short(smoke_cfg, 3)
    batch, _ = dispersion(cfg, 5)
    d = cfg.simulation.dispersion
    rng = np.random.default_rng(d.seed)
    x0 = np.array(cfg.simulation.start[:5])
    starts = x0 + rng.standard_normal((5, 5)) * np.array(d.sigma[:5])
    starts[0] = x0
    np.testing.assert_array_equal(batch.states[:, 0], starts)
    assert split(5, 3) == [(0, 2), (2, 5)]
    alone = fly_dispersed((cfg, panel_aero(cfg)), starts[2:5])  # the second chunk by itself
    np.testing.assert_array_equal(alone.states, batch.states[2:5])


# ------------------------------------------------------------------ build-mesh
def test_mesh_plan_cuts_within_the_budget_and_covers_every_node():
    from hvtfc.surrogates.mesh_chunks import plan, working_bytes

    shapes = {"full": (30, 30, 30), "trimmed": (30, 30), "four": (30, 30, 30, 30)}
    # the full mesh needs 6.5 MB (240 B a point); the four-input one 64 MB (26 MB of values, one 38 MB slab)
    for budget, kind, count in ((2e6, "full", 4), (5e7, "four", 3)):  # 9 and 14 of the 30 nodes fit
        chunks = plan(shapes, budget)
        for k, shape in shapes.items():
            mine = [(lo, hi) for kk, lo, hi in chunks if kk == k]
            assert [i for lo, hi in mine for i in range(lo, hi)] == list(range(shape[0]))
        mine = [(lo, hi) for k, lo, hi in chunks if k == kind]
        assert len(mine) == count
        assert all(working_bytes(kind, (hi - lo, *shapes[kind][1:])) <= budget for lo, hi in mine)
    # a budget below one node's needs: one-node chunks
    assert [c for c in plan(shapes, 1e6) if c[0] == "four"] == [("four", i, i + 1) for i in range(30)]
    assert len([c for c in plan(shapes, 1e12, min_chunks=4) if c[0] == "four"]) == 4
    assert [c for c in plan(shapes, 1e12) if c[0] == "trimmed"] == [("trimmed", 0, 30)]


def test_meshes_in_chunks_on_two_workers_are_the_in_process_meshes_bit_for_bit(smoke_cfg):
    from hvtfc.surrogates import mesh_chunks, meshes

    m = smoke_cfg.mesh
    sizes = {"full": m.full_state, "trimmed": m.trimmed, "four": m.four_input}
    whole = meshes.build_all(smoke_cfg, meshes.cgl_axes, sizes)
    axes = {k: meshes.cgl_axes(smoke_cfg, k, n) for k, n in sizes.items()}
    chunked = mesh_chunks.build(smoke_cfg, axes, Executor(dask=True, workers=2), 1e6, min_chunks=3)
    here = mesh_chunks.build(smoke_cfg, axes, Executor(), 1e6, min_chunks=5)
    assert list(chunked) == list(whole) == ["full", "trimmed", "four"]
    for kind in whole:
        assert list(chunked[kind]["values"]) == list(whole[kind]["values"])
        for name, v in whole[kind]["values"].items():
            np.testing.assert_array_equal(chunked[kind]["values"][name], v, err_msg=f"{kind}/{name}")
            np.testing.assert_array_equal(here[kind]["values"][name], v, err_msg=f"{kind}/{name}")


def _same_mesh(a, b):
    assert a.key == b.key  # where it ran is not part of the key
    for kind in ("full", "trimmed", "four"):
        assert sorted(a.group(kind)) == sorted(b.group(kind))
        for name, v in a.group(kind).items():
            np.testing.assert_array_equal(b.group(kind)[name], v, err_msg=f"{kind}/{name}")


def test_build_mesh_with_two_workers_writes_the_same_artifact(run_cli, tmp_path, monkeypatch):
    from hvtfc.pipeline.stage import run_stage
    from hvtfc.pipeline.store import read_artifact

    cfg = load_config(SMOKE)
    run_stage("build-mesh", cfg, tmp_path / "here")
    started = _count_clusters(monkeypatch)
    code, _, err = run_cli("--config", SMOKE, "--artifacts", tmp_path / "dask", "build-mesh", "--workers", 2)
    assert code == 0, err
    assert started == [2]  # it ran on an embedded cluster of two workers
    here = read_artifact(tmp_path / "here" / "mesh.h5", stage="build-mesh")
    _same_mesh(here, read_artifact(tmp_path / "dask" / "mesh.h5", stage="build-mesh"))
    # a mesh above executor.mesh_chunk_bytes goes to the embedded cluster in chunks by itself
    big = dataclasses.replace(cfg, executor=dataclasses.replace(cfg.executor, mesh_chunk_bytes=100_000, workers=0))
    run_stage("build-mesh", big, tmp_path / "big")
    assert started == [2, None]  # None: one worker per core
    _same_mesh(here, read_artifact(tmp_path / "big" / "mesh.h5", stage="build-mesh"))


# ------------------------------------------------------------------ command-line errors
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("command", [["simulate", "--scenario", "dispersion"], ["build-mesh"]])
def test_an_unreachable_scheduler_is_one_line_within_seconds(run_cli, tmp_path, command):
    address = f"tcp://127.0.0.1:{_free_port()}"
    t0 = time.perf_counter()
    code, _, err = run_cli("--config", SMOKE, "--artifacts", tmp_path, *command, "--scheduler", address)
    assert time.perf_counter() - t0 < 15.0
    assert code == 2 and err.count("\n") == 1 and address in err and "Dask scheduler" in err, err
    assert not list(tmp_path.iterdir())  # nothing was built


@pytest.mark.parametrize("args, fragment", [
    (["build-mesh", "--scheduler", "nowhere"], "tcp://HOST:PORT"),
    (["build-mesh", "--workers", 0], "--workers 0 is invalid"),
    (["simulate", "--workers", -1], "--workers -1 is invalid"),
    (["simulate", "--model", "zero-moment", "--control", "0", "--tf", 1, "--json", "--workers", 2],
     "--workers belongs to scenario mode"),
])
def test_bad_executor_options_are_one_line(run_cli, tmp_path, args, fragment):
    code, _, err = run_cli("--config", SMOKE, "--artifacts", tmp_path, *args)
    assert code == 2 and err.count("\n") == 1 and fragment in err, err
