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

import math

import numpy as np

from hvtfc._checks import _where, as_finite_array
from hvtfc.errors import DomainError, InputError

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
    """Mach angle μ = asin(1/M) [rad] of the Mach number ``mach``."""
    return np.arcsin(1.0 / np.asarray(mach, dtype=float))


def theta_from_beta(mach, beta, gamma: float = 1.4) -> np.ndarray:
    """Deflection θ [rad] behind a shock of angle ``beta`` [rad] at Mach ``mach`` (``gamma``: γ)."""
    m2 = np.asarray(mach, dtype=float) ** 2
    beta = np.asarray(beta, dtype=float)
    num = 2.0 / np.tan(beta) * (m2 * np.sin(beta) ** 2 - 1.0)
    den = m2 * (gamma + np.cos(2.0 * beta)) + 2.0
    return np.arctan(num / den)


def beta_max(mach, gamma: float = 1.4) -> np.ndarray:
    """Shock angle of maximum deflection [rad] at Mach ``mach`` (closed form; ``gamma``: γ)."""
    m2 = np.asarray(mach, dtype=float) ** 2
    g = gamma
    s2 = ((g + 1) * m2 / 4 - 1 + np.sqrt((g + 1) * (1 + (g - 1) * m2 / 2 + (g + 1) * m2**2 / 16))) / (
        g * m2
    )
    return np.arcsin(np.sqrt(np.clip(s2, 0.0, 1.0)))


def theta_max(mach, gamma: float = 1.4) -> np.ndarray:
    """Largest deflection [rad] an attached shock can turn a stream of Mach ``mach`` by (``gamma``: γ)."""
    return theta_from_beta(mach, beta_max(mach, gamma), gamma)


# Taylor coefficients of sin z, (-1)^k / (2k+1)!, and the largest |z| at which the first k terms
# leave a relative truncation error below 2^-54 (about a quarter of an ulp).
_SIN_COEF = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(12))
_SIN_REACH = tuple((math.factorial(2 * k + 1) * 2.0**-54) ** (1.0 / (2 * k)) for k in range(1, 12))


def _sin_poly(z: np.ndarray, terms: int) -> np.ndarray:
    """sin z by its first ``terms`` Taylor terms, in Horner form with in-place products."""
    if terms == 1:  # |z| ≤ ~1.8e-8: sin z = z to rounding
        return np.array(z, dtype=float, copy=True)
    z2 = z * z
    acc = z2 * _SIN_COEF[terms - 1]
    for c in _SIN_COEF[terms - 2:0:-1]:
        acc += c
        acc *= z2
    acc += 1.0
    acc *= z
    return acc


def _sin(x: np.ndarray) -> np.ndarray:
    """sin x as np.sin, but by a Taylor polynomial when every |x| ≤ π/2.

    numpy's sin of float64 costs about 80 µs per 10,000 points on the
    benchmark machine; the polynomial (as many terms as the largest |x| needs)
    is two to four times cheaper and as accurate (≤ 1 ulp or so).
    """
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return np.sin(x)
    amax = max(float(x.max()), -float(x.min()))
    if not amax <= 0.5 * math.pi:  # also NaN
        return np.sin(x)
    terms = next(k for k, reach in enumerate(_SIN_REACH, start=1) if amax <= reach)
    return _sin_poly(x, terms)


