"""The four LeafSystems one at a time: ports, hand values and exact identities."""

import dataclasses

import numpy as np
import pytest

from pathfollow_drake import (
    BishopPathSource,
    CircularArc,
    KinematicPlanner,
    MobileManipulatorModel,
    MobileManipulatorPlant,
    SlidingModeController,
    StraightLine,
)
from pathfollow_drake.systems.path_source import frame_to_vector, path_state_vector


def ports(system):
    return ([system.get_input_port(i).get_name() for i in range(system.num_input_ports())],
            [system.get_output_port(i).get_name() for i in range(system.num_output_ports())])


def test_path_source_ports_and_eq20_on_an_arc():
    arc = CircularArc([0.0, 0.0, 0.3], 0.5, sweep=np.pi)
    source = BishopPathSource(arc, s0=0.4)
    assert ports(source) == (["ee_position", "ee_velocity"],
                             ["frame", "xi", "d1", "singularity_margin", "path_state"])
    context = source.CreateDefaultContext()
    f = arc.frame(0.4)
    # 0.1 m towards the centre and 0.05 m up from r(s)
    inward = -(f.r - np.array([0.0, 0.0, 0.3])) / 0.5
    p = f.r + 0.1 * inward + 0.05 * np.array([0, 0, 1.0])
    p_dot = np.array([0.3, -0.2, 0.1])
    source.GetInputPort("ee_position").FixValue(context, p)
    source.GetInputPort("ee_velocity").FixValue(context, p_dot)
    margin = 1 - 0.1 / 0.5  # 1 - kappa * (distance towards the centre)
    assert source.GetOutputPort("singularity_margin").Eval(context)[0] == pytest.approx(margin)
    assert abs(source.GetOutputPort("d1").Eval(context)[0]) < 1e-15
    s_dot = source.EvalTimeDerivatives(context).CopyToVector()[0]
    assert s_dot == pytest.approx(f.T @ p_dot / margin, rel=1e-13)  # Eq. 20
    xi = source.GetOutputPort("xi").Eval(context)
    assert xi[0] == 0.4
    assert np.hypot(xi[1], xi[2]) == pytest.approx(np.hypot(0.1, 0.05), rel=1e-12)
    np.testing.assert_allclose(source.GetOutputPort("frame").Eval(context), frame_to_vector(f))
    # path_state: the same numbers in one vector, frame, d1, xi, margin
    np.testing.assert_array_equal(source.GetOutputPort("path_state").Eval(context), np.concatenate(
        [source.GetOutputPort(n).Eval(context) for n in ("frame", "d1", "xi",
                                                          "singularity_margin")]))


def test_path_source_initializes_s_by_projection():
    from pydrake.systems.analysis import Simulator

    line = StraightLine([1, 0.1, 0.15], [1, 1, 0.05])
    source = BishopPathSource(line)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    p = np.array([0.9, 0.2, 0.45])
    source.GetInputPort("ee_position").FixValue(context, p)
    source.GetInputPort("ee_velocity").FixValue(context, np.zeros(3))
    simulator.Initialize()
    assert context.get_continuous_state_vector()[0] == pytest.approx(line.project(p))


def closed_loop_point(model, seed=3):
    """A random state with path inputs consistent with it."""
    rng = np.random.default_rng(seed)
    q = np.array([0.4, 0.1, 0.3, 0.0, 0.0, 0.6, 0.45, -1.0]) + rng.normal(scale=0.05, size=8)
    z = rng.normal(scale=0.3, size=5)
    line = StraightLine([1, 0.1, 0.15], [1, 1, 0.05])
    p = model.ee_position(q)
    s = line.project(p)
    f = line.frame(s)
    d = f.S.T @ (p - f.r)
    return q, z, line, f, np.array([s, d[1], d[2]])


