"""Pipeline hardening (issue 6): killed writes, corrupt artifacts, caching by stage keys.

- a real subprocess killed with SIGKILL in the middle of ``write_artifact``
  leaves the previous artifact intact, and the next process's write succeeds
  and removes the temporary file the killed one left behind;
- a truncated or tampered stage artifact is shown as corrupt by ``hvtfc
  status``, never read as valid, and rebuilt with a note saying why;
- a second run with nothing changed is cached; a config value a stage depends
  on reruns it (and makes the stages downstream stale), one it does not
  depend on does not; file times alone decide nothing.

Stages run on a tiny copy of configs/smoke.toml (meshes 4/4/3, bases to fit)
so that each build takes a fraction of a second.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from hvtfc.config import load_config
from hvtfc.errors import ArtifactError
from hvtfc.pipeline import store
from hvtfc.pipeline.stage import run_stage, status
from hvtfc.pipeline.store import Artifact, read_artifact, write_artifact

ROOT = Path(__file__).resolve().parents[2]

#: smoke.toml -> tiny.toml: (pattern, replacement), each must match exactly once
TINY = [
    (r"full_state = 12 ", "full_state = 4 "),
    (r"trimmed = 16 ", "trimmed = 4 "),
    (r"four_input = 8 ", "four_input = 3 "),
    (r"basis = \[6, 6, 6\]", "basis = [3, 3, 3]"),
    (r"basis_trimmed = \[10, 10\]", "basis_trimmed = [3, 3]"),
    (r"basis_temperature = \[10, 10\]", "basis_temperature = [3, 3]"),
    (r"basis_four_input = \[4, 4, 4, 4\]", "basis_four_input = [2, 2, 2, 2]"),
    (r"basis_sweep = \[1, 2, 4, 6\]", "basis_sweep = [1, 2]"),
    (r"\nnodes = 10 ", "\nnodes = 3 "),
]


def tiny_text(**values: str) -> str:
    """The tiny config's TOML; ``values`` set keys, ``section__key="value"`` (TOML text)."""
    text = (ROOT / "configs" / "smoke.toml").read_text()
    for pattern, repl in TINY:
        text, n = re.subn(pattern, repl, text)
        assert n == 1, f"config edit {pattern!r} matched {n} times"
    for name, value in values.items():
        section, key = name.split("__")
        block = re.search(rf"^\[{section}\]\n(.*?)(?=^\[|\Z)", text, re.MULTILINE | re.DOTALL)
        assert block, section
        body, n = re.subn(rf"^{key} = [^#\n]*", f"{key} = {value} ", block.group(1), count=1,
                          flags=re.MULTILINE)
        assert n == 1, f"no key {key} in [{section}]"
        text = text[: block.start(1)] + body + text[block.end(1):]
    return text


@pytest.fixture
def tiny(tmp_path):
    """Path of the tiny config file (edit it with ``tiny.write_text(tiny_text(...))``)."""
    p = tmp_path / "tiny.toml"
    p.write_text(tiny_text())
    return p


def _rows(cfg, artifacts) -> dict[str, dict]:
    return {r["stage"]: r for r in status(cfg, artifacts)}


# ------------------------------------------------------------ SIGKILL mid-write
CHILD = r"""
import sys, time
import h5py, numpy as np
from hvtfc.pipeline.store import Artifact, write_artifact

real = h5py.Group.create_dataset
calls = [0]

def slow_create_dataset(self, *args, **kwargs):
    # a slow disk: every dataset takes a while; say so once the first one is written
    ds = real(self, *args, **kwargs)
    calls[0] += 1
    if calls[0] == 1:
        print("writing", flush=True)
    time.sleep(0.05)
    return ds

h5py.Group.create_dataset = slow_create_dataset
data = {f"block/{i:03d}": np.full(1 << 17, float(i)) for i in range(200)}  # 200 MB in all
art = Artifact("demo", "new-key", data, {k: "1" for k in data})
write_artifact(sys.argv[1], art)
print("finished", flush=True)
"""


def _good(key: str) -> Artifact:
    return Artifact("demo", key, {"x": np.arange(5.0)}, {"x": "ft"}, meta={"note": key})


def _temporaries(folder: Path) -> list[Path]:
    return sorted(folder.glob(".*.tmp"))