def _sin_cos(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sin x, cos x); for |x| ≤ π/4 everywhere, cos x = √(1 − sin²x) (≥ 1/√2, no cancellation)."""
    x = np.asarray(x, dtype=float)
    if x.size and max(float(x.max()), -float(x.min())) <= 0.25 * math.pi:
        s = _sin(x)
        return s, np.sqrt(1.0 - s * s)
    return np.sin(x), np.cos(x)


# the cubic's trigonometric root needs sin z for |z| ≤ π/6 (see _weak_shock)
_CUBIC_TERMS = next(k for k, reach in enumerate(_SIN_REACH, start=1) if math.pi / 6.0 <= reach)


def _weak_sin2beta(m2: np.ndarray, theta: np.ndarray, gamma: float, newton_steps: int = 1):
    """sin²β of the weak shock and a detachment mask, for M² = ``m2`` and θ > 0.

    sin²β solves the cubic x³ + b x² + c x + d = 0 (NACA 1135, eq. 150),
    whose three real roots are, in order, the strong shock, the weak shock and
    an entropy-decreasing solution. The trigonometric formula gives the
    intermediate root; Newton steps on the θ-β-M relation polish it to
    rounding level. The cubic has one real root only when θ exceeds θ_max
    (a detached shock).
    """
    x, detached, _ = _weak_shock(m2, theta, gamma, newton_steps)
    return x, detached


def _cubic_weak_root(m2: np.ndarray, theta: np.ndarray, g: float):
    """The weak-shock root x = sin²β of the cubic, its detachment mask, sin²θ and 1/M² (1-d arrays)."""
    s = _sin(theta)
    s *= s  # sin²θ
    inv = 1.0 / m2
    inv2 = inv * inv
    b = g * s  # b = −(M² + 2)/M² − γ s = −(1 + 2/M² + γ s)
    b += 1.0
    b += 2.0 * inv
    b *= -1.0
    c = (g - 1.0) * inv  # c = (2M² + 1)/M⁴ + ((γ+1)²/4 + (γ−1)/M²) s
    c += (g + 1.0) ** 2 / 4.0
    c *= s
    c += 2.0 * inv
    c += inv2
    d = s - 1.0
    d *= inv2
    b3 = b / 3.0
    p = b * b3  # depressed cubic y³ + p y + q, x = y − b/3
    np.subtract(c, p, out=p)
    q = b3 * b3
    q *= 2.0 * b3
    c *= b3
    q -= c
    q += d
    disc = p * p
    disc *= p
    disc *= 4.0
    d = q * q  # reuse d's name: 27 q² term of the discriminant
    d *= 27.0
    disc += d
    detached = disc > 0.0
    p *= -1.0 / 3.0
    r = np.maximum(p, 1e-300, out=p)
    sr = np.sqrt(r)
    r *= sr  # r^(3/2)
    r *= -2.0
    arg = np.divide(q, r, out=q)
    np.clip(arg, -1.0, 1.0, out=arg)
    # Roots 2√r cos(phi − 2πk/3) − b/3, phi = acos(arg)/3, are ordered
    # k = 0 > 1 > 2; k = 1 is the weak shock. cos(phi − 2π/3) = sin(z) with
    # z = phi − π/6 in [−π/6, π/6], where a short Taylor polynomial beats np.cos.
    z = np.arccos(arg)
    z *= 1.0 / 3.0
    z -= np.pi / 6.0
    x = _sin_poly(z, _CUBIC_TERMS)
    sr *= 2.0
    x *= sr
    x -= b3
    np.clip(x, inv, 1.0, out=x)
    return x, detached, s, inv


def _polish(x: np.ndarray, m2: np.ndarray, inv: np.ndarray, theta: np.ndarray, g: float, steps: int) -> None:
    """Newton steps on the θ-β-M relation in x = sin²β, in place.

    The cubic is ill-conditioned where its roots nearly merge (tiny θ, or θ
    near θ_max); Newton steps on the θ-β-M relation itself, written in
    x = sin²β (cot β = √((1−x)/x), cos 2β = 1 − 2x), fix both ends at the
    cost of one arctan each.
    """
    for _ in range(steps):
        cot = np.subtract(1.0, x)
        cot /= x
        np.maximum(cot, 1e-300, out=cot)
        np.sqrt(cot, out=cot)
        mx1 = m2 * x
        mx1 -= 1.0
        u = cot * mx1
        u *= 2.0
        w = x * -2.0
        w += g + 1.0
        w *= m2
        w += 2.0  # w = (γ + 1 − 2x) M² + 2 > 0 (x ≤ 1, γ > 1)
        du = x * x
        du *= cot
        np.divide(mx1, du, out=du)
        mx1 = m2 * cot  # (mx1 is not needed again)
        mx1 *= 2.0
        np.subtract(mx1, du, out=du)  # du/dx = 2 M² cot − (M² x − 1)/(x² cot)
        du *= w
        slope = m2 * u
        slope *= 2.0
        slope += du
        wu = w * w
        mx1 = u * u
        wu += mx1
        slope /= wu  # dθ/dx
        step = np.divide(u, w, out=u)  # w > 0, so arctan2(u, w) = arctan(u / w)
        np.arctan(step, out=step)
        step -= theta
        np.divide(step, slope, out=step, where=np.abs(slope) > 1e-12)
        x -= step
        np.clip(x, inv, 1.0, out=x)


def _weak_shock(m2, theta, gamma: float, newton_steps: int = 1):
    """:func:`_weak_sin2beta`, also returning sin²θ (callers reuse it instead of another sin).

    Written with in-place operations: each fresh 10k-point temporary costs
    a page-faulting allocation, several times the arithmetic itself.
    """
    shape = np.shape(theta)
    m2 = np.atleast_1d(np.asarray(m2, dtype=float))
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    x, detached, s, inv = _cubic_weak_root(m2, theta, gamma)
    _polish(x, m2, inv, theta, gamma, newton_steps)
    return x.reshape(shape), detached.reshape(shape), s.reshape(shape)


def _shock_p_ratio(mn2, g: float):
    """P₂/P₁ across a shock whose normal Mach number squared is ``mn2`` (floats or arrays)."""
    return 1.0 + 2.0 * g / (g + 1.0) * (mn2 - 1.0)


def _normal_shock(mn2, g: float):
    """(P₂/P₁, T₂/T₁, M²_n2) across a shock of normal Mach number squared ``mn2`` (floats or arrays)."""
    t_ratio = ((1.0 + (g - 1.0) / 2.0 * mn2) * (2.0 * g / (g - 1.0) * mn2 - 1.0)) / (
        (g + 1.0) ** 2 / (2.0 * (g - 1.0)) * mn2
    )
    mn2_after = (mn2 + 2.0 / (g - 1.0)) / (2.0 * g / (g - 1.0) * mn2 - 1.0)
    return _shock_p_ratio(mn2, g), t_ratio, mn2_after


def _plain_streams(mach: np.ndarray, *others: np.ndarray) -> bool:
    """More than one point, every value finite and every Mach number supersonic: the fast paths' case."""
    return mach.size > 1 and bool(np.isfinite(mach).all() and (mach > 1.0).all()) and all(
        np.isfinite(a).all() for a in others)


