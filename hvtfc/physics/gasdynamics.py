"""Calorically perfect gas dynamics: oblique shocks and Prandtl-Meyer expansions.

Every function is vectorised over numpy arrays with broadcasting and works in
radians. The relations are the standard ones of NACA Report 1135.

The weak oblique-shock angle comes from the closed-form cubic in sin²β
(the intermediate root is the weak shock) polished by two Newton steps on the
θ-β-M relation, which brings β to ~1e-15 rad. The inverse Prandtl-Meyer
function starts from Hall's rational approximation and takes Newton steps in
ln M, which stays well conditioned up to the vacuum limit.
"""

from __future__ import annotations

import numpy as np

from hvtfc._checks import _where, as_finite_array
from hvtfc.errors import DomainError

#: Turns smaller than this [rad] are treated as no turn at all.
NO_TURN = 1e-13


def _check_supersonic(mach: np.ndarray, name: str = "mach") -> None:
    bad = ~(mach > 1.0)
    if np.any(bad):
        raise DomainError(
            f"{name} = {mach[bad].flat[0]:g}{_where(bad)} is not supersonic; the panel "
            "method needs Mach > 1"
        )


def mach_angle(mach) -> np.ndarray:
    """Mach angle μ = asin(1/M) [rad]."""
    return np.arcsin(1.0 / np.asarray(mach, dtype=float))


def theta_from_beta(mach, beta, gamma: float = 1.4) -> np.ndarray:
    """Flow deflection θ [rad] behind an oblique shock of angle β [rad]."""
    m2 = np.asarray(mach, dtype=float) ** 2
    beta = np.asarray(beta, dtype=float)
    num = 2.0 / np.tan(beta) * (m2 * np.sin(beta) ** 2 - 1.0)
    den = m2 * (gamma + np.cos(2.0 * beta)) + 2.0
    return np.arctan(num / den)


def beta_max(mach, gamma: float = 1.4) -> np.ndarray:
    """Shock angle of maximum deflection [rad] (closed form)."""
    m2 = np.asarray(mach, dtype=float) ** 2
    g = gamma
    s2 = ((g + 1) * m2 / 4 - 1 + np.sqrt((g + 1) * (1 + (g - 1) * m2 / 2 + (g + 1) * m2**2 / 16))) / (
        g * m2
    )
    return np.arcsin(np.sqrt(np.clip(s2, 0.0, 1.0)))


def theta_max(mach, gamma: float = 1.4) -> np.ndarray:
    """Largest deflection [rad] an attached oblique shock can turn a stream by."""
    return theta_from_beta(mach, beta_max(mach, gamma), gamma)


def _theta_and_derivative(m2: np.ndarray, beta: np.ndarray, gamma: float):
    """θ(β) of the θ-β-M relation and dθ/dβ, for M² = ``m2``."""
    sb, cb = np.sin(beta), np.cos(beta)
    cot = cb / sb
    u = 2.0 * cot * (m2 * sb**2 - 1.0)
    w = m2 * (gamma + np.cos(2.0 * beta)) + 2.0
    du = -2.0 / sb**2 * (m2 * sb**2 - 1.0) + 4.0 * m2 * cb**2
    dw = -2.0 * m2 * np.sin(2.0 * beta)
    r = u / w
    dr = (du * w - u * dw) / w**2
    return np.arctan(r), dr / (1.0 + r**2)


