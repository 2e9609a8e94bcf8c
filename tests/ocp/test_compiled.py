"""The compiled discrete dynamics and forward pass (hvtfc.ocp.compiled) against the array path.

Every form the solver uses (batch step, exact Jacobians, second partials,
exact and differenced, one state, the line search's feedback rollout, the
domain check, OCP 3's T_max) is held to the
numpy path (:meth:`hvtfc.dynamics.Dynamics.rk4_step` and
:func:`hvtfc.ocp.problem.fd_stage_jacobian`) at random states across the
trimmed domain; then DPIP on OCP 1-3 is run both ways with the same options and
must take the same iterates.
"""

import dataclasses

import numpy as np
import pytest

from hvtfc.dynamics import IALPHA, IV, IZ
from hvtfc.errors import DomainError
from hvtfc.ocp.compiled import CompiledStep
from hvtfc.ocp.dpip import solve
from hvtfc.ocp.dpip.evaluation import fd_hessian_of_jacobian
from hvtfc.ocp.problem import FD_REL_STEP_JAC
from hvtfc.pipeline.aero_loading import load_aero
from hvtfc.thesis.problems import build_ocp, solve_ocp


@pytest.fixture(scope="module")
def tfc_aero(cfg, default_artifacts):
    return load_aero("tfc", cfg, default_artifacts, outside="extrapolate")


@pytest.fixture(scope="module")
def strict_aero(cfg, default_artifacts):
    return load_aero("tfc", cfg, default_artifacts)


def _states(cfg, ocp, rng, rows):
    """Random states around the problem's start: z, α and v spread across the trimmed domain."""
    X = np.tile(ocp.problem.x0, (rows, 1))
    X[:, IZ] = rng.uniform(50_000.0, 90_000.0, rows)
    X[:, IALPHA] = rng.uniform(*cfg.domains.trimmed_alpha, rows)
    X[:, IV] = rng.uniform(5_500.0, 6_500.0, rows)
    X[:, 2] = X[:, IALPHA] + rng.uniform(-0.05, 0.05, rows)  # θ: a flight-path angle of ±0.05 rad
    return X


def _controls(number, rng, rows):
    return (rng.uniform(-0.2, 0.2, (rows, 1)) if number == 1 else rng.uniform(-0.01, 0.01, (rows, 1)))


@pytest.mark.parametrize("number", [1, 2])
def test_step_jacobians_and_hessians_match_the_array_path(cfg, tfc_aero, number):
    """Measured: step 1.7e-14 (a component near zero; 1.5e-16 elsewhere), Jacobians 7e-13, differenced Hessians 3e-11 (relative to their largest entry)."""
    ocp = build_ocp(number, cfg, tfc_aero, compiled=False)
    dyn, dt = ocp.dynamics, ocp.dt
    fast = CompiledStep.for_model(dyn, dt)
    rng = np.random.default_rng(7 + number)
    X, U = _states(cfg, ocp, rng, 64), _controls(number, rng, 64)
    ref = dyn.rk4_step(X, U, dt)
    np.testing.assert_allclose(fast.step(X, U), ref, rtol=1e-12, atol=1e-15)
    _, gx, gu = dyn.rk4_step(X, U, dt, jacobian=True)
    fx, fu = fast.jacobians(X, U)
    np.testing.assert_allclose(fx, gx, rtol=0.0, atol=1e-11 * np.abs(gx).max())
    np.testing.assert_allclose(fu, gu, rtol=0.0, atol=1e-11 * np.abs(gu).max())
    H = fd_hessian_of_jacobian(lambda A, B, _k: dyn.rk4_step(A, B, dt, jacobian=True)[1:], X, U,
                               np.arange(X.shape[0]), FD_REL_STEP_JAC)
    n = dyn.n
    differenced = CompiledStep.for_model(dyn, dt, exact_second=False)
    for got, want in zip(differenced.hessians(X, U, FD_REL_STEP_JAC),
                         (H[..., :n, :n], H[..., :n, n:], H[..., n:, n:]), strict=True):
        np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-9 * np.abs(H).max())
    x, u = X[5], U[5]
    np.testing.assert_allclose(fast.point(x, u), ref[5], rtol=1e-12, atol=1e-15)