def test_planner_ports_and_eq27():
    model = MobileManipulatorModel()
    planner = KinematicPlanner(model, Kk=[100, 50, 20])
    assert ports(planner) == (["state", "path_state", "desired"],
                              ["z_ref", "z_ref_dot", "e_xi", "sigma_min_L"])
    q, z, line, f, xi = closed_loop_point(model)
    context = planner.CreateDefaultContext()
    desired = np.r_[xi + [0.01, -0.02, 0.03], [0.1, 0.0, 0.0], np.zeros(3)]
    for name, value in (("state", np.r_[q, z]),
                        ("path_state", path_state_vector(f, 0.0, xi, 1.0)),
                        ("desired", desired)):
        planner.GetInputPort(name).FixValue(context, value)
    z_ref = planner.GetOutputPort("z_ref").Eval(context)
    L = np.vstack([f.T, f.N1, f.N2]) @ model.J_star(q)  # F of Eq. 24 on a line (k = 0)
    # Eq. 27 is the minimum-norm solution of L z = xi_d' - Kk e_xi
    target = desired[3:6] - np.diag([100, 50, 20]) @ (xi - desired[:3])
    np.testing.assert_allclose(L @ z_ref, target, atol=1e-11)
    np.testing.assert_allclose(z_ref, np.linalg.pinv(L) @ target, atol=1e-11)
    sv = np.linalg.svd(L, compute_uv=False)
    assert planner.GetOutputPort("sigma_min_L").Eval(context)[0] == pytest.approx(sv.min())
    np.testing.assert_allclose(planner.GetOutputPort("e_xi").Eval(context), xi - desired[:3])


def test_exact_controller_on_the_surface_imposes_z_ref_dot():
    """With the exact model, sigma = 0 (e = 0, z = z_ref) and K sgn(0) = 0, Eq. 34 makes
    the plant accelerate exactly as planned: z' = z_ref' (Eq. 7 inverted)."""
    model = MobileManipulatorModel()
    controller = SlidingModeController(model, Kd=200.0, K=10.0, Lambda=0.1)
    assert ports(controller) == (["state", "z_ref", "z_ref_dot"], ["control", "sigma"])
    plant = MobileManipulatorPlant(model)
    q, z, *_ = closed_loop_point(model)
    z_ref_dot = np.array([0.5, -1.0, 0.2, 0.3, -0.4])
    c_ctx = controller.CreateDefaultContext()
    controller.GetInputPort("state").FixValue(c_ctx, np.r_[q, z])
    controller.GetInputPort("z_ref").FixValue(c_ctx, z)
    controller.GetInputPort("z_ref_dot").FixValue(c_ctx, z_ref_dot)
    tau = controller.GetOutputPort("control").Eval(c_ctx)
    np.testing.assert_array_equal(controller.GetOutputPort("sigma").Eval(c_ctx), np.zeros(5))
    p_ctx = plant.CreateDefaultContext()
    plant.set_state(p_ctx, q, z)
    plant.GetInputPort("control").FixValue(p_ctx, tau)
    z_dot = plant.EvalTimeDerivatives(p_ctx).CopyToVector()[8:]
    np.testing.assert_allclose(z_dot, z_ref_dot, atol=1e-9)
    # and the integral state follows e' = e_z (Eq. 36b)
    controller.GetInputPort("z_ref").FixValue(c_ctx, z - 0.1)
    np.testing.assert_allclose(controller.EvalTimeDerivatives(c_ctx).CopyToVector(),
                               np.full(5, 0.1), atol=1e-15)


def test_boundary_layer_and_sign():
    model = MobileManipulatorModel(drop_gravity=True)
    q, z, *_ = closed_loop_point(model)
    outputs = {}
    for phi in (0.0, 1.0):
        controller = SlidingModeController(model, Kd=1e-9, K=10.0, boundary_layer=phi)
        ctx = controller.CreateDefaultContext()
        controller.GetInputPort("state").FixValue(ctx, np.r_[q, z])
        controller.GetInputPort("z_ref").FixValue(ctx, z - np.array([0.5, -0.5, 2.0, 0, -2]))
        controller.GetInputPort("z_ref_dot").FixValue(ctx, np.zeros(5))
        outputs[phi] = controller.GetOutputPort("control").Eval(ctx).copy()
    # sgn gives +-10 (0 at sigma = 0), sat(sigma / 1) gives 10 sigma inside the layer
    np.testing.assert_allclose(outputs[1.0] - outputs[0.0],
                               -10 * (np.clip([0.5, -0.5, 2.0, 0, -2], -1, 1)
                                      - np.sign([0.5, -0.5, 2.0, 0, -2])), atol=1e-6)