def oblique_shock(mach, theta, gamma: float = 1.4, check: bool = True,
                  with_beta: bool = True) -> dict[str, np.ndarray]:
    """Weak oblique shock turning a stream of Mach ``mach`` by ``theta`` > 0 [rad].

    Returns a dict with ``beta`` [rad] (unless ``with_beta`` is false), ``mach2``,
    ``p_ratio`` (P₂/P₁) and ``t_ratio`` (T₂/T₁). ``gamma`` is γ; ``check=False``
    skips the input checks (the caller made them).

    Raises:
        InputError: a non-finite Mach number or deflection.
        DomainError: a subsonic stream, θ < 0 (an expansion), or θ above
            θ_max(M) (detached shock).
    """
    if check:
        mach = as_finite_array(mach, "mach")
        theta = as_finite_array(theta, "theta")
        mach, theta = np.broadcast_arrays(mach, theta)
        _check_supersonic(mach)
        neg = theta < 0.0
        if np.any(neg):
            raise DomainError(
                f"deflection {theta[neg].flat[0]:.6g} rad{_where(neg)} is negative: an oblique "
                "shock needs θ ≥ 0 (use expansion, or turn, for θ < 0)"
            )
    m2 = mach * mach
    x, detached, s2 = _weak_shock(m2, theta, gamma)
    # the cubic sees only sin²θ: θ and π − θ look alike, so a deflection past π/2
    # (always beyond θ_max) must be flagged here
    detached = detached | (theta > 0.5 * np.pi)
    if np.any(detached):
        # rounding can flag nearly merged roots at tiny θ: confirm with θ_max
        tmax = theta_max(mach, gamma)
        bad = detached & (theta > tmax)
    if np.any(detached) and np.any(bad):
        raise DomainError(
            f"deflection {theta[bad].flat[0]:.6g} rad at Mach {mach[bad].flat[0]:.6g}{_where(bad)} "
            f"exceeds the attached-shock limit {tmax[bad].flat[0]:.6g} rad (detached shock)"
        )
    p_ratio, t_ratio, mn2_after = _normal_shock(m2 * x, gamma)
    # sin(β − θ) = sin β cos θ − cos β sin θ, from sin²β and sin²θ: an attached
    # shock has 0 ≤ θ < π/2 and β ≤ π/2, so every square root is the positive one
    sin_bt = np.sqrt(x * (1.0 - s2)) - np.sqrt((1.0 - x) * s2)
    mach2 = np.sqrt(mn2_after) / sin_bt
    out = {"mach2": mach2, "p_ratio": p_ratio, "t_ratio": t_ratio}
    if with_beta:
        out["beta"] = np.arcsin(np.sqrt(x))
    return out


