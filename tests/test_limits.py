"""Limits in the loop: the actuator, the weighted and limited Eq. 27, anti-windup, and the
closed loop with every limit on."""

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake import (
    KinematicPlanner,
    MobileManipulatorModel,
    MobileManipulatorPlant,
    SlidingModeController,
    load_scenario,
    simulate,
)
from pathfollow_drake.plants import KinematicPlantConfig
from pathfollow_drake.robot import ModelFileWarning
from pathfollow_drake.robot.limits import (
    JointLimitOverride,
    JointLimits,
    LimitOptions,
    LimitsConfig,
    resolve_limits,
)
from pathfollow_drake.scenario import make_path
from pathfollow_drake.systems import desired_profile
from pathfollow_drake.systems.path_source import path_state_vector
from pathfollow_drake.systems.planner import kernels, orientation_kernels, plan_table

INF5 = np.full(5, np.inf)
DATA = Path(__file__).parent / "data"
# the vendor-style file's one expected parser warning (a finger's inertia, repaired)
VENDOR_WARNING = "ignore:.*triangle inequality:pathfollow_drake.robot.ModelFileWarning"


@pytest.fixture(scope="module")
def model():
    return MobileManipulatorModel()


def unlimited(**options):
    return JointLimits(np.full(8, -np.inf), np.full(8, np.inf), INF5.copy(), INF5.copy(),
                       options=LimitOptions(**options))


def instant(model, q):
    """Path quantities of the paper's line at q (s by projection, so d1 = 0), from the
    frame's fields in numpy (Eq. 15, 20)."""
    path = make_path(load_scenario("paper").path)
    p = model.ee_position(q)
    s = path.project(p)
    frame = path.frame(s)
    d = np.array([frame.T, frame.N1, frame.N2]) @ (p - frame.r)
    margin = 1.0 - frame.k1 * d[1] - frame.k2 * d[2]
    return path, frame, np.array([s, d[1], d[2]]), margin, float(d[0])


def planned(model, q, z, frame, xi, margin, d1, profile, kappa, Kk, limits):
    """The planner's kernel (kernels.kinematic_plan) with these limits:
    (z_ref, z_ref', kappa', scale)."""
    _, Jw, Jv, Gb = model.kinematics(q)
    table, options = plan_table(limits)
    out = kernels.kinematic_plan(Jw, Jv, Gb, q[3:], z, True, path_state_vector(
        frame, d1, xi, margin)[:16], xi, d1, margin, profile, kappa, Kk, 0.0, table, options,
        np.eye(3), orientation_kernels.free_orientation())
    tail = 2 * model.nz
    assert out[tail + kernels.PLAN_OK] == 1.0
    return (out[:5], out[5:10], out[tail + kernels.PLAN_KAPPA_DOT],
            out[tail + kernels.PLAN_SCALE])


def task_matrix(model, q, frame, margin):
    """L = F J* (Eqs. 24-26) in numpy."""
    return np.array([frame.T / margin, frame.N1, frame.N2]) @ model.J_star(q)


# ------------------------------------------------------------------ the kernels of Eq. 27
def test_weighted_solution_is_the_least_weighted_norm_and_its_rate_is_exact():
    """z = L# w + (I - L# L) z0 solves L z = w with the least (z - z0)^T W (z - z0) (the
    KKT system solved independently); an entry 0 of W^-1 keeps that joint at z0; the rate
    equals a central difference along L(t), w(t), z0(t)."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        L = rng.normal(size=(3, 5))
        W_inv = rng.uniform(0.1, 3.0, 5)
        w, z0 = rng.normal(size=3), rng.normal(size=5)
        z, A, y, ok = kernels.weighted_solution(L, W_inv, w, z0)
        assert ok
        np.testing.assert_allclose(L @ z, w, atol=1e-10)
        kkt = np.block([[np.diag(1 / W_inv), L.T], [L, np.zeros((3, 3))]])
        dz = np.linalg.solve(kkt, np.r_[np.zeros(5), w - L @ z0])[:5]
        np.testing.assert_allclose(z, z0 + dz, rtol=1e-8, atol=1e-10)
        L_dot, w_dot, z0_dot = rng.normal(size=(3, 5)), rng.normal(size=3), rng.normal(size=5)
        z_dot, ok = kernels.weighted_solution_rate(L, W_inv, A, y, z, L_dot, w_dot, z0_dot)
        h = 1e-6
        ends = [kernels.weighted_solution(L + t * L_dot, W_inv, w + t * w_dot,
                                          z0 + t * z0_dot)[0] for t in (h, -h)]
        np.testing.assert_allclose(z_dot, (ends[0] - ends[1]) / (2 * h), rtol=1e-6,
                                   atol=1e-8)
    W_inv[1] = 0.0  # joint 1 out of the solution
    z, *_ = kernels.weighted_solution(L, W_inv, w, z0)
    assert z[1] == z0[1]
    np.testing.assert_allclose(L @ z, w, atol=1e-10)


def test_identity_weight_without_stops_is_eq27(model):
    """Limits that never bind, W = I: the planner's kernel gives Eq. 27 with a
    pseudo-inverse, kappa stays 1 (kappa' = 0) and nothing is scaled."""
    q = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.7, 0.45, -1.2])
    z = np.array([0.5, -0.3, 0.2, 0.05, -0.1])
    path, frame, xi, margin, d1 = instant(model, q)
    profile = np.array([xi[0] - 0.01, 0.02, -0.01, 0.1, 0.0, 0.0, 0.003, 0.0, 0.0])
    Kk = np.diag([100.0, 50.0, 20.0])
    limits = unlimited(weighting="identity")
    limits.velocity[:] = 1e9
    z_ref, _, kappa_dot, scale = planned(model, q, z, frame, xi, margin, d1, profile, 1.0,
                                         Kk, limits)
    L = task_matrix(model, q, frame, margin)
    expected = np.linalg.pinv(L) @ (profile[3:6] - Kk @ (xi - profile[:3]))
    np.testing.assert_allclose(z_ref, expected, rtol=1e-12, atol=1e-14)
    assert kappa_dot == 0.0 and scale == 1.0