def test_sampled_controller_holds_between_samples():
    from pydrake.systems.analysis import Simulator

    model = MobileManipulatorModel()
    controller = SlidingModeController(model, sample_period=0.01)
    simulator = Simulator(controller)
    ctx = simulator.get_mutable_context()
    q, z, *_ = closed_loop_point(model)
    controller.GetInputPort("state").FixValue(ctx, np.r_[q, z])
    controller.GetInputPort("z_ref").FixValue(ctx, z - 0.2)
    controller.GetInputPort("z_ref_dot").FixValue(ctx, np.zeros(5))
    simulator.AdvanceTo(0.005)
    held = controller.GetOutputPort("control").Eval(ctx).copy()
    simulator.AdvanceTo(0.0099)
    np.testing.assert_array_equal(controller.GetOutputPort("control").Eval(ctx), held)
    # e integrates e_z by forward Euler at each sample: 0.01 * 0.2 after the first
    e = ctx.get_discrete_state(0).value()[:5]
    np.testing.assert_allclose(e, np.full(5, 0.2 * 0.01), atol=1e-15)
    simulator.AdvanceTo(0.0101)
    assert not np.allclose(controller.GetOutputPort("control").Eval(ctx), held)


@pytest.mark.parametrize("kwargs, message", [
    (dict(Kd=-1.0), "Kd must be symmetric with positive"),
    (dict(K=[1, 2, 3]), "K must be a number, 5 numbers"),
    (dict(Lambda=[[1, 1, 0, 0, 0]] * 5), "Lambda must be diagonal"),
    (dict(boundary_layer=-0.1), "boundary_layer must be >= 0"),
    (dict(sample_period=-0.01), "sample_period must be positive"),
])
def test_controller_bad_gains(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SlidingModeController(MobileManipulatorModel(), **kwargs)


def test_smallest_singular_value_of_L():
    """The closed-form eigenvalue of L L^T against numpy's SVD of L."""
    from pathfollow_drake.common.numerics import smallest_singular_value

    rng = np.random.default_rng(21)
    for _ in range(200):
        L = rng.normal(size=(3, 5)) * rng.uniform(0.1, 10.0, size=(3, 1))
        expected = np.linalg.svd(L, compute_uv=False).min()
        assert smallest_singular_value(L @ L.T) == pytest.approx(expected, rel=1e-8)
    assert smallest_singular_value(4.0 * np.eye(3)) == pytest.approx(2.0, rel=1e-15)
    rank2 = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0], [1.0, 1.0, 0, 0, 0]])
    assert smallest_singular_value(rank2 @ rank2.T) < 1e-7