def nu_max(gamma: float = 1.4) -> float:
    """Prandtl-Meyer angle [rad] of a stream expanded to vacuum, for ``gamma`` = γ."""
    return (np.sqrt((gamma + 1.0) / (gamma - 1.0)) - 1.0) * np.pi / 2.0


def prandtl_meyer(mach, gamma: float = 1.4) -> np.ndarray:
    """Prandtl-Meyer function ν(M) [rad] of ``mach`` for ``gamma`` = γ; ν(∞) = ν_max."""
    mach = np.asarray(mach, dtype=float)
    k = np.sqrt((gamma + 1.0) / (gamma - 1.0))
    with np.errstate(invalid="ignore"):
        r = np.sqrt(mach * mach - 1.0)
        nu = k * np.arctan(r / k) - np.arctan(r)
    inf = np.isinf(mach)
    return np.where(inf, nu_max(gamma), nu) if inf.any() else nu


def inverse_prandtl_meyer(nu, gamma: float = 1.4) -> np.ndarray:
    """Mach number with Prandtl-Meyer angle ``nu`` [rad] (``gamma``: γ); ∞ at or past ν_max.

    Raises:
        InputError: ``nu`` is NaN.
        DomainError: ``nu`` < 0 (no Mach number has a negative Prandtl-Meyer angle).
    """
    nu = np.asarray(nu, dtype=float)
    if not (nu >= 0.0).all():  # a NaN or a negative angle
        nan = np.isnan(nu)
        if nan.any():
            raise InputError(f"nu must not be NaN{_where(nan)}")
        neg = nu < 0.0
        raise DomainError(f"nu = {nu[neg].flat[0]:g} rad{_where(neg)} is negative; a Prandtl-Meyer "
                          "angle is at least 0")
    return _inverse_nu(np.atleast_1d(nu), gamma).reshape(nu.shape)


def _inverse_nu(nu: np.ndarray, gamma: float) -> np.ndarray:
    """:func:`inverse_prandtl_meyer` of a checked 1-d or larger array (ν ≥ 0, no NaN), in place."""
    numax = nu_max(gamma)
    k = math.sqrt((gamma + 1.0) / (gamma - 1.0))
    kap = (gamma - 1.0) / 2.0
    nu_c = np.clip(nu, 0.0, numax * (1 - 1e-15))
    y = nu_c * (1.0 / numax)
    np.cbrt(y, out=y)
    y *= y  # (ν/ν_max)^(2/3)
    m = y * -0.5127  # Hall's rational approximation, in Horner form
    m += 0.0962
    m *= y
    m += 1.3604
    m *= y
    m += 1.0
    den = y * -0.3278
    den -= 0.6722
    den *= y
    den += 1.0
    m /= den
    np.maximum(m, 1.0 + 1e-12, out=m)
    lnm = np.log(m, out=m)
    for _ in range(2):  # Hall is within 5e-4; two Newton steps reach rounding (4e-14)
        m2 = np.exp(lnm)
        m2 *= m2
        r = m2 - 1.0  # > 0: M ≥ exp(1e-12)
        np.sqrt(r, out=r)
        f = r / k  # f = ν(M) − ν = k atan(r/k) − atan(r) − ν
        np.arctan(f, out=f)
        f *= k
        f -= np.arctan(r)
        f -= nu_c
        m2 *= kap  # dν/dln M = r / B(M), B = 1 + (γ−1)/2 M²: the step is f B / r
        m2 += 1.0
        f *= m2
        f /= r
        lnm -= f
        np.maximum(lnm, 1e-12, out=lnm)
    out = np.exp(lnm, out=lnm)
    zero = nu <= 0.0
    if zero.any():
        out[zero] = 1.0
    vacuum = nu >= numax
    if vacuum.any():
        out[vacuum] = np.inf
    return out


