"""Shared fixtures: the default config and the model objects built from it."""

from __future__ import annotations

from pathlib import Path

import pytest

from hvtfc.config import load_config
from hvtfc.physics import atmosphere_from_config, vehicle_from_config

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def cfg():
    return load_config(ROOT / "configs" / "default.toml")


@pytest.fixture(scope="session")
def smoke_cfg():
    return load_config(ROOT / "configs" / "smoke.toml")


@pytest.fixture(scope="session")
def vehicle(cfg):
    return vehicle_from_config(cfg, "stable")


@pytest.fixture(scope="session")
def unstable_vehicle(cfg):
    return vehicle_from_config(cfg, "unstable")


@pytest.fixture(scope="session")
def atmosphere(cfg):
    return atmosphere_from_config(cfg)


@pytest.fixture
def run_cli(capsys, monkeypatch):
    """Run the console entry point in-process; returns (exit code, stdout, stderr)."""
    import sys

    from hvtfc.cli import main

    def run(*args):
        monkeypatch.setattr(sys, "argv", ["hvtfc", *map(str, args)])
        code = 0
        try:
            main()
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        out, err = capsys.readouterr()
        return code, out, err

    return run


@pytest.fixture(scope="session")
def default_artifacts(cfg, tmp_path_factory):
    """The default config's surrogate artifacts (meshes, TFC fits, lookup tables), built once."""
    from hvtfc.pipeline.stage import run_stage

    art = tmp_path_factory.mktemp("default_artifacts")
    for stage in ("build-mesh", "fit-xi", "build-lookup"):
        run_stage(stage, cfg, art)
    return art
