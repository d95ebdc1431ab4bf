"""The tool's orientation along the path: the Bishop frame's rate, the SO(3) error and its
rate, the stacked task's exponential decay, the vendor-style robot holding its tool, and
the refusal of a robot with too few rates."""

import dataclasses
import warnings
from pathlib import Path as FilePath

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator, SimulatorConfig
from scipy.spatial.transform import Rotation

from pathfollow_drake import (
    Chain,
    CircularArc,
    Helix,
    KinematicPlanner,
    OrientationConfig,
    ParametricCurve,
    SplinePath,
    StraightLine,
    load_scenario,
    simulate,
)
from pathfollow_drake.plants import ContactPlantConfig, DynamicPlantConfig, KinematicPlantConfig
from pathfollow_drake.robot import MobileManipulatorModel
from pathfollow_drake.run.simulation import _build
from pathfollow_drake.scenario import make_path
from pathfollow_drake.systems import AxisOrientation, FullOrientation
from pathfollow_drake.systems.planner import kernels as plan_kernels
from pathfollow_drake.systems.planner import orientation_kernels

from motion import rate_along_motion

DATA = FilePath(__file__).parent / "data"
HELIX_TOOL = DATA / "vendor_mobile_manipulator_helix_tool.yaml"
LINE_DOWN = DATA / "vendor_mobile_manipulator_line_down.yaml"
TIGHT = {"integration_scheme": "runge_kutta5", "use_error_control": True, "accuracy": 1e-12,
         "max_step_size": 1e-3}


def vee(S):
    """The vector of a (nearly) skew-symmetric 3x3 matrix."""
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


PATHS = {
    "line": lambda: StraightLine([1.0, 0.1, 0.15], [1.0, 1.0, 0.05], length=2.0),
    "arc": lambda: CircularArc(center=[1.0, 0.5, 0.6], radius=0.8, normal=[0.2, 0.1, 1.0],
                               sweep=3.0),
    "helix": lambda: Helix(center=[1.1, 0.45, 0.3], radius=0.25, pitch=0.5, turns=1.5),
    # between its table's nodes a tabulated frame is one RK4 step of the transport from the
    # node to the left, whose rate is N' = -T (T'^T N) to O(h^4 k^5): with the default
    # table (steps of at most 5 cm and 0.02 rad) to 2e-7 1/m, with 5 mm steps to 1e-9
    "spline": lambda: SplinePath([[0, 0, 0.5], [1, 0.5, 0.6], [2, 0, 0.7], [3, 1, 0.5]],
                                 frame_step=0.005),
    # a user curve with its derivatives (without them they are central differences)
    "user_curve": lambda: ParametricCurve(
        lambda u: np.array([np.cos(u), np.sin(u), 0.1 * u**2]), (0.0, 3.0),
        dr=lambda u: np.array([-np.sin(u), np.cos(u), 0.2 * u]),
        ddr=lambda u: np.array([-np.cos(u), -np.sin(u), 0.2]),
        dddr=lambda u: np.array([np.sin(u), -np.cos(u), 0.0]), frame_step=0.005),
    "chain": lambda: Chain([0.2, -0.1, 0.4], [1.0, 0.5, 0.1], [
        Chain.Line(0.3), Chain.Arc(0.4, 1.2, "left"),
        {"type": "Helix", "radius": 0.3, "pitch": 0.15, "turns": 0.5, "turn": "right"},
        Chain.Arc(0.25, 0.8, "up")]),
}