def isentropic_t_ratio(mach, gamma: float = 1.4) -> np.ndarray:
    """Stagnation-to-static temperature ratio B(M) = 1 + (γ-1)/2 M² at ``mach`` [-], ``gamma`` = γ [-]."""
    return 1.0 + (gamma - 1.0) / 2.0 * np.asarray(mach, dtype=float) ** 2


def expansion(mach, theta, gamma: float = 1.4, check: bool = True) -> dict[str, np.ndarray]:
    """Prandtl-Meyer expansion of a stream of Mach ``mach`` by |θ| (``theta`` [rad]; ``gamma``: γ).

    Returns ``mach2``, ``p_ratio`` and ``t_ratio``; a stream whose ν reaches
    ν_max has expanded to vacuum: ``mach2`` = ∞ and both ratios 0. ``check=False``
    skips the input checks.

    Raises:
        InputError: a non-finite deflection.
        DomainError: a subsonic (or NaN) Mach number.
    """
    mach = np.asarray(mach, dtype=float)
    if check:
        theta = as_finite_array(theta, "theta")
        _check_supersonic(mach)
    nu2 = prandtl_meyer(mach, gamma) + np.abs(theta)
    mach2 = inverse_prandtl_meyer(nu2, gamma)
    vacuum = np.isinf(mach2)
    if mach2.ndim and not vacuum.any() and not np.isinf(mach).any():  # the usual case, in place
        t_ratio = isentropic_t_ratio(mach, gamma) / isentropic_t_ratio(mach2, gamma)
        return {"mach2": mach2, "p_ratio": t_ratio ** (gamma / (gamma - 1.0)), "t_ratio": t_ratio}
    with np.errstate(invalid="ignore", divide="ignore"):
        t_ratio = np.where(
            vacuum, 0.0, isentropic_t_ratio(mach, gamma) / isentropic_t_ratio(np.where(vacuum, 2.0, mach2), gamma)
        )
    t_ratio = np.where(np.isinf(mach), 0.0, t_ratio)
    p_ratio = t_ratio ** (gamma / (gamma - 1.0))
    return {"mach2": mach2, "p_ratio": p_ratio, "t_ratio": t_ratio}


