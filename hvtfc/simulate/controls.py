"""Control laws ``u = control(t, x, t_hold=None) -> (B, m)`` (docs/model.md §9).

:class:`TimeControl` (a function of t [s]), :class:`NodeControl` (a node
history, held over each interval — N − 1 values for N nodes, the OCP
convention — or piecewise linear) and :class:`AlphaFeedback` (eq. 2.26,
δe = δe_0M(t) + K (α − α_0M(t))); :func:`parse_expression` turns a safe
expression of t into a function, :func:`control_from_columns` a table into
a node history. Every law also has :meth:`Control.one`, its value at one
state as a float (the single-trajectory path).
"""

from __future__ import annotations

import ast
import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hvtfc.dynamics import IALPHA
from hvtfc.errors import InputError


class Control:
    """A control law ``u = control(t, x, t_hold=None)`` returning ``(B, m)``.

    ``t`` is the time [s] of the evaluation, ``x`` the states ``(B, n)`` there;
    ``t_hold`` is the time that selects the interval of a held node history
    (the RK4 integrator passes the step's midpoint so that all four stages of
    a step use one interval's value).
    """

    m = 1
    label = "control"

    def __call__(self, t: float, x: np.ndarray, t_hold: float | None = None) -> np.ndarray:
        raise NotImplementedError

    def breakpoints(self, t0: float, t1: float) -> np.ndarray:
        """Times in (``t0``, ``t1``) [s] where the control jumps (the adaptive integrator restarts there)."""
        return np.empty(0)

    def one(self, t: float, x, t_hold: float | None = None) -> float | None:
        """The control at time ``t`` [s] and one state ``x`` (a sequence of floats) as a float.

        ``t_hold`` [s] selects a held history's interval, as in ``__call__``. None when the law does not give exactly one value there; the caller
        then takes the array path, which says what is wrong.
        """
        u = np.asarray(self(t, np.asarray(x, dtype=float)[None, :], t_hold=t_hold), dtype=float)
        return float(u[0, 0]) if u.shape == (1, 1) else None


@dataclass(frozen=True)
class TimeControl(Control):
    """A control given as a function of time: ``func(t [s]) -> value`` (same for every row)."""

    func: Callable[[float], float]
    label: str = "u(t)"

    def __call__(self, t, x, t_hold=None):
        b = np.shape(x)[0]
        val = np.asarray(self.func(float(t)), dtype=float).reshape(-1)
        return np.broadcast_to(val.reshape(1, -1), (b, val.size))

    def one(self, t, x, t_hold=None):
        val = self.func(float(t))
        if isinstance(val, float):
            return float(val)
        val = np.asarray(val, dtype=float)
        return float(val.reshape(-1)[0]) if val.size == 1 else None


@dataclass(frozen=True)
class NodeControl(Control):
    """A control history on nodes ``t`` [s].

    Attributes:
        t: node times ``(N,)`` [s], increasing.
        values: ``(N − 1, m)`` (or ``(N − 1,)``) values held over each interval
            (``kind="hold"``, the OCP convention), or ``(N, m)`` node values
            interpolated linearly (``kind="linear"``).
        kind: ``"hold"`` or ``"linear"``.
    """

    t: np.ndarray
    values: np.ndarray
    kind: str = "hold"
    label: str = "node history"

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        v = np.asarray(self.values, dtype=float)
        v = v.reshape(-1, 1) if v.ndim == 1 else v
        if self.kind not in ("hold", "linear"):
            raise InputError(f"control kind {self.kind!r} is unknown; allowed: hold, linear")
        if t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise InputError("control node times must be finite and strictly increasing (≥ 2 nodes)")
        need = t.size - 1 if self.kind == "hold" else t.size
        if v.shape[0] != need:
            raise InputError(
                f"a {self.kind} control on {t.size} nodes needs {need} values, got {v.shape[0]}"
            )
        if not np.all(np.isfinite(v)):
            raise InputError("control values must be finite")
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "values", v)
        # plain lists for the one-state path (bisect instead of searchsorted)
        object.__setattr__(self, "_t_list", t.tolist())
        object.__setattr__(self, "_v_list", v[:, 0].tolist())

    @property
    def m(self) -> int:  # type: ignore[override]
        return self.values.shape[1]

    def value(self, t: float, t_hold: float | None = None) -> np.ndarray:
        """The control ``(m,)`` at time ``t`` [s] (held histories: the interval of ``t_hold``)."""
        if self.kind == "hold":
            th = t if t_hold is None else t_hold
            k = int(np.clip(np.searchsorted(self.t, th, side="right") - 1, 0, self.t.size - 2))
            return self.values[k]
        return np.array([np.interp(t, self.t, self.values[:, j]) for j in range(self.m)])

    def __call__(self, t, x, t_hold=None):
        b = np.shape(x)[0]
        return np.broadcast_to(self.value(t, t_hold)[None, :], (b, self.m))

    def one(self, t, x, t_hold=None):
        if self.values.shape[1] != 1:
            return None
        if self.kind == "hold":
            th = t if t_hold is None else t_hold
            k = min(max(bisect.bisect_right(self._t_list, th) - 1, 0), len(self._t_list) - 2)
            return self._v_list[k]
        return float(np.interp(t, self.t, self.values[:, 0]))

    def breakpoints(self, t0, t1):
        inner = self.t[1:-1] if self.kind == "hold" else np.empty(0)
        return inner[(inner > t0) & (inner < t1)]


