"""One spelling per concept for the zero-moment idea (docs/model.md, "Names").

*zero-moment* names the equations of motion (eq. 2.23) and their runs;
*trimmed* names the aerodynamics at the elevon that zeroes the moment and all
that is built from them (groups, config keys, outputs, options); *trim* is
the solve alone. The retired spellings below must not come back into the
package, its configs, the docs, the examples, the benchmarks or the other
tests; the one allowed place is ``hvtfc.config.RENAMED_KEYS``, which maps an
old config key to its new name for the error message.
"""

import ast
import re
from pathlib import Path
from typing import ClassVar

import pytest

from hvtfc.config import RENAMED_KEYS, load_config
from hvtfc.errors import ConfigError

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "hvtfc"

#: retired spelling (regex) -> the spelling that replaced it
RETIRED = {
    r"\btrim_alpha\b": "domains.trimmed_alpha",
    r"\belevon_trim\b": "trimmed_elevon",
    r"\bTRIM_(?:OUTPUTS|INPUTS|AXES|OUT)\b": "TRIMMED_OUTPUTS, TRIMMED_INPUTS, TRIMMED_AXES, TRIMMED_OUT",
    r"""["']trim["'/]""": 'the HDF5 group / mesh kind "trimmed"',
    r"\b_trim_(?:values|idx)\b": "_trimmed_values, _trimmed_idx",
    r"\b(?:axes|xi)_trim\b": "axes_trimmed, xi_trimmed",
    r"\bbasis_zero_moment\b": "tfc.basis_trimmed",
    r"\.zero_moment\b|^\s*zero_moment\s*[:=]": "mesh.trimmed",
    r"\bzero_moment_values\b": "trimmed_values",
    r"\btrim[_ ]domain\b": "trimmed domain",
    r"\btrim0\b|\btrim_tfc\b": "trimmed_elevon0, trimmed_tfc",
    r"--trim\b(?![-\w])": "aero --trimmed",
    r"\bzero-moment (?:TFC|surrogates?|lookup|tables?|domain|mesh)\b": "trimmed TFC, surrogate, lookup, ...",
}
PATTERN = re.compile("|".join(f"(?:{p})" for p in RETIRED), re.MULTILINE)


#: folders the docs build writes (git-ignored, rebuilt from the sources this test reads)
_GENERATED = ("_build", "generated", "auto_examples")


def _sources() -> list[Path]:
    files = [*PACKAGE.rglob("*.py"), *(PACKAGE / "configs").glob("*.toml"), REPO / "README.md", REPO / "Makefile"]
    for folder in ("docs", "examples", "benchmarks", "tests"):
        files += [p for p in (REPO / folder).rglob("*") if p.suffix in (".py", ".md", ".rst", ".toml")
                  and not set(_GENERATED) & set(p.parts) and p != Path(__file__).resolve()]
    return sorted(files)


def _text(path: Path) -> str:
    """The file's text; in config.py the RENAMED_KEYS table (the old names on purpose) is blanked."""
    text = path.read_text(encoding="utf-8")
    if path == PACKAGE / "config.py":
        lines = text.splitlines()
        for node in ast.parse(text).body:
            if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "RENAMED_KEYS" for t in node.targets):
                for i in range(node.lineno - 1, node.end_lineno):
                    lines[i] = ""
        text = "\n".join(lines)
    return text


@pytest.mark.parametrize("sample, found", [
    ('cfg.domains.trim_alpha', True), ('cfg.domains.trimmed_alpha', False),
    ('out["elevon_trim"]', True), ('out["trimmed_elevon"]', False),
    ('from hvtfc.aero import TRIM_OUTPUTS', True), ('TRIM_NEWTON_STEPS = 8', False),
    ('xi.group("trim")', True), ('art["trim/xi/lift"]', True), ('xi.group("trimmed")', False),
    ('m.zero_moment', True), ('zero_moment = 16   # mesh', True), ('simulation.zero_moment_dt', False),
    ('hvtfc aero --trim --json', True), ('hvtfc trim-map', False), ('hvtfc aero --trimmed', False),
    ('the zero-moment TFC', True), ('the zero-moment model', False),
    ('from hvtfc.physics.trim import trim', False), ('t.trimmable', False),
])
def test_the_pattern_tells_retired_from_current_spellings(sample, found):
    assert bool(PATTERN.search(sample)) is found


def test_no_retired_spelling_comes_back():
    hits = []
    for path in _sources():
        for n, line in enumerate(_text(path).splitlines(), 1):
            for pat, new in RETIRED.items():
                if re.search(pat, line):
                    hits.append(f"{path.relative_to(REPO)}:{n}: {line.strip()}  (use {new})")
    assert not hits, "retired spellings of the zero-moment idea:\n" + "\n".join(hits)


def test_every_renamed_key_exists_under_its_new_name():
    cfg = load_config(REPO / "configs" / "smoke.toml")
    for new in RENAMED_KEYS.values():
        section, key = new.split(".")
        assert hasattr(getattr(cfg, section), key), new


@pytest.mark.parametrize("old, new", sorted(RENAMED_KEYS.items()))
def test_an_old_config_key_is_one_error_naming_the_new_one(tmp_path, old, new):
    _, key = old.split(".")
    text = (REPO / "configs" / "smoke.toml").read_text(encoding="utf-8")
    text, n = re.subn(rf"(?m)^{new.split('.')[1]}(\s*=)", rf"{key}\1", text)
    assert n == 1
    path = tmp_path / "old.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError) as exc:
        load_config(path)
    msg = str(exc.value)
    assert f"'{old}'" in msg and f"'{new}'" in msg and "\n" not in msg


def test_the_old_aero_flag_is_one_line_naming_the_new_one(run_cli):
    code, out, err = run_cli("aero", "--mach", "5", "--alpha", "0.05", "--trim")
    assert code == 2 and out == ""
    assert err.strip().count("\n") == 0 and "--trim" in err and "--trimmed" in err


def test_an_artifact_without_the_renamed_group_names_the_command_that_rebuilds_it(monkeypatch, tmp_path):
    """An xi.h5 written before the rename has 'trim', not 'trimmed': one error, not a missing-key crash."""
    from hvtfc.errors import ArtifactError
    from hvtfc.pipeline import aero_loading

    class Old:
        data: ClassVar[dict] = {"trim/xi/lift": 0.0}

        def group(self, prefix):
            return {k[len(prefix) + 1:]: v for k, v in self.data.items() if k.startswith(prefix + "/")}

    monkeypatch.setattr(aero_loading, "load_input", lambda folder, stage: Old())
    source = aero_loading.artifact_source(tmp_path)
    assert source("fit-xi", "trim") == {"xi/lift": 0.0}
    with pytest.raises(ArtifactError, match=r"xi\.h5 has no group 'trimmed': rebuild it with 'hvtfc fit-xi --force'"):
        source("fit-xi", "trimmed")