def test_sliding_mode_law_against_the_matrix_form():
    """Eq. 34 from Q*, C*, D* matrices (the law the controller calls)."""
    from pathfollow_drake.systems.controller import sliding_mode_law

    nominal = MobileManipulatorModel().with_options(drop_gravity=True,
                                                    drop_inertia_entries=[[3, 3]])
    rng = np.random.default_rng(22)
    q, z = rng.uniform(-1, 1, 8), rng.uniform(-1, 1, 5)
    z_ref, z_ref_dot, e = rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5)
    Kd, K, Lam = np.diag([200.0, 150, 100, 80, 60]), np.arange(1.0, 6.0), np.full(5, 0.3)
    sigma = z - z_ref + Lam * e
    z_dyn, z_dyn_dot = z_ref - Lam * e, z_ref_dot - Lam * (z - z_ref)
    expected = (nominal.Q_star(q) @ z_dyn_dot + nominal.C_star(q, nominal.Gbar(q) @ z) @ z_dyn
                + nominal.D_star(q) - Kd @ sigma - K * np.sign(sigma))
    for phi in (0.0, 0.2):
        tau, sig, e_z = sliding_mode_law(nominal, q, z, z_ref, z_ref_dot, e, Kd, K, Lam, phi)
        switch = np.sign(sigma) if phi == 0 else np.clip(sigma / phi, -1.0, 1.0)
        np.testing.assert_allclose(tau, expected + K * (np.sign(sigma) - switch),
                                   rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(sig, sigma, rtol=0, atol=1e-15)
        np.testing.assert_allclose(e_z, z - z_ref, rtol=0, atol=1e-15)


def test_path_source_stabilised_rate_and_d1_decay_rate():
    """s' = (T^T p' + gamma d1) / margin off the constraint; along that motion
    d1' = -gamma d1 (central difference of d1 = <T(s), p - r(s)>); gamma = 0 is Eq. 20."""
    arc = CircularArc([0.0, 0.0, 0.3], 0.5, sweep=np.pi)
    f = arc.frame(0.4)
    inward = -(f.r - np.array([0.0, 0.0, 0.3])) / 0.5
    p = f.r + 0.1 * inward + 0.05 * np.array([0, 0, 1.0]) + 0.02 * f.T  # d1 = 0.02
    p_dot = np.array([0.3, -0.2, 0.1])
    margin = 1 - 0.1 / 0.5
    for gamma in (0.0, 20.0, 150.0):
        source = BishopPathSource(arc, s0=0.4, projection_gain=gamma)
        context = source.CreateDefaultContext()
        source.GetInputPort("ee_position").FixValue(context, p)
        source.GetInputPort("ee_velocity").FixValue(context, p_dot)
        d1 = source.GetOutputPort("d1").Eval(context)[0]
        assert d1 == pytest.approx(0.02, rel=1e-12)
        # d1 moves the foot of the normal plane, not the margin: k1 d2 + k2 d3 as before
        assert source.GetOutputPort("singularity_margin").Eval(context)[0] == pytest.approx(margin)
        s_dot = source.EvalTimeDerivatives(context).CopyToVector()[0]
        assert s_dot == pytest.approx((f.T @ p_dot + gamma * 0.02) / margin, rel=1e-13)
        h = 1e-6
        d1_at = [arc.frame(0.4 + k * h * s_dot).T @ (p + k * h * p_dot - arc.frame(0.4 + k * h * s_dot).r)
                 for k in (1, -1)]
        assert (d1_at[0] - d1_at[1]) / (2 * h) == pytest.approx(-gamma * d1, abs=1e-7)
    with pytest.raises(ValueError, match="projection_gain must be >= 0"):
        BishopPathSource(arc, projection_gain=-1.0)


def test_path_source_d1_decays_exponentially():
    """A still end-effector 3 cm ahead of s on a line: d1(t) = d1(0) exp(-gamma t)."""
    from pydrake.systems.analysis import Simulator

    line = StraightLine([1, 0.1, 0.15], [1, 1, 0.05])
    p = line.frame(0.5).r + 0.1 * line.frame(0.5).N1
    source = BishopPathSource(line, s0=0.47, projection_gain=20.0)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    source.GetInputPort("ee_position").FixValue(context, p)
    source.GetInputPort("ee_velocity").FixValue(context, np.zeros(3))
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    for t in (0.01, 0.05, 0.2, 0.5):
        simulator.AdvanceTo(t)
        d1 = source.GetOutputPort("d1").Eval(context)[0]
        assert d1 == pytest.approx(0.03 * np.exp(-20.0 * t), rel=1e-6, abs=1e-11)


def test_sampled_path_source_steps_s_by_explicit_euler():
    """With a sample period h, s is a discrete state stepped by explicit Euler of the
    stabilised Eq. 20: a still end-effector 3 cm ahead of s on a line (margin 1) gives
    d1 = d1_0 (1 - gamma h)^n after n steps, exactly; the ports are those of the
    continuous source at the same s, there is no continuous state, and without s0 the
    source starts at the projection of p."""
    from pydrake.systems.analysis import Simulator

    line = StraightLine([1, 0.1, 0.15], [1, 1, 0.05])
    p = line.frame(0.5).r + 0.1 * line.frame(0.5).N1
    h, gamma = 2e-3, 20.0
    source = BishopPathSource(line, s0=0.47, projection_gain=gamma, sample_period=h)
    simulator = Simulator(source)
    context = simulator.get_mutable_context()
    assert context.num_continuous_states() == 0
    source.GetInputPort("ee_position").FixValue(context, p)
    source.GetInputPort("ee_velocity").FixValue(context, np.zeros(3))
    for k in (1, 5, 40):
        simulator.AdvanceTo(k * h + 1e-9)  # just after the k-th step (steps at 0, h, ...)
        d1 = source.GetOutputPort("d1").Eval(context)[0]
        assert d1 == pytest.approx(0.03 * (1 - gamma * h) ** (k + 1), rel=1e-10)
    continuous = BishopPathSource(line, s0=context.get_discrete_state(0).GetAtIndex(0),
                                  projection_gain=gamma)
    other = continuous.CreateDefaultContext()
    continuous.GetInputPort("ee_position").FixValue(other, p)
    for name in ("frame", "xi", "d1", "singularity_margin", "path_state"):
        np.testing.assert_array_equal(source.GetOutputPort(name).Eval(context),
                                      continuous.GetOutputPort(name).Eval(other))
    # without s0, the discrete s starts at the projection of p, as the continuous one does
    projected = BishopPathSource(line, sample_period=h)
    simulator = Simulator(projected)
    context = simulator.get_mutable_context()
    projected.GetInputPort("ee_position").FixValue(context, p)
    projected.GetInputPort("ee_velocity").FixValue(context, np.zeros(3))
    simulator.Initialize()
    assert context.get_discrete_state(0).GetAtIndex(0) == pytest.approx(0.5, abs=1e-12)
    with pytest.raises(ValueError, match="sample_period must be positive"):
        BishopPathSource(line, sample_period=0.0)


@pytest.mark.parametrize("integrator, step", [("runge_kutta3", 3e-3), ("runge_kutta5", 1e-2)])
def test_stabilised_projection_does_not_drift(integrator, step):
    """The paper's start on the velocity-controlled robot, integrated with a coarse step:
    Eq. 20 as written keeps the error the violent first 0.1 s puts into d1 (above
    1e-5 m) for good; stabilised, |d1| is below 1e-8 m after the first second."""
    from pydrake.systems.analysis import SimulatorConfig

    from pathfollow_drake import load_scenario, simulate
    from pathfollow_drake.plants import KinematicPlantConfig

    runs = {}
    for gamma in (0.0, None):
        scenario = load_scenario("paper")
        controller = scenario.controller if gamma is None else \
            dataclasses.replace(scenario.controller, projection_gain=gamma)
        scenario = dataclasses.replace(
            scenario, controller=controller, plant=KinematicPlantConfig(),
            simulator=SimulatorConfig(integration_scheme=integrator, max_step_size=step,
                                      use_error_control=False))
        runs[gamma] = simulate(scenario, duration=3.0, log_rate=100.0)
    today, stabilised = runs[0.0], runs[None]
    late = today.t >= 1.0
    print(integrator, step, "max |d1| after 1 s: Eq. 20", np.abs(today.d1[late]).max(),
          "stabilised", np.abs(stabilised.d1[late]).max())
    assert np.abs(today.d1[late]).min() > 1e-5
    assert np.abs(stabilised.d1[late]).max() < 1e-8
    # both converge to the path; the stabilised s is the true foot of the projection
    for r in runs.values():
        assert np.linalg.norm(r.e_xi[-1]) < 1e-6


# ------------------------------------------------------------------ sampling modes, live gains
LAW_MODES = [pytest.param(dict(), id="continuous"),
             pytest.param(dict(sample_period=0.01), id="sampled_hold"),
             pytest.param(dict(sample_period=0.01, hold=False), id="sampled_no_hold")]

NEW_GAINS = {"Kd": np.diag([150.0, 120.0, 90.0, 60.0, 30.0]), "K": [3.0, 4.0, 5.0, 6.0, 7.0],
             "Lambda": [0.5, 0.4, 0.3, 0.2, 0.1], "boundary_layer": 0.3}


def _controller_inputs(system, context, model):
    q, z, *_ = closed_loop_point(model)
    system.GetInputPort("state").FixValue(context, np.r_[q, z])
    system.GetInputPort("z_ref").FixValue(context, z - np.array([0.2, -0.1, 0.3, -0.2, 0.1]))
    system.GetInputPort("z_ref_dot").FixValue(context, np.array([0.5, 0.1, -0.2, 0.3, 0.0]))
    return q, z


@pytest.mark.parametrize("options", LAW_MODES)
def test_live_gain_change_acts_at_the_next_evaluation(options):
    """set_gain on a running context: the next evaluation of the law uses the new gain,
    equal to the law of a controller built with it (continuous and no-hold: the next read
    of control; hold: the next sample), one gain after the other."""
    model = MobileManipulatorModel()
    controller = SlidingModeController(model, **options)
    context = controller.CreateDefaultContext()
    _controller_inputs(controller, context, model)
    held = options.get("hold", True) and "sample_period" in options

    def law(system, ctx):
        if held:  # the sample's update: (e, held tau, held sigma)
            return system.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector(1).CopyToVector()
        return system.GetOutputPort("control").Eval(ctx).copy()

    before = law(controller, context)
    gains = {}
    for name, value in NEW_GAINS.items():
        controller.set_gain(context, name, value)
        gains[name] = value
        after = law(controller, context)
        reference = SlidingModeController(model, **gains, **options)
        ref_context = reference.CreateDefaultContext()
        _controller_inputs(reference, ref_context, model)
        np.testing.assert_array_equal(after, law(reference, ref_context), name)
        assert not np.allclose(after, before), name  # the gain really acted
        before = after


def test_no_hold_law_sees_a_gain_change_without_an_input_change():
    """The no-hold law's cached evaluation depends on the gains: after control was read,
    set_gain("Kd") changes control at once, by -(Kd_new - Kd_old) sigma (Eq. 34)."""
    model = MobileManipulatorModel()
    controller = SlidingModeController(model, Kd=200.0, sample_period=1e-3, hold=False)
    context = controller.CreateDefaultContext()
    _controller_inputs(controller, context, model)
    tau = controller.GetOutputPort("control").Eval(context).copy()
    sigma = controller.GetOutputPort("sigma").Eval(context).copy()
    controller.set_gain(context, "Kd", 250.0)
    np.testing.assert_allclose(controller.GetOutputPort("control").Eval(context),
                               tau - 50.0 * sigma, rtol=1e-12, atol=1e-9)


def test_no_hold_integral_steps_by_the_full_period():
    """The no-hold law's discrete update is e+ = e + h e_z (Eq. 36b, forward Euler), with
    e_z = z - z_ref of the inputs: checked against that closed form for a given e."""
    model = MobileManipulatorModel()
    h = 2e-3
    controller = SlidingModeController(model, sample_period=h, hold=False)
    context = controller.CreateDefaultContext()
    q, z = _controller_inputs(controller, context, model)
    e = np.array([0.01, -0.02, 0.03, -0.04, 0.05])
    context.SetDiscreteState(0, e)
    e_z = np.array([0.2, -0.1, 0.3, -0.2, 0.1])
    update = controller.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).CopyToVector()
    np.testing.assert_allclose(update, e + h * e_z, rtol=0, atol=1e-15)
    # and the law reads the sampled e: sigma = e_z + Lambda e (Eq. 35)
    np.testing.assert_allclose(controller.GetOutputPort("sigma").Eval(context),
                               e_z + 0.1 * e, rtol=0, atol=1e-15)