def test_null_space_term_leaves_the_task_and_its_rate_is_exact(model):
    """With stops and velocity weights: L z_ref = w (Theorem 1's premise), z_ref differs
    from the weighted solution only in the null space of L, and z_ref' matches a central
    difference along q' = Gbar z, tau' = kappa, kappa' (Eq. 27 extended)."""
    q = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.7, 0.45, -1.2])
    z = np.array([0.5, -0.3, 0.2, 0.05, -0.1])
    limits = unlimited(cost_gain=3.0, cost_margin=0.2, kappa_rate=7.0)
    limits.lower[6], limits.upper[7] = 0.3, -1.1  # q2 and q3 inside their margins
    limits.velocity[:] = [5.0, 5.0, 2.0, 1.0, 2.0]
    xi_q = instant(model, q)[2]
    profile_traj = desired_profile(xi_q[0] - 0.035, speed=0.1, d2=xi_q[1] - 0.01,
                                   d3=xi_q[2] + 0.01)
    Kk = np.diag([10.0, 10.0, 10.0])
    tau_p, kappa = 0.3, 0.8

    def plan(q, tau_p, kappa):
        path, frame, xi, margin, d1 = instant(model, q)
        profile = np.concatenate([profile_traj.value(tau_p)[:, 0],
                                  profile_traj.EvalDerivative(tau_p, 1)[:, 0],
                                  profile_traj.EvalDerivative(tau_p, 2)[:, 0]])
        return planned(model, q, z, frame, xi, margin, d1, profile, kappa, Kk, limits), (
            frame, xi, margin, profile)

    (z_ref, z_ref_dot, kappa_dot, scale), (frame, xi, margin, profile) = plan(q, tau_p, kappa)
    assert scale == 1.0 and kappa_dot != 0.0
    L = task_matrix(model, q, frame, margin)
    w = kappa * profile[3:6] - Kk @ (xi - profile[:3])
    np.testing.assert_allclose(L @ z_ref, w, atol=1e-10)
    W_inv = limits.velocity**2
    task = W_inv * (L.T @ np.linalg.solve(L @ (W_inv[:, None] * L.T), w))
    np.testing.assert_allclose(L @ (z_ref - task), 0.0, atol=1e-10)
    # the push: k (l + m - q) on q2 (index 3 of z), -k (q - u + m) on q3
    push = np.array([0.0, 0.0, 0.0, 3.0 * (0.3 + 0.2 - q[6]), -3.0 * (q[7] + 1.1 + 0.2)])
    expected = push + task - W_inv * (L.T @ np.linalg.solve(L @ (W_inv[:, None] * L.T),
                                                            L @ push))
    np.testing.assert_allclose(z_ref, expected, rtol=1e-10, atol=1e-12)
    assert np.linalg.norm(z_ref - task) > 1e-3  # the push is really there
    # kappa' = r (kappa_max - kappa), kappa_max the largest scale in [0, 1] that keeps
    # |kappa p + c| within 0.95 v (z_ref = kappa p + c)
    p_ref = W_inv * (L.T @ np.linalg.solve(L @ (W_inv[:, None] * L.T), profile[3:6]))
    c_ref = expected - kappa * p_ref
    ends = np.sort(np.stack([(-0.95 * limits.velocity - c_ref) / p_ref,
                             (0.95 * limits.velocity - c_ref) / p_ref]), axis=0)
    kappa_max = min(1.0, ends[1].min())
    assert max(0.0, ends[0].max()) <= kappa_max  # feasible
    assert kappa_dot == pytest.approx(7.0 * (kappa_max - kappa), rel=1e-9)
    h = 1e-6
    qdot = model.Gbar(q) @ z
    plus = plan(q + h * qdot, tau_p + h * kappa, kappa + h * kappa_dot)[0][0]
    minus = plan(q - h * qdot, tau_p - h * kappa, kappa - h * kappa_dot)[0][0]
    np.testing.assert_allclose(z_ref_dot, (plus - minus) / (2 * h), rtol=1e-5, atol=1e-7)


TAU_P, KAPPA = 0.3, 0.8  # the profile's time and progress of the plans near a stop


