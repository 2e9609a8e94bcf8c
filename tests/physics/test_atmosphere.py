"""US Standard Atmosphere 1976 against the published tables."""

import numpy as np
import pytest

from hvtfc.errors import DomainError, InputError

M_PER_FT = 0.3048

# Geometric altitude [m], temperature [K], pressure [Pa], density [kg/m^3]
# from the U.S. Standard Atmosphere 1976 tables (NOAA-S/T 76-1562).
US1976 = [
    (0.0, 288.150, 101325.0, 1.2250),
    (5000.0, 255.676, 54048.0, 0.73643),
    (11000.0, 216.774, 22700.0, 0.36480),
    (20000.0, 216.650, 5529.3, 0.088910),
    (30000.0, 226.509, 1197.0, 0.018410),
    (50000.0, 270.650, 79.779, 0.0010269),
]


@pytest.mark.parametrize("z_m, t_k, p_pa, rho", US1976)
def test_table_values(atmosphere, z_m, t_k, p_pa, rho):
    out = atmosphere(z_m / M_PER_FT)
    assert out["phi"] == pytest.approx(t_k / 288.15, rel=1e-5)
    assert out["delta"] == pytest.approx(p_pa / 101325.0, rel=5e-5)
    assert out["density"] * 515.379 == pytest.approx(rho, rel=2e-4)  # slug/ft^3 -> kg/m^3


@pytest.mark.parametrize("h_gp_ft, p_pa", [(36089.24, 22632.06), (65616.80, 5474.889)])
def test_layer_boundaries(atmosphere, h_gp_ft, p_pa):
    """Tropopause (11 km) and stratopause-1 (20 km) geopotential boundaries: 216.65 K from both sides."""
    r = atmosphere.earth_radius_ft
    z = r * h_gp_ft / (r - h_gp_ft)  # geometric altitude of the boundary
    delta, phi = atmosphere.ratios(np.array([z - 1e-6, z, z + 1e-6]))
    assert phi * 288.15 == pytest.approx(216.65, abs=1e-4)
    assert delta[1] * 101325 == pytest.approx(p_pa, rel=2e-6)
    assert np.ptp(delta) < 1e-9


def test_model_reference_60000ft(atmosphere):
    out = atmosphere(60000.0)
    assert out["delta"] == pytest.approx(0.071366, abs=1e-6)
    assert out["phi"] == pytest.approx(0.751865, abs=1e-6)
    assert out["speed_of_sound"] == pytest.approx(968.08, abs=0.01)


def test_arrays_and_scalars_agree(atmosphere):
    z = np.linspace(0, 100000, 7)
    d_arr, p_arr = atmosphere.ratios(z.reshape(7, 1))
    for i, zi in enumerate(z):
        d, p = atmosphere.ratios(zi)
        assert d == d_arr[i, 0] and p == p_arr[i, 0]


def test_derivatives_match_finite_differences(atmosphere):
    z = np.array([1000.0, 30000.0, 50000.0, 70000.0, 90000.0])
    dd, dp = atmosphere.dratios_dz(z)
    h = 0.5
    d1, p1 = atmosphere.ratios(z + h)
    d0, p0 = atmosphere.ratios(z - h)
    np.testing.assert_allclose(dd, (d1 - d0) / (2 * h), rtol=1e-7)
    np.testing.assert_allclose(dp, (p1 - p0) / (2 * h), rtol=1e-7, atol=1e-15)


def test_outside_range_names_value_and_index(atmosphere):
    with pytest.raises(DomainError, match=r"altitude_ft = 300000 ft at index 2 is outside"):
        atmosphere.ratios([0.0, 1000.0, 300000.0])
    with pytest.raises(DomainError, match="-5"):
        atmosphere.ratios(-5.0)
    with pytest.raises(InputError, match="finite.*index 1"):
        atmosphere.ratios([0.0, np.nan])