def test_law_modes_as_types():
    """The constructor's keywords map onto the mode types; a mode given as a type gives
    the same system; sampling given twice is refused."""
    from pathfollow_drake.systems import ContinuousLaw, SampledIntegralLaw, ZeroOrderHoldLaw

    model = MobileManipulatorModel()
    for options, kind in ((dict(), ContinuousLaw), (dict(sample_period=0.0), ContinuousLaw),
                          (dict(sample_period=0.01), ZeroOrderHoldLaw),
                          (dict(sample_period=0.01, hold=False), SampledIntegralLaw)):
        by_keywords = SlidingModeController(model, **options)
        assert type(by_keywords.mode) is kind
        mode = kind(0.01) if kind is not ContinuousLaw else kind()
        by_type = SlidingModeController(model, mode=mode)
        assert by_type.mode is not mode and by_type.sample_period == by_keywords.sample_period
        for system in (by_keywords, by_type):
            context = system.CreateDefaultContext()
            assert (context.num_continuous_states(), context.num_discrete_state_groups()) == {
                ContinuousLaw: (5, 0), ZeroOrderHoldLaw: (0, 3),
                SampledIntegralLaw: (0, 1)}[kind]
    with pytest.raises(ValueError, match="either as mode or as sample_period"):
        SlidingModeController(model, sample_period=0.01, mode=ContinuousLaw())
    with pytest.raises(ValueError, match="sample_period must be positive"):
        SlidingModeController(model, mode=SampledIntegralLaw(-1.0))