def _weak_beta(mach: np.ndarray, theta: np.ndarray, gamma: float) -> np.ndarray:
    """Weak-shock angle for 0 < θ ≤ θ_max (arrays of equal shape)."""
    m2 = mach**2
    s = np.sin(theta) ** 2
    b = -(m2 + 2.0) / m2 - gamma * s
    c = (2.0 * m2 + 1.0) / m2**2 + ((gamma + 1.0) ** 2 / 4.0 + (gamma - 1.0) / m2) * s
    d = -np.cos(theta) ** 2 / m2**2
    # Depressed cubic y^3 + p y + q = 0 with x = y - b/3; three real roots.
    p = c - b**2 / 3.0
    q = 2.0 * b**3 / 27.0 - b * c / 3.0 + d
    r = np.sqrt(np.maximum(-p / 3.0, 0.0))
    arg = np.clip(-q / (2.0 * np.maximum(r, 1e-300) ** 3), -1.0, 1.0)
    phi = np.arccos(arg) / 3.0
    roots = np.stack([2.0 * r * np.cos(phi - 2.0 * np.pi * k / 3.0) - b / 3.0 for k in range(3)])
    roots.sort(axis=0)
    x = np.clip(roots[1], 0.0, 1.0)  # intermediate root: the weak shock
    beta = np.arcsin(np.sqrt(x))
    lo = mach_angle(mach)
    hi = beta_max(mach, gamma)
    beta = np.clip(beta, lo, hi)
    for _ in range(2):
        f, fp = _theta_and_derivative(m2, beta, gamma)
        step = np.where(np.abs(fp) > 1e-8, (f - theta) / np.where(fp == 0, 1.0, fp), 0.0)
        beta = np.clip(beta - step, lo, hi)
    return beta


def oblique_shock(mach, theta, gamma: float = 1.4) -> dict[str, np.ndarray]:
    """Weak oblique shock turning a stream of Mach ``mach`` by ``theta`` > 0 [rad].

    Returns a dict with ``beta`` [rad], ``mach2``, ``p_ratio`` (P₂/P₁) and
    ``t_ratio`` (T₂/T₁).

    Raises:
        DomainError: a subsonic stream, or θ above θ_max(M) (detached shock).
    """
    mach = as_finite_array(mach, "mach")
    theta = as_finite_array(theta, "theta")
    mach, theta = np.broadcast_arrays(mach, theta)
    _check_supersonic(mach)
    tmax = theta_max(mach, gamma)
    bad = theta > tmax
    if np.any(bad):
        raise DomainError(
            f"deflection {theta[bad].flat[0]:.6g} rad at Mach {mach[bad].flat[0]:.6g}{_where(bad)} "
            f"exceeds the attached-shock limit {tmax[bad].flat[0]:.6g} rad (detached shock)"
        )
    beta = _weak_beta(mach, theta, gamma)
    mn2 = (mach * np.sin(beta)) ** 2
    g = gamma
    p_ratio = 1.0 + 2.0 * g / (g + 1.0) * (mn2 - 1.0)
    t_ratio = ((1.0 + (g - 1.0) / 2.0 * mn2) * (2.0 * g / (g - 1.0) * mn2 - 1.0)) / (
        (g + 1.0) ** 2 / (2.0 * (g - 1.0)) * mn2
    )
    mn2_after = (mn2 + 2.0 / (g - 1.0)) / (2.0 * g / (g - 1.0) * mn2 - 1.0)
    mach2 = np.sqrt(mn2_after) / np.sin(beta - theta)
    return {"beta": beta, "mach2": mach2, "p_ratio": p_ratio, "t_ratio": t_ratio}


def nu_max(gamma: float = 1.4) -> float:
    """Prandtl-Meyer angle of a stream expanded to vacuum [rad]."""
    return (np.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0) * np.pi / 2.0


def prandtl_meyer(mach, gamma: float = 1.4) -> np.ndarray:
    """Prandtl-Meyer function ν(M) [rad]; ν(∞) = ν_max."""
    mach = np.asarray(mach, dtype=float)
    k = np.sqrt((gamma + 1.0) / (gamma - 1.0))
    with np.errstate(invalid="ignore"):
        m21 = mach**2 - 1.0
        nu = k * np.arctan(np.sqrt(m21) / k) - np.arctan(np.sqrt(m21))
    return np.where(np.isinf(mach), nu_max(gamma), nu)


