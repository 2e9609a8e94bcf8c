"""Legendre polynomials and Chebyshev–Gauss–Lobatto collocation (thesis §3.2, §3.6).

Everything here works on the reference interval z ∈ [−1, 1] (dimensionless).
A physical input x ∈ [a, b] maps to it linearly (eqs. 3.2, 3.3, 3.7)::

    c = 2 / (b − a)          z = (x − a) c − 1          x = a (1 − z)/2 + b (1 + z)/2

so a derivative with respect to x is the derivative with respect to z times c
(and a second derivative times c²), eq. 3.10.

The values come from Bonnet's three-term recurrence (eq. 3.9, first line)::

    L_{k+1} = ((2k+1) z L_k − k L_{k−1}) / (k+1),     L_0 = 1, L_1 = z

The derivatives use the equivalent two-term recurrences

    L'_{k+1}  = L'_{k−1}  + (2k+1) L_k,       L'_0 = 0,  L'_1 = 1
    L''_{k+1} = L''_{k−1} + (2k+1) L'_k,      L''_0 = 0, L''_1 = 0

which follow from the derivative lines of eq. 3.9 and cost two array
operations per polynomial instead of five. (As printed, the thesis's
second-derivative line has ``2 L_k`` where differentiating the first-derivative
line gives ``2 L'_k``.) The tests check all three against numpy's own
``legval``/``legder``.
"""

from __future__ import annotations

import numpy as np

from hvtfc.errors import InputError

__all__ = [
    "cgl_nodes",
    "cgl_points",
    "from_unit",
    "legendre",
    "legendre_derivatives",
    "legendre_rows",
    "scale_factor",
    "to_unit",
]


def cgl_points(n: int) -> np.ndarray:
    """Chebyshev–Gauss–Lobatto points on [−1, 1], eq. 3.1.

    ``z_i = cos(π (i − n) / (n − 1))`` for ``i = 1 … n``, so ``z`` increases
    from exactly −1 to exactly 1 and is symmetric about 0. Dimensionless;
    ``n ≥ 2`` is the number of points.
    """
    n = _positive_int(n, "n", minimum=2)
    i = np.arange(1, n + 1)
    z = np.cos(np.pi * (i - n) / (n - 1))
    # cos gives the endpoints to rounding; pin them and enforce the symmetry exactly.
    z = 0.5 * (z - z[::-1])
    z[0], z[-1] = -1.0, 1.0
    return z


def cgl_nodes(n: int, a: float, b: float) -> np.ndarray:
    """The ``n`` CGL points mapped to the physical interval [a, b] (units of a, b).

    Uses ``x = a (1 − z)/2 + b (1 + z)/2`` so the end nodes are exactly ``a`` and ``b``.
    """
    a, b = _interval(a, b)
    return from_unit(cgl_points(n), a, b)


def scale_factor(a: float, b: float) -> float:
    """Domain scale factor ``c = 2 / (b − a)`` of eq. 3.2 (1 / units of ``a``, ``b``)."""
    a, b = _interval(a, b)
    return 2.0 / (b - a)


def to_unit(x, a: float, b: float) -> np.ndarray:
    """Map physical ``x`` on [``a``, ``b``] to ``z = (x − a) c − 1`` on [−1, 1] (eq. 3.7)."""
    a, b = _interval(a, b)
    return (np.asarray(x, dtype=float) - a) * (2.0 / (b - a)) - 1.0


def from_unit(z, a: float, b: float) -> np.ndarray:
    """Map ``z`` on [−1, 1] to physical ``x = a (1 − z)/2 + b (1 + z)/2`` on [``a``, ``b``] (eq. 3.3)."""
    a, b = _interval(a, b)
    z = np.asarray(z, dtype=float)
    return a * (0.5 - 0.5 * z) + b * (0.5 + 0.5 * z)


def legendre_rows(z, n: int, order: int = 0, out: np.ndarray | None = None) -> np.ndarray:
    """Legendre values and derivatives in the layout the surrogates contract with.

    Parameters
    ----------
    z : array of points, any shape (dimensionless, normally in [−1, 1]).
    n : number of polynomials, P_0 … P_{n−1}.
    order : highest derivative (0, 1 or 2).
    out : optional array of shape ``(order + 1, n) + z.shape`` to fill (saves an allocation).

    Returns
    -------
    Array of shape ``(order + 1, n) + z.shape``: ``out[m, k, ...]`` is
    ``d^m P_k / dz^m`` at ``z[...]``. The points stay on the last axes
    (contiguous), which is what makes the recurrences and the later
    contractions fast; a (d, P) block of points for d inputs costs one call.
    """
    n = _positive_int(n, "n")
    if order not in (0, 1, 2):
        raise InputError(f"derivative order must be 0, 1 or 2, got {order!r}")
    z = np.asarray(z, dtype=float)
    shape = (order + 1, n) + z.shape
    if out is None:
        out = np.empty(shape)
    elif out.shape != shape:
        raise InputError(f"out must have shape {shape}, got {out.shape}")
    if z.ndim == 0:  # the in-place recurrence needs array rows, not scalars
        legendre_rows(z.reshape(1), n, order, out=out[..., None])
        return out
    v = out[0]
    v[0] = 1.0
    out[1:, 0] = 0.0
    if n == 1:
        return out
    v[1] = z
    for m in range(1, order + 1):
        out[m, 1] = 1.0 if m == 1 else 0.0
    tmp = np.empty_like(z)
    for k in range(1, n - 1):
        # L_{k+1} = ((2k+1) z L_k − k L_{k−1}) / (k+1)
        np.multiply(z, v[k], out=tmp)
        tmp *= (2 * k + 1) / (k + 1)
        np.multiply(v[k - 1], k / (k + 1), out=v[k + 1])
        np.subtract(tmp, v[k + 1], out=v[k + 1])
        # L^(m)_{k+1} = L^(m)_{k−1} + (2k+1) L^(m−1)_k
        for m in range(1, order + 1):
            np.multiply(out[m - 1, k], 2 * k + 1, out=out[m, k + 1])
            out[m, k + 1] += out[m, k - 1]
    return out


def legendre(z, n: int) -> np.ndarray:
    """Values of the first ``n`` Legendre polynomials P_0 … P_{n−1} at ``z`` (any shape); returns ``z.shape + (n,)``."""
    return np.moveaxis(legendre_rows(z, n, 0)[0], 0, -1)


def legendre_derivatives(z, n: int, order: int = 2) -> tuple[np.ndarray, ...]:
    """Values and z-derivatives of the first ``n`` polynomials P_0 … P_{n−1} at ``z`` [-] (any shape).

    Returns a tuple ``(P, dP/dz, d²P/dz²)`` truncated to ``order + 1`` entries,
    each of shape ``z.shape + (n,)``.
    """
    return tuple(np.moveaxis(r, 0, -1) for r in legendre_rows(z, n, order))


def _positive_int(value, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise InputError(f"{name} must be at least {minimum}, got {value}")
    return int(value)


def _interval(a, b) -> tuple[float, float]:
    a, b = float(a), float(b)
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise InputError(f"interval must be finite with a < b, got [{a}, {b}]")
    return a, b