def test_live_planner_gains_act_at_the_next_evaluation():
    """Kk and the live profile's v_d, d2_d, d3_d set on a running context act at the next
    evaluation of z_ref: equal to a planner with that Kk fed the warped profile
    (x(tau) + o, r x'(tau), r^2 x''(tau)) on its desired port; with and without limits
    (limits that never bind, W = I)."""
    from pathfollow_drake.robot.limits import JointLimits, LimitOptions
    from pathfollow_drake.systems import desired_profile

    model = MobileManipulatorModel()
    q, z, line, f, xi = closed_loop_point(model)
    profile = desired_profile(xi[0] - 0.05, speed=0.1, d2=xi[1] + 0.01, d3=xi[2] - 0.02)
    loose = JointLimits(np.full(8, -np.inf), np.full(8, np.inf), np.full(5, 1e9),
                        np.full(5, np.inf), options=LimitOptions(weighting="identity"))
    tau = 0.4
    path_state = path_state_vector(f, 0.0, xi, 1.0)
    for limits in (None, loose):
        planner = KinematicPlanner(model, Kk=10.0, profile=profile, limits=limits)
        context = planner.CreateDefaultContext()
        context.SetContinuousState([tau] if limits is None else [tau, 1.0])
        planner.GetInputPort("state").FixValue(context, np.r_[q, z])
        planner.GetInputPort("path_state").FixValue(context, path_state)
        before = planner.GetOutputPort("z_ref").Eval(context).copy()
        values = {"Kk": 10.0, "v_d": 0.1, "d2_d": xi[1] + 0.01, "d3_d": xi[2] - 0.02}
        for name, value in (("Kk", 30.0), ("v_d", 0.25), ("d2_d", xi[1] + 0.03),
                            ("d3_d", xi[2] - 0.05)):
            planner.set_gain(context, name, value)
            values[name] = value
            after = planner.GetOutputPort("z_ref").Eval(context).copy()
            r = values["v_d"] / 0.1
            offsets = np.array([0.0, values["d2_d"] - (xi[1] + 0.01),
                                values["d3_d"] - (xi[2] - 0.02)])
            warped = np.r_[profile.value(tau)[:, 0] + offsets,
                           r * profile.EvalDerivative(tau, 1)[:, 0],
                           r**2 * profile.EvalDerivative(tau, 2)[:, 0]]
            reference = KinematicPlanner(model, Kk=values["Kk"])
            ref_context = reference.CreateDefaultContext()
            reference.GetInputPort("state").FixValue(ref_context, np.r_[q, z])
            reference.GetInputPort("path_state").FixValue(ref_context, path_state)
            reference.GetInputPort("desired").FixValue(ref_context, warped)
            np.testing.assert_allclose(after, reference.GetOutputPort("z_ref").Eval(ref_context),
                                       rtol=1e-12, atol=1e-13, err_msg=name)
            assert not np.allclose(after, before), name
            before = after