@pytest.mark.parametrize("name", list(PATHS))
def test_bishop_frame_turns_at_s_rate_times_k1_N2_minus_k2_N1(name):
    """``d/ds [T N1 N2] = [b]x [T N1 N2]`` with ``b = k1 N2 - k2 N1`` (no spin about T):
    the central difference of the frame along s, to 1e-8; and ``db/ds`` (the kernel's
    ``k1' N2 - k2' N1``) against the central difference of ``b``, to 1e-6."""
    path = PATHS[name]()
    h = 1e-5
    checked = 0
    for s in np.linspace(0.05, path.length - 0.05, 23):
        if any(abs(s - jump[0]) < 3 * h for jump in path.curvature_jumps):
            continue  # b jumps where the curvature does (a chain's joints)
        frame = path.frame_vector(s)
        R = orientation_kernels.frame_rotation(frame)
        R_plus = orientation_kernels.frame_rotation(path.frame_vector(s + h))
        R_minus = orientation_kernels.frame_rotation(path.frame_vector(s - h))
        # per unit length along the curve itself (the chord, to h^2 k^2 / 24): a
        # tabulated arc length (a spline's) differs from it by about 1e-6
        chord = np.linalg.norm(path.position(s + h) - path.position(s - h))
        Omega = (R_plus - R_minus) / chord @ R.T
        b = plan_kernels.bishop_angular_velocity(frame)
        np.testing.assert_allclose(vee(Omega), b, rtol=0, atol=1e-8)
        assert np.allclose(Omega + Omega.T, 0.0, atol=1e-8)
        assert abs(b @ frame[3:6]) < 1e-12  # no spin about the tangent
        b_fd = (plan_kernels.bishop_angular_velocity(path.frame_vector(s + h))
                - plan_kernels.bishop_angular_velocity(path.frame_vector(s - h))) / (2 * h)
        np.testing.assert_allclose(plan_kernels.bishop_angular_velocity_rate(frame), b_fd,
                                   rtol=0, atol=1e-6)
        checked += 1
    assert checked >= 15
    if name != "line":
        assert np.linalg.norm(plan_kernels.bishop_angular_velocity(path.frame_vector(0.3))) > 0.5


def test_rotation_log_against_scipy_at_every_angle():
    """``rotation_log`` equals scipy's rotation vector, near 0, at pi/2 and near pi."""
    rng = np.random.default_rng(3)
    for angle in (0.0, 1e-9, 1e-4, 0.3, np.pi / 2, 3.0, np.pi - 1e-7):
        axis = rng.standard_normal(3)
        vector = angle * axis / np.linalg.norm(axis)
        R = Rotation.from_rotvec(vector).as_matrix()
        np.testing.assert_allclose(orientation_kernels.rotation_log(R), vector, rtol=0, atol=1e-9)


def _logged_run(path_name):
    """A short run of the package's robot (dynamic plant, so z is not z_ref) along a
    helix, a spline or a chain with an arc: its model, path, logs and gamma."""
    path = {
        "helix": Helix([1.0, 0.3, 0.2], 0.3, 0.15, 1.5),
        "spline": SplinePath([[0.9, 0.2, 0.45], [1.2, 0.4, 0.5], [1.5, 0.3, 0.6],
                              [1.8, 0.6, 0.5]]),
        "chain": None,  # line-arc-line
    }[path_name]
    scenario = load_scenario("line-arc-line" if path is None else "paper")
    result = simulate(scenario, duration=0.6, path=path)
    model = MobileManipulatorModel(None, config=scenario.robot)
    return model, result.path, result, scenario.controller.projection_gain


