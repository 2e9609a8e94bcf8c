"""The Mach TFC aero model (``tfc``) at one condition (compiled), with its partials.

The kernels of :meth:`hvtfc.aero.surrogate.MachTFCAero.point_full` and
``point_trimmed`` (and of its analytic Jacobians, the ``jac`` of
:meth:`~hvtfc.aero.base.AeroModel.full` / ``trimmed``): the freestream of
:mod:`hvtfc.kernels.atmosphere`, the TFC contraction of
:mod:`hvtfc.kernels.tfc`, δ(z) and φ(z) scaling and the chain rule through
M(z, v).

The model enters as a *pack*, one flat float array built by :func:`make_pack`
(one array crosses from Python to compiled code far faster than a tuple of
them): 16 ints (lift, drag, moment positions in the full fit, upper, lower,
smooth positions in the temperature fit, lift, drag, δe_trim, upper, lower,
smooth positions in the trimmed fit, smooth-temperature flag, strict flags
of the three fits, stored as floats), T_SL, the atmosphere of
:func:`~hvtfc.kernels.atmosphere.atmosphere_params`, then the three fits
as offsets and data. The kernels read it by offset and compute in a work
area of :func:`work`, passing only these two arrays from call to call: in
compiled code, passing a dozen views or small arrays costs more than a
trimmed evaluation's arithmetic. Each kernel has two forms: ``*_k(pack, ...)``, the
entry from Python (it allocates its work area), and ``*_w(pack, W, ...)``,
what compiled loops call with one work area for all their points. Every
kernel returns ``ok`` first: False where the point is outside the
atmosphere or a strict fit's domain, or not finite (the model's array path
then decides).
"""

from __future__ import annotations

import math

import numpy as np

from hvtfc.kernels._jit import njit, njit_inline
from hvtfc.kernels.atmosphere import freestream_derivs_k, freestream_k, freestream_second_k
from hvtfc.kernels.tfc import fit_eval, fit_work_size

_NAN = math.nan
_N_INTS = 16


_HEADER = _N_INTS + 1 + 6 + 1 + 3 * 5  # ints, T_SL, atmosphere, work size, per fit (d, n_out, axes, ξ, work)
_OUT = 20  # the work area's first floats: values (4,) and Jacobian (4, 4) of the *_w kernels


def make_pack(atm_params, fits, ints, t_sl: float) -> np.ndarray:
    """The flat pack of the model: the atmosphere, three (axes, ξ matrix) fits, 16 ints, T_SL.

    Args:
        atm_params: :func:`~hvtfc.kernels.atmosphere.atmosphere_params` ``(6,)``.
        fits: the full, temperature and trimmed fits, each ``(axes (d, 5), ξ (∏N, n_outputs))``.
        ints: the 16 positions and flags of the module docstring ``(16,)``.
        t_sl: the sea-level temperature T_SL [R].

    Layout: the ints, T_SL, the atmosphere, the size of the work area (:func:`work`), then
    per fit (d, n_outputs, offset of its axes, offset of its ξ, offset of its area in the
    work array), then the fits' axes and ξ.
    """
    atm_params = np.asarray(atm_params, dtype=np.float64).reshape(-1)
    if len(fits) != 3 or atm_params.size != 6:
        raise ValueError(f"make_pack takes 3 fits and 6 atmosphere parameters, got {len(fits)} and "
                         f"{atm_params.size}")
    head = [*np.asarray(ints, dtype=np.float64).reshape(_N_INTS), float(t_sl), *atm_params, 0.0]
    body, at, w_at, descr = [], _HEADER, _OUT, []
    for axes, xi_t in fits:
        axes = np.asarray(axes, dtype=np.float64)
        xi_t = np.asarray(xi_t, dtype=np.float64)
        descr += [axes.shape[0], xi_t.shape[1], at, at + axes.size, w_at]
        body += [axes.reshape(-1), xi_t.reshape(-1)]
        at += axes.size + xi_t.size
        w_at += fit_work_size(axes[:, 4], xi_t.shape[1])
    head[-1] = float(w_at)
    return np.ascontiguousarray(np.concatenate([np.array(head + descr, dtype=np.float64), *body]))