def _plan_near_a_stop(model, q, z):
    """``plan(q, tau_p, kappa, limits)``: the planner's kernel at ``q`` and the rate
    ``z`` towards a profile 3.5 cm ahead of the end-effector, with Kk = 10."""
    xi_q = instant(model, q)[2]
    profile_traj = desired_profile(xi_q[0] - 0.035, speed=0.1, d2=xi_q[1] - 0.01,
                                   d3=xi_q[2] + 0.01)
    Kk = np.diag([10.0, 10.0, 10.0])

    def plan(q, tau_p, kappa, limits):
        path, frame, xi, margin, d1 = instant(model, q)
        profile = np.concatenate([profile_traj.value(tau_p)[:, 0],
                                  profile_traj.EvalDerivative(tau_p, 1)[:, 0],
                                  profile_traj.EvalDerivative(tau_p, 2)[:, 0]])
        return planned(model, q, z, frame, xi, margin, d1, profile, kappa, Kk, limits)

    return plan


def _assert_central_rate(plan, model, q, z, z_ref_dot, kappa_dot, limits):
    """``z_ref_dot`` equals a central difference of the plan's ``z_ref`` along
    ``q' = Gbar z``, ``tau_p' = kappa``, ``kappa'``."""
    h = 1e-6
    qdot = model.Gbar(q) @ z
    plus = plan(q + h * qdot, TAU_P + h * KAPPA, KAPPA + h * kappa_dot, limits)[0]
    minus = plan(q - h * qdot, TAU_P - h * KAPPA, KAPPA - h * kappa_dot, limits)[0]
    np.testing.assert_allclose(z_ref_dot, (plus - minus) / (2 * h), rtol=1e-5, atol=1e-7)


def test_a_joint_braking_at_its_acceleration_limit_has_the_exact_plan_rate(model):
    """q2 0.02 above its lower stop with an acceleration limit of 0.1 m/s^2: the plan
    holds its rate at the braking curve, z_ref = -sqrt(2 a d) (below the linear ramp's
    d / T and the unbounded plan's rate), and z_ref' (the bound's rate for q2,
    -a z / sqrt(2 a d), then the weighted solution's rate) matches a central difference
    along q' = Gbar z."""
    q = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.7, 0.45, -1.2])
    z = np.array([0.5, -0.3, 0.2, 0.05, -0.1])
    a, d = 0.1, 0.02
    limits = unlimited(cost_gain=0.0, kappa_rate=7.0)
    limits.velocity[:] = [5.0, 5.0, 2.0, 1.0, 2.0]
    limits.lower[6] = q[6] - d
    limits.acceleration = np.array([np.inf, np.inf, np.inf, a, np.inf])
    plan = _plan_near_a_stop(model, q, z)

    free = plan(q, TAU_P, KAPPA, dataclasses.replace(limits, acceleration=None))[0]
    assert free[3] < -np.sqrt(2 * a * d) and -d / limits.brake_time < -np.sqrt(2 * a * d)
    z_ref, z_ref_dot, kappa_dot, scale = plan(q, TAU_P, KAPPA, limits)
    assert scale == 1.0
    assert z_ref[3] == pytest.approx(-np.sqrt(2 * a * d), rel=1e-12)
    assert z_ref_dot[3] == pytest.approx(-a * z[3] / np.sqrt(2 * a * d), rel=1e-12)
    _assert_central_rate(plan, model, q, z, z_ref_dot, kappa_dot, limits)


def test_a_joint_past_its_stop_has_a_constant_bound_and_the_exact_plan_rate(model):
    """q2 1 cm below its lower stop (a dynamic plant pressed it there), moving further
    out, the unbounded plan asking for more: its rate is held at the bound 0, which stays
    0 while the joint is past the stop, so z_ref'[q2] = 0 and the whole z_ref' matches a
    central difference along q' = Gbar z."""
    q = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.7, 0.45, -1.2])
    z = np.array([0.5, -0.3, 0.2, -0.05, -0.1])
    limits = unlimited(cost_gain=0.0, kappa_rate=7.0)
    limits.velocity[:] = [5.0, 5.0, 2.0, 1.0, 2.0]
    limits.lower[6] = q[6] + 0.01
    plan = _plan_near_a_stop(model, q, z)

    free = plan(q, TAU_P, KAPPA, unlimited(cost_gain=0.0, kappa_rate=7.0))[0]
    assert free[3] < -1e-3  # the plan alone would drive q2 further past its stop
    z_ref, z_ref_dot, kappa_dot, scale = plan(q, TAU_P, KAPPA, limits)
    assert scale == 1.0 and z_ref[3] == 0.0
    assert z_ref_dot[3] == 0.0
    _assert_central_rate(plan, model, q, z, z_ref_dot, kappa_dot, limits)


def test_joint_limit_push_closed_form():
    lower = np.array([-np.inf, -np.inf, -1.0, 0.0, -2.0])
    upper = np.array([np.inf, np.inf, 1.0, 0.8, 2.0])
    joints = np.array([5.0, -5.0, -0.95, 0.75, 0.0])
    z0, dz0 = kernels.joint_limit_push(joints, lower, upper, 0.1, 4.0)
    # q1 0.05 inside its lower margin, q2 0.05 inside its upper one, q3 free, wheels free
    np.testing.assert_allclose(z0, [0.0, 0.0, 4.0 * 0.05, -4.0 * 0.05, 0.0], atol=1e-15)
    np.testing.assert_array_equal(dz0, [0.0, 0.0, -4.0, -4.0, 0.0])


