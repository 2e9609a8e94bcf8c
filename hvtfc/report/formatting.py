"""Number formatting for the report's tables: significant digits, signed percentages, ratios, times.

Every function returns the text of one cell; missing or non-finite values
print as "—" (NaN) or ∞, minus signs as "−".
"""

from __future__ import annotations

import math

import numpy as np


def isnum(v) -> bool:
    """Whether ``v`` is a real number (not a bool).

    Args:
        v: the object to test; a number may be in any unit [any].
    """
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def num(v, sig: int = 4) -> str:
    """The number ``v`` to ``sig`` significant digits, with a compact exponent when needed.

    Args:
        v: the value [the caller's unit; the text keeps it].
        sig: the significant digits.
    """
    v = float(v)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e6:
        s = f"{v:.{sig}g}"
        if "e" in s:  # e.g. 1.235e+05 below 1e6 cannot happen, but keep it safe
            s = f"{v:.0f}"
        return s.replace("-", "−")
    m, e = f"{v:.{max(sig - 1, 0)}e}".split("e")
    return f"{m}e{int(e)}".replace("-", "−")


def fmt_value(v, spec) -> str:
    """A cell's text for the value ``v``: ``spec`` is ``"num"``, a format spec (``".2f"``) or a function.

    Args:
        v: the cell's value [the caller's unit] (None: a dash).
        spec: ``"num"``, a format spec or a function of the value.
    """
    if v is None:
        return "—"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if callable(spec):
        return spec(v)
    if isinstance(v, (int, np.integer)) and spec == "num":
        return str(int(v))
    if isnum(v):
        if not math.isfinite(float(v)):
            return num(v)
        if spec == "num":
            return num(v)
        return format(float(v), spec).replace("-", "−")
    return str(v)


def signed(v, digits: int, unit: str) -> str:
    """``v`` with its sign, ``digits`` decimals and the suffix ``unit`` (0 without a sign).

    Args:
        v: the value [``unit``].
        digits: the decimals.
        unit: the suffix (the value's unit, ``""`` for none).
    """
    if v is None or not math.isfinite(float(v)):
        return "—"
    v = float(v)
    if round(v, digits) == 0:
        return f"{0:.{digits}f}{unit}"
    return f"{v:+.{digits}f}{unit}".replace("-", "−")


def pct(v) -> str:
    """``v`` [%] with its sign and two decimals."""
    return signed(v, 2, " %")


def pct1(v) -> str:
    """``v`` [%] with its sign and one decimal."""
    return signed(v, 1, "%")


def psf(v) -> str:
    """The pressure ``v`` [psf]: three significant digits, tiny values in compact exponent form."""
    return num(v, 3) if isnum(v) else fmt_value(v, "num")


def ratio(v) -> str:
    """The ratio ``v`` to three significant digits with a ×, or a dash when missing.

    Args:
        v: the ratio [-] (None or NaN: a dash).
    """
    return "—" if v is None or not math.isfinite(float(v)) else f"{num(v, 3)}×"


def seconds(v) -> str:
    """The wall time ``v`` [s] in µs, ms or s."""
    if v is None or not math.isfinite(float(v)):
        return "—"
    v = float(v)
    if v < 1e-3:
        return f"{v * 1e6:.3g} µs"
    if v < 1:
        return f"{v * 1e3:.3g} ms"
    return f"{v:.3g} s"


def finite(v):
    """``v`` as a finite float, or None (JSON meta carries None and NaN for missing values).

    Args:
        v: the value [the caller's unit], a number, None or anything else (then None).
    """
    if v is None or isinstance(v, (str, bool)):
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def pct_diff(ours, ref):
    """100 (``ours`` − ``ref``) / ``ref`` [%], or None."""
    ours, ref = finite(ours), finite(ref)
    return None if ours is None or ref in (None, 0.0) else 100.0 * (ours - ref) / ref


def ratio_of(ours, ref):
    """``ours`` / ``ref``, or None."""
    ours, ref = finite(ours), finite(ref)
    return None if ours is None or ref in (None, 0.0) else ours / ref


def big_pct(limit: float = 10.0):
    """A cell flag: |value| over ``limit``."""
    return lambda v: finite(v) is not None and abs(v) > limit


def worse_than_thesis(v) -> bool:
    """A cell flag for an "ours / thesis" ratio of an error or a time: above 1 is worse than the thesis.

    Args:
        v: the ratio [-] (None or NaN: no flag).
    """
    f = finite(v)
    return f is not None and f > 1.0


def more_than_thesis(v) -> bool:
    """A cell flag for a Δ = ours − thesis of a count (iterations): above 0 is worse.

    Args:
        v: the difference, a count [-] (None or NaN: no flag).
    """
    f = finite(v)
    return f is not None and f > 0.0


def count_diff(v) -> str:
    """A signed count difference: +38, −2, 0.

    Args:
        v: the difference, a count [-].
    """
    return signed(v, 0, "")


def safe(fn, v) -> bool:
    """``bool(fn(v))``, False when ``fn`` cannot take ``v``.

    Args:
        fn: the cell flag (:func:`worse_than_thesis`, ...).
        v: the cell's value [the caller's unit].
    """
    try:
        return bool(fn(v))
    except (TypeError, ValueError):
        return False


def max_abs(rows, key):
    """Largest ``|row[key]|`` over the ``rows`` with a finite value at ``key`` (None if none)."""
    vals = [abs(v) for v in (finite(r.get(key)) for r in rows) if v is not None]
    return max(vals) if vals else None
