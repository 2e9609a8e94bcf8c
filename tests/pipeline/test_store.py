"""Artifact store: round trip, atomic writes, corruption and tampering detected."""

import h5py
import numpy as np
import pytest

from hvtfc.errors import ArtifactError
from hvtfc.pipeline.store import Artifact, read_artifact, write_artifact


def make(key="k1"):
    return Artifact(
        stage="demo",
        key=key,
        data={"a": np.arange(6.0).reshape(2, 3), "grp/b": np.array([1, 2, 3])},
        units={"a": "ft", "grp/b": "1"},
        meta={"table": [{"x": 1.5}]},
    )


def test_round_trip(tmp_path):
    p = write_artifact(tmp_path / "d.h5", make(), config_file="c.toml", provenance={"inputs": {}})
    a = read_artifact(p, stage="demo")
    assert a.key == "k1" and a.meta == {"table": [{"x": 1.5}]}
    np.testing.assert_array_equal(a["a"], make().data["a"])
    np.testing.assert_array_equal(a.group("grp")["b"], [1, 2, 3])
    assert a.units == {"a": "ft", "grp/b": "1"}
    for attr in ("stage", "stage_key", "created", "hvtfc_version", "config_file"):
        assert attr in a.attrs
    assert "versions" in a.provenance and "git_commit" in a.provenance


def test_units_required(tmp_path):
    art = Artifact("demo", "k", {"a": np.zeros(2)}, {})
    with pytest.raises(ValueError, match="without units: a"):
        write_artifact(tmp_path / "x.h5", art)
    assert not (tmp_path / "x.h5").exists()
    assert list(tmp_path.iterdir()) == []  # no temporary file left behind


def test_truncated_file_detected(tmp_path):
    p = write_artifact(tmp_path / "d.h5", make())
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(ArtifactError, match="unreadable or truncated"):
        read_artifact(p)


def test_tampered_dataset_detected(tmp_path):
    p = write_artifact(tmp_path / "d.h5", make())
    with h5py.File(p, "r+") as f:
        f["a"][0, 0] = 99.0
    with pytest.raises(ArtifactError, match="checksum does not match"):
        read_artifact(p)


def test_foreign_and_wrong_stage(tmp_path):
    foreign = tmp_path / "f.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = 1
    with pytest.raises(ArtifactError, match="foreign"):
        read_artifact(foreign)
    (tmp_path / "t.h5").write_text("not hdf5")
    with pytest.raises(ArtifactError, match="unreadable"):
        read_artifact(tmp_path / "t.h5")
    p = write_artifact(tmp_path / "d.h5", make())
    with pytest.raises(ArtifactError, match="expected 'other'"):
        read_artifact(p, stage="other")


def test_failed_write_keeps_previous(tmp_path):
    p = write_artifact(tmp_path / "d.h5", make("old"))
    bad = Artifact("demo", "new", {"a": np.zeros(2), "b": object()}, {"a": "1", "b": "1"})
    with pytest.raises(ValueError, match="object array"):
        write_artifact(p, bad)
    assert read_artifact(p).key == "old"
    assert [q.name for q in tmp_path.iterdir()] == ["d.h5"]
