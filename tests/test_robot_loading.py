"""A vendor-style robot file loaded as it is: lenient parsing, the added planar base
joint, wheels off the base origin, locked joints, limits and damping read from the file."""

import logging
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, JacobianWrtVariable, PlanarJoint

from pathfollow_drake import load_scenario, simulate
from pathfollow_drake.robot import MobileManipulatorModel, ModelFileWarning, RobotConfig
from pathfollow_drake.robot.limits import JointLimitOverride, LimitsConfig, resolve_limits

from derivation import gbar

DATA = Path(__file__).parent / "data"
VENDOR = DATA / "vendor_mobile_manipulator.urdf"
ARM = ["torso_lift_joint", "shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint",
       "elbow_flex_joint", "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]
WHEELS = ["r_wheel_joint", "l_wheel_joint"]
EXTRA = ["head_pan_joint", "head_tilt_joint", "bellows_joint", "r_gripper_finger_joint",
         "l_gripper_finger_joint"]
CONFIG = RobotConfig(base_body="base_link", wheel_joints=WHEELS, arm_joints=ARM,
                     end_effector_frame="gripper_link")
LOCKED = {"head_tilt_joint": 0.3, "bellows_joint": 0.1}


def xml_joints(path=VENDOR):
    """The file's joints as the XML has them: name -> element."""
    return {j.get("name"): j for j in ET.parse(path).getroot().findall("joint")}


def xyz(element, tag="origin", attr="xyz"):
    node = element.find(tag)
    return np.array([float(v) for v in node.get(attr).split()])


def load(path=VENDOR, **config_fields):
    fields = dict(base_body="base_link", wheel_joints=WHEELS, arm_joints=ARM,
                  end_effector_frame="gripper_link")
    fields.update(config_fields)
    with pytest.warns(ModelFileWarning, match="triangle inequality"):
        return MobileManipulatorModel(path, config=RobotConfig(**fields))


@pytest.fixture(scope="module")
def vendor():
    with pytest.warns(ModelFileWarning) as record:
        model = MobileManipulatorModel(VENDOR, config=CONFIG)
    assert len(record) == 1
    return model


@pytest.fixture(scope="module")
def vendor_locked():
    with pytest.warns(ModelFileWarning):
        return MobileManipulatorModel(VENDOR, config=RobotConfig(
            base_body="base_link", wheel_joints=WHEELS, arm_joints=ARM,
            end_effector_frame="gripper_link", locked_joints=LOCKED))


def variant(tmp_path, old, new, count=1):
    text = VENDOR.read_text()
    assert text.count(old) == count, old
    path = tmp_path / "variant.urdf"
    path.write_text(text.replace(old, new))
    return path


def test_the_five_points_of_a_vendor_file(vendor):
    """The file loads without edits from the four names alone."""
    # 1. lenient parsing: one warning naming the file and the repaired inertia; strict
    #    parsing refuses the file in one line
    with pytest.warns(ModelFileWarning) as record:
        MobileManipulatorModel(VENDOR, config=CONFIG)
    assert len(record) == 1
    message = str(record[0].message)
    assert str(VENDOR) in message and "triangle inequality" in message and "\n" not in message
    with pytest.raises(ValueError, match="cannot parse model file") as err:
        MobileManipulatorModel(VENDOR, config=CONFIG, strict=True)
    assert "\n" not in str(err.value)
    # 2. fixed root: the planar joint is added
    assert vendor._loaded.base_joint_added and isinstance(vendor.base_joint, PlanarJoint)
    assert (vendor.nq, vendor.nz) == (13, 10)
    # 3. the joints that are neither wheels nor arm are locked at 0 (inside their limits)
    assert vendor.locked_joints == {name: 0.0 for name in EXTRA}
    # 4. the axle 1.3 mm ahead of the base origin: P under its midpoint, on the floor
    joints = xml_joints()
    right, left = xyz(joints["r_wheel_joint"]), xyz(joints["l_wheel_joint"])
    radius = float(ET.parse(VENDOR).getroot().find(
        "link[@name='r_wheel_link']/collision/geometry/cylinder").get("radius"))
    assert right[0] == pytest.approx(0.0013, abs=1e-4)
    assert vendor.wheel_radius == radius
    assert vendor.half_track == pytest.approx((left[1] - right[1]) / 2, rel=1e-15)
    np.testing.assert_allclose(vendor.P_in_base,
                               [right[0], 0.0, right[2] - radius], rtol=0, atol=1e-15)
    # 5. the effort limits, lost by Drake without transmissions, are read from the file
    assert vendor.plant.num_actuators() == 0
    assert np.all(np.isfinite(vendor.effort_limits))


def test_added_base_joint_moves_like_a_differential_drive(vendor):
    """From the MultibodyPlant's own kinematics: equal wheel rates move the axle midpoint
    along the heading at R omega; opposite rates keep it in place and turn the heading at
    R omega / L; the wheels' lowest points do not slip."""
    plant = vendor.plant
    context = plant.CreateDefaultContext()
    joints = xml_joints()
    right, left = xyz(joints["r_wheel_joint"]), xyz(joints["l_wheel_joint"])
    p_B_mid = 0.5 * (right + left)  # in base_link, from the file
    R, L = vendor.wheel_radius, (left[1] - right[1]) / 2
    base = plant.GetBodyByName("base_link")
    world = plant.world_frame()
    rng = np.random.default_rng(21)
    q = np.r_[0.4, -0.2, 0.7, rng.uniform(-1, 1, 2), 0.2, rng.uniform(-0.5, 0.5, 7)]
    omega = 3.0

    def velocities(z):
        v = np.zeros(vendor.nq)
        v[vendor._loaded.v_index] = gbar(q[2], R, L, 8) @ z
        plant.SetPositions(context, vendor.plant_positions(q))
        plant.SetVelocities(context, v)
        J_mid = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, base.body_frame(), p_B_mid, world, world)
        w_base = plant.EvalBodySpatialVelocityInWorld(context, base).rotational()
        lowest = []
        for name in WHEELS:
            wheel = plant.GetJointByName(name).child_body()
            p_W = plant.EvalBodyPoseInWorld(context, wheel).translation() - [0, 0, R]
            p_Wo = wheel.EvalPoseInWorld(context)
            J = plant.CalcJacobianTranslationalVelocity(
                context, JacobianWrtVariable.kV, wheel.body_frame(), p_Wo.inverse() @ p_W,
                world, world)
            lowest.append(J @ v)
        return J_mid @ v, w_base, lowest

    heading = np.array([np.cos(q[2]), np.sin(q[2]), 0.0])
    v_mid, w, lowest = velocities(np.r_[omega, omega, np.zeros(8)])
    np.testing.assert_allclose(v_mid, R * omega * heading, rtol=0, atol=1e-14)
    np.testing.assert_allclose(w, 0.0, atol=1e-14)
    np.testing.assert_allclose(lowest, 0.0, atol=1e-14)
    v_mid, w, lowest = velocities(np.r_[omega, -omega, np.zeros(8)])
    np.testing.assert_allclose(v_mid, 0.0, atol=1e-14)
    np.testing.assert_allclose(w, [0.0, 0.0, R * omega / L], rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(lowest, 0.0, atol=1e-14)


def reference_plant(locked):
    """The same file built here: the extra joints welded at their locked positions and a
    planar joint at the floor point under the axle midpoint (numbers from the XML)."""
    plant = MultibodyPlant(time_step=0.0)
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)  # the repaired finger inertia, reported elsewhere
    try:
        Parser(plant).AddModels(str(VENDOR))
    finally:
        drake_log.setLevel(level)
    joints = xml_joints()
    for name in EXTRA:
        joint = plant.GetJointByName(name)
        axis = xyz(joints[name], "axis")
        position = locked.get(name, 0.0)
        if joints[name].get("type") == "prismatic":
            X_FM = RigidTransform(position * axis)
        else:
            X_FM = RigidTransform(AngleAxis(position, axis), np.zeros(3))
        F, M = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.WeldFrames(F, M, X_FM)
    right = xyz(joints["r_wheel_joint"])
    P = plant.AddFrame(FixedOffsetFrame("P", plant.GetFrameByName("base_link"),
                                        RigidTransform([right[0], 0.0, right[2] - 0.0613])))
    plant.AddJoint(PlanarJoint("planar", plant.world_frame(), P, np.zeros(3)))
    plant.Finalize()
    names = [*WHEELS, *ARM]
    index = [plant.GetJointByName("planar").velocity_start() + i for i in range(3)]
    index += [plant.GetJointByName(n).velocity_start() for n in names]
    return plant, np.array(index)