def test_stop_bound_is_the_linear_ramp_or_the_braking_curve_whichever_is_lower():
    """b(d) = min(d / T, sqrt(2 a d)), 0 at or past the stop, and its slope b'(d) equals
    a central difference; without an acceleration limit it is d / T; rate_bounds applies
    it to each side of each joint."""
    T, a = 0.1, 0.5
    for d in (1e-4, 2 * a * T**2 - 1e-6, 2 * a * T**2 + 1e-6, 0.05, 0.3, 2.0):
        bound, slope = kernels.stop_bound(d, a, T)
        assert bound == pytest.approx(min(d / T, np.sqrt(2 * a * d)), rel=1e-15)
        h = 1e-9 * d
        central = (kernels.stop_bound(d + h, a, T)[0] - kernels.stop_bound(d - h, a, T)[0]) / 2 / h
        assert slope == pytest.approx(central, rel=1e-5)
        assert kernels.stop_bound(d, np.inf, T) == (d / T, 1.0 / T)
    assert kernels.stop_bound(0.0, a, T)[0] == 0.0 and kernels.stop_bound(-0.1, a, T)[0] == 0.0
    # past the stop the bound is 0 for every d < 0; at it the slope of the inner side
    assert kernels.stop_bound(-0.1, a, T)[1] == 0.0 and kernels.stop_bound(0.0, a, T)[1] == 1 / T
    lower, upper = np.array([-1.0, 0.0, -np.inf]), np.array([1.0, 0.8, np.inf])
    joints, velocity = np.array([0.9, 0.01, 3.0]), np.array([2.0, 2.0, 2.0])
    acceleration = np.array([a, np.inf, a])
    lo, hi, kind_lo, kind_hi = kernels.rate_bounds(joints, lower, upper, velocity,
                                                   acceleration, 0.95, T)
    # q0: 0.1 from its upper stop and 1.9 from its lower one, both on the braking curve
    # (below 0.95 v = 1.9); q1: 0.01 from its lower stop, no acceleration limit: d / T
    np.testing.assert_allclose(hi, [np.sqrt(2 * a * 0.1), 1.9, 1.9], rtol=1e-15)
    np.testing.assert_allclose(lo, [-np.sqrt(2 * a * 1.9), -0.01 / T, -1.9], rtol=1e-15)
    assert list(kind_hi) == [kernels.SATURATED_STOP, kernels.SATURATED_VELOCITY,
                             kernels.SATURATED_VELOCITY]
    assert list(kind_lo) == [kernels.SATURATED_STOP, kernels.SATURATED_STOP,
                             kernels.SATURATED_VELOCITY]


def test_progress_bound_is_the_largest_feasible_scale():
    rng = np.random.default_rng(5)
    grid = np.linspace(0.0, 1.0, 20001)
    for _ in range(50):
        p, c = rng.normal(size=5), 0.3 * rng.normal(size=5)
        v = rng.uniform(0.3, 2.0, 5)
        kappa, feasible = kernels.progress_bound(p, c, 0.9 * v)
        ok = np.all(np.abs(np.outer(grid, p) + c) <= 0.9 * v, axis=1)
        assert feasible == ok.any()
        if feasible:
            assert kappa == pytest.approx(grid[ok].max(), abs=1e-4)
            assert np.all(np.abs(kappa * p + c) <= 0.9 * v + 1e-12)


def test_limits_config_checks_itself():
    """Each section checks its own fields, one line naming the field."""
    for config, message in ((LimitsConfig(weighting="fast"), "limits.weighting must be"),
                            (LimitsConfig(cost_gain=-1.0), "limits.cost_gain must be >= 0"),
                            (LimitsConfig(kappa_rate=0.0), "limits.kappa_rate must be positive"),
                            (LimitsConfig(velocity_margin=1.5), "limits.velocity_margin"),
                            (LimitsConfig(joints=[JointLimitOverride("q1", velocity=0.0)]),
                             "q1 velocity must be positive"),
                            (LimitsConfig(joints=[JointLimitOverride("q1", acceleration=-2.0)]),
                             "q1 acceleration must be positive"),
                            (LimitsConfig(joints=[JointLimitOverride("q2", lower=float("nan"))]),
                             "q2 lower must be a number")):
        with pytest.raises(ValueError, match=message) as info:
            config.check()
        assert "\n" not in str(info.value)
    LimitsConfig().check()
    # the options are one definition: LimitsConfig is a LimitOptions, JointLimits holds one
    assert {f.name for f in dataclasses.fields(LimitOptions)} < {
        f.name for f in dataclasses.fields(LimitsConfig)}
    limits = unlimited(cost_gain=2.0, anti_windup=False)
    assert limits.cost_gain == 2.0 and limits.anti_windup is False and limits.kappa_rate == 50.0