def test_sigkill_mid_write_keeps_previous_artifact(tmp_path):
    target = tmp_path / "demo.h5"
    write_artifact(target, _good("old-key"))
    before = target.read_bytes()
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(target)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1"},
    )
    try:
        line = child.stdout.readline()  # blocks until the first dataset is in the temporary file
        assert line.strip() == "writing", child.stderr.read()
        tmps = _temporaries(tmp_path)
        assert len(tmps) == 1 and tmps[0].name.startswith(".demo.h5.")
        time.sleep(0.2)  # a few more datasets in flight
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == -signal.SIGKILL
    assert "finished" not in child.stdout.read()

    # the previous artifact is untouched, byte for byte, and reads back valid
    assert target.read_bytes() == before
    a = read_artifact(target, stage="demo")
    assert a.key == "old-key" and a.meta == {"note": "old-key"}
    np.testing.assert_array_equal(a["x"], np.arange(5.0))
    # the killed write left its half-written temporary behind; nothing reads it
    (leftover,) = _temporaries(tmp_path)
    assert leftover.stat().st_size > 0
    with pytest.raises(ArtifactError):  # and it would not pass for an artifact if it were read
        read_artifact(leftover)
    assert store.peek_key(target) == "old-key"

    # the next run (a new process) writes the artifact and clears the leftover
    script = (
        "import sys, numpy as np\n"
        "from hvtfc.pipeline.store import Artifact, write_artifact\n"
        "write_artifact(sys.argv[1], Artifact('demo', 'next-key', {'x': np.ones(3)}, {'x': 'ft'}))\n"
    )
    subprocess.run([sys.executable, "-c", script, str(target)], check=True, timeout=60,
                   env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    assert read_artifact(target, stage="demo").key == "next-key"
    assert _temporaries(tmp_path) == []


def test_stale_temporaries_removed_only_for_this_artifact_and_only_if_old(tmp_path):
    target = tmp_path / "demo.h5"
    old = tmp_path / ".demo.h5.abc123.tmp"  # left by a killed write of demo.h5
    other = tmp_path / ".other.h5.abc123.tmp"  # another artifact's: not ours to judge
    fresh = tmp_path / ".demo.h5.fresh.tmp"  # modified after this process started
    lookalike = tmp_path / "demo.h5.tmp"  # not one of our names
    for p in (old, other, fresh, lookalike):
        p.write_bytes(b"half an HDF5 file")
    past = store._LOADED - 3600
    for p in (old, other, lookalike):
        os.utime(p, (past, past))
    os.utime(fresh, (store._LOADED + 5, store._LOADED + 5))
    write_artifact(target, _good("k"))
    assert not old.exists()
    assert other.exists() and fresh.exists() and lookalike.exists()
    assert read_artifact(target).key == "k"  # the leftovers never reach a reader
    assert store.remove_stale_temporaries(target) == []  # nothing old is left to remove
    # the write's own temporary is gone too: only the artifact and the untouched files
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        ["demo.h5", other.name, fresh.name, lookalike.name]
    )


def test_killed_write_without_previous_artifact_is_just_missing(tmp_path, tiny):
    """No artifact yet plus a leftover temporary: status says missing, the stage builds."""
    cfg = load_config(tiny)
    (tmp_path / ".mesh.h5.dead.tmp").write_bytes(b"\x89HDF\r\n\x1a\n truncated")
    rows = _rows(cfg, tmp_path)
    assert rows["build-mesh"]["state"] == "missing"
    r = run_stage("build-mesh", cfg, tmp_path)
    assert not r.cached and read_artifact(r.path, stage="build-mesh").key == r.artifact.key


# --------------------------------------------------- corrupt artifacts: stage level
def _flip_a_byte(path: Path) -> None:
    """Change one value of the first float dataset in place (h5py r+), keeping the file valid HDF5."""
    with h5py.File(path, "r+") as f:
        names = []
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset)
                     and o.dtype.kind == "f" and o.size and not n.startswith("provenance") else None)
        ds = f[names[0]]
        flat = ds[()].reshape(-1)
        raw = flat.view(np.uint8).copy()
        raw[3] ^= 0x10
        ds[()] = raw.view(flat.dtype).reshape(ds.shape)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) * 2 // 3])


@pytest.mark.parametrize(
    "damage, problem",
    [(_flip_a_byte, "content checksum does not match"), (_truncate, "unreadable or truncated")],
)
def test_damaged_artifact_shown_corrupt_and_rebuilt(tmp_path, tiny, run_cli, damage, problem):
    cfg = load_config(tiny)
    first = run_stage("build-mesh", cfg, tmp_path)
    assert not first.cached
    damage(first.path)
    with pytest.raises(ArtifactError, match=problem):
        read_artifact(first.path, stage="build-mesh")

    row = _rows(cfg, tmp_path)["build-mesh"]
    assert row["state"].startswith("corrupt: ") and problem in row["state"]
    code, out, err = run_cli("--config", tiny, "--artifacts", tmp_path, "status")
    assert code == 0 and err == ""
    flat = " ".join(out.replace("│", " ").split())
    assert "build-mesh" in flat and "corrupt: " in flat

    # a stage that reads it refuses it, naming the command that rebuilds it, in one line
    code, _, err = run_cli("--quiet", "--config", tiny, "--artifacts", tmp_path, "fit-xi")
    assert code == 2 and len(err.splitlines()) == 1
    assert err.startswith("error: ") and problem in err and "hvtfc build-mesh --force" in err

    again = run_stage("build-mesh", cfg, tmp_path)
    assert not again.cached
    assert again.note.startswith("rebuilding: ") and problem in again.note
    assert again.artifact.key == first.artifact.key  # same inputs, same key
    np.testing.assert_array_equal(again.artifact["full/lift"], first.artifact["full/lift"])
    assert _rows(cfg, tmp_path)["build-mesh"]["state"] == "current"
    assert run_stage("build-mesh", cfg, tmp_path).cached


