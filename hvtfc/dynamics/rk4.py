"""THE classical RK4 step (docs/model.md §10), with optional exact first and second derivatives.

One step of ``ẋ = f(x, u)`` over ``dt`` with the control held constant::

    k1 = f(x, u),  k2 = f(x + dt/2 k1, u),  k3 = f(x + dt/2 k2, u),  k4 = f(x + dt k3, u),
    x⁺ = x + dt/6 (k1 + 2 k2 + 2 k3 + k4).

Simulation (:mod:`hvtfc.simulate`), the optimal-control problems and the
Carleman study all step with this one function; the trajectory loop, which
evaluates a control law and the domain at every stage, uses its pieces
:func:`stage_state` and :func:`combine` (the weights are written once, in
:func:`increment`). Its only twin is the float kernel
:func:`hvtfc.kernels.dynamics.rk4_one` (one state, the same arithmetic).

The field is ``field(x (B, n), u (B, m), order)`` returning

- order 0: ``f (B, n)``;
- order 1: ``(f, fx (B, n, n), fu (B, n, m))``;
- order 2: ``(f, fx, fu, fxx (B, n, n, n), fxu (B, n, n, m), fuu (B, n, m, m))``
  with ``fxx[b, i, a, c] = ∂²f_i/∂x_a∂x_c`` (the shapes of :mod:`hvtfc.ocp.problem`),

and :func:`rk4_step` returns the same structure for the step: ``x⁺``,
``(x⁺, Fx, Fu)`` or ``(x⁺, Fx, Fu, Fxx, Fxu, Fuu)``, the derivatives exact
(propagated through the four stages by the chain rule).
"""

from __future__ import annotations

import numpy as np

from hvtfc.errors import InputError

#: the stage nodes c_i: stage i is evaluated at x + c_i dt k_(i-1) (time t + c_i dt)
STAGE_NODES = (0.0, 0.5, 0.5, 1.0)


def stage_state(x, k_prev, c: float, dt: float):
    """The argument ``x + c dt k_prev`` of an RK4 stage (``x`` itself for ``c = 0``).

    Args:
        x: states at the step's start ``(B, n)``.
        k_prev: the previous stage's rates ``(B, n)`` (unused for ``c = 0``).
        c: the stage's fraction of the step [-].
        dt: the step [s].
    """
    return x if c == 0.0 else x + (c * dt) * k_prev


def increment(ks, dt: float):
    """``dt/6 (k1 + 2 k2 + 2 k3 + k4)`` of the four stage values ``ks`` (rates, or their derivatives).

    Args:
        ks: the four stage values, each ``(B, n, ...)``.
        dt: the step [s].
    """
    k1, k2, k3, k4 = ks
    return (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)


def combine(x, ks, dt: float):
    """``x⁺ = x + dt/6 (k1 + 2 k2 + 2 k3 + k4)`` from the four stage rates ``ks`` over the step ``dt`` [s].

    Args:
        x: states at the step's start ``(B, n)``.
        ks: the four stage rates, each ``(B, n)``.
        dt: the step [s].
    """
    return x + increment(ks, dt)


def rk4_step(field, x, u, dt: float, order: int = 0):
    """One classical RK4 step of ``dt`` with ``u`` held; with ``order`` 1 or 2 its derivatives.

    Args:
        field: ``field(x, u, order)`` (see the module docstring).
        x: states ``(B, n)``.
        u: controls ``(B, m)``.
        dt: the step [s].
        order: 0, 1 (Jacobians ``Fx = ∂x⁺/∂x``, ``Fu = ∂x⁺/∂u``) or 2 (also
            the second partials ``Fxx``, ``Fxu``, ``Fuu``).
    """
    if order not in (0, 1, 2):
        raise InputError(f"rk4_step: order must be 0, 1 or 2, got {order!r}")
    if order == 0:
        ks: list = []
        for c in STAGE_NODES:
            ks.append(field(stage_state(x, ks[-1] if ks else None, c, dt), u, 0))
        return combine(x, ks, dt)
    b, n = x.shape
    m = u.shape[1]
    eye = np.broadcast_to(np.eye(n), (b, n, n))
    ks, kx, ku, kw2 = [], [], [], []
    for c in STAGE_NODES:
        cdt = c * dt
        out = field(stage_state(x, ks[-1] if ks else None, c, dt), u, order)
        f, fx, fu = out[0], out[1], out[2]
        if not ks:
            kx.append(fx)
            ku.append(fu)
        else:
            kx.append(fx @ (eye + cdt * kx[-1]))
            ku.append(fx @ (cdt * ku[-1]) + fu)
        if order == 2:
            kw2.append(_stage_hessian(out, kx, ku, kw2, cdt, eye, m))
        ks.append(f)
    xn = combine(x, ks, dt)
    fx_step = eye + increment(kx, dt)
    fu_step = increment(ku, dt)
    if order == 1:
        return xn, fx_step, fu_step
    h = increment(kw2, dt)
    return xn, fx_step, fu_step, h[:, :, :n, :n], h[:, :, :n, n:], h[:, :, n:, n:]