def test_limits_merge_the_model_with_overrides_by_joint_name(model):
    config = LimitsConfig(joints=[JointLimitOverride("wheel_left_joint", effort=9.0),
                                  JointLimitOverride("q2", velocity=0.1, lower=0.1, upper=0.7,
                                                     acceleration=0.4)])
    limits = resolve_limits(model, config)
    np.testing.assert_array_equal(limits.effort, [np.inf, 9.0, np.inf, np.inf, np.inf])
    np.testing.assert_array_equal(limits.velocity, [np.inf, np.inf, np.inf, 0.1, np.inf])
    np.testing.assert_array_equal(limits.acceleration, [np.inf, np.inf, np.inf, 0.4, np.inf])
    table, _ = plan_table(limits)
    np.testing.assert_array_equal(table[kernels.LIMIT_ACCELERATION], limits.acceleration)
    assert limits.lower[6] == 0.1 and limits.upper[6] == 0.7 and np.isinf(limits.lower[5])
    assert resolve_limits(model, LimitsConfig()) is None  # the package's file has none
    assert resolve_limits(model, dataclasses.replace(config, enforce=False)) is None
    for joint, message in ((JointLimitOverride("elbow", effort=1.0), "unknown joint 'elbow'"),
                           (JointLimitOverride("q1", effort=-1.0), "q1 effort must be positive"),
                           (JointLimitOverride("q3", lower=1.0, upper=0.5), "q3 lower")):
        with pytest.raises(ValueError, match=message):
            resolve_limits(model, LimitsConfig(joints=[joint]))


# ------------------------------------------------------------------ the plant
def test_plant_applies_at_most_the_limit(model):
    effort = np.array([8.0, 8.0, 50.0, 100.0, np.inf])
    plant = MobileManipulatorPlant(model, effort_limits=effort)
    free = MobileManipulatorPlant(model)
    q = np.array([0.5, 0.1, 0.2, 0.0, 0.0, 0.7, 0.45, -1.2])
    z = np.array([0.3, -0.2, 0.1, 0.05, -0.1])
    tau = np.array([20.0, -3.0, -80.0, 300.0, 1e4])
    disturbance = np.array([1.0, 2.0, -3.0, 4.0, -5.0])
    for system, applied in ((plant, np.array([8.0, -3.0, -50.0, 100.0, 1e4])), (free, tau)):
        context = system.CreateDefaultContext()
        system.set_state(context, q, z)
        system.GetInputPort("control").FixValue(context, tau)
        system.GetInputPort("disturbance").FixValue(context, disturbance)
        zdot = system.EvalTimeDerivatives(context).CopyToVector()[8:]
        np.testing.assert_allclose(zdot, model.forward_dynamics(q, z, applied + disturbance),
                                   rtol=1e-12, atol=1e-12)  # the disturbance after the clip


def test_inactive_limits_leave_the_loop_bit_identical():
    base = load_scenario("paper")
    reference = simulate(base, duration=0.3)
    loose = dataclasses.replace(base, limits=LimitsConfig(joints=[
        JointLimitOverride(name, effort=1e9) for name in
        ("wheel_right_joint", "wheel_left_joint", "q1", "q2", "q3")]))
    off = dataclasses.replace(base, limits=LimitsConfig(enforce=False, joints=[
        JointLimitOverride("q1", effort=1.0, velocity=0.1, lower=0.0, upper=0.1)]))
    for scenario in (loose, off):
        run = simulate(scenario, duration=0.3)
        for name in ("q", "z", "e_xi", "z_ref", "sigma", "tau", "tau_command"):
            np.testing.assert_array_equal(getattr(run, name), getattr(reference, name), name)
    assert simulate(loose, duration=0.3).limits is not None  # the limits were really on


# ------------------------------------------------------------------ closed loops
def kinematic_paper(**limits):
    """The paper-ideal loop on the velocity-controlled robot without plant stops: what
    the planner alone does with the limits."""
    s = load_scenario("paper-ideal")
    s.plant = KinematicPlantConfig(stops=False)
    s.limits = LimitsConfig(**limits)
    return s


def test_velocity_limits_keep_theorem1_while_progress_slows():
    """Kinematic plant, tight rate limits: every |z_ref_i| <= v_i, kappa < 1, and
    e_xi(t) = e_xi(0) exp(-Kk t) (Theorem 1) all the while."""
    v = np.array([1.0, 1.0, 0.5, 0.2, 0.35])
    names = ("wheel_right_joint", "wheel_left_joint", "q1", "q2", "q3")
    s = kinematic_paper(joints=[JointLimitOverride(n, velocity=float(x))
                                for n, x in zip(names, v)])
    s.desired.d2, s.desired.d3 = 0.29, -0.13  # start 15 mm off the desired offsets
    Kk = 2.0
    s.gains.Kk = [Kk] * 3
    r = simulate(s, duration=2.5)
    assert np.all(np.abs(r.z_ref) <= v * (1 + 1e-12))
    slowed = r.progress_scale < 0.99
    assert slowed.mean() > 0.9 and r.progress_scale.min() < 0.95
    e0 = r.e_xi[0]
    assert np.linalg.norm(e0) > 0.01
    decay = e0 * np.exp(-Kk * r.t)[:, None]
    deviation = np.linalg.norm(r.e_xi - decay, axis=1)[slowed]
    assert np.all(deviation <= 2e-3 * np.linalg.norm(decay, axis=1)[slowed])
    # progress really slowed: s_d ran behind the unscaled profile
    assert r.xi_d[-1, 0] - r.xi_d[0, 0] < 0.95 * 0.1 * r.t[-1]