def scaled_pack(pack: np.ndarray, scalings) -> np.ndarray:
    """A copy of ``pack`` with some ξ columns multiplied by factors: the pack of the model whose
    fits have those weights scaled, to the bit, without building it again.

    Args:
        pack: a :func:`make_pack` array.
        scalings: ``(fit, column, factor)`` triples: fit 0 full, 1 temperature, 2 trimmed; the
            column of that fit's ξ matrix in the pack; the factor [-].
    """
    out = pack.copy()
    for f, col, factor in scalings:
        at = _N_INTS + 8 + 5 * int(f)
        n_out, o_axes, o_xi = int(pack[at + 1]), int(pack[at + 2]), int(pack[at + 3])
        rows = int(np.prod(pack[o_axes + 4:o_xi:5]))  # ∏N: the axes block (d, 5) ends where ξ starts
        out[o_xi + int(col):o_xi + rows * n_out:n_out] *= factor
    return out


@njit
def atmosphere_of(pack):
    """The pack's atmosphere (:func:`~hvtfc.kernels.atmosphere.atmosphere_params`), a view."""
    return pack[_N_INTS + 1:_N_INTS + 7]


@njit
def work(pack):
    """A work area for the ``*_w`` kernels of ``pack``: allocate once per compiled loop, reuse per point.

    Not initialised: every kernel writes what it reads.
    """
    return np.empty(int(pack[_N_INTS + 7]))


@njit_inline
def _fit(pack, W, f, order):
    """Fit ``f`` (0 full, 1 temperature, 2 trimmed) at the point in its work area; returns (ok, values offset)."""
    at = _N_INTS + 8 + 5 * f
    d, n_out, w0 = int(pack[at]), int(pack[at + 1]), int(pack[at + 4])
    # int(order): a run-time order, so fit_eval compiles once, not once per order its callers pass
    # (its order branches sit outside the loops over ξ; measured: the same speed, 3 s less compile)
    ok = fit_eval(pack, int(pack[at + 2]), pack, int(pack[at + 3]), d, n_out, pack[13 + f] != 0.0, int(order),
                  W, w0)
    return ok, w0 + d, d


@njit_inline
def _x_at(pack, f):
    """Offset of fit ``f``'s input point in the work area."""
    return int(pack[_N_INTS + 8 + 5 * f + 4])


@njit_inline
def _t_ratio(W, o_val, ints_at, pack, smooth):
    iu, il, ism = int(pack[ints_at]), int(pack[ints_at + 1]), int(pack[ints_at + 2])
    if smooth:
        return W[o_val + ism], ism
    return (W[o_val + iu], iu) if W[o_val + iu] >= W[o_val + il] else (W[o_val + il], il)


@njit
def point_full_k(pack, z, v, alpha, elevon):
    """:func:`point_full_w` with a fresh work area (the entry from Python: one array crosses)."""
    return point_full_w(pack, work(pack), z, v, alpha, elevon)


@njit
def point_full_w(pack, W, z, v, alpha, elevon):
    """(ok, lift, drag [lbf/ft], moment [ft·lbf/ft], T_max [R], Mach) of the full-state fits (``W``: :func:`work`)."""
    atm = atmosphere_of(pack)
    ok, delta, phi, _, mach = freestream_k(atm, z, v)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    xf, xt = _x_at(pack, 0), _x_at(pack, 1)
    W[xf], W[xf + 1], W[xf + 2] = mach, alpha, elevon
    ok, of, _ = _fit(pack, W, 0, 0)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    W[xt], W[xt + 1] = mach, alpha
    ok, ot, _ = _fit(pack, W, 1, 0)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    tr, _ = _t_ratio(W, ot, 3, pack, pack[12] != 0.0)
    return (True, delta * W[of + int(pack[0])], delta * W[of + int(pack[1])], delta * W[of + int(pack[2])],
            phi * pack[_N_INTS] * tr, mach)


@njit
def point_trimmed_k(pack, z, v, alpha):
    """:func:`point_trimmed_w` with a fresh work area (the entry from Python: one array crosses)."""
    return point_trimmed_w(pack, work(pack), z, v, alpha)