@pytest.mark.parametrize("path_name", ["helix", "spline", "chain"])
def test_orientation_rate_equals_finite_differences_along_a_logged_run(path_name):
    """At logged states of a run, the kernel's rate of the orientation error (from
    ``w_E = Jw Gbar z`` and the frame's ``s' (k1 N2 - k2 N1)``, ``s'`` of Eq. 20) equals
    the central difference of the error along the motion (``q +- h Gbar z``,
    ``s +- h s'``), to 1e-6: full and axis tasks, in the path's frame and the world's."""
    model, path, r, gamma = _logged_run(path_name)
    R_rel = Rotation.from_rotvec([0.3, -0.5, 0.2]).as_matrix()
    tasks = [FullOrientation(gain=5.0, on_path=True, relative=R_rel),
             FullOrientation(gain=5.0, on_path=False, relative=R_rel),
             AxisOrientation(gain=5.0, on_path=True, axis=np.array([1.0, 0.0, 0.0]),
                             direction=np.array([0.2, 0.6, -0.7])),
             AxisOrientation(gain=5.0, on_path=False, axis=np.array([0.0, 1.0, 1.0]),
                             direction=np.array([0.0, 0.0, -1.0]))]
    h = 1e-6
    largest = 0.0
    for k in range(5, len(r.t), max(1, len(r.t) // 12)):
        q, z, s, d1 = r.q[k], r.z[k], r.xi[k, 0], r.d1[k]
        _, Jw, Jv, Gb = model.kinematics(q)
        frame = path.frame_vector(s)
        margin = 1.0 - frame[12] * r.xi[k, 1] - frame[13] * r.xi[k, 2]
        s_dot = plan_kernels.s_rate(frame, Jv @ Gb @ z, d1, margin, gamma)  # Eq. 20
        qdot = Gb @ z
        for task in tasks:
            v = task.vector()
            y, G, _, _ = plan_kernels.orientation_error(model.ee_rotation(q), frame, v)
            rate, _ = plan_kernels.orientation_rate(y, G, model.ee_rotation(q), frame, v,
                                                    Jw @ Gb @ z, s_dot)
            ends = [plan_kernels.orientation_error(model.ee_rotation(q + sign * h * qdot),
                                                   path.frame_vector(s + sign * h * s_dot), v)[0]
                    for sign in (1.0, -1.0)]
            fd = (ends[0] - ends[1]) / (2 * h)
            np.testing.assert_allclose(rate, fd, rtol=0, atol=1e-6)
            largest = max(largest, np.abs(rate).max())
    assert largest > 0.1  # the errors really move


def _vendor(file, plant, **changes):
    scenario = load_scenario(str(file))
    return dataclasses.replace(scenario, plant=plant, **changes)


def _quiet_simulate(scenario, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(scenario, **kwargs)


@pytest.mark.parametrize("file, frame", [(LINE_DOWN, "world"), (HELIX_TOOL, "path"),
                                         (LINE_DOWN, "axis")])
def test_kinematic_plant_orientation_error_decays_as_exp_minus_Ko_t(file, frame):
    """z = z_ref, no limit in the plan: the orientation angle is ``e_R(0) exp(-Ko t)``
    to 1e-6 relative (a tight RK5), the position error ``e_xi(0) exp(-Kk t)`` as
    Theorem 1 says, in the world's frame and the path's (which turns along the helix);
    for an axis task the error is the cross product of the two axes, ``sin(e_R)``."""
    scenario = _vendor(file, KinematicPlantConfig(), simulator=SimulatorConfig(**TIGHT))
    scenario.limits.enforce = False
    if frame == "axis":  # the gripper's x axis down, its spin free
        scenario.orientation = OrientationConfig(mode="axis", frame="world", axis=[1, 0, 0],
                                                 direction=[0, 0, -1], gain=5.0)
    if frame == "path":  # the held rotation turned by 0.2 rad: an initial error
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = MobileManipulatorModel(scenario.model_file, config=scenario.robot)
        curve = make_path(scenario.path)
        q0 = np.asarray(scenario.q0)
        R_F = orientation_kernels.frame_rotation(curve.frame_vector(curve.project(model.ee_position(q0))))
        R_rel = R_F.T @ model.ee_rotation(q0) @ Rotation.from_rotvec([0.2, 0.0, 0.0]).as_matrix()
        rpy = RollPitchYaw(RotationMatrix(R_rel)).vector().tolist()
        scenario.orientation = dataclasses.replace(scenario.orientation, from_initial=False,
                                                   rpy=rpy)
    r = _quiet_simulate(scenario, duration=0.5, log_rate=1000.0)
    Ko, Kk = scenario.orientation.gain, scenario.gains.Kk
    assert r.e_R[0] > 0.09  # 5.8 and 11.5 degrees
    if frame == "axis":
        predicted = np.arcsin(np.sin(r.e_R[0]) * np.exp(-Ko * r.t))
    else:
        predicted = r.e_R[0] * np.exp(-Ko * r.t)
    np.testing.assert_allclose(r.e_R, predicted, rtol=1e-6, atol=0)
    e0 = r.e_xi[0]
    for i in range(0, len(r.t), 50):
        expected = e0 * np.exp(-Kk * r.t[i])
        assert np.linalg.norm(r.e_xi[i] - expected) <= 1e-6 * np.linalg.norm(e0)
    assert r.summary["final_e_R"] == pytest.approx(predicted[-1], rel=1e-6)


def _within_limits(r, tol_rate=1.01):
    lim = r.limits
    assert np.all(r.q >= lim.lower - 1e-3) and np.all(r.q <= lim.upper + 1e-3)
    assert np.all(np.abs(r.z) <= tol_rate * lim.velocity)
    assert np.all(np.abs(r.tau) <= lim.effort)


#: the Fetch-style file has no caster: on the contact plant a front one touching the
#: floor and a rear one lifted 3 mm (as in the vendor files' contact tests)
CASTERS = [[0.2, 0.0, 0.03, 0.0], [-0.2, 0.0, 0.03, 0.003]]


@pytest.mark.slow
@pytest.mark.parametrize("file", [HELIX_TOOL, LINE_DOWN], ids=["helix_tool", "line_down"])
@pytest.mark.parametrize("plant", ["kinematic", "dynamic", "contact"])
def test_vendor_robot_holds_its_tool_along_a_helix_and_a_line(file, plant):
    """The 10-rate vendor-style robot with every limit of its file enforced: on the
    kinematic plant, on the dynamic one with the scenario's model errors (no joint
    damping, a heavier gripper) and on Drake's contact physics (the law at its 1 ms step,
    the velocity feedback implicit in the actuators), position below 5 mm and
    orientation below 1 degree after the first second, every stop, rate and effort
    kept."""
    if plant == "contact":
        base = load_scenario(str(file))
        scenario = _vendor(
            file, ContactPlantConfig(casters=CASTERS),
            controller=dataclasses.replace(base.controller, sample_rate=1000.0, hold=False),
            simulator=SimulatorConfig(integration_scheme="explicit_euler",
                                      max_step_size=1e-3, use_error_control=False))
    else:
        kind = KinematicPlantConfig() if plant == "kinematic" else DynamicPlantConfig()
        scenario = _vendor(file, kind)
    r = _quiet_simulate(scenario, duration=2.0)
    after = r.t >= 1.0
    assert np.linalg.norm(r.e_xi[after], axis=1).max() < 5e-3
    assert np.degrees(r.e_R[after].max()) < 1.0
    _within_limits(r)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = MobileManipulatorModel(scenario.model_file, config=scenario.robot)
    # the logged angle is the angle of R_d^T R_E
    angle = Rotation.from_matrix(r.R_d[-1].T @ model.ee_rotation(r.q[-1])).magnitude()
    assert angle == pytest.approx(r.e_R[-1], abs=1e-9)


@pytest.mark.parametrize("offset", [0.0, 0.005], ids=["on", "off_projection"])
def test_stacked_z_ref_dot_is_the_time_derivative_of_z_ref(offset):
    """With the orientation rows (path frame, along the helix) z_ref_dot equals the
    central difference of z_ref along the closed loop's motion (x +- h x', t +- h): the
    rates of ``Jw Gbar``, of the frame's ``k1 N2 - k2 N1`` and of the SO(3) error; also
    with s moved 5 mm off the foot of the projection (the rows' ``gamma d1 / margin``
    terms)."""
    scenario = _vendor(HELIX_TOOL, DynamicPlantConfig())
    scenario.limits.enforce = False  # no active set to switch
    scenario.orientation = dataclasses.replace(scenario.orientation, from_initial=False,
                                               rpy=[0.1, 1.2, -0.3])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        built = _build(scenario)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.set_state(built.plant.GetMyMutableContextFromRoot(context), scenario.q0)
    simulator.AdvanceTo(0.05)
    if offset:
        source_context = built.controller.path_source.GetMyMutableContextFromRoot(context)
        s = source_context.get_continuous_state_vector()[0]
        source_context.SetContinuousState([s + offset])
        d1 = built.controller.GetOutputPort("d1").Eval(
            built.controller.GetMyContextFromRoot(context))[0]
        assert d1 == pytest.approx(-offset, abs=5e-4)  # a curved path: about the offset
    expected = built.controller.GetOutputPort("z_ref_dot").Eval(
        built.controller.GetMyContextFromRoot(context)).copy()
    fd = rate_along_motion(built, context, "z_ref")
    assert np.linalg.norm(expected) > 1e-1
    np.testing.assert_allclose(expected, fd, rtol=0, atol=1e-6 * np.linalg.norm(expected))


def test_package_robot_refuses_a_full_orientation_with_one_line():
    """The package's robot has 5 rates for the 6 rows of a full task: refused before the
    run, naming both counts; an axis task (5 rows) passes the count."""
    scenario = load_scenario("paper")
    scenario.orientation = OrientationConfig(mode="full")
    with pytest.raises(ValueError) as err:
        simulate(scenario, duration=0.01)
    message = str(err.value)
    assert "\n" not in message
    assert "needs 6 rates" in message and "has 5" in message
    model = MobileManipulatorModel()
    with pytest.raises(ValueError, match="needs 6 rates"):
        KinematicPlanner(model, orientation=FullOrientation(gain=1.0, on_path=False))
    OrientationConfig(mode="axis").check(model.nz)  # 5 rows, 5 rates


@pytest.mark.parametrize("field, value, words", [
    ("mode", "roll", "orientation.mode"), ("frame", "tool", "orientation.frame"),
    ("gain", 0.0, "orientation.gain"), ("rpy", [0.0, 1.0], "orientation.rpy")])
def test_bad_orientation_section_is_refused_naming_the_field(field, value, words):
    config = dataclasses.replace(OrientationConfig(), **{field: value})
    with pytest.raises(ValueError, match=words):
        config.check()


def test_rank_loss_of_the_stacked_task_stops_the_run_naming_it():
    """The package's robot asked to turn its tool's z axis vertical: its arm tilts the
    tool about one horizontal axis only (q3's), so the two rows of the axis task have
    rank 1 and the stacked task rank 4 of 5, and the run stops as a rank loss does,
    naming the stacked task."""
    scenario = load_scenario("paper")
    scenario.plant = KinematicPlantConfig()
    scenario.orientation = OrientationConfig(mode="axis", frame="world", axis=[0, 0, 1],
                                             direction=[0, 0, 1])
    with pytest.raises(ValueError, match=r"the stacked task \[L; L_o\].* lost rank") as err:
        simulate(scenario, duration=0.1)
    assert "\n" not in str(err.value)


def test_run_writes_the_orientation_logs_and_summary(tmp_path, capsys):
    """``pathfollow-drake run`` on the line-pointing-down scenario: log.npz has ``e_R``
    and ``R_d``, summary.json the final and largest-after-transient angle (those of the
    logs), and the last line says the final angle in degrees."""
    import json

    from pathfollow_drake.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert main(["run", "--scenario", str(LINE_DOWN), "--duration", "0.4",
                     "--out", str(tmp_path / "run")]) == 0
    log = np.load(tmp_path / "run" / "log.npz")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert log["e_R"].shape == (len(log["t"]),) and log["R_d"].shape == (len(log["t"]), 3, 3)
    np.testing.assert_allclose(log["R_d"][-1] @ log["R_d"][-1].T, np.eye(3), atol=1e-12)
    assert summary["final_e_R"] == log["e_R"][-1]
    assert summary["max_e_R_after_transient"] == log["e_R"][log["t"] >= 0.2].max()
    last = capsys.readouterr().out.strip().splitlines()
    assert f"final e_R = {np.degrees(log['e_R'][-1]):.3g} deg" in "\n".join(last[-2:])