def _stages(field, x, u, dt: float, jacobian: bool):
    """The four stages of one step: arguments ``zs``, rates ``ks`` and (``jacobian``) the rates'
    partials ``kx (B, n, n)``, ``ku (B, n, m)``, propagated as in :func:`rk4_step`."""
    b, n = x.shape
    eye = np.broadcast_to(np.eye(n), (b, n, n))
    zs, ks, kx, ku = [], [], [], []
    for c in STAGE_NODES:
        z = stage_state(x, ks[-1] if ks else None, c, dt)
        zs.append(z)
        if not jacobian:
            ks.append(field(z, u, 0))
            continue
        f, fx, fu = field(z, u, 1)[:3]
        if kx:
            kx.append(fx @ (eye + c * dt * kx[-1]))
            ku.append(fx @ (c * dt * ku[-1]) + fu)
        else:
            kx.append(fx)
            ku.append(fu)
        ks.append(f)
    return zs, ks, kx, ku


def stage_states(field, x, u, dt: float, jacobian: bool = False):
    """The arguments of RK4 stages 2-4 of one step (``x + dt/2 k1``, ``x + dt/2 k2``, ``x + dt k3``).

    Stage 1's argument is ``x`` itself (the node), so it is left out. They
    approximate the states at ``t + dt/2`` (twice) and ``t + dt``; path
    constraints imposed there act between the nodes.

    Args:
        field: ``field(x, u, order)`` (see the module docstring).
        x: states at the step's start ``(B, n)``.
        u: controls held over the step ``(B, m)``.
        dt: the step [s].
        jacobian: also return the stage states' exact partials.

    Returns:
        ``Z (B, 3, n)``; with ``jacobian`` also ``Zx (B, 3, n, n)`` and
        ``Zu (B, 3, n, m)``, exact: ``∂z_i/∂x = I + c_i dt ∂k_(i-1)/∂x`` and
        ``∂z_i/∂u = c_i dt ∂k_(i-1)/∂u``, with the stage rates' partials
        propagated as in :func:`rk4_step`. (Stage 4's rate is never needed: it
        is evaluated for the shared loop's simplicity.)
    """
    zs, _, kx, ku = _stages(field, x, u, dt, jacobian)
    Z = np.stack(zs[1:], axis=1)
    if not jacobian:
        return Z
    b, n = x.shape
    eye = np.broadcast_to(np.eye(n), (b, n, n))
    zx = [eye + (c * dt) * kx[i] for i, c in enumerate(STAGE_NODES[1:])]
    zu = [(c * dt) * ku[i] for i, c in enumerate(STAGE_NODES[1:])]
    return Z, np.stack(zx, axis=1), np.stack(zu, axis=1)


def dense_weights(theta):
    """The weights ``b_i(θ)`` of classical RK4's continuous extension (order 3), ``(S, 4)``.

    ``x(t + θ dt) ≈ x + dt Σ b_i(θ) k_i`` with ``b1 = θ − 3θ²/2 + 2θ³/3``,
    ``b2 = b3 = θ² − 2θ³/3``, ``b4 = −θ²/2 + 2θ³/3``; at ``θ = 1`` they are the
    step's own weights (1/6, 1/3, 1/3, 1/6).

    Args:
        theta: the fractions θ of the step ``(S,)`` [-], in [0, 1].
    """
    t = np.asarray(theta, dtype=float)[:, None]
    b23 = t**2 - 2 * t**3 / 3
    return np.hstack([t - 1.5 * t**2 + 2 * t**3 / 3, b23, b23, -0.5 * t**2 + 2 * t**3 / 3])


