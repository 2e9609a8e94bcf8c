"""Every public function documents every parameter (python-control's docstring meta-test).

Walks every public module of hvtfc (no path component starting with ``_``)
and every public function, method and class constructor defined there. A
parameter counts as documented when the docstring lists it (numpydoc
``name : type``, Google ``name: text`` or ``name (type): text``, or a
comma-separated group such as ``rtol, atol:``) or names it as an inline
literal (````name````) in the text. ``self``/``cls``, ``*args``/``**kwargs``
and typer command callbacks (their options are documented by ``help=`` and
rendered in the CLI reference) are exempt. A function with parameters and no
docstring fails.

The test also checks that every public function and class has a summary line,
and that a parameter with a physical meaning (its name is one of
:data:`PHYSICAL`: altitude, velocity, angles, Mach, times, states, controls,
...) gives its unit in brackets (``[ft]``, ``[rad/s]``, ``[-]`` for a
dimensionless one) or its array shape (``(N, n)``, ``(S,)``) in its
description. There is no exemption list: every public callable passes.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import pkgutil
import re

import hvtfc

_SKIP_PARAMS = {"self", "cls"}
#: parameter names that always carry a physical quantity (or an array of them) in hvtfc
PHYSICAL = frozenset({
    "z", "altitude_ft", "v", "velocity_fps", "alpha", "alpha0", "alpha1", "alpha_range", "elevon", "theta",
    "gamma", "q", "Q", "mach", "dt", "tf", "t", "t0", "t1", "t_hold", "times", "t_max", "t_sl", "p_sl",
    "temperature", "pressure", "p_inf", "t_inf", "lift", "drag", "iyy", "x0", "x", "u", "X", "U", "U0",
    "states", "fine_states",
})
#: a unit in brackets: ``[ft]``, ``[rad/s]``, ``[-]``, ``[ft, ft, rad, rad, ft/s]``
_UNIT = re.compile(r"\[[^\]\s][^\]]*\]")
#: an array shape: ``(N, n)``, ``(S,)``, ``(N − 1, 1)``, ``(∏N, n_outputs)``, ``(R, ...)``
_DIM = r"[\w+\-−*∏. ]{1,16}"
_SHAPE = re.compile(rf"\((?:{_DIM},\s*)+(?:{_DIM})?\)")


def _public_modules() -> list[str]:
    names = ["hvtfc"]
    for info in pkgutil.walk_packages(hvtfc.__path__, "hvtfc."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return sorted(names)


def _is_typer_command(func) -> bool:
    """A CLI command: registered on the typer app, or taking typer options as defaults."""
    from hvtfc.cli import app

    if any(c.callback is func for c in app.registered_commands):
        return True
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return False
    return any(type(p.default).__module__.startswith("typer") for p in sig.parameters.values())


def _callables(modname: str):
    """``(qualified name, object, docstring owner)`` of the public callables defined in a module."""
    mod = importlib.import_module(modname)
    for name, obj in vars(mod).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != modname:
            continue
        if inspect.isfunction(obj):
            yield f"{modname}.{name}", obj, obj
        elif inspect.isclass(obj):
            yield f"{modname}.{name}", obj, obj
            for mname, member in vars(obj).items():
                if mname.startswith("_"):
                    continue
                func = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
                if inspect.isfunction(func) and func.__qualname__.startswith(obj.__qualname__ + "."):
                    yield f"{modname}.{name}.{mname}", func, func


def _params(obj) -> list[str]:
    target = obj
    if inspect.isclass(obj):
        if dataclasses.is_dataclass(obj):
            return []  # fields are attributes, documented as such where they need it
        target = obj.__init__
        if target is object.__init__ or getattr(target, "__module__", "") != obj.__module__:
            return []
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    kinds = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return [p.name for p in sig.parameters.values() if p.name not in _SKIP_PARAMS and p.kind not in kinds]


def _documented(name: str, doc: str) -> bool:
    n = re.escape(name)
    listed = rf"(?m)^\s*(?:[\w*]+\s*,\s*)*\*{{0,2}}{n}(?:\s*,\s*[\w*]+)*\s*(?:\([^)]*\))?\s*:"
    literal = rf"``\*{{0,2}}{n}``|`{n}`|``{n}\b[^`]*``"
    return re.search(listed, doc) is not None or re.search(literal, doc) is not None


def _doc(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    if inspect.isclass(obj) and "__init__" in vars(obj):
        doc += "\n" + (inspect.getdoc(obj.__init__) or "")
    return doc


def _cases():
    for modname in _public_modules():
        for qualname, obj, _ in _callables(modname):
            yield qualname, obj


CASES = list(_cases())


def test_walks_the_package():
    assert len(CASES) > 200
    assert any(q == "hvtfc.ocp.dpip.driver.solve" for q, _ in CASES)


def _param_gap(qualname, obj) -> str | None:
    """What is missing from ``obj``'s docstring, or None."""
    if inspect.isfunction(obj) and _is_typer_command(obj):
        return None
    params = _params(obj)
    if not params:
        return None
    doc = _doc(obj)
    if not doc.strip():
        return f"parameters {params} and no docstring"
    missing = [p for p in params if not _documented(p, doc)]
    return f"parameters not documented: {', '.join(missing)}" if missing else None


