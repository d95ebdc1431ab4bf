"""The controller systems in closed loop, and the paper's simulation study."""

import copy
import dataclasses
from pathlib import Path as FilePath

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from pathfollow_drake import (
    Helix,
    MobileManipulatorModel,
    MobileManipulatorPlant,
    ParametricCurve,
    PathFollowingController,
    SplinePath,
    load_scenario,
    simulate,
    simulate_many,
)
from pathfollow_drake.plants import KinematicPlantConfig
from pathfollow_drake.run import SimulationStopped
from pathfollow_drake.run.simulation import _build
from pathfollow_drake.systems import desired_profile

from motion import rate_along_motion


def variant(name="paper", **changes):
    """A named scenario with some sub-fields changed: variant(simulator={"max_step_size": ...})
    (a section given as a dict changes those fields of a copy of that section)."""
    scenario = load_scenario(name)
    for section, fields in changes.items():
        if isinstance(fields, dict):
            section_copy = copy.deepcopy(getattr(scenario, section))
            for key, value in fields.items():
                setattr(section_copy, key, value)
            fields = section_copy
        scenario = dataclasses.replace(scenario, **{section: fields})
    return scenario


TIGHT = {"integration_scheme": "runge_kutta5", "use_error_control": True, "accuracy": 1e-11,
         "max_step_size": 1e-3}


def test_theorem1_kinematic_level():
    """z = z_ref: e_xi(t) = e_xi(0) exp(-Kk t) (Eq. 28) and d1 stays 0 (Eq. 20)."""
    scenario = variant(plant=KinematicPlantConfig(), simulator=TIGHT)
    r = simulate(scenario, duration=0.08, log_rate=1000.0)
    Kk = scenario.gains.Kk[0]
    e0 = r.e_xi[0]
    assert np.linalg.norm(e0) > 0.1  # the paper's start is 0.33 m off the line
    for t in (0.005, 0.01, 0.02, 0.04, 0.08):
        i = int(np.argmin(np.abs(r.t - t)))
        predicted = e0 * np.exp(-Kk * r.t[i])
        assert np.linalg.norm(r.e_xi[i] - predicted) <= 1e-3 * np.linalg.norm(predicted)
    assert np.max(np.abs(r.d1)) < 1e-8
    # the velocity-controlled robot keeps the non-holonomic constraint (Eq. 2-3)
    h = np.gradient(r.q[:, :2], r.t, axis=0)
    lateral = -h[:, 0] * np.sin(r.q[:, 2]) + h[:, 1] * np.cos(r.q[:, 2])
    assert np.max(np.abs(lateral[5:-5])) < 1e-4 * np.max(np.abs(h))


@pytest.mark.parametrize("path_name", ["line", "helix", "spline"])
def test_z_ref_dot_is_time_derivative_of_z_ref(path_name):
    """z_ref_dot equals a central difference of z_ref along the motion (x +- h x', t +- h)."""
    path = {
        "line": None,
        "helix": Helix([1.0, 0.3, 0.2], 0.3, 0.15, 1.5),
        "spline": SplinePath([[0.9, 0.2, 0.45], [1.2, 0.4, 0.5], [1.5, 0.3, 0.6],
                              [1.8, 0.6, 0.5]]),
    }[path_name]
    scenario = variant("paper", simulator={"max_step_size": 1e-3})
    built = _build(scenario, path=path)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.set_state(built.plant.GetMyMutableContextFromRoot(context), scenario.q0)
    simulator.get_mutable_integrator().set_fixed_step_mode(True)
    simulator.get_mutable_integrator().set_maximum_step_size(1e-3)
    rate_port = built.controller.GetOutputPort("z_ref_dot")
    for t_check in (0.03, 0.2):
        simulator.AdvanceTo(t_check)
        expected = rate_port.Eval(built.controller.GetMyContextFromRoot(context)).copy()
        fd = rate_along_motion(built, context, "z_ref")
        assert np.linalg.norm(expected) > 1e-2
        np.testing.assert_allclose(expected, fd, rtol=0, atol=1e-6 * np.linalg.norm(expected))