def inverse_prandtl_meyer(nu, gamma: float = 1.4) -> np.ndarray:
    """Mach number with Prandtl-Meyer angle ``nu`` [rad]; ∞ at or past ν_max."""
    nu = np.asarray(nu, dtype=float)
    numax = nu_max(gamma)
    vacuum = nu >= numax
    nu_c = np.clip(nu, 0.0, numax * (1 - 1e-15))
    y = (nu_c / numax) ** (2.0 / 3.0)
    m = (1.0 + 1.3604 * y + 0.0962 * y**2 - 0.5127 * y**3) / (1.0 - 0.6722 * y - 0.3278 * y**2)
    lnm = np.log(np.maximum(m, 1.0 + 1e-12))
    for _ in range(8):
        mm = np.exp(lnm)
        f = prandtl_meyer(mm, gamma) - nu_c
        dfdln = np.sqrt(np.maximum(mm**2 - 1.0, 1e-300)) / (1.0 + (gamma - 1.0) / 2.0 * mm**2)
        lnm = np.maximum(lnm - f / dfdln, 1e-12)
    out = np.exp(lnm)
    out = np.where(nu <= 0.0, 1.0, out)
    return np.where(vacuum, np.inf, out)


def isentropic_t_ratio(mach, gamma: float = 1.4) -> np.ndarray:
    """Stagnation-to-static temperature ratio B(M) = 1 + (γ-1)/2 M²."""
    return 1.0 + (gamma - 1.0) / 2.0 * np.asarray(mach, dtype=float) ** 2


def expansion(mach, theta, gamma: float = 1.4) -> dict[str, np.ndarray]:
    """Prandtl-Meyer expansion of a stream by |theta| [rad].

    Returns ``mach2``, ``p_ratio`` and ``t_ratio``; a stream whose ν reaches
    ν_max has expanded to vacuum: ``mach2`` = ∞ and both ratios 0.
    """
    mach = np.asarray(mach, dtype=float)
    nu2 = prandtl_meyer(mach, gamma) + np.abs(theta)
    mach2 = inverse_prandtl_meyer(nu2, gamma)
    vacuum = np.isinf(mach2)
    with np.errstate(invalid="ignore", divide="ignore"):
        t_ratio = np.where(
            vacuum, 0.0, isentropic_t_ratio(mach, gamma) / isentropic_t_ratio(np.where(vacuum, 2.0, mach2), gamma)
        )
    t_ratio = np.where(np.isinf(mach), 0.0, t_ratio)
    p_ratio = t_ratio ** (gamma / (gamma - 1.0))
    return {"mach2": mach2, "p_ratio": p_ratio, "t_ratio": t_ratio}


def turn(mach, pressure, temperature, theta, gamma: float = 1.4):
    """Turn a supersonic stream (M, P, T) by θ [rad]: a shock for θ > 0, an expansion for θ < 0.

    ``pressure`` and ``temperature`` may be in any units (the ratios are unit
    free). A stream already at vacuum (M = ∞) stays at vacuum. Returns the
    tuple (M₂, P₂, T₂).

    Raises:
        DomainError: a subsonic stream or a detached shock.
    """
    mach, pressure, temperature, theta = np.broadcast_arrays(
        np.asarray(mach, float), np.asarray(pressure, float), np.asarray(temperature, float),
        np.asarray(theta, float),
    )
    vac = np.isinf(mach)
    _check_supersonic(np.where(vac, 2.0, mach))
    m_out = mach.copy()
    p_out = pressure.copy()
    t_out = temperature.copy()
    comp = (theta > NO_TURN) & ~vac
    if np.any(comp):
        s = oblique_shock(mach[comp], theta[comp], gamma)
        m_out[comp] = s["mach2"]
        p_out[comp] = pressure[comp] * s["p_ratio"]
        t_out[comp] = temperature[comp] * s["t_ratio"]
    exp = (theta < -NO_TURN) & ~vac
    if np.any(exp):
        e = expansion(mach[exp], theta[exp], gamma)
        m_out[exp] = e["mach2"]
        p_out[exp] = pressure[exp] * e["p_ratio"]
        t_out[exp] = temperature[exp] * e["t_ratio"]
    p_out[vac] = 0.0
    t_out[vac] = 0.0
    return m_out, p_out, t_out