@pytest.mark.parametrize(
    "attr, value, note",
    [
        ("stage_key", "0" * 64, "checksum does not match"),  # the key is covered by the checksum
        ("created", "1999-01-01T00:00:00+00:00", "checksum does not match"),
        ("stage", "fit-xi", "expected 'build-mesh'"),  # someone else's file at our name
        ("hvtfc_artifact", "not-ours", "foreign"),
    ],
)
def test_tampered_attributes_never_read_as_current(tmp_path, tiny, attr, value, note):
    cfg = load_config(tiny)
    first = run_stage("build-mesh", cfg, tmp_path)
    with h5py.File(first.path, "r+") as f:
        f.attrs[attr] = value
    assert _rows(cfg, tmp_path)["build-mesh"]["state"] != "current"
    again = run_stage("build-mesh", cfg, tmp_path)
    assert not again.cached and note in again.note
    assert again.artifact.key == first.artifact.key


def test_tampered_provenance_is_a_checksum_mismatch(tmp_path, tiny):
    cfg = load_config(tiny)
    first = run_stage("build-mesh", cfg, tmp_path)
    with h5py.File(first.path, "r+") as f:
        f["provenance"].attrs["options"] = '{"forged": true}'
    assert _rows(cfg, tmp_path)["build-mesh"]["state"].startswith("corrupt")
    again = run_stage("build-mesh", cfg, tmp_path)
    assert not again.cached and "checksum does not match" in again.note
    assert again.artifact.provenance["options"] == {}


def test_tampered_meta_is_a_checksum_mismatch(tmp_path, tiny):
    cfg = load_config(tiny)
    first = run_stage("build-mesh", cfg, tmp_path)
    with h5py.File(first.path, "r+") as f:
        f.attrs["meta"] = '{"mesh_sizes": {"full": [99, 99, 99]}}'
    again = run_stage("build-mesh", cfg, tmp_path)
    assert not again.cached and "checksum does not match" in again.note
    assert again.artifact.meta == first.artifact.meta


# ------------------------------------------------------------------ caching
def _cli_stage(run_cli, config, artifacts, *args):
    """Run a command; its status lines (stderr), as printed (never folded)."""
    code, _, err = run_cli("--config", config, "--artifacts", artifacts, *args)
    assert code == 0, err
    return err


def test_second_run_cached_and_keys_decide(tmp_path, tiny, run_cli):
    art = tmp_path / "art"
    err = _cli_stage(run_cli, tiny, art, "build-mesh")
    assert re.search(r"build-mesh: built .*mesh\.h5", err)
    assert f"built {art / 'mesh.h5'} in" in err  # a long path stays whole in a log (no folding)
    err = _cli_stage(run_cli, tiny, art, "build-mesh")
    assert "build-mesh: cached" in err

    # file times alone decide nothing: an old artifact, a freshly touched config
    mesh = art / "mesh.h5"
    os.utime(mesh, (1e9, 1e9))
    tiny.write_text(tiny.read_text())
    assert "build-mesh: cached" in _cli_stage(run_cli, tiny, art, "build-mesh")
    # --force rebuilds even so
    err = _cli_stage(run_cli, tiny, art, "--force", "build-mesh")
    assert "build-mesh: built" in err and "forced rebuild" in err

    # a value build-mesh does not depend on: still cached
    tiny.write_text(tiny_text(ocp2__weight="5.0"))
    cfg = load_config(tiny)
    assert cfg.ocp2.weight == 5.0 and cfg.ocp3.weight == 100.0
    assert "build-mesh: cached" in _cli_stage(run_cli, tiny, art, "build-mesh")

    # a value it depends on: rebuilt, and says why
    tiny.write_text(tiny_text(mesh__full_state="5"))
    assert load_config(tiny).mesh.full_state == 5
    err = _cli_stage(run_cli, tiny, art, "build-mesh")
    assert "build-mesh: built" in err and "config or inputs changed" in err
    assert read_artifact(mesh, stage="build-mesh").meta["mesh_sizes"]["full"] == [5, 5, 5]
    assert "build-mesh: cached" in _cli_stage(run_cli, tiny, art, "build-mesh")