def lyapunov_V2(r, model):
    """V2 = 1/2 e_xi^T e_xi + 1/2 sigma^T Q* sigma (Eqs. 29, 44), true Q*."""
    V1 = 0.5 * np.sum(r.e_xi**2, axis=1)
    Vs = np.array([0.5 * s @ model.Q_star(q) @ s for q, s in zip(r.q, r.sigma)])
    return V1 + Vs


def test_exact_model_without_switching_V2_decreases():
    """Exact model, K = 0 (no sgn): V2 of Eq. 44 is non-increasing, e_xi, e_z -> 0.

    Started with z(0) = z_ref(0) and e(0) = 0, so that sigma(0) = 0: then the proof of
    Theorem 2 (Eqs. 45-46) holds exactly, sigma stays 0 and V2' = -e_xi^T Kk e_xi.
    From rest (z(0) = 0) the cross term e_xi^T L e_z of V1' can be positive for a while,
    which the paper's proof does not show; that start is checked for convergence only.
    """
    model = MobileManipulatorModel()
    base = variant("paper-ideal", gains={"K": [0.0] * 5, "Lambda": [2.0] * 5},
                   simulator={"integration_scheme": "runge_kutta3", "max_step_size": 5e-4})
    # z(0) = z_ref(0): one evaluation of the planner at the initial state
    built = _build(base)
    ctx = built.diagram.CreateDefaultContext()
    built.plant.set_state(built.plant.GetMyMutableContextFromRoot(ctx), base.q0)
    z_ref0 = built.controller.GetOutputPort("z_ref").Eval(
        built.controller.GetMyContextFromRoot(ctx)).copy()
    started = dataclasses.replace(base, z0=z_ref0.tolist())
    r = simulate(started, duration=1.0, log_rate=500.0)
    V2 = lyapunov_V2(r, model)
    assert np.all(np.diff(V2) <= 1e-9 * V2[0])
    assert V2[-1] < 1e-6 * V2[0]
    # sigma stays on the surface up to the integration error of the 10 ms transient
    assert np.max(np.abs(r.sigma)) < 1e-3 * np.max(np.abs(r.z_ref))
    # from rest: e_xi and e_z still tend to zero
    r = simulate(base, duration=4.0, log_rate=100.0)
    e_xi = np.linalg.norm(r.e_xi, axis=1)
    e_z = np.linalg.norm(r.e_z, axis=1)
    print("from rest: |e_xi|", e_xi[0], e_xi[-1], "|e_z|", e_z[0], e_z[-1])
    assert e_xi[-1] < 1e-3 * e_xi[0] and e_z[-1] < 1e-3 * e_z[0]
    V2 = lyapunov_V2(r, model)
    late = r.t > 1.0
    assert np.all(np.diff(V2[late]) <= 1e-9 * V2[0])


def windowed_max(t, values, width):
    edges = np.arange(t[0], t[-1] + 1e-9, width)
    return np.array([values[(t >= a) & (t < a + width)].max() for a in edges[:-1]])


@pytest.fixture(scope="module")
def paper_result():
    """20 s of ``paper`` (read, never changed, by the tests that use it)."""
    return simulate("paper")


@pytest.mark.slow
def test_paper_scenario_converges_despite_model_errors(paper_result):
    """Theorem 2 with the paper's model errors (Sec. 7.2), 20 s."""
    r = paper_result
    e = np.linalg.norm(r.e_xi, axis=1)
    ez = np.linalg.norm(r.e_z, axis=1)
    s = r.summary
    print("paper: final |e_xi|", e[-1], "max |d1|", s["max_abs_d1"], "max |tau|", s["max_abs_tau"])
    # on the sliding surface e_z = -Lambda e decays as exp(-0.1 t) (Eq. 52) and e_xi
    # follows L e_z / Kk: from ~0.04 m at 1 s the error must be below 5e-3 at 20 s
    assert e[-1] < 5e-3
    assert e[-1] < 0.1 * e[0]
    assert ez[-1] < 0.02 * ez[0]
    assert s["max_abs_d1"] < 1e-5
    assert s["min_singularity_margin"] > 0.5 and s["min_sigma_L"] > 0.01
    half = r.t >= 10.0
    w = windowed_max(r.t[half], e[half], 2.0)
    assert np.all(np.diff(w) < 0), w
    # gravity is missing from the controller's model, yet q2 holds the 40 kg arm
    np.testing.assert_allclose(r.tau[-1, 3], 40 * 9.81, rtol=0.02)