def test_the_exact_second_partials_of_the_zero_moment_step_are_the_differences(cfg, tfc_aero):
    """Exact d²x⁺/dz² (kernels.second_order) against central differences of the exact Jacobians, and symmetric.

    Measured: 4e-10 of each component's largest entry (the differences' own error); the
    full-state model keeps the differences.
    """
    ocp = build_ocp(2, cfg, tfc_aero)
    dyn, dt, n = ocp.dynamics, ocp.dt, ocp.dynamics.n
    exact, differenced = (CompiledStep.for_model(dyn, dt, exact_second=e) for e in (True, False))
    rng = np.random.default_rng(21)
    X, U = _states(cfg, ocp, rng, 80), _controls(2, rng, 80)
    for got, want in zip(exact.hessians(X, U, FD_REL_STEP_JAC), differenced.hessians(X, U, FD_REL_STEP_JAC),
                         strict=True):  # Fxx, Fxu, Fuu
        for p in range(n):
            np.testing.assert_allclose(got[:, p], want[:, p], rtol=0.0, atol=2e-9 * np.abs(want[:, p]).max())
    fxx = exact.hessians(X, U, FD_REL_STEP_JAC)[0]
    np.testing.assert_array_equal(fxx, np.swapaxes(fxx, 2, 3))
    assert np.all(fxx[:, :, 0, :] == 0.0)  # nothing depends on the downrange x
    full = build_ocp(1, cfg, tfc_aero).dynamics
    assert not CompiledStep.for_model(full, dt, exact_second=True).exact_second


def test_freestream_second_partials_are_the_differences_of_the_first(cfg):
    """freestream_second_k's δ_zz, φ_zz, M_zz, M_zv against central differences of freestream_derivs_k's partials."""
    from hvtfc.kernels.atmosphere import atmosphere_params, freestream_derivs_k, freestream_second_k
    from hvtfc.physics import atmosphere_from_config

    params = atmosphere_params(atmosphere_from_config(cfg))
    for z in (20_000.0, 52_000.0, 75_000.0, 110_000.0, 160_000.0):  # inside layers 1, 2, 3, 4 (not at a base)
        v, h = 6_000.0, 1.0
        res = freestream_second_k(params, z, v)
        up, dn = freestream_derivs_k(params, z + h, v), freestream_derivs_k(params, z - h, v)
        assert res[0]
        for got, i in ((res[8], 4), (res[9], 5), (res[10], 6)):  # δ_zz, φ_zz, M_zz from δ_z, φ_z, M_z
            assert got == pytest.approx((up[i] - dn[i]) / (2 * h), rel=1e-8, abs=1e-20)  # measured 1e-9
        vu, vd = freestream_derivs_k(params, z, v + h), freestream_derivs_k(params, z, v - h)
        assert res[11] == pytest.approx((vu[6] - vd[6]) / (2 * h), rel=1e-10)  # measured 5e-13


def test_a_batch_the_kernels_cannot_finish_is_the_array_paths(cfg, strict_aero):
    """Outside a strict fit's domain the compiled step gives the array path's own error."""
    ocp = build_ocp(2, cfg, strict_aero, compiled=False)
    fast = CompiledStep.for_model(ocp.dynamics, ocp.dt)
    X = np.tile(ocp.problem.x0, (3, 1))
    X[1, IV] = 12_000.0  # Mach about 12: outside the fits' Mach interval
    U = np.zeros((3, 1))
    with pytest.raises(DomainError, match="mach") as compiled:
        fast.step(X, U)
    with pytest.raises(DomainError, match="mach") as array:
        ocp.dynamics.rk4_step(X, U, ocp.dt)
    assert str(compiled.value) == str(array.value)
    with pytest.raises(DomainError, match="mach"):
        fast.jacobians(X, U)


def test_only_the_plain_models_with_the_mach_tfc_are_compiled(cfg, tfc_aero, default_artifacts):
    ocp = build_ocp(2, cfg, load_aero("direct", cfg, default_artifacts))
    assert CompiledStep.for_model(ocp.dynamics, ocp.dt) is None
    assert ocp.problem.feedback_rollout is None
    assert build_ocp(2, cfg, tfc_aero).problem.feedback_rollout is not None
    assert build_ocp(2, cfg, tfc_aero, compiled=False).problem.feedback_rollout is None


