"""OCP 2's node constraints on the next state in one compiled batch: the no-fly zones and the trimmed domain.

The array path (:func:`hvtfc.thesis.path_constraints.zone_constraint` and
:func:`~hvtfc.thesis.path_constraints.trimmed_domain_constraint`, imposed on
the next state by :func:`hvtfc.ocp.problem.next_state_constraint`) makes a
dozen numpy calls per row set and two stacked matrix products; here each
stage row is one pass. Per state ``x`` of node ``j`` the rows are, in order,

- zone ``i`` (where ``active[i, j]``): ``(z_i − z)/s_ft`` (a floor) or
  ``(z − z_i)/s_ft`` (a ceiling), else the switched-off value;
- ``(α − α_hi)/s_rad``, ``(α_lo − α)/s_rad``, ``(M − M_hi)/s_M``, ``(M_lo − M)/s_M``,

the arithmetic of the array path (the values are its numbers to the bit), with M
from :func:`~hvtfc.kernels.atmosphere.freestream_derivs_k`. The Jacobians over
the stage's state and control are the rows' partials times the step's:
``c_x f_x`` and ``c_x f_u``, summed over the rows' nonzero partials only. The
caller checks that every node index is inside the node sets (compiled code does not).

``prm`` packs the constants: ``[s_ft, inactive, α_lo, α_hi, s_rad, M_lo, M_hi, s_M,
n_zones, (z_i, floor_i) per zone]``. States are (x, z, θ, α, v) [ft, ft, rad, rad, ft/s].
"""

from __future__ import annotations

import math

from hvtfc.kernels._jit import njit
from hvtfc.kernels.atmosphere import freestream_derivs_k

_IZ, _IALPHA, _IV = 1, 3, 4


@njit
def zone_domain_rows_k(prm, atm, Xn, active, j, c, dz, dv):
    """The rows at next states ``Xn`` ``(R, n)`` of nodes ``j`` ``(R,)`` into ``c`` ``(R, nz + 4)``; returns ok.

    ``active`` ``(nz, N)``: each zone's node set; ``dz``, ``dv`` ``(R,)``: ∂M/∂z [1/ft] and
    ∂M/∂v [s/ft] written for :func:`zone_domain_jac_k`. Not ok (the rest unfinished) at the
    first state outside the atmosphere or not finite: the caller asks the array path.
    """
    nzones = int(prm[8])
    s_ft, off = prm[0], prm[1]
    for r in range(Xn.shape[0]):
        z, a = Xn[r, _IZ], Xn[r, _IALPHA]
        ok, _, _, mach, _, _, dz[r], dv[r] = freestream_derivs_k(atm, z, Xn[r, _IV])
        if not ok:
            return False
        for i in range(nzones):
            zl = prm[9 + 2 * i]
            if active[i, j[r]]:
                c[r, i] = ((zl - z) if prm[10 + 2 * i] != 0.0 else (z - zl)) / s_ft
            else:
                c[r, i] = off
        c[r, nzones] = (a - prm[3]) / prm[4]
        c[r, nzones + 1] = (prm[2] - a) / prm[4]
        c[r, nzones + 2] = (mach - prm[6]) / prm[7]
        c[r, nzones + 3] = (prm[5] - mach) / prm[7]
    return True


@njit
def zone_domain_jac_k(prm, active, j, dz, dv, fx, fu, gx, gu):
    """``c_x f_x`` into ``gx`` ``(R, p, n)`` and ``c_x f_u`` into ``gu`` ``(R, p, m)``; returns ok.

    ``dz``, ``dv``: the Mach partials :func:`zone_domain_rows_k` wrote at the same states;
    ``fx`` ``(R, n, n)``, ``fu`` ``(R, n, m)``: the step's Jacobians at the stages. Not ok (nothing
    written) when any of them is not finite: the array path's products spread a NaN or inf through
    the zero partials too, which these sums skip, so the caller asks it.
    """
    nzones = int(prm[8])
    s_ft, s_rad, s_m = prm[0], prm[4], prm[7]
    n, m = fx.shape[2], fu.shape[2]
    for r in range(fx.shape[0]):
        for p in range(n):
            for col in range(n):
                if not math.isfinite(fx[r, p, col]):
                    return False
            for col in range(m):
                if not math.isfinite(fu[r, p, col]):
                    return False
    for r in range(fx.shape[0]):
        for i in range(nzones):
            w = ((-1.0 if prm[10 + 2 * i] != 0.0 else 1.0) / s_ft) if active[i, j[r]] else 0.0
            for col in range(n):
                gx[r, i, col] = w * fx[r, _IZ, col]
            for col in range(m):
                gu[r, i, col] = w * fu[r, _IZ, col]
        wa, mz, mv = 1.0 / s_rad, dz[r] / s_m, dv[r] / s_m
        for col in range(n):
            gx[r, nzones, col] = wa * fx[r, _IALPHA, col]
            gx[r, nzones + 1, col] = -wa * fx[r, _IALPHA, col]
            hm = mz * fx[r, _IZ, col] + mv * fx[r, _IV, col]
            gx[r, nzones + 2, col] = hm
            gx[r, nzones + 3, col] = -mz * fx[r, _IZ, col] + -mv * fx[r, _IV, col]
        for col in range(m):
            gu[r, nzones, col] = wa * fu[r, _IALPHA, col]
            gu[r, nzones + 1, col] = -wa * fu[r, _IALPHA, col]
            gu[r, nzones + 2, col] = mz * fu[r, _IZ, col] + mv * fu[r, _IV, col]
            gu[r, nzones + 3, col] = -mz * fu[r, _IZ, col] + -mv * fu[r, _IV, col]
    return True


__all__ = ["zone_domain_jac_k", "zone_domain_rows_k"]