@pytest.mark.parametrize("which", ["helix", "spline"])
def test_converges_on_helix_and_spline(which):
    path = {
        "helix": Helix([1.1, 0.4, 0.35], 0.35, 0.12, 1.0),
        "spline": SplinePath([[0.95, 0.15, 0.45], [1.3, 0.45, 0.5], [1.7, 0.4, 0.6],
                              [2.1, 0.7, 0.5], [2.5, 0.6, 0.45]]),
    }[which]
    scenario = variant("paper", gains={"Lambda": [2.0] * 5})
    r = simulate(scenario, duration=4.0, path=path, log_rate=100.0)
    e = np.linalg.norm(r.e_xi, axis=1)
    ez = np.linalg.norm(r.e_z, axis=1)
    print(which, "|e_xi|", e[0], e[-1], "|e_z|", ez[-1], r.summary["min_singularity_margin"])
    assert e[-1] < 2e-3 and e[-1] < 0.02 * e[0]
    assert ez[-1] < 0.05 * ez[0]
    assert r.summary["max_abs_d1"] < 1e-5
    assert r.xi[-1, 0] > r.xi[0, 0] + 0.3  # it moved along the path


def test_integrator_independence_paper_ideal():
    """The default RK2 at 1 ms, RK3 at 1 and 0.5 ms and RK5 at 1 ms agree on paper-ideal.

    The continuous-time sgn(sigma) chatters at the step size, so agreement is to a
    stated tolerance over the first 2 s (the violent 10 ms start included): 2.5e-4 m on
    xi (0.1 % of the initial 0.33 m error) and 2e-3 of the largest planned velocity on z
    for the third- and fifth-order runs; RK2 chatters more in z (2.2e-3 of it), its own
    bound is 3e-3."""
    runs = {}
    for name, sim in {"rk2_1ms": {"max_step_size": 1e-3},
                      "rk3_1ms": {"integration_scheme": "runge_kutta3", "max_step_size": 1e-3},
                      "rk3_0.5ms": {"integration_scheme": "runge_kutta3", "max_step_size": 5e-4},
                      "rk5_1ms": {"integration_scheme": "runge_kutta5", "max_step_size": 1e-3}}.items():
        runs[name] = simulate(variant("paper-ideal", simulator=sim), duration=2.0,
                              log_rate=50.0)
    ref = runs["rk3_0.5ms"]
    scale = np.max(np.abs(ref.z_ref))
    diffs = {name: (np.max(np.abs(r.xi - ref.xi)), np.max(np.abs(r.z - ref.z)))
             for name, r in runs.items()}
    print("max |dxi|, max |dz| against rk3 at 0.5 ms:", diffs, "max |z_ref|", scale)
    for name, (dxi, dz) in diffs.items():
        assert dxi < 2.5e-4
        assert dz < (3e-3 if name == "rk2_1ms" else 2e-3) * scale