def _summary_gap(qualname, obj) -> str | None:
    if inspect.isfunction(obj) and "." in obj.__qualname__:
        return None  # methods: the class docstring carries the summary
    return None if (inspect.getdoc(obj) or "").strip() else "no docstring (the API reference needs a summary)"


def _description(name: str, doc: str) -> str | None:
    """The text documenting ``name``: its list entry with the indented lines under it, else the
    paragraphs that name it as a literal."""
    n = re.escape(name)
    entry = re.compile(rf"^(\s*)(?:[\w*]+\s*,\s*)*\*{{0,2}}{n}(?:\s*,\s*[\w*]+)*\s*(?:\([^)]*\))?\s*:")
    lines = doc.splitlines()
    for i, line in enumerate(lines):
        m = entry.match(line)
        if m:
            indent, out = len(m.group(1)), [line]
            for nxt in lines[i + 1:]:
                if nxt.strip() and len(nxt) - len(nxt.lstrip()) <= indent:
                    break
                out.append(nxt)
            return "\n".join(out)
    literal = re.compile(rf"``\*{{0,2}}{n}``|`{n}`|``{n}\b[^`]*``")
    paragraphs = [p for p in re.split(r"\n\s*\n", doc) if literal.search(p)]
    return "\n\n".join(paragraphs) if paragraphs else None


def _unit_gap(qualname, obj) -> str | None:
    """The physical parameters whose description gives neither a unit nor a shape, or None."""
    if inspect.isfunction(obj) and _is_typer_command(obj):
        return None
    doc = _doc(obj)
    bare = []
    for p in _params(obj):
        text = _description(p, doc) if p in PHYSICAL else None
        if text is not None and not (_UNIT.search(text) or _SHAPE.search(text)):
            bare.append(p)
    return f"no [unit] or (shape) for: {', '.join(bare)}" if bare else None


def _check(gap) -> None:
    gaps = {q: g for q, o in CASES if (g := gap(q, o))}
    assert not gaps, "\n".join(f"{q}: {g}" for q, g in sorted(gaps.items()))


def test_parameters_documented():
    _check(_param_gap)


def test_summary_line():
    _check(_summary_gap)


def test_physical_parameters_give_units():
    _check(_unit_gap)


def test_unit_rule_reads_descriptions():
    """The rule itself: a unit or a shape passes, a bare description fails, either style."""
    google = "Summary.\n\nArgs:\n    z: altitude [ft].\n    v: speed.\n    X: states ``(N, 5)``.\n"
    assert _UNIT.search(_description("z", google))
    assert not (_UNIT.search(_description("v", google)) or _SHAPE.search(_description("v", google)))
    assert _SHAPE.search(_description("X", google))
    numpy = "Summary.\n\nParameters\n----------\nx0:\n    Initial state, shape ``(n,)``.\n"
    assert _SHAPE.search(_description("x0", numpy))
    assert _description("t", "Flies from ``t`` [s] on.") == "Flies from ``t`` [s] on."