def test_Q_star_equals_an_independently_welded_plant(vendor_locked):
    assert vendor_locked.locked_joints == {**{n: 0.0 for n in EXTRA}, **LOCKED}
    plant, index = reference_plant(LOCKED)
    context = plant.CreateDefaultContext()
    joints = xml_joints()
    R = 0.0613
    L = xyz(joints["l_wheel_joint"])[1]
    rng = np.random.default_rng(22)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, 13)
        x = np.zeros(13)
        x[index] = q
        plant.SetPositions(context, x)
        M = plant.CalcMassMatrix(context)[np.ix_(index, index)]
        Gb = gbar(q[2], R, L, 8)
        expected = Gb.T @ M @ Gb
        np.testing.assert_allclose(vendor_locked.Q_star(q), expected, rtol=1e-12,
                                   atol=1e-12 * np.abs(expected).max())
    # welded at other positions, the locked bodies would sit elsewhere
    plant0, index0 = reference_plant({})
    context0 = plant0.CreateDefaultContext()
    x = np.zeros(13)
    x[index0] = q
    plant0.SetPositions(context0, x)
    M0 = plant0.CalcMassMatrix(context0)[np.ix_(index0, index0)]
    assert not np.allclose(vendor_locked.Q_star(q), Gb.T @ M0 @ Gb, rtol=1e-6)