def test_controller_drives_a_user_diagram():
    """PathFollowingController embedded in a diagram the user builds around a plant."""
    model = MobileManipulatorModel()
    path = SplinePath([[0.9, 0.2, 0.45], [1.4, 0.5, 0.5], [1.9, 0.5, 0.5]])
    q0 = np.array(load_scenario("paper").q0)
    s0 = path.project(model.ee_position(q0))
    builder = DiagramBuilder()
    plant = builder.AddSystem(MobileManipulatorPlant(model))
    ctrl = builder.AddSystem(PathFollowingController(
        model, path, s0, Kk=20.0, Lambda=2.0,
        desired=desired_profile(s0, speed=0.05, length=path.length)))
    for name in ("state", "ee_position", "ee_velocity"):
        builder.Connect(plant.GetOutputPort(name), ctrl.GetInputPort(name))
    builder.Connect(ctrl.GetOutputPort("control"), plant.GetInputPort("control"))
    log = builder.AddSystem(VectorLogSink(3, 0.05))
    builder.Connect(ctrl.GetOutputPort("e_xi"), log.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    plant.set_state(plant.GetMyMutableContextFromRoot(sim.get_mutable_context()), q0)
    sim.get_mutable_integrator().set_fixed_step_mode(True)
    sim.get_mutable_integrator().set_maximum_step_size(1e-3)
    sim.AdvanceTo(2.0)
    e = np.linalg.norm(log.FindLog(sim.get_context()).data(), axis=0)
    assert e[-1] < 0.05 * e[0]


def test_monitor_stops_at_singularity():
    """A path through the robot's reach whose centre of curvature the end-effector
    approaches: the run stops with a message naming the singularity."""
    arc = Helix([0.95, 0.25, 0.45], 0.06, 0.0, 0.9, start_angle=np.pi)
    scenario = variant("paper-ideal", desired={"d3": -0.07},
                       simulation={"min_singularity_margin": 0.5})
    with pytest.raises(ValueError, match="singularity: 1 - k1 d2 - k2 d3"):
        simulate(scenario, duration=1.0, path=arc)


def test_sampled_controller_tracks():
    scenario = variant("paper-ideal", controller={"sample_rate": 1000.0},
                       gains={"Lambda": [2.0] * 5})
    r = simulate(scenario, duration=3.0, log_rate=100.0)
    e = np.linalg.norm(r.e_xi, axis=1)
    assert e[-1] < 0.02 * e[0]
    # the control is held between samples: piecewise constant at 1 kHz
    assert r.summary["max_abs_d1"] < 1e-5


def test_desired_profile_stops_smoothly_at_the_end():
    traj = desired_profile(0.2, speed=0.1, length=1.0, stop_time=2.0)
    t = np.linspace(0, traj.end_time() + 2, 2001)
    s = np.array([traj.value(x)[0, 0] for x in t])
    v = np.array([traj.EvalDerivative(x, 1)[0, 0] for x in t])
    a = np.array([traj.EvalDerivative(x, 2)[0, 0] for x in t])
    assert s[0] == pytest.approx(0.2) and s[-1] == pytest.approx(1.0, abs=1e-12)
    assert np.all(np.diff(s) >= -1e-15) and s.max() <= 1.0 + 1e-12
    assert v[0] == pytest.approx(0.1) and abs(v[-1]) < 1e-12
    assert np.max(np.abs(np.diff(a))) < 1e-3  # continuous acceleration (C2)
    # the cruise lasts (0.8 - 0.1) / 0.1 = 7 s, then 2 s of braking
    assert traj.end_time() == pytest.approx(7.0 + 2.0 + 1.0)


def test_scenario_file_with_its_own_robot(tmp_path):
    """A scenario YAML naming another robot (relative to the YAML) and its parts."""
    import shutil

    data = tmp_path / "robots"
    data.mkdir()
    shutil.copy(__import__("pathlib").Path(__file__).parent / "data" / "mm_four_joint_arm.urdf",
                data / "four.urdf")
    yaml_file = tmp_path / "four.yaml"
    yaml_file.write_text("""
name: four-joint
model_file: robots/four.urdf
robot: {base_body: base, wheel_joints: [right_drive, left_drive],
        arm_joints: [yaw, shoulder, elbow, wrist], end_effector_frame: tool}
q0: [0, 0, 0, 0, 0, 0.3, 0.6, -1.2, 0.0]
z0: [0, 0, 0, 0, 0, 0]
path: {type: StraightLine, r0: [0.8, 0.1, 0.5], direction: [1, 0.3, 0]}
gains: {Kk: [20, 20, 20], Kd: [50, 50, 50, 50, 50, 50], K: [1, 1, 1, 1, 1, 1],
        Lambda: [2, 2, 2, 2, 2, 2]}
nominal: {overrides: [{body: a3, mass: 4.0}]}
simulation: {plant: kinematic}
""")
    scenario = load_scenario(str(yaml_file))
    assert scenario.model_file == str((data / "four.urdf").resolve())
    r = simulate(scenario, duration=0.3, log_rate=100.0)
    assert r.q.shape[1] == 9 and r.z.shape[1] == 6
    e = np.linalg.norm(r.e_xi, axis=1)
    assert e[-1] < 0.01 * e[0]  # Theorem 1 at Kk = 20 over 0.3 s: exp(-6) = 0.0025


def test_build_diagram_starts_at_the_scenario_state():
    from pathfollow_drake import build_diagram, configure_integrator

    scenario = load_scenario("paper")
    diagram = build_diagram(scenario)
    simulator = Simulator(diagram)
    plant = diagram.GetSubsystemByName("plant")
    context = plant.GetMyContextFromRoot(simulator.get_context())
    np.testing.assert_array_equal(plant.GetOutputPort("state").Eval(context),
                                  np.r_[scenario.q0, scenario.z0])
    integrator = configure_integrator(simulator, scenario)
    assert integrator.get_fixed_step_mode() and integrator.get_maximum_step_size() == 1e-3
    simulator.AdvanceTo(0.01)  # and it runs
    ctrl = diagram.GetSubsystemByName("path_following_controller")
    xi = ctrl.GetOutputPort("xi").Eval(ctrl.GetMyContextFromRoot(simulator.get_context()))
    assert xi[0] > 0


def test_simulate_many_equals_serial_runs_in_order():
    """Runs in worker processes give the same numbers as the same runs here, in the
    order of the items."""
    items = ["paper", variant("paper-ideal", gains={"K": [0.0] * 5})]
    serial = [simulate(item, duration=0.1, log_rate=500.0) for item in items]
    parallel = simulate_many(items, duration=0.1, processes=2, log_rate=500.0)
    here = simulate_many(items, duration=0.1, processes=1, log_rate=500.0)
    for mine, theirs in zip(serial, here):
        np.testing.assert_array_equal(theirs.tau, mine.tau)
    assert [r.summary["scenario"] for r in parallel] == ["paper", "paper-ideal"]
    for mine, theirs in zip(serial, parallel):
        for name in ("t", "q", "z", "e_xi", "tau", "sigma"):
            np.testing.assert_array_equal(getattr(theirs, name), getattr(mine, name))
    # the items differ (model errors and K = 10 against the exact model and K = 0), so
    # the order is checked, not assumed
    assert not np.allclose(parallel[0].tau, parallel[1].tau)


def test_simulate_many_with_a_path_of_your_own():
    """A spline path goes to the workers by pickle and gives the same run as here."""
    spline = SplinePath([[0.95, 0.15, 0.45], [1.3, 0.45, 0.5], [1.7, 0.4, 0.6]])
    item = variant("paper-ideal", gains={"Lambda": [2.0] * 5})
    mine = simulate(item, duration=0.1, path=spline)
    theirs = simulate_many([item, item], duration=0.1, processes=2, path=spline)
    for result in theirs:
        np.testing.assert_array_equal(result.e_xi, mine.e_xi)
        np.testing.assert_array_equal(result.tau, mine.tau)
    # a curve of a lambda goes by cloudpickle; one holding a generator cannot go at all
    curve = ParametricCurve(lambda u: np.array([u, 0.1 * u, 0.2 + 0.0 * u]), (0.0, 2.0))
    mine = simulate(item, duration=0.1, path=curve)
    theirs = simulate_many([item], duration=0.1, processes=2, path=curve)
    np.testing.assert_array_equal(theirs[0].e_xi, mine.e_xi)
    gen = (k for k in range(3))
    held = ParametricCurve(lambda u: np.array([u, 0.1 * u, 0.2 + 0.0 * u]) if gen else None,
                           (0.0, 2.0))
    with pytest.raises(ValueError, match="cannot be sent to worker processes"):
        simulate_many([item, item], duration=0.1, processes=2, path=held)


def test_simulate_many_errors_name_the_item():
    with pytest.raises(ValueError, match="unknown scenario 'no-such-scenario'"):
        simulate_many(["paper", "no-such-scenario"], duration=0.1)
    with pytest.raises(ValueError, match="processes must be a positive integer"):
        simulate_many(["paper"], processes=0)
    with pytest.raises(ValueError, match="duration must be positive"):
        simulate_many(["paper"], duration=-1.0)
    # a run that stops in its worker: the margin of a straight line is 1 < 1.5
    stopped = variant("paper-ideal", simulation={"min_singularity_margin": 1.5})
    with pytest.raises(SimulationStopped, match=r"scenario 1 \('paper-ideal'\): singularity"):
        simulate_many(["paper", stopped], duration=0.1, processes=2)


def test_line_arc_line_from_yaml_converges(tmp_path):
    """The named chain scenario, written out as a YAML file and run from it, through the
    arc: after the 1 s transient the end-effector stays within 5 mm of the path (its
    distance to the closest point, by global projection of the logged positions)."""
    from pydrake.common.yaml import yaml_dump, yaml_load

    from pathfollow_drake.paths import Chain

    named = FilePath(__file__).parents[1] / "pathfollow_drake" / "scenario" / "scenarios.yaml"
    file = tmp_path / "line_arc_line.yaml"
    file.write_text(yaml_dump(yaml_load(filename=str(named))["line-arc-line"]))
    r = simulate(str(file), duration=7.0, log_rate=50.0)
    assert r.summary["scenario"] == "line-arc-line"
    assert isinstance(r.path, Chain) and len(r.path.pieces) == 3
    arc_end = 0.2 + 0.3 * np.pi / 2
    assert r.xi[-1, 0] > arc_end + 0.05  # through the arc and onto the last line
    after = r.t >= 1.0
    distance = [np.linalg.norm(p - r.path.frame(r.path.project(p)).r) for p in r.p[after]]
    print("line-arc-line: max distance after 1 s", max(distance), "e_xi", r.e_xi[-1])
    assert max(distance) < 5e-3
    assert np.linalg.norm(r.e_xi[-1]) < 5e-3
    assert r.summary["max_abs_d1"] < 1e-5


def test_z_ref_dot_is_exact_off_the_projection():
    """With s moved 5 mm off the foot of the projection (d1 = -5 mm), the stabilised
    s' = (T^T p' + gamma d1) / margin differs from Eq. 20 by 0.1 m/s, and z_ref_dot is
    still a central difference of z_ref along the motion."""
    scenario = variant("paper", simulator={"max_step_size": 1e-3})
    built = _build(scenario)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.set_state(built.plant.GetMyMutableContextFromRoot(context), scenario.q0)
    simulator.get_mutable_integrator().set_fixed_step_mode(True)
    simulator.get_mutable_integrator().set_maximum_step_size(1e-3)
    simulator.AdvanceTo(0.2)
    source = built.controller.path_source
    source_context = source.GetMyMutableContextFromRoot(context)
    s = source_context.get_continuous_state_vector()[0]
    source_context.SetContinuousState([s + 0.005])
    ctrl_context = built.controller.GetMyContextFromRoot(context)
    d1 = built.controller.GetOutputPort("d1").Eval(ctrl_context)[0]
    assert d1 == pytest.approx(-0.005, abs=1e-6)
    assert source.projection_gain * abs(d1) == pytest.approx(0.1, rel=1e-3)
    expected = built.controller.GetOutputPort("z_ref_dot").Eval(ctrl_context).copy()
    fd = rate_along_motion(built, context, "z_ref")
    np.testing.assert_allclose(expected, fd, rtol=0, atol=1e-6 * np.linalg.norm(expected))


@pytest.mark.slow
def test_stabilised_projection_keeps_the_papers_results(paper_result):
    """20 s of `paper` with Eq. 20 as written and stabilised: d1 drifts past 1e-6 m
    without, stays below 1e-8 m over the last 10 s with; the summary results and
    e_xi over the last 10 s move by less than 1e-6."""
    written = simulate(variant("paper", controller={"projection_gain": 0.0}))
    stabilised = paper_result
    late = written.t >= 10.0
    print("paper max |d1| over the last 10 s: Eq. 20", np.abs(written.d1[late]).max(),
          "stabilised", np.abs(stabilised.d1[late]).max())
    assert np.abs(written.d1[-1]) > 1e-6
    assert np.abs(stabilised.d1[late]).max() < 1e-8
    for name in ("s0", "final_e_xi", "final_e_z_norm", "max_abs_tau", "min_singularity_margin",
                 "min_sigma_L"):
        np.testing.assert_allclose(stabilised.summary[name], written.summary[name], rtol=0,
                                   atol=1e-6, err_msg=name)
    np.testing.assert_allclose(stabilised.e_xi[late], written.e_xi[late], rtol=0, atol=1e-6)