@dataclass(frozen=True)
class AlphaFeedback(Control):
    """Eq. 2.26: δe = δe_0M(t) + K (α − α_0M(t)), saturated at ±limit.

    Attributes:
        t: reference times ``(N,)`` [s] (a zero-moment run's nodes).
        elevon_ref: δe_0M at those times [rad] (the recovered δe_trim).
        alpha_ref: α_0M at those times [rad].
        gain: K [rad/rad]; positive K raises δe (nose down) when α is high.
        limit: elevon saturation [rad].
    """

    t: np.ndarray
    elevon_ref: np.ndarray
    alpha_ref: np.ndarray
    gain: float
    limit: float
    label: str = "alpha feedback"

    def __call__(self, t, x, t_hold=None):
        de0 = np.interp(t, self.t, self.elevon_ref)
        a0 = np.interp(t, self.t, self.alpha_ref)
        de = de0 + self.gain * (np.asarray(x)[:, IALPHA] - a0)
        return np.clip(de, -self.limit, self.limit)[:, None]

    def one(self, t, x, t_hold=None):
        de = float(np.interp(t, self.t, self.elevon_ref)) + self.gain * (
            float(x[IALPHA]) - float(np.interp(t, self.t, self.alpha_ref)))
        return min(max(de, -self.limit), self.limit)


def constant_control(value: float, label: str | None = None) -> TimeControl:
    """A constant control ``value`` (its unit: the model's control), named ``label``."""
    v = float(value)
    return TimeControl(lambda t: v, label or f"u = {v:g}")


def cosine_control(mean: float, amplitude: float, period: float, label: str) -> TimeControl:
    """u(t) = ``mean`` + ``amplitude`` cos(π t / ``period``), named ``label``; ``period`` in s."""
    return TimeControl(lambda t: mean + amplitude * math.cos(math.pi * t / period), label)


# -- safe expressions ----------------------------------------------------------

_FUNCS = {"sin": np.sin, "cos": np.cos, "exp": np.exp, "sqrt": np.sqrt, "tanh": np.tanh}
_CONSTS = {"pi": math.pi}
_BINOPS = {
    ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply,
    ast.Div: np.divide, ast.Pow: np.power,
}
_MAX_EXPR = 500


def _func_name(node) -> str | None:
    """``sin`` for ``sin``, ``np.sin`` and ``numpy.sin``; None for anything else."""
    if isinstance(node, ast.Name):
        return node.id
    if (
        isinstance(node, ast.Attribute)
        and isinstance(node.value, ast.Name)
        and node.value.id in ("np", "numpy")
    ):
        return node.attr
    return None


def _check(node, text: str) -> None:
    """Raise InputError unless the tree ``node`` of ``text`` holds only the allowed pieces."""

    def bad(what):
        return InputError(
            f"control expression {text!r}: {what} is not allowed (use numbers, t, pi, "
            "+ - * / **, sin cos exp sqrt tanh)"
        )

    if isinstance(node, ast.Expression):
        return _check(node.body, text)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise bad(f"the constant {node.value!r}")
        return None
    if isinstance(node, ast.Name):
        if node.id != "t" and node.id not in _CONSTS:
            raise bad(f"the name {node.id!r}")
        return None
    if isinstance(node, ast.BinOp):
        if type(node.op) not in _BINOPS:
            raise bad(f"the operator {type(node.op).__name__}")
        _check(node.left, text)
        return _check(node.right, text)
    if isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.UAdd, ast.USub)):
            raise bad(f"the operator {type(node.op).__name__}")
        return _check(node.operand, text)
    if isinstance(node, ast.Call):
        name = _func_name(node.func)
        if name not in _FUNCS:
            raise bad(f"calling {ast.unparse(node.func)!r}")
        if node.keywords or len(node.args) != 1 or isinstance(node.args[0], ast.Starred):
            raise bad(f"{name}() with other than one positional argument")
        return _check(node.args[0], text)
    raise bad(f"a {type(node).__name__} ({ast.unparse(node)!r})")