def test_limits_equal_the_file_joint_by_joint(vendor):
    joints = xml_joints()
    lower, upper = vendor.position_limits
    np.testing.assert_array_equal(lower[:3], -np.inf)
    np.testing.assert_array_equal(upper[:3], np.inf)
    for k, name in enumerate([*WHEELS, *ARM]):
        limit = joints[name].find("limit")
        assert vendor.velocity_limits[k] == float(limit.get("velocity")), name
        assert vendor.effort_limits[k] == float(limit.get("effort")), name
        if joints[name].get("type") == "continuous":
            assert (lower[3 + k], upper[3 + k]) == (-np.inf, np.inf), name
        else:
            assert lower[3 + k] == float(limit.get("lower")), name
            assert upper[3 + k] == float(limit.get("upper")), name
    np.testing.assert_array_equal(vendor.acceleration_limits, np.inf)  # none in the file
    # the package's own robot file has no limits at all (SPEC: the paper's robot)
    own = MobileManipulatorModel()
    for limits in (*own.position_limits, own.velocity_limits, own.effort_limits,
                   own.acceleration_limits):
        assert np.all(np.isinf(limits))


@pytest.mark.parametrize("declared", [True, False], ids=["xmlns-drake", "undeclared"])
def test_acceleration_limits_come_from_drake_acceleration(tmp_path, declared):
    """``drake:acceleration`` on a URDF ``<limit>`` is the joint's acceleration limit over
    z, and the scenario's override replaces it (the planner's braking towards a stop).
    Drake reads the prefix whether or not the file declares it, and so does the package
    (the file's efforts are still read: 450 N on the lift)."""
    joints = xml_joints()
    limit = joints["torso_lift_joint"].find("limit")
    tag = f'upper="{limit.get("upper")}" velocity="{limit.get("velocity")}"'
    path = variant(tmp_path, tag, tag + ' drake:acceleration="0.25"')
    if declared:
        root = '<robot name="vendor_mobile_manipulator">'
        path.write_text(path.read_text().replace(
            root, root[:-1] + ' xmlns:drake="http://drake.mit.edu">'))
    model = load(path)
    assert model.effort_limits[2 + ARM.index("torso_lift_joint")] == 450.0
    k = 2 + ARM.index("torso_lift_joint")
    expected = np.full(model.nz, np.inf)
    expected[k] = 0.25
    np.testing.assert_array_equal(model.acceleration_limits, expected)
    header = next(line for line in model.describe().splitlines() if "velocity" in line)
    assert header.split()[-1] == "accel"
    assert "accel" not in load().describe()  # the column only where a file has a limit
    overridden = resolve_limits(model, LimitsConfig(joints=[
        JointLimitOverride("torso_lift_joint", acceleration=0.5)]))
    assert overridden.acceleration[k] == 0.5