def turn(mach, pressure, temperature, theta, gamma: float = 1.4):
    """Turn a supersonic stream (M, P, T) by θ [rad]: a shock for θ > 0, an expansion for θ < 0.

    ``mach``, ``pressure``, ``temperature`` and ``theta`` broadcast together; ``gamma`` is γ.
    ``pressure`` and ``temperature`` may be in any units (the ratios are unit
    free). A stream already at vacuum (M = ∞) stays at vacuum. Returns the
    tuple (M₂, P₂, T₂).

    Raises:
        InputError: a non-finite pressure, temperature or deflection.
        DomainError: a subsonic stream or a detached shock.
    """
    mach, pressure, temperature, theta = np.broadcast_arrays(
        np.asarray(mach, float), np.asarray(pressure, float), np.asarray(temperature, float),
        np.asarray(theta, float),
    )
    if not (np.isfinite(pressure).all() and np.isfinite(temperature).all() and np.isfinite(theta).all()):
        _check_finite(pressure, temperature, theta)
    vac = np.isinf(mach)
    any_vac = vac.any()
    _check_supersonic(np.where(vac, 2.0, mach) if any_vac else mach)
    if not any_vac:  # every point one kind of turn (most panels): no masked copies
        if (theta > NO_TURN).all():
            s = oblique_shock(mach, theta, gamma, check=False, with_beta=False)
            return s["mach2"], pressure * s["p_ratio"], temperature * s["t_ratio"]
        if (theta < -NO_TURN).all():
            e = expansion(mach, theta, gamma, check=False)
            return e["mach2"], pressure * e["p_ratio"], temperature * e["t_ratio"]
    m_out = mach.copy()
    p_out = pressure.copy()
    t_out = temperature.copy()
    # the shock and the expansion points by integer index: take and indexed
    # stores cost a few µs per 10k points, boolean-mask gathers and scatters ~20-40
    outs = m_out.reshape(-1), p_out.reshape(-1), t_out.reshape(-1)  # views of the copies
    for kind in ("shock", "expansion"):
        sel = theta > NO_TURN if kind == "shock" else theta < -NO_TURN
        if any_vac:
            sel &= ~vac
        idx = np.flatnonzero(sel)
        if idx.size:
            m_i, th_i = mach.take(idx), theta.take(idx)
            if kind == "shock":
                try:
                    r = oblique_shock(m_i, th_i, gamma, check=False, with_beta=False)
                except DomainError:
                    # detached: raise again over the caller's array (harmless M = 2,
                    # θ = 0.1 rad elsewhere) so the message names the caller's index
                    oblique_shock(np.where(sel, mach, 2.0), np.where(sel, theta, 0.1), gamma,
                                  check=False, with_beta=False)
                    raise
            else:
                r = expansion(m_i, th_i, gamma, check=False)
            outs[0][idx] = r["mach2"]
            outs[1][idx] = pressure.take(idx) * r["p_ratio"]
            outs[2][idx] = temperature.take(idx) * r["t_ratio"]
    if any_vac:
        p_out[vac] = 0.0
        t_out[vac] = 0.0
    return m_out, p_out, t_out


def _turn_both_ways(mach, pressure, temperature, theta, gamma: float = 1.4):
    """Pressures (P₊, P₋) after turning (M, P, T) by +θ and by −θ: ``turn``'s P₂ for each.

    At every point one of the two turns is a shock of |θ| and the other an
    expansion of |θ| (or both no turn, |θ| ≤ NO_TURN), so one shock and one
    expansion over all points, picked by the sign of θ, replace two mixed
    turns and their gathers and scatters (an elevon's two faces). Anything off
    the common path (one point, vacuum, a non-finite or subsonic input, a
    detached shock) goes through ``turn`` itself, which raises its usual
    errors in its usual order.
    """
    mach, pressure, temperature, theta = np.broadcast_arrays(
        np.asarray(mach, float), np.asarray(pressure, float), np.asarray(temperature, float),
        np.asarray(theta, float),
    )

    def by_turn():
        return (turn(mach, pressure, temperature, theta, gamma)[1],
                turn(mach, pressure, temperature, -theta, gamma)[1])

    if not _plain_streams(mach, pressure, temperature, theta):
        return by_turn()
    a = np.abs(theta)
    m2 = mach * mach
    x, detached, _ = _weak_shock(m2, a, gamma)
    flag = detached | (a > 0.5 * np.pi)  # as in oblique_shock
    if flag.any():
        # rounding flags nearly merged roots at tiny θ, and θ ≤ NO_TURN is no
        # turn at all (whatever the cubic says): only a real detachment goes to
        # turn, for its error
        idx = np.flatnonzero(flag & (a > NO_TURN))
        if idx.size and (a.take(idx) > theta_max(mach.take(idx), gamma)).any():
            return by_turn()
    p_shock = _shock_p_ratio(m2 * x, gamma)  # M² sin²β is the normal Mach number squared
    p_shock *= pressure
    p_exp = expansion(mach, a, gamma, check=False)["p_ratio"]
    p_exp *= pressure
    still = a <= NO_TURN
    if still.any():
        np.copyto(p_shock, pressure, where=still)
        np.copyto(p_exp, pressure, where=still)
    up = theta > 0.0
    return np.where(up, p_shock, p_exp), np.where(up, p_exp, p_shock)