@njit
def point_trimmed_w(pack, W, z, v, alpha):
    """(ok, lift, drag [lbf/ft], δe_trim [rad], T_max [R], Mach) of the trimmed fit (``W``: :func:`work`)."""
    atm = atmosphere_of(pack)
    ok, delta, phi, _, mach = freestream_k(atm, z, v)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    xr = _x_at(pack, 2)
    W[xr], W[xr + 1] = mach, alpha
    ok, o, _ = _fit(pack, W, 2, 0)
    if not ok:
        return False, _NAN, _NAN, _NAN, _NAN, _NAN
    tr, _ = _t_ratio(W, o, 9, pack, pack[12] != 0.0)
    return (True, delta * W[o + int(pack[6])], delta * W[o + int(pack[7])], W[o + int(pack[8])],
            phi * pack[_N_INTS] * tr, mach)


@njit
def _failed(W, mach):
    for i in range(_OUT):
        W[i] = np.nan if i < 4 else 0.0
    return False, mach


@njit
def _t_max_row(pack, W, o_val, o_grad, d, ints_at, phi, dphidz, dmdz, dmdv):
    """T_max [R] into ``W[3]`` and its partials over (z, v, α) into ``W[16:19]``: T_SL φ(z) times the
    temperature ratio of the fit whose values are at ``W[o_val]`` and gradients (over M, α) at ``W[o_grad]``."""
    tr, it = _t_ratio(W, o_val, ints_at, pack, pack[12] != 0.0)
    ts, g = pack[_N_INTS], o_grad + it * d
    W[3] = phi * ts * tr
    W[16] = ts * (dphidz * tr + phi * W[g] * dmdz)
    W[17] = ts * phi * W[g] * dmdv
    W[18] = ts * phi * W[g + 1]


@njit
def full_jac_k(pack, z, v, alpha, elevon):
    """(ok, values (lift, drag, moment, T_max), jac ``(4, 4)`` over (z, v, α, δe), Mach) of :func:`full_jac_w`."""
    W = work(pack)
    ok, mach = full_jac_w(pack, W, z, v, alpha, elevon)
    return ok, W[:4].copy(), W[4:_OUT].copy().reshape(4, 4), mach


@njit
def full_jac_w(pack, W, z, v, alpha, elevon):
    """(ok, Mach); the values (lift, drag, moment, T_max) into ``W[0:4]`` and their Jacobian over
    (z, v, α, δe) into ``W[4:20]`` (row-major ``(4, 4)``); NaN and zeros when not ok."""
    atm = atmosphere_of(pack)
    ok, delta, phi, mach, ddz, dphidz, dmdz, dmdv = freestream_derivs_k(atm, z, v)
    if not ok:
        return _failed(W, mach)
    xf, xt = _x_at(pack, 0), _x_at(pack, 1)
    W[xf], W[xf + 1], W[xf + 2] = mach, alpha, elevon
    ok, of, df = _fit(pack, W, 0, 1)
    if not ok:
        return _failed(W, mach)
    W[xt], W[xt + 1] = mach, alpha
    ok, ot, dt = _fit(pack, W, 1, 1)
    if not ok:
        return _failed(W, mach)
    gf, gt = of + int(pack[_N_INTS + 9]), ot + int(pack[_N_INTS + 14])  # the gradients follow the values
    for r in range(3):
        i = int(pack[r])
        f, g = W[of + i], gf + i * df
        W[r] = delta * f
        W[4 + 4 * r] = ddz * f + delta * W[g] * dmdz
        W[5 + 4 * r] = delta * W[g] * dmdv
        W[6 + 4 * r] = delta * W[g + 1]
        W[7 + 4 * r] = delta * W[g + 2]
    _t_max_row(pack, W, ot, gt, dt, 3, phi, dphidz, dmdz, dmdv)
    W[19] = 0.0
    return True, mach


@njit
def trimmed_jac_k(pack, z, v, alpha):
    """(ok, values (lift, drag, δe_trim, T_max), jac ``(4, 3)`` over (z, v, α), Mach) of :func:`trimmed_jac_w`."""
    W = work(pack)
    ok, mach = trimmed_jac_w(pack, W, z, v, alpha)
    return ok, W[:4].copy(), W[4:_OUT].copy().reshape(4, 4)[:, :3].copy(), mach


