"""The declarative pipeline, one stage key, a truthful status, sub-selections apart.

Issue 11 item 6 (one ordered tuple), issue 16 items 4 and 5 (one key whoever
runs a stage; status says what run would do), issue 15 items 2 and 7 (a
sub-selection never replaces the pipeline's artifact; ``status --check`` and
``--json``). The expensive stages are replaced by stubs (the tuple is data, so a
test swaps entries); the surrogate stages run for real on the tiny config.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from hvtfc.config import load_config
from hvtfc.pipeline import stage as stage_mod
from hvtfc.pipeline import stages as stages_mod
from hvtfc.pipeline.stage import (
    StageOutput,
    canonical_options,
    get_stage,
    run_stage,
    stage_key,
    status,
    variant_filename,
)
from hvtfc.pipeline.store import Columns, read_artifact
from tests.pipeline.test_hardening import tiny_text

CHEAP = ("build-mesh", "fit-xi", "build-lookup")


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(tiny_text())
    return p


def _stub(name):
    def func(cfg, inputs, options, progress, artifacts=None):
        meta = {"options": options, "table_4_2": [], "runs": {}, "scenario": options.get("scenario", "all")}
        return StageOutput({"x": np.arange(3.0)}, {"x": "1"}, meta)

    func.__name__ = f"stub_{name}"
    return func


@pytest.fixture
def stubbed(monkeypatch):
    """The pipeline with every stage past the surrogates replaced by a cheap stub."""
    new = tuple(s if s.name in CHEAP else dataclasses.replace(s, func=_stub(s.name)) for s in stages_mod.STAGES)
    monkeypatch.setattr(stages_mod, "STAGES", new)
    return new


def _rows(cfg, art):
    return {r["stage"]: r for r in status(cfg, art)}


# ----------------------------------------------------------- one ordered tuple
def test_stages_are_one_ordered_tuple_with_static_inputs():
    assert isinstance(stages_mod.STAGES, tuple)
    names = [s.name for s in stages_mod.STAGES]
    assert names == ["build-mesh", "fit-xi", "build-lookup", "compare", "simulate", "solve-ocp",
                     "carleman", "closed-loop", "report"]
    for i, s in enumerate(stages_mod.STAGES):
        assert all(names.index(d) < i for d in s.inputs), s.name
    assert get_stage("simulate").inputs == ("fit-xi", "build-lookup")
    assert get_stage("report").inputs == ("compare", "simulate", "solve-ocp", "carleman", "closed-loop")
    assert not hasattr(stage_mod, "register")  # nothing registers itself at import time
    assert stage_mod.ORDER == tuple(names)


@pytest.mark.parametrize("first", ["stages_report", "stages_simulate", "stages_ocp"])
def test_inputs_do_not_depend_on_import_order(first):
    script = (f"import hvtfc.pipeline.{first}\n"
              "from hvtfc.pipeline.stages import STAGES\n"
              "print({s.name: list(s.inputs) for s in STAGES})\n")
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True,
                         timeout=120).stdout
    inputs = eval(out)  # our own repr of a dict of lists
    assert inputs["simulate"] == ["fit-xi", "build-lookup"]
    assert inputs["report"] == ["compare", "simulate", "solve-ocp", "carleman", "closed-loop"]


# ------------------------------------------------------------------ one key
def test_spelled_out_defaults_give_the_same_key(tmp_path, tiny):
    """make runs 'hvtfc simulate' (scenario all) and 'hvtfc report'; run passes nothing."""
    cfg = load_config(tiny)
    keys = {i: "0" * 64 for i in ("fit-xi", "build-lookup")}
    sim = get_stage("simulate")
    plain = stage_key(sim, cfg, keys, {}, tmp_path)
    assert stage_key(sim, cfg, keys, {"scenario": "all"}, tmp_path) == plain
    samples = cfg.simulation.dispersion.samples
    assert stage_key(sim, cfg, keys, {"scenario": "all", "samples": samples}, tmp_path) == plain
    assert stage_key(sim, cfg, keys, {"scenario": "verification"}, tmp_path) != plain
    ocp = get_stage("solve-ocp")
    assert canonical_options(ocp, cfg, {"problems": list(cfg.solve.problems), "aero": None}) == {}
    assert canonical_options(ocp, cfg, {"problems": [2]}) == {"problems": [2]}
    with pytest.raises(Exception, match="no option 'bench'"):
        canonical_options(get_stage("report"), cfg, {"bench": "x"})
    # the report's key covers bench.json itself, whoever runs it
    rep = get_stage("report")
    rkeys = {i: "1" * 64 for i in rep.inputs}
    before = stage_key(rep, cfg, rkeys, None, tmp_path)
    (tmp_path / "bench.json").write_text("{}")
    assert stage_key(rep, cfg, rkeys, None, tmp_path) != before


def test_make_then_run_rebuilds_nothing(tmp_path, tiny, run_cli, stubbed):
    """Issue 16 item 4: each command as make calls it, then 'hvtfc run' on the same config."""
    art = tmp_path / "art"
    (art).mkdir()
    (art / "bench.json").write_text('{"rows": []}')
    cfg = load_config(tiny)
    for name in CHEAP + ("compare",):
        run_stage(name, cfg, art)
    run_stage("simulate", cfg, art, options={"scenario": "all"})  # 'hvtfc simulate'
    run_stage("solve-ocp", cfg, art, options={})
    run_stage("carleman", cfg, art, options={"repeats": 3})
    run_stage("closed-loop", cfg, art)
    run_stage("report", cfg, art)
    code, _, err = run_cli("--config", tiny, "--artifacts", art, "run")
    assert code == 0, err
    flat = " ".join(err.split())
    assert "built" not in flat and flat.count(": cached") == 9


# ----------------------------------------------------------- truthful status
def test_status_propagates_staleness_and_matches_run(tmp_path, tiny, run_cli, stubbed):
    """Issue 16 item 5: a config change to build-lookup makes simulate and report stale too."""
    art = tmp_path / "art"
    code, _, err = run_cli("--config", tiny, "--artifacts", art, "run")
    assert code == 0, err
    cfg = load_config(tiny)
    assert {r["state"] for r in _rows(cfg, art).values()} == {"current"}
    tiny.write_text(tiny_text(lookup__nodes="4"))
    cfg = load_config(tiny)
    rows = _rows(cfg, art)
    stale = {n for n, r in rows.items() if r["state"] == "stale"}
    assert stale == {"build-lookup", "compare", "simulate", "report"}
    assert "build-lookup" in rows["simulate"]["reason"] and rows["simulate"]["run"] == "rebuild"
    assert rows["solve-ocp"]["state"] == "current" and rows["solve-ocp"]["run"] == "cached"
    # and run rebuilds exactly those
    code, _, err = run_cli("--config", tiny, "--artifacts", art, "run")
    flat = " ".join(err.split())
    built = {n for n in rows if f"{n}: built" in flat}
    assert built == stale


def test_non_default_options_at_the_stage_file_are_stale(tmp_path, tiny, run_cli):
    """An artifact made with non-default options (an older hvtfc wrote them in place) is stale."""
    art = tmp_path / "art"
    cfg = load_config(tiny)
    run_stage("build-mesh", cfg, art)
    variant = run_stage("fit-xi", cfg, art, options={"basis": 2})
    assert variant.path.name == "xi.basis-2.h5" and not (art / "xi.h5").exists()
    variant.path.rename(art / "xi.h5")
    row = _rows(cfg, art)["fit-xi"]
    assert row["state"] == "stale" and "non-default options (basis=2)" in row["reason"]
    code, _, err = run_cli("--config", tiny, "--artifacts", art, "run", "--until", "fit-xi")
    assert code == 0 and "fit-xi: built" in " ".join(err.split())


def test_status_check_and_json(tmp_path, tiny, run_cli, stubbed):
    """Issue 15 item 7: --check exits 1 unless every artifact is current; --json has a schema."""
    art = tmp_path / "art"
    code, out, _ = run_cli("--config", tiny, "--artifacts", art, "status", "--check")
    assert code == 1 and "missing" in out  # every artifact missing
    code, out, _ = run_cli("--config", tiny, "--artifacts", art, "status", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["schema"] == "hvtfc.status/1" and doc["all_current"] is False
    assert [r["stage"] for r in doc["stages"]] == [s.name for s in stages_mod.STAGES]
    assert {r["state"] for r in doc["stages"]} == {"missing"} and {r["run"] for r in doc["stages"]} == {"build"}
    assert run_cli("--config", tiny, "--artifacts", art, "run")[0] == 0
    code, out, _ = run_cli("--config", tiny, "--artifacts", art, "status", "--check", "--json")
    assert code == 0 and json.loads(out)["all_current"] is True
    (art / "carleman.h5").write_bytes(b"junk")
    code, out, _ = run_cli("--config", tiny, "--artifacts", art, "status", "--check")
    assert code == 1 and "carleman: corrupt: " in out


# ---------------------------------------------------------- sub-selections
def test_sub_selections_never_replace_the_pipeline_artifact(tmp_path, tiny, run_cli, stubbed):
    """Issue 15 item 2: solve-ocp --problem 2, --output, simulate --scenario ...."""
    art = tmp_path / "art"
    assert run_cli("--config", tiny, "--artifacts", art, "run")[0] == 0
    before = {p.name: p.read_bytes() for p in art.glob("*.h5")}
    cfg = load_config(tiny)
    out = tmp_path / "sol.h5"
    for args in (["solve-ocp", "--problem", "2"], ["solve-ocp", "--problem", "1", "--output", out],
                 ["simulate", "--scenario", "verification"], ["fit-xi", "--basis", "2"]):
        code, _, err = run_cli("-q", "--config", tiny, "--artifacts", art, *args)
        assert code == 0, (args, err)
    assert {p.name: p.read_bytes() for p in art.glob("*.h5") if p.name in before} == before
    assert {p.name for p in art.glob("*.h5")} - set(before) == {
        "ocp.problems-2.h5", "ocp.problems-1.h5", "trajectories.scenario-verification.h5", "xi.basis-2.h5"}
    assert read_artifact(out, stage="solve-ocp").meta["options"] == {"problems": [1]}
    assert {r["state"] for r in _rows(cfg, art).values()} == {"current"}
    code, out, _ = run_cli("--config", tiny, "--artifacts", art, "status", "--json", "--check")
    assert code == 0 and {v["file"].rpartition("/")[2] for v in json.loads(out)["variants"]} == {
        "ocp.problems-2.h5", "ocp.problems-1.h5", "trajectories.scenario-verification.h5", "xi.basis-2.h5"}
    assert variant_filename(get_stage("solve-ocp"), {"aero": ["direct"], "problems": [1, 3]}) == \
        "ocp.aero-direct.problems-1+3.h5"


# ------------------------------------------------------------ unit encoding
def test_columns_store_one_unit_per_dataset_and_stack_back(tmp_path):
    from hvtfc.pipeline.store import Artifact, write_artifact

    states = np.arange(12.0).reshape(4, 3)
    art = Artifact("demo", "k", {"run/states": Columns(states, ("x", "z", "v"), ("ft", "ft", "ft/s")),
                                 "run/t": np.arange(4.0)}, {"run/t": "s"})
    a = read_artifact(write_artifact(tmp_path / "d.h5", art))
    assert a.units == {"run/states/x": "ft", "run/states/z": "ft", "run/states/v": "ft/s", "run/t": "s"}
    np.testing.assert_array_equal(a["run/states"], states)
    np.testing.assert_array_equal(a.group("run")["states"], states)
    np.testing.assert_array_equal(a["run/states/v"], states[:, 2])
    assert a.columns("run/states") == ("x", "z", "v") and a.column_units("run/states")[2] == "ft/s"


UNIT = r"^(1|s|ft|ft/s|rad|rad/s|R|lbf/ft|ft\*lbf/ft|byte)$"


def test_every_dataset_the_surrogate_stages_write_has_one_unit(tmp_path, tiny):
    """Issue 11 item 8: no prose lists ("lbf/ft, lbf/ft, ft*lbf/ft (sea level)")."""
    import re

    cfg = load_config(tiny)
    for name in CHEAP:
        a = run_stage(name, cfg, tmp_path).artifact
        bad = {k: u for k, u in a.units.items() if not re.fullmatch(UNIT, u)}
        assert bad == {}, name
    xi = read_artifact(tmp_path / "xi.h5", stage="fit-xi")
    assert xi.units["full/xi/moment"] == "ft*lbf/ft" and xi.units["trimmed/xi/trimmed_elevon"] == "rad"
    assert xi.units["four/domains/velocity"] == "ft/s" and xi["full/xi"].shape[0] == 3
    lk = read_artifact(tmp_path / "lookup.h5", stage="build-lookup")
    assert lk.units["four/values/t_max"] == "R" and lk.units["mach/domains/alpha"] == "rad"
