"""Ctrl-C (issue 16 item 15): one line "interrupted; artifacts ... intact", exit code 130.

Typer turns a KeyboardInterrupt inside a command into Exit(130) before hvtfc's
handler sees it; the message was lost.
"""

from __future__ import annotations

import os
import signal
import time

import pytest


@pytest.mark.parametrize("how", ["signal", "raise"])
def test_ctrl_c_prints_one_line_and_exits_130(run_cli, monkeypatch, how):
    from hvtfc.cli import aero_cmd

    def interrupted(*a, **k):
        if how == "signal":  # a real SIGINT, delivered while the command runs
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)  # the default handler raises KeyboardInterrupt here
            raise AssertionError("SIGINT was not delivered")
        raise KeyboardInterrupt

    monkeypatch.setattr(aero_cmd, "evaluate_rows", interrupted)
    code, out, err = run_cli("aero", "--mach", "5", "--alpha", "0", "--elevon", "0", "--json")
    assert code == 130
    lines = err.strip().splitlines()
    assert lines == ["interrupted; artifacts already written are intact"], err
    assert out == ""


# --------------------------------------------- a real SIGINT inside the artifact write (16.15)
#: The child: hvtfc's CLI with one function of the atomic artifact write wrapped so that its first call
#: creates the marker file and then sleeps (the SIGINT arrives there), started with ``python -c``.
_CHILD = """
import sys, time
from pathlib import Path

import h5py
import hvtfc.pipeline.store as store

point, marker = sys.argv[1], Path(sys.argv[2])
owner, name = {"disk": (store, "_pwrite_all"), "file-driver": (store._TeeFile, "write"),
               "hdf5": (h5py.Group, "create_dataset"), "fsync": (store, "_finish")}[point]
inner = getattr(owner, name)
first = [True]

def slow(*args, **kwargs):
    if first[0]:
        first[0] = False
        marker.write_text(point)
        time.sleep(60)  # a SIGINT ends this sleep with KeyboardInterrupt
    return inner(*args, **kwargs)

setattr(owner, name, slow)
sys.argv = ["hvtfc", *sys.argv[3:]]
from hvtfc.cli import main
main()
"""


@pytest.mark.parametrize("point", ["disk", "file-driver", "hdf5", "fsync"])
def test_sigint_during_the_artifact_write_exits_130_and_keeps_the_old_artifact(tmp_path, smoke_cfg, point):
    """16.15: a SIGINT inside the HDF5 write was swallowed and the stage finished.

    Points: inside the copy to the temporary file (``_pwrite_all``), inside the
    HDF5 library's call of the file driver (``_TeeFile.write``), inside h5py
    building a dataset, and after HDF5 closed, before the fsync and rename.
    """
    import subprocess
    import sys
    from pathlib import Path

    from hvtfc.pipeline.stage import run_stage

    root = Path(__file__).resolve().parents[2]
    art = tmp_path / "artifacts"
    good = run_stage("build-lookup", smoke_cfg, art).path  # the previous good artifact
    before = good.read_bytes()
    marker = tmp_path / "in-write"
    env = {**os.environ, "PYTHONPATH": str(root), "OPENBLAS_NUM_THREADS": "1"}
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD, point, str(marker), "--config", str(root / "configs" / "smoke.toml"),
         "--artifacts", str(art), "--quiet", "--force", "build-lookup"],
        cwd=root, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        while not marker.exists() and child.poll() is None:
            time.sleep(0.02)
        assert marker.exists(), f"the write was never reached: {child.communicate()[1]}"
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 130, err
    assert err.splitlines() == ["interrupted; artifacts already written are intact"]
    assert out == ""
    assert good.read_bytes() == before  # the previous artifact, byte for byte
    assert sorted(p.name for p in art.iterdir() if p.name.endswith(".tmp")) == []  # no temporary file left