@pytest.mark.parametrize("number", [1, 3])
def test_the_feedback_rollout_is_the_node_by_node_loop(cfg, tfc_aero, number):
    """u_k = U_k + step k_k + K_k (x_k - X_k), x_{k+1} = f(x_k, u_k): both ways, to rounding."""
    ocp = build_ocp(number, cfg, tfc_aero)
    pb = ocp.problem
    fast = CompiledStep.for_model(ocp.dynamics, ocp.dt)
    rng = np.random.default_rng(number)
    K, n = pb.N - 1, pb.n
    U = ocp.u0 + _controls(number, rng, K) * 0.05
    X = np.empty((K + 1, n))
    X[0] = pb.x0
    for k in range(K):
        X[k + 1] = ocp.dynamics.rk4_step(X[k], U[k], ocp.dt)
    ku = rng.normal(0.0, 1e-3, (K, 1))
    Ku = rng.normal(0.0, 1e-7, (K, 1, n))
    Xn, Un = np.empty_like(X), np.empty_like(U)
    assert fast.rollout(X, U, ku, Ku, 0.5, Xn, Un) == K
    Xr, Ur = np.empty_like(X), np.empty_like(U)
    Xr[0] = X[0]
    for k in range(K):
        Ur[k] = U[k] + 0.5 * ku[k] + Ku[k] @ (Xr[k] - X[k])
        Xr[k + 1] = ocp.dynamics.rk4_step(Xr[k], Ur[k], ocp.dt)
    np.testing.assert_allclose(Un, Ur, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(Xn, Xr, rtol=1e-12, atol=1e-9)
    ku[7, 0] = np.nan  # a non-finite control stops the kernel at its node; the solver's loop rejects it
    assert fast.rollout(X, U, ku, Ku, 0.5, Xn, Un) == 7


def _completed_trial(cfg, tfc_aero, seed):
    """OCP 2 and one trial (Xn, Un) its problem's rollout completed, from random controls and gains."""
    ocp = build_ocp(2, cfg, tfc_aero)
    pb, K = ocp.problem, ocp.problem.N - 1
    rng = np.random.default_rng(seed)
    U = ocp.u0 + _controls(2, rng, K) * 0.05
    X = np.empty((K + 1, pb.n))
    X[0] = pb.x0
    for k in range(K):
        X[k + 1] = ocp.dynamics.rk4_step(X[k], U[k], ocp.dt)
    ku, Ku = rng.normal(0.0, 1e-3, (K, 1)), rng.normal(0.0, 1e-7, (K, 1, pb.n))
    Xn, Un = np.empty_like(X), np.empty_like(U)
    assert pb.feedback_rollout(X, U, ku, Ku, 0.5, Xn, Un) == K
    return ocp, Xn, Un


def test_a_completed_rollout_answers_the_next_state_step_bit_for_bit(cfg, tfc_aero, monkeypatch):
    """After the problem's rollout of every node, its dynamics at (Xn[:-1], Un) is Xn[1:] exactly (the
    batch kernel's own numbers), answered without stepping again."""
    from hvtfc.ocp import compiled

    stepped = []
    zm = compiled.BY_MODEL[False]  # count the batch steps of the problem's compiled step
    monkeypatch.setitem(compiled.BY_MODEL, False, zm._replace(step=lambda *a: stepped.append(1) or zm.step(*a)))
    ocp, Xn, Un = _completed_trial(cfg, tfc_aero, 11)
    pb, K = ocp.problem, ocp.problem.N - 1
    fresh = CompiledStep.for_model(ocp.dynamics, ocp.dt)  # no memo: it steps
    want = fresh.step(Xn[:-1], Un)
    stepped.clear()
    nodes = np.arange(K)
    got = pb.dynamics(Xn[:-1], Un, nodes)
    assert not stepped  # answered from the rollout
    assert np.array_equal(got, Xn[1:]) and np.array_equal(got, want)
    got[0, 0] += 1.0  # the answer is a copy
    assert np.array_equal(pb.dynamics(Xn[:-1], Un, nodes), want)
    Um = Un.copy()
    Um[3, 0] += 1e-9  # another batch is stepped, not answered from the rollout
    np.testing.assert_array_equal(pb.dynamics(Xn[:-1], Um, nodes), fresh.step(Xn[:-1], Um))
    assert len(stepped) == 2
    assert not np.array_equal(pb.dynamics(Xn[:-1], Um, nodes)[3], Xn[4])


@pytest.mark.parametrize("number", [1, 2, 3])
def test_the_compiled_domain_check_is_the_array_paths(cfg, tfc_aero, number):
    """in_domain compiled against Dynamics.violations: inside, and each limit crossed at one node (also NaN)."""
    fast_pb = build_ocp(number, cfg, tfc_aero).problem
    ref_pb = build_ocp(number, cfg, tfc_aero, compiled=False).problem
    sol = solve_ocp(number, cfg, tfc_aero).result
    X, U = sol.X, sol.U
    assert fast_pb.in_domain(X, U) and ref_pb.in_domain(X, U)
    dyn = build_ocp(number, cfg, tfc_aero).dynamics
    lim = dyn.limits
    cases = [(IALPHA, lim.alpha[1] + 1e-9), (IALPHA, lim.alpha[0] - 1e-9), (IZ, lim.altitude[1] + 1.0),
             (IV, -1.0), (IV, np.nan), (IALPHA, np.nan)]
    if lim.mach is not None:  # a speed just over the Mach limit at that node's altitude
        z = X[40, IZ]
        cases.append((IV, lim.mach[1] * dyn.aero.atmosphere.freestream(z, 1.0).speed_of_sound * (1 + 1e-9)))
        cases.append((IV, lim.mach[1] * dyn.aero.atmosphere.freestream(z, 1.0).speed_of_sound * (1 - 1e-9)))
    for node in (0, 40, X.shape[0] - 1):
        for col, value in cases:
            Xb = X.copy()
            Xb[node, col] = value
            assert fast_pb.in_domain(Xb, U) == ref_pb.in_domain(Xb, U), (node, col, value)
    Ub = U.copy()
    Ub[-1, 0] = np.nan  # the last control is checked with the last two states
    assert fast_pb.in_domain(X, Ub) == ref_pb.in_domain(X, Ub)


def test_the_compiled_t_max_batch_is_the_array_paths(cfg, tfc_aero, strict_aero):
    """OCP 3's T_max and its partials over (z, v, α) compiled against MachTFCAero.trimmed; None where it cannot finish."""
    from hvtfc.aero.surrogate import MachTFCAero
    from hvtfc.kernels.tfc_aero import trimmed_t_max_batch_k
    from hvtfc.ocp.compiled import trimmed_t_max

    rng = np.random.default_rng(5)
    z, v = rng.uniform(50_000.0, 90_000.0, 50), rng.uniform(5_500.0, 6_500.0, 50)
    a = rng.uniform(*cfg.domains.trimmed_alpha, 50)
    t, jac = trimmed_t_max(tfc_aero, z, v, a)
    ref = tfc_aero.trimmed(z, v, a, derivatives=True)
    np.testing.assert_allclose(t, ref["t_max"], rtol=1e-12)
    jt = np.asarray(ref.jac["t_max"])
    for col in range(3):
        np.testing.assert_allclose(jac[:, col], jt[col], rtol=0.0, atol=1e-11 * np.abs(jt[col]).max())
    t_all, jac_all = np.empty(50), np.empty((50, 3))  # the temperature-only pack: the whole pack's T_max exactly
    assert trimmed_t_max_batch_k(tfc_aero.kernel_pack(), z, v, a, t_all, jac_all)
    assert np.array_equal(t, t_all) and np.array_equal(jac, jac_all)
    smooth = MachTFCAero(tfc_aero.vehicle, tfc_aero.atmosphere, tfc_aero.full_tfc, tfc_aero.temperature_tfc,
                         tfc_aero.trimmed_tfc, tfc_aero.t_sl, smooth_temperature=True)
    np.testing.assert_allclose(trimmed_t_max(smooth, z, v, a)[0], smooth.trimmed(z, v, a)["t_max"], rtol=1e-12)
    v[7] = 12_000.0  # Mach about 12: outside the strict fit's Mach interval
    assert trimmed_t_max(strict_aero, z, v, a) is None
    assert trimmed_t_max(tfc_aero, z, np.where(np.arange(50) == 3, np.nan, v), a) is None


@pytest.mark.parametrize("number", [1, 2, 3])
def test_dpip_takes_the_same_iterates_compiled_and_on_the_array_path(cfg, tfc_aero, number):
    """The same options, the same iterates: every iteration's cost and step, and the solution, to 1e-8."""
    fixed = solve_ocp(2, cfg, tfc_aero).result.X if number == 2 else None
    zones = None
    if fixed is not None:
        from hvtfc.thesis.zones import zone_masks
        zones = zone_masks(cfg, fixed[:, 0])
    runs = []
    for compiled in (True, False):
        ocp = build_ocp(number, cfg, tfc_aero, zones=zones, compiled=compiled, max_iter=60)
        opts = dataclasses.replace(ocp.options, hessian="full")  # both second-partial paths
        runs.append(solve(ocp.problem, ocp.u0, opts))
    fast, ref = runs
    assert fast.converged and ref.converged, (fast.message, ref.message)
    assert fast.iterations == ref.iterations
    np.testing.assert_allclose(fast.history.cost, ref.history.cost, rtol=1e-8)
    np.testing.assert_allclose(fast.history.step, ref.history.step, rtol=0.0, atol=0.0)
    np.testing.assert_allclose(fast.U, ref.U, rtol=0.0, atol=1e-8 * np.abs(ref.U).max())
    np.testing.assert_allclose(fast.X, ref.X, rtol=1e-8)


def test_the_compiled_stationarity_is_the_costate_recursion():
    """max_k |q_u + f_u' lam_{k+1}| with lam_k = q_x + f_x' lam_{k+1}: the kernel against the numpy loop."""
    from hvtfc.kernels.riccati import stationarity_k

    rng = np.random.default_rng(3)
    K, n, m = 40, 5, 2
    fx, fu = rng.normal(size=(K, n, n)) * 0.3, rng.normal(size=(K, n, m))
    qx, qu, vx = rng.normal(size=(K, n)), rng.normal(size=(K, m)), rng.normal(size=n)
    lam, worst = vx, 0.0
    for k in range(K - 1, -1, -1):
        worst = max(worst, float(np.max(np.abs(qu[k] + fu[k].T @ lam))))
        lam = qx[k] + fx[k].T @ lam
    assert stationarity_k(fx, fu, qx, qu, vx) == pytest.approx(worst, rel=1e-12)


def test_the_linear_rollout_kernel_is_the_numpy_loop():
    """du_k = k_k + K_k dx_k, dx_(k+1) = f_x dx_k + f_u du_k from dx_0 = 0: the kernel against the loop."""
    from hvtfc.kernels.riccati import linear_rollout_k

    rng = np.random.default_rng(5)
    K, n, m = 30, 5, 2
    fx, fu = np.eye(n) + 0.1 * rng.normal(size=(K, n, n)), rng.normal(size=(K, n, m))
    ku, Ku = rng.normal(size=(K, m)), 0.2 * rng.normal(size=(K, m, n))
    dx, du = np.full((K + 1, n), np.nan), np.full((K, m), np.nan)
    linear_rollout_k(fx, fu, ku, Ku, dx, du)
    x = np.zeros(n)
    assert np.array_equal(dx[0], x)
    for k in range(K):
        u = ku[k] + Ku[k] @ x
        np.testing.assert_allclose(du[k], u, rtol=1e-12, atol=1e-12 * np.abs(u).max())
        x = fx[k] @ x + fu[k] @ u
        np.testing.assert_allclose(dx[k + 1], x, rtol=1e-12, atol=1e-12 * np.abs(x).max())


@pytest.mark.parametrize("number", [1, 2, 3])
def test_the_predicted_boundary_leaves_the_thesis_solves_unchanged(cfg, tfc_aero, number, monkeypatch):
    """On OCP 1-3 every trial the prediction skips is one the full solve rejects: the iterates are the
    same to the bit, with fewer trials rolled out."""
    import hvtfc.ocp.dpip.linesearch as ls

    real = ls.trial
    runs = {}
    for on in (False, True):
        count = []
        monkeypatch.setattr(ls, "trial", lambda *a, c=count, **k: c.append(1) or real(*a, **k))
        section = f"ocp{number}"
        c = dataclasses.replace(cfg, **{section: dataclasses.replace(getattr(cfg, section), predicted_boundary=on)})
        runs[on] = solve_ocp(number, c, tfc_aero), len(count)
    (off, n_off), (pred, n_pred) = runs[False], runs[True]
    assert pred.converged and off.converged
    np.testing.assert_array_equal(pred.history["step"], off.history["step"])
    np.testing.assert_array_equal(pred.result.X, off.result.X)
    assert n_pred < n_off


def test_a_completed_rollout_answers_the_jacobians_bit_for_bit(cfg, tfc_aero, monkeypatch):
    """The problem's rollout writes each node's RK4 Jacobians as the batch kernel gives them, and the
    derivatives at an accepted trial are answered from it, without evaluating them again."""
    from hvtfc.ocp import compiled

    calls = []
    zm = compiled.BY_MODEL[False]
    monkeypatch.setitem(compiled.BY_MODEL, False,
                        zm._replace(jacobians=lambda *a: calls.append(1) or zm.jacobians(*a)))
    ocp, Xn, Un = _completed_trial(cfg, tfc_aero, 12)
    pb, K = ocp.problem, ocp.problem.N - 1
    want = CompiledStep.for_model(ocp.dynamics, ocp.dt).jacobians(Xn[:-1], Un)
    calls.clear()
    got = pb.dynamics_jac(Xn[:-1], Un, np.arange(K))
    assert not calls  # answered from the rollout
    for g, w in zip(got, want):
        assert np.array_equal(g, w)
    np.testing.assert_allclose(got[0], ocp.dynamics.rk4_step(Xn[:-1], Un, ocp.dt, jacobian=True)[1],
                               rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("number", [2, 3])
def test_the_stacked_next_state_rows_are_the_generic_builders(cfg, tfc_aero, number):
    """OCP 2's and 3's next-state rows, imposed together, against next_state_constraint of each row block
    stacked by stack_constraints (the generic builders), on the array path's step: the same values and
    Jacobians."""
    from hvtfc.ocp.problem import next_state_constraint, stack_constraints
    from hvtfc.thesis import path_constraints as pc
    from hvtfc.thesis.zones import zone_masks

    rng = np.random.default_rng(number)
    first = build_ocp(number, cfg, tfc_aero)
    dyn, K = first.dynamics, first.problem.N - 1
    U = first.u0 + _controls(number, rng, K) * 0.05
    X = np.empty((K + 1, dyn.n))
    X[0] = first.problem.x0
    for k in range(K):
        X[k + 1] = dyn.rk4_step(X[k], U[k], first.dt)
    zones = zone_masks(cfg, X[:, 0])
    pb = build_ocp(2, cfg, tfc_aero, zones=zones).problem if number == 2 else first.problem
    rows = pc.zone_constraint(cfg, dyn.n, zones) if number == 2 else pc.temperature_constraint(cfg, dyn)
    dc = pc.trimmed_domain_constraint(cfg, dyn)

    def f(A, B, _k):
        return dyn.rk4_step(A, B, first.dt)

    def f_jac(A, B, _k):
        return dyn.rk4_step(A, B, first.dt, jacobian=True)[1:]

    g, g_jac = stack_constraints(next_state_constraint(rows[0], f, rows[1], f_jac),
                                 next_state_constraint(dc[0], f, dc[1], f_jac))
    nodes = np.arange(K)
    np.testing.assert_allclose(pb.ineq(X[:-1], U, nodes), g(X[:-1], U, nodes), rtol=1e-12, atol=1e-12)
    for got, want in zip(pb.ineq_jac(X[:-1], U, nodes), g_jac(X[:-1], U, nodes)):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12 * np.abs(want).max())
