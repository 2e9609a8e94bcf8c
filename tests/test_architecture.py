"""The package's structure: layers that only look down, no import cycles, modest file and function sizes.

The imports are read from the source (ast), function-level imports included,
so a lazy import cannot hide an upward dependency.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "hvtfc"

#: Layer of each top-level part of the package; a module may import only from its own
#: layer or lower ones. The library (up to ocp) knows nothing of the thesis, the
#: pipeline, the report or the command line.
LAYERS = {
    "hvtfc": 0, "errors": 0, "_checks": 0, "_memory": 0, "_executor": 0, "config": 0, "io": 0,
    "physics": 1,
    "kernels": 2,
    "surrogates": 3,
    "aero": 4,
    "dynamics": 5,
    "simulate": 6, "ocp": 6,
    "guidance": 7,
    "thesis": 8,
    "report": 9,
    "pipeline": 10,
    "cli": 11, "__main__": 11,
}
LIBRARY = ("physics", "kernels", "surrogates", "aero", "dynamics", "simulate", "ocp")
MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, Path]:
    mods = {}
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT.parent).with_suffix("")
        name = ".".join(rel.parts)
        mods[name.removesuffix(".__init__")] = path
    return mods


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_pkg = path.name == "__init__.py"
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in MODULES:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


GRAPH = {m: _imports(m, p) for m, p in MODULES.items()}


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else parts[0]


def test_every_part_has_a_layer():
    assert {_part(m) for m in MODULES} <= set(LAYERS), set(map(_part, MODULES)) - set(LAYERS)


def test_layers_only_look_down():
    upward = [f"{m} imports {t}" for m, targets in GRAPH.items() for t in targets
              if LAYERS[_part(t)] > LAYERS[_part(m)]]
    assert not upward, "\n".join(sorted(upward))


def test_the_library_knows_nothing_of_the_thesis_pipeline_report_or_cli():
    bad = [f"{m} imports {t}" for m, targets in GRAPH.items() if _part(m) in LIBRARY
           for t in targets if _part(t) in ("thesis", "pipeline", "report", "cli")]
    assert not bad, "\n".join(sorted(bad))


def _cycles(graph):
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    assert _cycles(GRAPH) == []


def test_cycle_finder_finds_a_planted_cycle():
    """The checker itself can fail: a → b → c → a is reported, d is not."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_size(name):
    lines = MODULES[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_FILE_LINES, f"{name}: {lines} lines"


def test_function_sizes():
    long = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{name}.{node.name}: {n} lines")
    assert not long, "\n".join(long)


def test_one_rk4_combination():
    """One RK4 step in the package: the (k1 + 2 k2 + 2 k3 + k4) / 6 combination is written once
    for arrays (hvtfc.dynamics) and at most once more for the single-point kernels."""
    homes = []
    for name, path in MODULES.items():
        text = re.sub(r"\[[a-z0-9_, ]+\]", "", path.read_text(encoding="utf-8")).replace(" ", "")  # k2[i] too
        if "2*k2+2*k3" in text or "2.0*k2+2.0*k3" in text or "2*c+2*d" in text:
            homes.append(name)
    assert set(homes) <= {"hvtfc.dynamics.rk4", "hvtfc.kernels.dynamics"}, homes
