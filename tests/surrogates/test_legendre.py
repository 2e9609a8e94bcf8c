"""Legendre recurrences and CGL points against numpy's own Legendre routines."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import legendre as npleg

from hvtfc.errors import InputError
from hvtfc.surrogates.legendre import (
    cgl_nodes,
    cgl_points,
    from_unit,
    legendre,
    legendre_derivatives,
    legendre_rows,
    scale_factor,
    to_unit,
)

# Points in [−1, 1], the endpoints included (where derivatives are largest).
Z = np.concatenate([[-1.0, 1.0, 0.0], np.random.default_rng(7).uniform(-1, 1, 200)])


def _numpy_reference(z: np.ndarray, n: int, order: int) -> np.ndarray:
    """d^order P_k/dz^order for k < n via legval/legder on identity coefficients, (z.size, n)."""
    coef = np.eye(n)
    if order:
        coef = npleg.legder(coef, order, axis=0)
    return npleg.legval(z, coef).T


@pytest.mark.parametrize("n", [1, 2, 3, 6, 10, 15])
@pytest.mark.parametrize("order", [0, 1, 2])
def test_matches_numpy_legval_legder(n, order):
    got = legendre_derivatives(Z, n, order=2)[order]
    ref = _numpy_reference(Z, n, order)
    scale = max(1.0, np.abs(ref).max())
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-13 * scale)


def test_known_closed_forms():
    z = np.linspace(-1, 1, 11)
    p, dp, d2p = legendre_derivatives(z, 4)
    np.testing.assert_allclose(p[:, 2], 1.5 * z**2 - 0.5, atol=1e-15)
    np.testing.assert_allclose(p[:, 3], 2.5 * z**3 - 1.5 * z, atol=1e-15)
    np.testing.assert_allclose(dp[:, 3], 7.5 * z**2 - 1.5, atol=1e-14)
    np.testing.assert_allclose(d2p[:, 3], 15.0 * z, atol=1e-14)
    # P_k(1) = 1, P_k'(1) = k(k+1)/2, P_k''(1) = (k−1)k(k+1)(k+2)/8
    k = np.arange(10)
    p, dp, d2p = (a[0] for a in legendre_derivatives(np.array([1.0]), 10))
    np.testing.assert_allclose(p, 1.0, atol=0)
    np.testing.assert_allclose(dp, k * (k + 1) / 2, rtol=1e-15)
    np.testing.assert_allclose(d2p, (k - 1) * k * (k + 1) * (k + 2) / 8, rtol=1e-14)


def test_shapes_and_layouts_agree():
    z = np.random.default_rng(1).uniform(-1, 1, (4, 5))
    assert legendre(z, 6).shape == (4, 5, 6)
    rows = legendre_rows(z, 6, 2)
    assert rows.shape == (3, 6, 4, 5)
    for m, arr in enumerate(legendre_derivatives(z, 6, order=2)):
        np.testing.assert_array_equal(np.moveaxis(arr, -1, 0), rows[m])
    np.testing.assert_array_equal(legendre(z, 6), legendre_derivatives(z, 6, order=0)[0])
    out = np.empty((2, 6, 4, 5))
    assert legendre_rows(z, 6, 1, out=out) is out
    np.testing.assert_array_equal(out, rows[:2])
    assert legendre(0.3, 3).shape == (3,)


@pytest.mark.parametrize("n", [2, 3, 4, 7, 30])
def test_cgl_points(n):
    z = cgl_points(n)
    i = np.arange(1, n + 1)
    assert z[0] == -1.0 and z[-1] == 1.0
    np.testing.assert_array_equal(z, -z[::-1])
    np.testing.assert_allclose(z, np.cos(np.pi * (i - n) / (n - 1)), atol=2e-16)
    assert np.all(np.diff(z) > 0)


def test_cgl_nodes_and_mapping():
    a, b = -0.21, 0.21
    x = cgl_nodes(30, a, b)
    assert x[0] == a and x[-1] == b
    assert np.all((x >= a) & (x <= b))
    np.testing.assert_allclose(to_unit(x, a, b), cgl_points(30), atol=1e-15)
    np.testing.assert_allclose(from_unit(cgl_points(30), a, b), x, atol=0)
    assert scale_factor(3.0, 7.0) == 0.5  # eq. 3.2: c = 2 / (b − a)
    np.testing.assert_allclose(to_unit([3.0, 5.0, 7.0], 3.0, 7.0), [-1.0, 0.0, 1.0])


@pytest.mark.parametrize(
    "call",
    [
        lambda: cgl_points(1),
        lambda: cgl_points(2.5),
        lambda: legendre(0.0, 0),
        lambda: legendre_rows(np.zeros(3), 4, order=3),
        lambda: legendre_rows(np.zeros(3), 4, out=np.empty((1, 4, 2))),
        lambda: cgl_nodes(5, 1.0, 1.0),
        lambda: to_unit(0.0, 2.0, 1.0),
    ],
)
def test_bad_arguments_raise_input_error(call):
    with pytest.raises(InputError):
        call()