def test_efforts_of_transmissions_come_from_drakes_actuators(tmp_path):
    """With <transmission> elements Drake creates actuators; their effort limits are used,
    and a locked joint's actuator goes with its joint."""
    joints = xml_joints()
    transmissions = "".join(
        f'<transmission name="{n}_trans"><type>transmission_interface/SimpleTransmission'
        f'</type><joint name="{n}"><hardwareInterface>EffortJointInterface</hardwareInterface>'
        f'</joint><actuator name="{n}_motor"><mechanicalReduction>1</mechanicalReduction>'
        f'</actuator></transmission>' for n in ["r_wheel_joint", "elbow_flex_joint",
                                                "head_pan_joint"])
    path = variant(tmp_path, "</robot>", transmissions + "</robot>")
    path.write_text(path.read_text().replace('effort="66.18"', 'effort="70.5"'))
    model = load(path)
    assert model.plant.num_actuators() == 2  # head_pan's went with the joint
    assert model.effort_limits[0] == float(joints["r_wheel_joint"].find("limit").get("effort"))
    assert model.effort_limits[2 + ARM.index("elbow_flex_joint")] == 70.5


def test_locked_position_defaults_to_zero_clamped_into_the_limits(tmp_path):
    path = variant(tmp_path, 'lower="0" upper="0.4"', 'lower="0.05" upper="0.4"')
    model = load(path)
    assert model.locked_joints["bellows_joint"] == 0.05
    with pytest.raises(ValueError, match="'bellows_joint' is outside its limits"):
        load(path, locked_joints={"bellows_joint": 0.5})