def dense_states(field, x, u, dt: float, theta, jacobian: bool = False):
    """States at ``t + θ_s dt`` inside one RK4 step from its own stages (no further field evaluations).

    Args:
        field: ``field(x, u, order)`` (see the module docstring).
        x: states at the step's start ``(B, n)``.
        u: controls held over the step ``(B, m)``.
        dt: the step [s].
        theta: the fractions θ of the step ``(S,)`` [-], in [0, 1].
        jacobian: also return the points' exact partials.

    Returns:
        ``Z (B, S, n)``; with ``jacobian`` also ``Zx (B, S, n, n)`` and
        ``Zu (B, S, n, m)``, exact: ``I + dt Σ b_i ∂k_i/∂x`` and ``dt Σ b_i ∂k_i/∂u``
        (:func:`dense_weights`).
    """
    w = dense_weights(theta) * dt  # (S, 4)
    _, ks, kx, ku = _stages(field, x, u, dt, jacobian)
    Z = x[:, None, :] + np.einsum("si,ibn->bsn", w, np.stack(ks))
    if not jacobian:
        return Z
    n = x.shape[1]
    Zx = np.eye(n) + np.einsum("si,ibnj->bsnj", w, np.stack(kx))
    Zu = np.einsum("si,ibnj->bsnj", w, np.stack(ku))
    return Z, Zx, Zu


def step_and_points(field, x, u, dt: float, theta=None, jacobian: bool = False):
    """One RK4 step and points inside it from the same four stages (each stage evaluated once).

    ``theta`` ``(S,)``: the points of :func:`dense_states`; None: the stage
    states of :func:`stage_states`. Returns ``(x⁺, Z)`` or, with ``jacobian``,
    ``(x⁺, Fx, Fu, Z, Zx, Zu)``; ``x⁺``, ``Fx`` and ``Fu`` are those of
    :func:`rk4_step` (the same operations).

    Args:
        field: ``field(x, u, order)`` (see the module docstring).
        x: states at the step's start ``(B, n)``.
        u: controls held over the step ``(B, m)``.
        dt: the step [s].
        theta: the fractions θ of the step ``(S,)`` [-] (None: the stage states).
        jacobian: also return the step's and the points' exact partials.
    """
    zs, ks, kx, ku = _stages(field, x, u, dt, jacobian)
    xn = combine(x, ks, dt)
    b, n = x.shape
    eye = np.broadcast_to(np.eye(n), (b, n, n))
    if theta is None:
        Z = np.stack(zs[1:], axis=1)
    else:
        w = dense_weights(theta) * dt
        Z = x[:, None, :] + np.einsum("si,ibn->bsn", w, np.stack(ks))
    if not jacobian:
        return xn, Z
    if theta is None:
        Zx = np.stack([eye + (c * dt) * kx[i] for i, c in enumerate(STAGE_NODES[1:])], axis=1)
        Zu = np.stack([(c * dt) * ku[i] for i, c in enumerate(STAGE_NODES[1:])], axis=1)
    else:
        Zx = np.eye(n) + np.einsum("si,ibnj->bsnj", w, np.stack(kx))
        Zu = np.einsum("si,ibnj->bsnj", w, np.stack(ku))
    return xn, eye + increment(kx, dt), increment(ku, dt), Z, Zx, Zu


def _stage_hessian(out, kx, ku, kw2, cdt: float, eye, m: int):
    """∂²k/∂w² ``(B, n, n+m, n+m)`` of one stage over ``w = (x, u)``.

    The stage argument is ``z(w) = x + c dt k_prev(w)`` with ``u`` held, so
    ``∂²k_i/∂w² = Gᵀ H_i G + Σ_p f_x[i, p] c dt ∂²k_prev,p/∂w²`` with
    ``G = ∂(z, u)/∂w`` and ``H`` the field's Hessian over ``(z, u)``.
    """
    fx, fxx, fxu, fuu = out[1], out[3], out[4], out[5]
    b, n = fx.shape[:2]
    nw = n + m
    hw = np.empty((b, n, nw, nw))
    hw[:, :, :n, :n] = fxx
    hw[:, :, :n, n:] = fxu
    hw[:, :, n:, :n] = np.swapaxes(fxu, 2, 3)
    hw[:, :, n:, n:] = fuu
    g = np.zeros((b, nw, nw))
    g[:, n:, n:] = np.eye(m)
    if not kw2:
        g[:, :n, :n] = eye
        return np.swapaxes(g, 1, 2)[:, None] @ hw @ g[:, None]
    g[:, :n, :n] = eye + cdt * kx[-2]
    g[:, :n, n:] = cdt * ku[-2]
    d2 = np.swapaxes(g, 1, 2)[:, None] @ hw @ g[:, None]
    return d2 + cdt * np.einsum("bip,bpcd->bicd", fx, kw2[-1])


__all__ = ["STAGE_NODES", "combine", "dense_states", "dense_weights", "increment", "rk4_step", "stage_state",
           "stage_states", "step_and_points"]
