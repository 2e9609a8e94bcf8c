"""Config loading: every key checked, errors name file, key, value and what is allowed."""

from pathlib import Path

import pytest

from hvtfc.config import load_config
from hvtfc.errors import ConfigError

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = (ROOT / "configs" / "default.toml").read_text()


def write(tmp_path, text):
    p = tmp_path / "c.toml"
    p.write_text(text)
    return p


def test_default_and_smoke_load(cfg, smoke_cfg):
    assert cfg.vehicle.s_cg == {"stable": 50.0, "unstable": 55.0}
    assert cfg.ocp3.t_limit == 490.0 and cfg.ocp1.alpha_ref == 0.025
    assert smoke_cfg.mesh.full_state < cfg.mesh.full_state
    # smoke changes sizes only, never the physics
    assert smoke_cfg.vehicle == cfg.vehicle and smoke_cfg.constants == cfg.constants
    assert smoke_cfg.ocp2 == cfg.ocp2


def test_unknown_key(tmp_path):
    p = write(tmp_path, DEFAULT.replace("[lookup]\n", "[lookup]\nnodez = 3\n"))
    with pytest.raises(ConfigError, match=r"c\.toml: unknown key 'lookup\.nodez'; allowed keys: nodes"):
        load_config(p)


def test_missing_key(tmp_path):
    p = write(tmp_path, DEFAULT.replace("gamma = 1.4 ", "# gamma removed "))
    with pytest.raises(ConfigError, match=r"missing key 'constants\.gamma'"):
        load_config(p)


def test_wrong_type(tmp_path):
    p = write(tmp_path, DEFAULT.replace("nodes = 30  ", 'nodes = "thirty"  '))
    with pytest.raises(ConfigError, match=r"key 'lookup\.nodes' = 'thirty' is invalid; expected an integer"):
        load_config(p)


def test_out_of_range(tmp_path):
    p = write(tmp_path, DEFAULT.replace("mass = 300.0 ", "mass = -300.0 "))
    with pytest.raises(ConfigError, match=r"'vehicle\.mass' = -300\.0 .*\[0, 1e\+09\]"):
        load_config(p)


def test_bad_choice_and_list_length(tmp_path):
    p = write(tmp_path, DEFAULT.replace('variant = "stable"', 'variant = "wobbly"'))
    with pytest.raises(ConfigError, match="one of stable, unstable"):
        load_config(p)
    p = write(tmp_path, DEFAULT.replace("mach = [3.0, 7.0]", "mach = [3.0]"))
    with pytest.raises(ConfigError, match="a list of 2 values"):
        load_config(p)
    p = write(tmp_path, DEFAULT.replace("mach = [3.0, 7.0]", "mach = [7.0, 3.0]"))
    with pytest.raises(ConfigError, match="low < high"):
        load_config(p)


def test_a_switch_is_a_toml_boolean_and_the_estimate_bounds_hold_one(tmp_path):
    p = write(tmp_path, DEFAULT.replace("cold_start = true ", 'cold_start = "yes" '))
    with pytest.raises(ConfigError, match=r"'closed_loop\.cold_start' = 'yes' is invalid; expected true or false"):
        load_config(p)
    p = write(tmp_path, DEFAULT.replace("cold_start = true ", "cold_start = 1 "))
    with pytest.raises(ConfigError, match="expected true or false"):
        load_config(p)
    assert load_config(write(tmp_path, DEFAULT.replace("cold_start = true ", "cold_start = false "))
                       ).closed_loop.cold_start is False
    p = write(tmp_path, DEFAULT.replace("force_estimate_bounds = [0.5, 2.0]", "force_estimate_bounds = [1.1, 2.0]"))
    with pytest.raises(ConfigError, match=r"force_estimate_bounds' = \[1\.1, 2\.0\] must hold 1"):
        load_config(p)


def test_not_toml_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(write(tmp_path, "this is [not toml"))
    with pytest.raises(ConfigError, match="config file not found"):
        load_config(tmp_path / "nope.toml")


def test_frozen(cfg):
    with pytest.raises(AttributeError):
        cfg.vehicle.mass = 1.0