def test_null_space_term_keeps_a_joint_inside_its_stop():
    """The paper's line drives q3 from -pi/2 towards 0: with an upper stop at -0.8 the
    plain solution passes it; the null-space term keeps q3 inside with margin, on the
    path."""
    runs = {}
    for gain in (0.0, 100.0):
        s = kinematic_paper(cost_gain=gain, cost_margin=0.2, hard_stops=False,
                            joints=[JointLimitOverride("q3", lower=-3.0, upper=-0.8)])
        runs[gain] = simulate(s, duration=3.0)
    assert runs[0.0].q[:, 7].max() > -0.8 + 0.2  # through the stop without the term
    hard = simulate(kinematic_paper(cost_gain=0.0, joints=[
        JointLimitOverride("q3", lower=-3.0, upper=-0.8)]), duration=3.0)
    assert hard.q[:, 7].max() <= -0.8 + 1e-9  # the planner's hard bound alone keeps it
    with_term = runs[100.0]
    assert with_term.q[:, 7].max() < -0.8 - 0.05
    assert with_term.summary["min_distance_to_stops"][7] > 0.05
    after = with_term.t > 1.0
    assert np.linalg.norm(with_term.e_xi[after, 1:], axis=1).max() < 5e-3


def test_null_space_term_keeps_a_vendor_joint_inside_its_file_stop():
    """The vendor-style robot with its file's own limits, velocity-controlled: from the arm
    raised 0.121 rad short of the shoulder lift's stop (-1.221 rad), a vertical line up
    drives shoulder_lift_joint through that stop without the null-space term; with it the
    joint stays inside with margin, every other stop and rate limit holds, and the path
    error stays at the integrator's level (Theorem 1: the term leaves xi' unchanged)."""
    base = load_scenario(str(DATA / "vendor_mobile_manipulator.yaml"))
    base.plant = KinematicPlantConfig(stops=False)  # the planner alone keeps the stops
    base.q0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.2, 0.0, -1.1, 0.0, 1.1, 0.0, 0.0, 0.0]
    with pytest.warns(ModelFileWarning, match="triangle inequality"):
        vendor = MobileManipulatorModel(base.model_file, config=base.robot)
    shoulder = 3 + 2 + base.robot.arm_joints.index("shoulder_lift_joint")  # in q
    lower = vendor.position_limits[0][shoulder]
    assert lower == -1.221  # the file's stop, no override
    base.path.type = "StraightLine"
    base.path.r0 = vendor.ee_position(np.array(base.q0)).tolist()  # on the path at t = 0
    base.path.direction = [0.0, 0.0, 1.0]
    base.desired.speed = 0.15
    runs = {}
    for gain in (0.0, 10.0):
        s = dataclasses.replace(base, limits=LimitsConfig(cost_gain=gain, cost_margin=0.1,
                                                          hard_stops=False))
        with pytest.warns(ModelFileWarning, match="triangle inequality"):
            runs[gain] = simulate(s, duration=3.0)
    assert runs[0.0].q[:, shoulder].min() < lower - 0.05  # through the stop without it
    with_term = runs[10.0]
    lim = with_term.limits
    assert with_term.q[:, shoulder].min() > lower + 0.05
    assert with_term.summary["min_distance_to_stops"][shoulder] > 0.05
    assert all(d > 0 for d in with_term.summary["min_distance_to_stops"] if d is not None)
    assert np.all(np.abs(with_term.z) <= lim.velocity)
    path_error = np.linalg.norm(with_term.e_xi[:, 1:], axis=1)
    assert path_error.max() < 5e-3 and path_error.max() < 1e-6


def test_anti_windup_reduces_the_overshoot():
    efforts = {"wheel_right_joint": 20.0, "wheel_left_joint": 20.0, "q1": 100.0,
               "q2": 600.0, "q3": 60.0}
    overshoot = {}
    for anti_windup in (True, False):
        s = load_scenario("paper-ideal")
        s.gains.Lambda = [2.0] * 5  # an integral fast enough to wind up in the transient
        s.limits = LimitsConfig(anti_windup=anti_windup, joints=[
            JointLimitOverride(n, effort=e) for n, e in efforts.items()])
        r = simulate(s, duration=2.5)
        assert r.summary["time_saturated_s"][0] > 0.1  # a saturated transient
        e0 = r.e_xi[0]
        # how far d2 and d3 swing past zero, against their initial sign
        overshoot[anti_windup] = np.hypot(*[max(0.0, (-np.sign(e0[j]) * r.e_xi[:, j]).max())
                                            for j in (1, 2)])
    assert overshoot[True] < 0.7 * overshoot[False]


def check_every_limit(r, settle):
    lim = r.limits
    assert np.all(np.abs(r.tau) <= lim.effort)  # exactly
    assert np.any(np.abs(r.tau_command) > lim.effort)  # the limits were needed
    assert np.all(np.abs(r.z) <= 1.01 * lim.velocity)
    span = np.where(np.isfinite(lim.upper - lim.lower), lim.upper - lim.lower, np.inf)
    assert np.all(r.q >= lim.lower - 0.01 * span) and np.all(r.q <= lim.upper + 0.01 * span)
    path_error = np.linalg.norm(r.e_xi[r.t > settle, 1:], axis=1)
    assert path_error.max() < 5e-3