def test_downstream_stale_follows_input_keys(tmp_path, tiny, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)  # short relative paths keep the status table's rows on one line
    art, tiny = Path("art"), Path(tiny.name)
    err = _cli_stage(run_cli, tiny, art, "run", "--until", "build-lookup")
    for name in ("build-mesh", "fit-xi", "build-lookup"):
        assert f"{name}: built" in err
    # a second run with nothing changed: every stage cached
    err = _cli_stage(run_cli, tiny, art, "run", "--until", "build-lookup")
    for name in ("build-mesh", "fit-xi", "build-lookup"):
        assert f"{name}: cached" in err
    assert "built" not in err
    cfg = load_config(tiny)
    rows = _rows(cfg, art)
    assert [rows[n]["state"] for n in ("build-mesh", "fit-xi", "build-lookup")] == ["current"] * 3
    assert rows["compare"]["state"] == "missing"
    assert rows["fit-xi"]["config_file"] == str(tiny)

    # change a mesh value: build-mesh stale, and fit-xi with it (staleness propagates:
    # 'hvtfc run' would rebuild both, issue 16 item 5); build-lookup does not read the mesh
    tiny.write_text(tiny_text(mesh__four_input="4"))
    cfg = load_config(tiny)
    assert cfg.mesh.four_input == 4
    rows = _rows(cfg, art)
    assert rows["build-mesh"]["state"] == "stale"
    assert rows["fit-xi"]["state"] == "stale" and "build-mesh" in rows["fit-xi"]["reason"]
    assert rows["build-lookup"]["state"] == "current"
    err = _cli_stage(run_cli, tiny, art, "build-mesh")
    assert "build-mesh: built" in err
    rows = _rows(cfg, art)
    assert (rows["build-mesh"]["state"], rows["fit-xi"]["state"]) == ("current", "stale")
    assert rows["build-lookup"]["state"] == "current"
    code, out, _ = run_cli("--config", tiny, "--artifacts", art, "status")
    table = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.split("│")[1:-1]]
        if cells and cells[0]:
            table[cells[0]] = cells
    assert code == 0
    assert table["build-mesh"][1:3] == ["art/mesh.h5", "current"]
    assert table["fit-xi"][1:3] == ["art/xi.h5", "stale"]
    assert table["compare"][1:3] == ["art/compare.h5", "missing"]
    assert table["fit-xi"][5] == "tiny.toml"  # what made it
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", table["fit-xi"][3])

    # rerunning the pipeline rebuilds only what is stale
    err = _cli_stage(run_cli, tiny, art, "run", "--until", "build-lookup")
    assert "build-mesh: cached" in err and "fit-xi: built" in err and "build-lookup: cached" in err
    assert all(_rows(cfg, art)[n]["state"] == "current" for n in ("build-mesh", "fit-xi", "build-lookup"))

    # a value only fit-xi depends on: fit-xi stale, the meshes are not
    tiny.write_text(tiny_text(mesh__four_input="4", tfc__basis="[2, 3, 3]"))
    cfg = load_config(tiny)
    assert cfg.tfc.basis == (2, 3, 3)
    rows = _rows(cfg, art)
    assert (rows["build-mesh"]["state"], rows["fit-xi"]["state"]) == ("current", "stale")
    # and fit-xi's options are part of its key: --basis differs from the config's, so its
    # output is a variant artifact that never replaces xi.h5 (issue 15 item 2), which
    # stays stale: 'hvtfc run' would rebuild it (issue 16 item 5)
    err = _cli_stage(run_cli, tiny, art, "--quiet", "fit-xi", "--basis", "2")
    assert (art / "xi.basis-2.h5").is_file()
    assert _rows(cfg, art)["fit-xi"]["state"] == "stale"
    assert "fit-xi: cached" in _cli_stage(run_cli, tiny, art, "fit-xi", "--basis", "2")
    assert "fit-xi: built" in _cli_stage(run_cli, tiny, art, "fit-xi")


@pytest.mark.parametrize("first", ["stages_ocp", "stages_carleman", "stages_simulate"])
def test_pipeline_order_does_not_depend_on_import_order(first):
    """Importing one stage module first (as tests/ocp does) must not put its stage first."""
    script = (
        f"import hvtfc.pipeline.{first}\n"
        "from hvtfc.pipeline.stage import ORDER, REGISTRY, get_stage\n"
        "get_stage('build-mesh')\n"
        "print(' '.join(ORDER))\n"
        "for i, n in enumerate(ORDER):\n"
        "    assert all(ORDER.index(d) < i for d in REGISTRY[n].inputs if d in ORDER), n\n"
    )
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True,
                         timeout=120, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"}).stdout.split()
    assert out[:4] == ["build-mesh", "fit-xi", "build-lookup", "compare"]
    assert out.index("simulate") < out.index("solve-ocp") < out.index("carleman")