def test_joint_damping_of_the_file(vendor):
    """Power balance: with the file's damping d (100 N s/m on the torso lift),
    dE/dt = z^T tau - q'^T diag(d) q' along the plant's motion; the nominal model keeps the
    damping force in its reference forces unless it drops it."""
    d = np.zeros(13)
    d[5] = float(xml_joints()["torso_lift_joint"].find("dynamics").get("damping"))
    np.testing.assert_array_equal(vendor.damping, d)
    rng = np.random.default_rng(23)
    q = np.r_[0.1, 0.2, 0.3, 0.0, 0.0, 0.2, rng.uniform(-0.5, 0.5, 7)]
    z = rng.uniform(-0.5, 0.5, 10)
    tau = rng.uniform(-5, 5, 10)
    zdot = vendor.forward_dynamics(q, z, tau)
    qdot = vendor.Gbar(q) @ z
    h = 1e-6
    power = (vendor.energy(q + h * qdot, z + h * zdot)
             - vendor.energy(q - h * qdot, z - h * zdot)) / (2 * h)
    expected = z @ tau - qdot @ (d * qdot)
    assert qdot @ (d * qdot) > 0.1 * abs(expected)  # the damping matters here
    assert power == pytest.approx(expected, rel=1e-6)
    w, w_dot = rng.uniform(-1, 1, 10), rng.uniform(-1, 1, 10)
    dropped = vendor.with_options(drop_damping=True)
    assert not dropped.is_exact
    np.testing.assert_allclose(
        vendor.reference_forces(q, z, w, w_dot) - dropped.reference_forces(q, z, w, w_dot),
        vendor.Gbar(q).T @ (d * qdot), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("edit, fields, message", [
    (('<origin xyz="0.0012914 0.18738 0.055325" rpy="0 0 0"/>',
      '<origin xyz="0.0012914 0.18738 0.055325" rpy="0.001 0 0"/>'), {},
     "wheel joint 'l_wheel_joint' must turn about an axis parallel to the y axis"),
    (('<origin xyz="0.0012914 0.18738 0.055325"', '<origin xyz="0.0022914 0.18738 0.055325"'),
     {}, "'r_wheel_joint' and 'l_wheel_joint' must lie on one axle line"),
    (('<joint name="l_wheel_joint" type="continuous">\n    <origin xyz="0.0012914 0.18738 '
      '0.055325" rpy="0 0 0"/>\n    <parent link="base_link"/>\n    <child '
      'link="l_wheel_link"/>\n    <axis xyz="0 1 0"/>\n    <limit effort="8.85" '
      'velocity="17.4"/>', '<joint name="l_wheel_joint" type="revolute">\n    <origin '
      'xyz="0.0012914 0.18738 0.055325" rpy="0 0 0"/>\n    <parent link="base_link"/>\n    '
      '<child link="l_wheel_link"/>\n    <axis xyz="0 1 0"/>\n    <limit effort="8.85" '
      'velocity="17.4" lower="-1" upper="1"/>'), {},
     r"wheel joint 'l_wheel_joint' has position stops \[-1, 1\] rad: a wheel turns without "
     "end"),
    (None, dict(locked_joints={"antenna_joint": 0.0}), "joint 'antenna_joint' not found"),
    (None, dict(locked_joints={"r_wheel_joint": 0.0}), "'r_wheel_joint' is a wheel or arm joint"),
    (None, dict(locked_joints={"elbow_flex_joint": 0.0}), "'elbow_flex_joint' is a wheel or arm"),
    (None, dict(arm_joints=["torso_lift_joint", "head_pan_joint", *ARM[1:]]),
     "arm joint 'head_pan_joint' is not on the chain from 'base_link' to the end-effector "
     "frame 'gripper_link'"),
    (None, dict(arm_joints=ARM[:3] + ARM[4:]), "joint 'upperarm_roll_joint' moves the "
     "end-effector"),
    (None, dict(wheel_radius=0.0), "wheel_radius must be positive"),
    (None, dict(wheel_radius=-0.06), "wheel_radius must be positive"),
    (None, dict(end_effector_frame="tool0"), "end-effector frame 'tool0' not found"),
])
def test_bad_configurations(tmp_path, edit, fields, message):
    path = variant(tmp_path, *edit) if edit else VENDOR
    with pytest.raises(ValueError, match=message) as err:
        load(path, **fields)
    assert "\n" not in str(err.value)


def test_revolute_wheel_without_stops_is_a_wheel(tmp_path):
    """A wheel given as a revolute joint without position limits turns freely like a
    continuous one: it loads, with the same dynamics."""
    revolute = variant(tmp_path, '<joint name="r_wheel_joint" type="continuous">',
                       '<joint name="r_wheel_joint" type="revolute">')
    model, reference = load(revolute), load()
    q = np.r_[0.1, 0.2, 0.3, 0.5, -0.4, 0.2, np.linspace(-0.5, 0.5, 7)]
    np.testing.assert_allclose(model.Q_star(q), reference.Q_star(q), rtol=1e-13, atol=1e-13)


def test_wheel_about_minus_y_rolls_forward(tmp_path):
    """A wheel joint whose axis is -y is re-added about +y: a positive wheel rate still
    rolls forward, and the dynamics equal those of the file with the axis +y."""
    flipped = variant(tmp_path, '<axis xyz="0 1 0"/>\n    <limit effort="8.85"',
                      '<axis xyz="0 -1 0"/>\n    <limit effort="8.85"', count=2)
    model, reference = load(flipped), load()
    q = np.r_[0.1, 0.2, 0.3, 0.5, -0.4, 0.2, np.linspace(-0.5, 0.5, 7)]
    np.testing.assert_allclose(model.Q_star(q), reference.Q_star(q), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(model.ee_position(q), reference.ee_position(q), atol=1e-15)


def test_vendor_scenario_converges():
    """The vendor robot's scenario end to end (controller model without the damping and
    with a heavier gripper): the path error falls below 5 mm after the transient, within
    the file's velocity, effort and position limits."""
    scenario = load_scenario(str(DATA / "vendor_mobile_manipulator.yaml"))
    assert scenario.z0 is None  # zeros of the model's size
    with pytest.warns(ModelFileWarning, match="triangle inequality"):
        r = simulate(scenario, log_rate=50.0)
    assert r.q.shape[1] == 13 and r.z.shape[1] == 10
    e = np.linalg.norm(r.e_xi, axis=1)
    assert e[0] > 0.015
    after = r.t >= 2.0
    assert np.max(e[after]) < 5e-3
    assert e[-1] < 2e-3
    with pytest.warns(ModelFileWarning):
        model = MobileManipulatorModel(scenario.model_file, config=scenario.robot)
    lower, upper = model.position_limits
    assert np.all(r.q >= lower) and np.all(r.q <= upper)
    assert np.all(np.abs(r.z) <= model.velocity_limits)
    assert np.all(np.abs(r.tau) <= model.effort_limits)


SDF = """<?xml version="1.0"?>
<sdf version="1.7"><model name="sdf_mm">
  <link name="chassis"><inertial><mass>30</mass>
    <inertia><ixx>1</ixx><iyy>1</iyy><izz>1.5</izz></inertia></inertial></link>
  <link name="wr"><pose>0.02 -0.2 0.09 0 0 0</pose><inertial><mass>2</mass>
    <inertia><ixx>0.004</ixx><iyy>0.008</iyy><izz>0.004</izz></inertia></inertial></link>
  <joint name="wr_joint" type="revolute"><parent>chassis</parent><child>wr</child>
    <axis><xyz>0 1 0</xyz><limit><effort>5.5</effort><velocity>12</velocity></limit></axis>
  </joint>
  <link name="wl"><pose>0.02 0.2 0.09 0 0 0</pose><inertial><mass>2</mass>
    <inertia><ixx>0.004</ixx><iyy>0.008</iyy><izz>0.004</izz></inertia></inertial></link>
  <joint name="wl_joint" type="revolute"><parent>chassis</parent><child>wl</child>
    <axis><xyz>0 1 0</xyz><limit><effort>5.5</effort><velocity>12</velocity></limit></axis>
  </joint>
  <link name="upper"><pose>0.1 0 0.3 0 0 0</pose><inertial><mass>3</mass>
    <inertia><ixx>0.01</ixx><iyy>0.01</iyy><izz>0.01</izz></inertia></inertial></link>
  <joint name="yaw" type="revolute"><parent>chassis</parent><child>upper</child>
    <axis><xyz>0 0 1</xyz><limit><lower>-2</lower><upper>2</upper><effort>20</effort>
      <velocity>1.5</velocity></limit></axis></joint>
  <link name="lower"><pose>0.4 0 0.3 0 0 0</pose><inertial><mass>1</mass>
    <inertia><ixx>0.005</ixx><iyy>0.005</iyy><izz>0.005</izz></inertia></inertial></link>
  <joint name="pitch" type="revolute"><parent>upper</parent><child>lower</child>
    <axis><xyz>0 1 0</xyz></axis></joint>
  <frame name="tip" attached_to="lower"><pose>0.2 0 0 0 0 0</pose></frame>
</model></sdf>
"""


def test_sdformat_efforts_come_from_its_actuators(tmp_path):
    """An SDFormat file: the planar joint is added on its root link, the effort limits are
    Drake's actuator limits (inf for a joint without <effort>), the radius is the axle
    height above the chassis origin."""
    path = tmp_path / "robot.sdf"
    path.write_text(SDF)
    model = MobileManipulatorModel(path, config=RobotConfig(
        base_body="chassis", wheel_joints=["wr_joint", "wl_joint"], arm_joints=["yaw", "pitch"],
        end_effector_frame="tip"))
    assert model.plant.num_actuators() == 4
    np.testing.assert_array_equal(model.effort_limits, [5.5, 5.5, 20.0, np.inf])
    np.testing.assert_array_equal(model.velocity_limits, [12.0, 12.0, 1.5, np.inf])
    lower, upper = model.position_limits
    assert (lower[5], upper[5]) == (-2.0, 2.0)
    assert model.wheel_radius == 0.09 and model.half_track == 0.2
    np.testing.assert_allclose(model.P_in_base, [0.02, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(model.ee_position(np.zeros(7)), [0.58, 0.0, 0.3], atol=1e-15)


def test_a_file_with_an_undeclared_drake_prefix_reads_as_drake_reads_it(tmp_path):
    """Drake reads ``<drake:proximity_properties>`` without ``xmlns:drake``; the
    package's own reading of the file (which collision has Drake's properties) sees the
    same, and a file that is not XML is one line naming it."""
    from pathfollow_drake.plants.contact.geometry import _drake_proximity_given
    from pathfollow_drake.robot.loading import model_file_root

    path = tmp_path / "two.urdf"
    path.write_text(
        '<?xml version="1.0"?>\n<!-- a <comment> with drake:words in it -->\n'
        '<robot name="two"><link name="a"><collision><geometry><sphere radius="0.1"/>'
        '</geometry><drake:proximity_properties><drake:mu_dynamic value="0.5"/>'
        '</drake:proximity_properties></collision><collision><geometry>'
        '<sphere radius="0.2"/></geometry></collision></link></robot>')
    assert model_file_root(path).get("name") == "two"
    assert _drake_proximity_given(path) == {("a", 0): True, ("a", 1): False}
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link></robot>")
    with pytest.raises(ValueError, match="bad.urdf: not an XML model file") as info:
        model_file_root(bad)
    assert "\n" not in str(info.value)


_VENDOR_FILE = Path(__file__).parent / "data" / "vendor_mobile_manipulator.urdf"


@pytest.mark.parametrize("old, new, message", [
    ('lower="-1.6056" upper="1.6056"', 'lower="1.6056" upper="-1.6056"',
     "joint 'shoulder_pan_joint': limit lower 1.6056 is above upper -1.6056"),
    ('upper="1.6056" velocity="1.256"', 'upper="1.6056" velocity="-1.256"',
     "joint 'shoulder_pan_joint': velocity limit -1.256 is negative"),
    ('<limit effort="33.82" lower="-1.6056"', '<limit effort="-100" lower="-1.6056"',
     "joint 'shoulder_pan_joint': effort limit -100 is negative"),
    ('<mass value="2.5587"/>', '<mass value="-20"/>', "mass -20 must be finite and >= 0"),
    ('<mass value="2.5587"/>', '<mass value="heavy"/>', "mass is not a number: 'heavy'"),
])
def test_numbers_drake_would_abort_on_or_misread_are_refused_naming_the_joint(
        tmp_path, old, new, message):
    """Drake's parser aborts on a lower limit above the upper one or a negative velocity
    limit (a SystemExit naming neither file nor joint) and reads a negative effort as no
    limit and a negative mass as 1 kg: each is one ValueError naming the file and the
    joint or link, before Drake sees the file."""
    text = _VENDOR_FILE.read_text()
    assert text.count(old) == 1
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace(old, new))
    with pytest.raises(ValueError, match=rf"^{bad}: .*{re.escape(message)}"):
        MobileManipulatorModel(bad, config=CONFIG)