# A robot with limits in its model file is one more (scenario, duration, settle) entry.
# paper-limited's feedback alone asks more than the limits at its start (the progress
# stops); the vendor helix starts with its torso at a stop, which the plan saturates
# while the progress goes on.
LIMITED = [("paper-limited", 3.0, 2.0, True),
           pytest.param(str(DATA / "vendor_mobile_manipulator_helix.yaml"), 5.0, 1.0, False,
                        id="vendor-helix", marks=pytest.mark.filterwarnings(VENDOR_WARNING))]


@pytest.mark.parametrize("scenario, duration, settle, slows", LIMITED)
def test_limited_scenario_keeps_every_limit_and_converges(scenario, duration, settle, slows):
    r = simulate(scenario, duration=duration)
    check_every_limit(r, settle)
    s = r.summary
    assert (s["min_progress_scale"] < 1e-3) == slows
    lim = r.limits
    assert np.all(r.q >= lim.lower - 1e-3) and np.all(r.q <= lim.upper + 1e-3)
    lower, upper = r.limits.lower, r.limits.upper
    for i, distance in enumerate(s["min_distance_to_stops"]):
        if np.isfinite(lower[i]) or np.isfinite(upper[i]):
            assert distance == pytest.approx(min((r.q[:, i] - lower[i]).min(),
                                                 (upper[i] - r.q[:, i]).min()))
        else:
            assert distance is None


def test_paper_limited_saturates_the_wheels_only():
    s = load_scenario("paper-limited")
    assert s.nominal.overrides == [] and s.gains.Kk == [100.0] * 3  # the paper's gains
    r = simulate(s, duration=0.3)
    saturated = r.summary["time_saturated_s"]
    assert saturated[0] > 0 and saturated[1] > 0 and saturated[2:] == [0.0, 0.0, 0.0]
    np.testing.assert_array_equal(r.tau[:, :2], np.clip(r.tau_command[:, :2], -40.0, 40.0))


def test_cli_writes_limits_figure_and_summary(tmp_path):
    out = tmp_path / "limited"
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "run", "--scenario",
                           "paper-limited", "--duration", "0.2", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert (out / "limits.png").stat().st_size > 10_000
    summary = json.loads((out / "summary.json").read_text())
    log = np.load(out / "log.npz")
    dt = np.diff(log["t"], append=log["t"][-1])
    effort = resolve_limits(MobileManipulatorModel(), load_scenario("paper-limited").limits).effort
    np.testing.assert_allclose(summary["time_saturated_s"],
                               dt @ (np.abs(log["tau_command"]) >= effort))
    assert summary["min_progress_scale"] == pytest.approx(log["progress_scale"].min())
    assert np.all(np.abs(log["tau"]) <= effort)


def test_cli_bad_limits_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("limits: {joints: [{joint: elbow, effort: 3.0}]}\n")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "run", "--scenario",
                           str(bad), "--duration", "0.1", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode != 0
    assert "unknown joint 'elbow'" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not out.exists()


# ------------------------------------------------------------------ the systems
def test_conditional_integration_in_the_controller(model):
    """e' = e_z (Eq. 36b), except where tau_i is at its limit and e_z,i would drive it
    further (tau_i e_z,i < 0); continuous and sampled law alike."""
    q = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.7, 0.45, -1.2])
    z = np.array([0.5, -0.3, 0.2, 0.05, -0.1])
    z_ref = z - np.array([0.2, -0.2, 0.2, -0.2, 0.2])  # e_z = (0.2, -0.2, ...)
    e = np.array([-6.0, 6.0, 0.0, 0.0, 0.0])  # sigma = e_z + Lambda e against e_z on 0, 1
    free = SlidingModeController(model, Kd=200.0, K=10.0, Lambda=0.1)
    ctx = free.CreateDefaultContext()
    ctx.SetContinuousState(e)
    free.GetInputPort("state").FixValue(ctx, np.r_[q, z])
    free.GetInputPort("z_ref").FixValue(ctx, z_ref)
    free.GetInputPort("z_ref_dot").FixValue(ctx, np.zeros(5))
    tau = free.GetOutputPort("control").Eval(ctx)
    e_z = z - z_ref
    np.testing.assert_allclose(free.EvalTimeDerivatives(ctx).CopyToVector(), e_z, atol=1e-15)
    # limits just below |tau| on every actuator: frozen where tau e_z < 0, else e_z
    effort = 0.999 * np.abs(tau)
    expected = np.where(tau * e_z < 0, 0.0, e_z)
    assert 0 < np.count_nonzero(expected) < 5
    for period in (None, 1e-3):
        limited = SlidingModeController(model, Kd=200.0, K=10.0, Lambda=0.1,
                                        sample_period=period, effort_limits=effort)
        context = limited.CreateDefaultContext()
        if period is None:
            context.SetContinuousState(e)
        else:
            context.SetDiscreteState(0, e)
        limited.GetInputPort("state").FixValue(context, np.r_[q, z])
        limited.GetInputPort("z_ref").FixValue(context, z_ref)
        limited.GetInputPort("z_ref_dot").FixValue(context, np.zeros(5))
        if period is None:
            np.testing.assert_array_equal(limited.GetOutputPort("control").Eval(context), tau)
            e_dot = limited.EvalTimeDerivatives(context).CopyToVector()
        else:
            update = limited.EvalUniquePeriodicDiscreteUpdate(context)
            e_dot = (update.get_vector(0).CopyToVector() - e) / period  # e += T e'
            np.testing.assert_allclose(update.get_vector(1).CopyToVector(), tau, rtol=1e-12)
        np.testing.assert_allclose(e_dot, expected, atol=1e-9)
    # far from the limits: the paper's law
    loose = SlidingModeController(model, Kd=200.0, K=10.0, Lambda=0.1,
                                  effort_limits=10 * np.abs(tau))
    context = loose.CreateDefaultContext()
    context.SetContinuousState(e)
    loose.GetInputPort("state").FixValue(context, np.r_[q, z])
    loose.GetInputPort("z_ref").FixValue(context, z_ref)
    loose.GetInputPort("z_ref_dot").FixValue(context, np.zeros(5))
    np.testing.assert_array_equal(loose.EvalTimeDerivatives(context).CopyToVector(), e_z)