@njit
def trimmed_jac_w(pack, W, z, v, alpha):
    """(ok, Mach); the values (lift, drag, δe_trim, T_max) into ``W[0:4]`` and their Jacobian over
    (z, v, α) into ``W[4:20]`` (row-major ``(4, 4)``, its last column 0); NaN and zeros when not ok."""
    atm = atmosphere_of(pack)
    ok, delta, phi, mach, ddz, dphidz, dmdz, dmdv = freestream_derivs_k(atm, z, v)
    if not ok:
        return _failed(W, mach)
    xr = _x_at(pack, 2)
    W[xr], W[xr + 1] = mach, alpha
    ok, o, d = _fit(pack, W, 2, 1)
    if not ok:
        return _failed(W, mach)
    gr = o + int(pack[_N_INTS + 19])  # the gradient follows the values
    for row in range(2):
        i = int(pack[6 + row])
        r, g = W[o + i], gr + i * d
        W[row] = delta * r
        W[4 + 4 * row] = ddz * r + delta * W[g] * dmdz
        W[5 + 4 * row] = delta * W[g] * dmdv
        W[6 + 4 * row] = delta * W[g + 1]
    ie = int(pack[8])
    g = gr + ie * d
    W[2] = W[o + ie]
    W[12], W[13], W[14] = W[g] * dmdz, W[g] * dmdv, W[g + 1]
    _t_max_row(pack, W, o, gr, d, 9, phi, dphidz, dmdz, dmdv)
    for row in range(4):
        W[7 + 4 * row] = 0.0
    return True, mach


@njit_inline
def trimmed_forces_second_w(pack, W, z, v, alpha, out):
    """Lift and drag [lbf/ft] of the trimmed fit with their first and second partials over (z, v, α); returns ok.

    ``out`` ``(2, 10)``: per force (lift, drag) the value, the gradient (∂/∂z, ∂/∂v, ∂/∂α) and the
    Hessian entries (zz, zv, zα, vv, vα, αα), in ft, ft/s and rad. The chain rule through
    F = δ(z) C(M(z, v), α) with C the fit (its second partials from :func:`~hvtfc.kernels.tfc.fit_eval`)
    and δ, M from :func:`~hvtfc.kernels.atmosphere.freestream_second_k`.
    """
    res = freestream_second_k(atmosphere_of(pack), z, v)
    if not res[0]:
        return False
    _, delta, _, mach, dz, _, mz, mv, dzz, _, mzz, mzv = res
    xr = _x_at(pack, 2)
    W[xr], W[xr + 1] = mach, alpha
    ok, o, d = _fit(pack, W, 2, 2)
    if not ok:
        return False
    n_out = int(pack[_N_INTS + 19])
    og, oh = o + n_out, o + n_out + n_out * d
    for row in range(2):
        i = int(pack[6 + row])
        c, cm, ca = W[o + i], W[og + i * d], W[og + i * d + 1]
        cmm, cma, caa = W[oh + i * d * d], W[oh + i * d * d + 1], W[oh + i * d * d + d + 1]  # (M, α) of d inputs
        out[row, 0] = delta * c
        out[row, 1] = dz * c + delta * cm * mz
        out[row, 2] = delta * cm * mv
        out[row, 3] = delta * ca
        out[row, 4] = dzz * c + 2.0 * dz * cm * mz + delta * (cmm * mz * mz + cm * mzz)
        out[row, 5] = dz * cm * mv + delta * (cmm * mz * mv + cm * mzv)
        out[row, 6] = dz * ca + delta * cma * mz
        out[row, 7] = delta * cmm * mv * mv
        out[row, 8] = delta * cma * mv
        out[row, 9] = delta * caa
    return True


@njit
def trimmed_t_max_batch_k(pack, z, v, alpha, t_max, jac):
    """T_max [R] of the trimmed fit and its partials over (z [ft], v [ft/s], α [rad]) at a batch of
    conditions, into ``t_max`` ``(R,)`` and ``jac`` ``(R, 3)``; returns ok (False at the first row
    :func:`trimmed_jac_w` cannot compute; the rest unfinished)."""
    W = work(pack)
    for r in range(z.shape[0]):
        if not trimmed_jac_w(pack, W, z[r], v[r], alpha[r])[0]:
            return False
        t_max[r] = W[3]
        jac[r, 0], jac[r, 1], jac[r, 2] = W[16], W[17], W[18]
    return True


__all__ = ["atmosphere_of", "full_jac_k", "full_jac_w", "make_pack", "point_full_k", "point_full_w", "point_trimmed_k",
           "point_trimmed_w", "scaled_pack", "trimmed_forces_second_w", "trimmed_jac_k", "trimmed_jac_w",
           "trimmed_t_max_batch_k", "work"]