def _expansion_pressures(mach, pressure, thetas, gamma: float = 1.4) -> list[np.ndarray]:
    """Pressures after successive Prandtl-Meyer expansions of one stream by |θ₁|, then |θ₂|, ...

    ``mach`` (an array) must be finite and supersonic. ν adds up along the
    chain (ν after k turns is ν(M) + |θ₁| + ... + |θ_k|), so one forward ν
    serves them all, and each pressure follows from the first stream's by the
    isentropic relation (the stagnation pressure is conserved). A stream at
    vacuum (M = ∞) gets P = 0, as from :func:`expansion`.
    """
    nu = prandtl_meyer(mach, gamma)
    b1 = isentropic_t_ratio(mach, gamma)
    out = []
    for theta in thetas:
        nu = nu + abs(theta)
        t_ratio = _inverse_nu(nu, gamma)  # M_k (∞ at vacuum, where T_k/T and P_k/P come out 0)
        t_ratio *= t_ratio
        t_ratio *= (gamma - 1.0) / 2.0
        t_ratio += 1.0
        np.divide(b1, t_ratio, out=t_ratio)  # T_k / T = B(M) / B(M_k)
        out.append(pressure * t_ratio ** (gamma / (gamma - 1.0)))
    return out


def _check_finite(pressure, temperature, theta) -> None:
    """Raise InputError naming the first non-finite stream value (a NaN turn is no turn at all)."""
    for value, name in ((pressure, "pressure"), (temperature, "temperature"), (theta, "theta")):
        as_finite_array(value, name)


def pressure_and_slope(mach, pressure, theta, gamma: float = 1.4):
    """P₂ after turning (``mach``, ``pressure``) by ``theta`` [rad], and dP₂/dθ [P per rad] (``gamma``: γ).

    The slope is analytic: for a shock, dP₂/dθ = P · 2γ/(γ+1) · M² · dx/dθ with
    x = sin²β and dθ/dx from the θ-β-M relation; for an expansion,
    dP₂/dθ = γ P₂ M₂ / (B(M₂) ν'(M₂)); a stream at vacuum has none. At θ = 0
    both sides meet the linear value γ M² P / √(M² − 1). Inputs must already
    be checked (supersonic, attached); this is the trim iteration's kernel.
    """
    mach, pressure, theta = np.broadcast_arrays(np.asarray(mach, float), np.asarray(pressure, float),
                                                np.asarray(theta, float))
    g = gamma
    m2 = mach * mach
    p2 = pressure.copy()
    slope = np.array(g * m2 * pressure / np.sqrt(m2 - 1.0))  # θ = 0 (and |θ| below NO_TURN)
    comp = theta > NO_TURN
    if comp.any():
        mc, tc, pc = m2[comp], theta[comp], pressure[comp]
        x, _ = _weak_sin2beta(mc, tc, g)
        cot = np.sqrt(np.maximum((1.0 - x) / x, 1e-300))
        mx1 = mc * x - 1.0
        u = 2.0 * cot * mx1
        w = (g + 1.0 - 2.0 * x) * mc + 2.0
        du = 2.0 * mc * cot - mx1 / (x * x * cot)
        dtheta_dx = (du * w + 2.0 * mc * u) / (w * w + u * u)
        p2[comp] = pc * _shock_p_ratio(mc * x, g)
        slope[comp] = pc * 2.0 * g / (g + 1.0) * mc / dtheta_dx
    exp = theta < -NO_TURN
    if exp.any():
        me, te, pe = mach[exp], theta[exp], pressure[exp]
        m_out = inverse_prandtl_meyer(prandtl_meyer(me, g) - te, g)
        vac = np.isinf(m_out)
        mo = np.where(vac, 2.0, m_out)
        b1 = 1.0 + (g - 1.0) / 2.0 * me * me
        b2 = 1.0 + (g - 1.0) / 2.0 * mo * mo
        pe2 = np.where(vac, 0.0, pe * (b1 / b2) ** (g / (g - 1.0)))
        dnu = np.sqrt(mo * mo - 1.0) / (mo * b2)  # dν/dM at M₂
        p2[exp] = pe2
        slope[exp] = np.where(vac, 0.0, g * pe2 * mo / (b2 * dnu))
    return p2, slope