def _evaluate(node, t):
    """The value of a checked tree at ``t`` (a float64 array or scalar)."""
    if isinstance(node, ast.Expression):
        return _evaluate(node.body, t)
    if isinstance(node, ast.Constant):
        return np.float64(node.value)
    if isinstance(node, ast.Name):
        return t if node.id == "t" else np.float64(_CONSTS[node.id])
    if isinstance(node, ast.BinOp):
        return _BINOPS[type(node.op)](_evaluate(node.left, t), _evaluate(node.right, t))
    if isinstance(node, ast.UnaryOp):
        val = _evaluate(node.operand, t)
        return -val if isinstance(node.op, ast.USub) else +val
    return _FUNCS[_func_name(node.func)](_evaluate(node.args[0], t))  # ast.Call


def parse_expression(text: str) -> Callable[[np.ndarray], np.ndarray]:
    """A function of t [s] from an expression ``text`` like ``"0.01*cos(pi*t/30)"``.

    Only numbers, the name ``t``, ``pi``, ``+ - * / **``, unary ``+``/``-``,
    parentheses and the functions ``sin cos exp sqrt tanh`` (optionally
    written ``np.sin`` or ``numpy.sin``) are allowed; the expression is
    parsed with :mod:`ast` and evaluated by walking the tree — it is never
    passed to ``eval``. The returned function works on scalars and arrays.

    Raises:
        InputError: anything else (names, attributes, calls of other
            functions, keyword arguments, subscripts, strings, ...).
    """
    if not isinstance(text, str) or not text.strip():
        raise InputError("control expression is empty")
    if len(text) > _MAX_EXPR:
        raise InputError(f"control expression is longer than {_MAX_EXPR} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise InputError(f"control expression {text!r} is not valid: {exc.msg}") from None
    _check(tree, text)

    def f(t):
        tt = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            out = np.asarray(_evaluate(tree, tt), dtype=float) + np.zeros_like(tt)
        if not np.all(np.isfinite(out)):
            raise InputError(f"control expression {text!r} is not finite at some t")
        return out if out.ndim else float(out)

    f(np.array([0.0, 1.0]))  # fail early on constant nonsense like 1/0
    return f


def control_from_columns(cols: dict[str, np.ndarray], kind: str = "linear", source: str = "") -> NodeControl:
    """A node control from table columns ``cols``: ``t`` [s] and one control column.

    The control column is the one named ``elevon``, ``q``, ``u`` or ``control``,
    else the only other column. With ``kind="hold"`` the value of each row is
    held until the next row's time (the last row's value is unused).
    ``source`` names the file in error messages.
    """
    where = f" in {source}" if source else ""
    if "t" not in cols:
        raise InputError(f"control table{where} has no column 't' (time [s]); has {', '.join(cols)}")
    others = [c for c in cols if c != "t"]
    named = [c for c in ("elevon", "q", "u", "control") if c in cols]
    if named:
        col = named[0]
    elif len(others) == 1:
        col = others[0]
    else:
        raise InputError(
            f"control table{where} needs one control column (elevon, q, u or control); "
            f"has {', '.join(cols)}"
        )
    t, v = cols["t"], cols[col]
    if kind == "hold":
        v = v[:-1]
    return NodeControl(t, v, kind=kind, label=f"{col} from {source or 'table'}")


def as_control(control) -> Control:
    """A :class:`Control` from ``control``: a Control, a function of t [s], or a number."""
    if isinstance(control, Control):
        return control
    if callable(control):
        return TimeControl(control, getattr(control, "__name__", "u(t)"))
    try:
        return constant_control(float(control))
    except (TypeError, ValueError):
        raise InputError(f"cannot use {control!r} as a control") from None


__all__ = [
    "AlphaFeedback",
    "Control",
    "NodeControl",
    "TimeControl",
    "as_control",
    "constant_control",
    "control_from_columns",
    "cosine_control",
    "parse_expression",
]