def test_planner_with_limits_carries_tau_and_kappa(model):
    limits = unlimited()
    limits.velocity[:] = [0.2, 0.2, 0.2, 0.2, 0.2]  # tight: kappa must fall
    profile = desired_profile(0.0, speed=0.1)
    planner = KinematicPlanner(model, Kk=10.0, limits=limits, profile=profile)
    inputs = [planner.get_input_port(i).get_name() for i in range(planner.num_input_ports())]
    outputs = [planner.get_output_port(i).get_name()
               for i in range(planner.num_output_ports())]
    assert inputs == ["state", "path_state"]
    assert outputs == ["z_ref", "z_ref_dot", "e_xi", "sigma_min_L", "progress_scale"]
    q = np.array([0.5, 0.0, 0.3, 0.0, 0.0, 0.7, 0.45, -1.2])
    path, frame, xi, margin, d1 = instant(model, q)
    context = planner.CreateDefaultContext()
    context.SetContinuousState([0.4, 0.7])  # tau, kappa
    planner.GetInputPort("state").FixValue(context, np.r_[q, np.zeros(5)])
    planner.GetInputPort("path_state").FixValue(context, path_state_vector(frame, d1, xi,
                                                                           margin))
    profile_values = np.concatenate([profile.value(0.4)[:, 0],
                                     profile.EvalDerivative(0.4, 1)[:, 0],
                                     profile.EvalDerivative(0.4, 2)[:, 0]])
    # the reference in numpy: z = kappa p + c (Eq. 27 weighted, W^-1 = v^2, no stops),
    # kappa' = r (kappa_max - kappa) with kappa_max the largest feasible progress
    L = task_matrix(model, q, frame, margin)
    W_inv = limits.velocity**2
    solve = lambda w: W_inv * (L.T @ np.linalg.solve(L @ (W_inv[:, None] * L.T), w))  # noqa
    p = solve(profile_values[3:6])
    feedback = -10.0 * (xi - profile_values[:3])
    c = solve(feedback)
    bound = 0.95 * limits.velocity
    ends = np.sort(np.stack([(-bound - c) / p, (bound - c) / p]), axis=0)
    lo, hi = max(0.0, ends[0].max()), min(1.0, ends[1].min())
    assert lo > hi  # so tight that even zero progress leaves no solution: kappa_max = 0
    derivatives = planner.EvalTimeDerivatives(context).CopyToVector()
    # the profile's time stands still (the plan uses no progress), kappa falls to 0
    np.testing.assert_allclose(derivatives, [0.0, 50.0 * (0.0 - 0.7)], rtol=1e-10, atol=0)
    # the whole task is scaled: L z_ref = a feedback within the rate limits; the largest
    # such a is a linear program (scipy's, the reference).  Saturation in the Null Space
    # saturates one joint at a time and reaches that optimum only when the joints it
    # saturates are the optimum's (Flacco et al. 2015, Sec. IV); here it stops at 87 %
    # of it, a feasible scale
    from scipy.optimize import linprog

    nz = 5
    lp = linprog(np.r_[np.zeros(nz), -1.0],
                 A_eq=np.c_[L, -feedback], b_eq=np.zeros(3),
                 bounds=[(-0.95 * v, 0.95 * v) for v in limits.velocity] + [(0.0, 1.0)],
                 method="highs")  # the plan keeps velocity_margin = 0.95 of the limits
    assert lp.success
    z_ref = planner.GetOutputPort("z_ref").Eval(context)
    assert np.all(np.abs(z_ref) <= 0.95 * limits.velocity + 1e-12)
    a = np.linalg.lstsq(feedback[:, None], L @ z_ref, rcond=None)[0][0]
    np.testing.assert_allclose(L @ z_ref, a * feedback, rtol=0, atol=1e-12)
    assert 0.85 * lp.x[-1] < a <= lp.x[-1] + 1e-12
    assert planner.GetOutputPort("progress_scale").Eval(context)[0] == 0.0

    np.testing.assert_allclose(planner.GetOutputPort("e_xi").Eval(context),
                               xi - profile_values[:3], rtol=1e-12)
