"""Loading a robot file: parsing, the planar base joint, wheels, arm, locked joints, limits.

The file is parsed into a :class:`MultibodyPlant` that is then given the package's
structure (paper Sec. 2, conventions of the package):

- parsing is lenient: each of Drake's parser warnings (e.g. an inertia it had to repair)
  becomes one :class:`ModelFileWarning`; ``strict=True`` turns them into a ``ValueError``;
- frame P of the platform is on the floor below the wheel-axle midpoint, ``Xp`` along the
  base body's +x axis; when the base body has no joint from the world, a
  ``FixedOffsetFrame`` at P and a ``PlanarJoint`` from the world to it are added, so
  ``(x, y, phi)`` are always P's pose;
- the wheels are two continuous joints (revolute without position stops) on the base
  body on one axle line parallel to its y axis (a wheel turning about -y is re-added
  about +y, so a positive wheel angle always rolls forward); an axis within
  ``ANGLE_TOLERANCE`` (1e-4 rad) of y, as angles written with four or five digits give,
  is re-added exactly about y, and wheel centres or an axle midpoint within
  ``LENGTH_TOLERANCE`` (1e-4 m) of where they belong are taken as there, each with one
  :class:`ModelFileWarning` naming the joint and the rounding;
- every other joint that is neither a wheel nor an arm joint is welded at its locked
  position (``RemoveJoint`` + ``WeldFrames``), so its body stays in the dynamics;
- position, velocity, acceleration (``drake:acceleration``) and effort limits are read
  from the file, in the package's coordinates.
"""

import logging
import math
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.geometry import Cylinder, SceneGraph, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    PlanarJoint,
    PrismaticJoint,
    RevoluteJoint,
    WeldJoint,
)

from ..common.errors import one_line

__all__ = [
    "ANGLE_TOLERANCE",
    "CoupledJoint",
    "LENGTH_TOLERANCE",
    "LoadedRobot",
    "ModelFileWarning",
    "align_wheel_axes",
    "couplings",
    "RobotConfig",
    "default_model_file",
    "load_robot",
    "parse_model_file",
    "weld_joint",
]

_PACKAGE_DIR = Path(__file__).resolve().parent.parent
#: The loader's geometric tolerances: a wheel axis within ``ANGLE_TOLERANCE`` rad of the
#: base's y axis is taken as parallel to it (angles written with four or five digits,
#: such as ``-1.5708``, are 3.7e-6 rad off), wheel centres within ``LENGTH_TOLERANCE``
#: m of one axle line are on it, and so is the axle midpoint above a planar joint's
#: origin; each such rounding beyond ``_EXACT`` is one :class:`ModelFileWarning`.
ANGLE_TOLERANCE = 1e-4
LENGTH_TOLERANCE = 1e-4
_EXACT = 1e-9  # below this a geometric check holds exactly (to the file's precision)


def default_model_file() -> Path:
    """Path of the robot model shipped with the package (``models/`` in the repo)."""
    for candidate in (_PACKAGE_DIR / "models", _PACKAGE_DIR.parent / "models"):
        path = candidate / "mobile_manipulator.urdf"
        if path.is_file():
            return path
    raise ValueError("the default model file models/mobile_manipulator.urdf is missing")


class ModelFileWarning(UserWarning):
    """A problem Drake's parser found (and repaired) in a model file."""


@dataclass
class CoupledJoint:
    """A joint that moves with another: ``q = multiplier * q_leader + offset`` (as URDF's
    ``<mimic joint multiplier offset>``)."""

    joint: str = ""
    multiplier: float = 1.0
    offset: float = 0.0


@dataclass
class RobotConfig:
    """Names in the model file of the parts the controller needs.

    Fields:
        base_body: the platform body: moved by a planar joint from the world, or the
            file's root body with no joint to the world (the planar joint is then added).
        wheel_joints: the right and the left driven wheel joints (in that order).
        arm_joints: the arm's joints from base to tip (revolute or prismatic); fixed
            joints may lie between them.
        end_effector_frame: the frame (or link) whose origin is the controlled point E.
        wheel_radius: wheel radius R in m; None: the radius of the wheel's collision
            cylinder or sphere, else the axle's height above the base origin.
        locked_joints: positions of joints that are neither wheels nor arm joints
            (m or rad); every such joint is locked, where not named here at 0 clamped
            into its limits.
        coupled_joints: joints that move with an arm joint, for a coupling the file does
            not state with ``<mimic>``: leader -> its followers, each a joint name
            (equal positions) or a :class:`CoupledJoint` (``!CoupledJoint {joint,
            multiplier, offset}`` in YAML).  A leader and its followers (the file's
            ``<mimic>`` joints included) are one coordinate of the model, named after the
            leader; a follower of a locked joint is locked with it.
    """

    base_body: str = "platform"
    wheel_joints: list[str] = field(
        default_factory=lambda: ["wheel_right_joint", "wheel_left_joint"]
    )
    arm_joints: list[str] = field(default_factory=lambda: ["q1", "q2", "q3"])
    end_effector_frame: str = "end_effector"
    wheel_radius: float | None = None
    locked_joints: dict[str, float] = field(default_factory=dict)
    coupled_joints: dict[str, list[str | CoupledJoint]] = field(default_factory=dict)


@dataclass
class LoadedRobot:
    """A finalized plant with the package's structure, and what was read from the file.

    Fields: ``plant``; ``base_body``, ``base_joint`` (the planar joint) and
    ``base_joint_added``; ``wheel_joints`` (right, left) and ``arm_joints`` (joint
    objects); ``ee_frame``; ``wheel_radius``, ``wheel_radius_source`` (how R was found),
    ``half_track``; ``locked_joints`` (name -> position); over ``q``: ``q_index``
    (plant position index of each), ``position_lower``, ``position_upper``, ``damping``
    (viscous damping of each velocity); over ``z``: ``velocity_limits``,
    ``acceleration_limits``, ``effort_limits``; ``warnings`` (the parser's, one line each).
    """

    plant: MultibodyPlant
    base_body: object
    base_joint: PlanarJoint
    base_joint_added: bool
    wheel_joints: list
    arm_joints: list
    ee_frame: object
    wheel_radius: float
    wheel_radius_source: str
    half_track: float
    locked_joints: dict
    q_index: np.ndarray
    v_index: np.ndarray
    position_lower: np.ndarray
    position_upper: np.ndarray
    damping: np.ndarray
    velocity_limits: np.ndarray
    effort_limits: np.ndarray
    warnings: list = field(default_factory=list)
    #: ``drake:acceleration`` of each joint over z (``inf`` where none)
    acceleration_limits: np.ndarray | None = None
    #: follower -> (leader, multiplier, offset) of the joints that move with an arm joint
    followers: dict = field(default_factory=dict)
    #: the coupling over the plant's velocities: v_plant = coupling @ v (package order)
    coupling: np.ndarray | None = None
    #: the plant's positions: q_plant = coupling_q @ q + coupling_offset
    coupling_q: np.ndarray | None = None
    coupling_offset: np.ndarray | None = None


class _Collect(logging.Filter):
    """Takes Drake's log records of warnings (and worse) off the 'drake' logger."""

    def __init__(self):
        super().__init__()
        self.messages = []

    def filter(self, record):
        if record.levelno >= logging.WARNING:
            self.messages.append(" ".join(record.getMessage().split()))
            return False
        return True


def _number(value, where: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{where} is not a number: {value!r}") from None


def check_model_numbers(model_file: Path) -> None:
    """``ValueError`` (one line naming the file and the joint or link) for the numbers
    that Drake's parser aborts on or reads as something else: a joint's lower limit above
    its upper one, a negative velocity or effort limit (URDF; SDFormat's -1 means none),
    a negative or non-finite mass."""
    if model_file.suffix.lower() not in (".urdf", ".sdf"):
        return
    root = model_file_root(model_file)
    urdf = model_file.suffix.lower() == ".urdf"
    for joint in root.iter("joint"):
        name = joint.get("name")
        if urdf:
            limit = joint.find("limit")
            fields = {} if limit is None else {k: limit.get(k) for k in
                                              ("lower", "upper", "velocity", "effort")}
        else:
            limit = joint.find("axis/limit")
            fields = {} if limit is None else {k: limit.findtext(k) for k in
                                              ("lower", "upper", "velocity", "effort")}
        where = f"{model_file}: joint '{name}'"
        values = {k: _number(v, f"{where}: limit {k}") for k, v in fields.items()
                  if v is not None}
        if "lower" in values and "upper" in values and values["lower"] > values["upper"]:
            raise ValueError(f"{where}: limit lower {values['lower']:g} is above upper "
                             f"{values['upper']:g}")
        for key in ("velocity", "effort"):
            if urdf and values.get(key, 0.0) < 0:
                raise ValueError(f"{where}: {key} limit {values[key]:g} is negative (a "
                                 f"limit is > 0; 0 or no attribute means none)")
    for link in root.iter("link"):
        mass = link.find("inertial/mass")
        if mass is None:
            continue
        value = _number(mass.get("value") if urdf else mass.text,
                        f"{model_file}: link '{link.get('name')}': mass")
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{model_file}: link '{link.get('name')}': mass {value:g} must "
                             "be finite and >= 0")


def parse_model_file(plant, model_file: Path, strict: bool) -> list[str]:
    """Add the file's models to ``plant``: Drake's parser warnings as one line each
    (``strict``: any of them is a ``ValueError``); a file Drake cannot parse, or whose
    numbers it would abort on (:func:`check_model_numbers`), is a one-line
    ``ValueError``."""
    check_model_numbers(Path(model_file))
    parser = Parser(plant)
    if strict:
        parser.SetStrictParsing()  # parser warnings (e.g. a replaced inertia) are errors
    collect = _Collect()
    logger = logging.getLogger("drake")
    logger.addFilter(collect)
    try:
        parser.AddModels(str(model_file))
    except (RuntimeError, SystemExit) as err:  # Drake's failed checks end in SystemExit
        message = one_line(err)
        raise ValueError(f"cannot parse model file {model_file}: {message}") from None
    finally:
        logger.removeFilter(collect)
    return collect.messages


def _joint(plant, name, file_name, role):
    if not plant.HasJointNamed(name):
        raise ValueError(f"{role} '{name}' not found in {file_name}")
    return plant.GetJointByName(name)


def _inboard_joints(plant) -> dict:
    """Child body index -> the joint that carries it (before Finalize)."""
    return {plant.get_joint(i).child_body().index(): plant.get_joint(i)
            for i in plant.GetJointIndices()}


def _pose_in_body(frame) -> RigidTransform:
    """Pose of a frame in its body's frame (before Finalize: body or fixed-offset frame)."""
    if frame.index() == frame.body().body_frame().index():
        return RigidTransform()
    return frame.GetFixedPoseInBodyFrame()


def _collision_radius(plant, scene_graph, body):
    """Radius of the body's first collision cylinder or sphere, or None."""
    inspector = scene_graph.model_inspector()
    for geometry in plant.GetCollisionGeometriesForBody(body):
        shape = inspector.GetShape(geometry)
        if isinstance(shape, (Cylinder, Sphere)):
            return float(shape.radius())
    return None


_PREFIX = re.compile(r"[<\s/]([A-Za-z_][\w.-]*):[A-Za-z_]")
_ROOT_TAG = re.compile(r"<(?![?!])[A-Za-z_][\w.:-]*")


def model_file_root(model_file) -> ET.Element:
    """The root element of a model file.  Drake reads ``drake:`` tags and attributes
    whether or not the file declares the prefix (``xmlns:drake``); a file that leaves a
    prefix undeclared is read here with it declared, so the package sees what Drake
    sees.  ``ValueError`` (one line) for a file that is not XML."""
    text = Path(model_file).read_bytes()
    try:
        return ET.fromstring(text)
    except ET.ParseError as err:
        if "unbound prefix" not in str(err):
            raise ValueError(f"{model_file}: not an XML model file ({err})") from None
    source = text.decode("utf-8", errors="replace")
    prefixes = sorted(set(_PREFIX.findall(source)) - {"xmlns", "xml"})
    declared = "".join(f' xmlns:{p}="urn:undeclared:{p}"' for p in prefixes
                       if f"xmlns:{p}=" not in source)
    comments = [m.span() for m in re.finditer(r"<!--.*?-->", source, re.S)]
    root = next(m for m in _ROOT_TAG.finditer(source)
                if not any(a <= m.start() < b for a, b in comments))
    source = source[:root.end()] + declared + source[root.end():]
    try:
        return ET.fromstring(source.encode("utf-8"))
    except ET.ParseError as err:
        raise ValueError(f"{model_file}: not an XML model file ({err})") from None


def _urdf_efforts(model_file: Path) -> dict:
    """``<limit effort>`` of each joint of a URDF file (Drake drops it without a
    transmission); a zero effort means none, as for Drake's transmissions."""
    if model_file.suffix.lower() != ".urdf":
        return {}
    efforts = {}
    for joint in model_file_root(model_file).findall("joint"):
        limit = joint.find("limit")
        if limit is not None and limit.get("effort") is not None:
            value = float(limit.get("effort"))
            if value > 0:
                efforts[joint.get("name")] = value
    return efforts


def _urdf_mimics(model_file: Path) -> dict:
    """``<mimic joint multiplier offset>`` of each joint of a URDF file: follower ->
    (leader, multiplier, offset)."""
    if model_file.suffix.lower() != ".urdf":
        return {}
    mimics = {}
    for joint in model_file_root(model_file).findall("joint"):
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint"):
            mimics[joint.get("name")] = (mimic.get("joint"), float(mimic.get("multiplier", 1)),
                                         float(mimic.get("offset", 0)))
    return mimics


def couplings(model_file, cfg) -> dict:
    """Follower -> (leader, multiplier, offset) of every coupled joint: the file's
    ``<mimic>`` joints and ``cfg.coupled_joints``, a follower of a follower resolved to
    its first leader (``q_f = m q_leader + o``)."""
    direct = dict(_urdf_mimics(Path(model_file)))
    for leader, followers in cfg.coupled_joints.items():
        for follower in followers:
            if isinstance(follower, str):
                follower = CoupledJoint(joint=follower)
            elif isinstance(follower, dict):
                follower = CoupledJoint(**follower)
            m, o = float(follower.multiplier), float(follower.offset)
            if not (math.isfinite(m) and m != 0 and math.isfinite(o)):
                raise ValueError(f"coupled_joints: '{follower.joint}' needs a finite non-zero "
                                 f"multiplier and a finite offset, got {m}, {o}")
            if follower.joint in direct and direct[follower.joint][0] != leader:
                raise ValueError(f"coupled_joints: '{follower.joint}' already follows "
                                 f"'{direct[follower.joint][0]}'")
            if follower.joint == leader:
                raise ValueError(f"coupled_joints: '{leader}' cannot follow itself")
            direct[follower.joint] = (leader, m, o)
    resolved = {}
    for follower in direct:
        leader, m, o = direct[follower]
        seen = {follower}
        while leader in direct:  # q_f = m (m2 q_l2 + o2) + o
            if leader in seen:
                raise ValueError(f"coupled joints form a loop through '{leader}'")
            seen.add(leader)
            up, m2, o2 = direct[leader]
            leader, m, o = up, m * m2, m * o2 + o
        resolved[follower] = (leader, m, o)
    return resolved


def _leader_limits(lower, upper, m, o) -> tuple[float, float]:
    """The range of the leader that keeps ``q_f = m q + o`` within ``[lower, upper]``."""
    a, b = (lower - o) / m, (upper - o) / m
    return (a, b) if m > 0 else (b, a)


def _locked_pose(joint, position) -> RigidTransform:
    """X_FM of a one-dof joint at a position."""
    if isinstance(joint, RevoluteJoint):
        return RigidTransform(AngleAxis(position, joint.revolute_axis()), np.zeros(3))
    return RigidTransform(position * joint.translation_axis())


def wheel_axis_angle(axis_B) -> float:
    """The angle between a wheel axis (in the base frame) and the base's y axis (either
    sense), rad."""
    axis_B = np.asarray(axis_B, dtype=float)
    return float(math.atan2(np.linalg.norm(np.cross(axis_B, [0.0, 1.0, 0.0])),
                            abs(axis_B[1])))


def align_wheel_axis(plant, joint, X_BF):
    """The revolute wheel ``joint`` (before Finalize) re-added about the axis of its frame
    F that is exactly parallel to the base's y axis (``X_BF``: F in the base frame), with
    its limits, damping and actuator; the joint turns the same way."""
    axis_B = X_BF.rotation().multiply(joint.revolute_axis())
    axis_F = X_BF.rotation().inverse().multiply([0.0, math.copysign(1.0, axis_B[1]), 0.0])
    actuators = [plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices()
                 if plant.get_joint_actuator(a).joint().index() == joint.index()]
    kept = [(a.name(), a.effort_limit()) for a in actuators]
    for actuator in actuators:
        plant.RemoveJointActuator(actuator)
    replacement = RevoluteJoint(
        joint.name(), joint.frame_on_parent(), joint.frame_on_child(), axis_F,
        joint.position_lower_limits()[0], joint.position_upper_limits()[0],
        joint.default_damping())
    replacement.set_velocity_limits(joint.velocity_lower_limits(),
                                    joint.velocity_upper_limits())
    replacement.set_acceleration_limits(joint.acceleration_lower_limits(),
                                        joint.acceleration_upper_limits())
    plant.RemoveJoint(joint)
    joint = plant.AddJoint(replacement)
    for name, effort in kept:
        plant.AddJointActuator(name, joint, effort)
    return joint


def align_wheel_axes(plant, wheel_joints) -> None:
    """Re-add each named wheel joint of ``plant`` (before Finalize) whose axis the loader
    takes as parallel to its parent's y axis exactly about that axis (as
    :func:`load_robot` does), so that another plant of the same file turns its wheels
    about the same axes."""
    for name in wheel_joints:
        joint = plant.GetJointByName(name)
        X_BF = _pose_in_body(joint.frame_on_parent())
        angle = wheel_axis_angle(X_BF.rotation().multiply(joint.revolute_axis()))
        if _EXACT < angle <= ANGLE_TOLERANCE:
            align_wheel_axis(plant, joint, X_BF)


def _note(notes, message):
    """A geometric rounding the loader accepted: one line for the file's warnings."""
    notes.append(message)


def _wheels(plant, base, cfg, notes):
    """The two wheel joints (a wheel within ``ANGLE_TOLERANCE`` of the y axis re-added
    exactly about it, one about -y re-added about +y), the axle midpoint in the base frame
    and the half track; each rounding accepted is a line added to ``notes``."""
    wheels, centres = [], []
    for n in cfg.wheel_joints:
        joint = plant.GetJointByName(n)
        if not isinstance(joint, RevoluteJoint):
            raise ValueError(f"wheel joint '{n}' must be revolute")
        stops = (joint.position_lower_limits()[0], joint.position_upper_limits()[0])
        if np.any(np.isfinite(stops)):
            raise ValueError(f"wheel joint '{n}' has position stops [{stops[0]:g}, "
                             f"{stops[1]:g}] rad: a wheel turns without end (a continuous "
                             "joint, or a revolute one without position limits)")
        if joint.parent_body().index() != base.index():
            raise ValueError(f"wheel joint '{n}' must have '{cfg.base_body}' as parent")
        X_BF = _pose_in_body(joint.frame_on_parent())
        axis_B = X_BF.rotation().multiply(joint.revolute_axis())
        angle = wheel_axis_angle(axis_B)
        if angle > ANGLE_TOLERANCE:
            raise ValueError(f"wheel joint '{n}' must turn about an axis parallel to the y axis"
                             f" of '{cfg.base_body}' (its axis there is {np.round(axis_B, 9)},"
                             f" {angle:.3g} rad off, beyond {ANGLE_TOLERANCE:g} rad)")
        if angle > _EXACT:
            _note(notes, f"wheel joint '{n}' turns {angle:.3g} rad off the y axis of "
                         f"'{cfg.base_body}': taken as parallel to it (within "
                         f"{ANGLE_TOLERANCE:g} rad)")
            joint = align_wheel_axis(plant, joint, X_BF)
        if axis_B[1] < 0:  # re-add about +y: a positive angle rolls forward
            joint = _flipped(plant, joint)
        wheels.append(joint)
        centres.append(X_BF.translation())
    right, left = centres
    offset = max(abs(right[0] - left[0]), abs(right[2] - left[2]))
    if offset > LENGTH_TOLERANCE:
        raise ValueError(f"wheel joints '{cfg.wheel_joints[0]}' and '{cfg.wheel_joints[1]}' "
                         f"must lie on one axle line parallel to y (centres {right}, {left})")
    if offset > _EXACT:
        _note(notes, f"wheel joints '{cfg.wheel_joints[0]}' and '{cfg.wheel_joints[1]}' are "
                     f"{offset:.3g} m off one axle line parallel to y: taken as on it (within "
                     f"{LENGTH_TOLERANCE:g} m)")
    if not right[1] < left[1]:
        raise ValueError(f"the right wheel '{cfg.wheel_joints[0]}' must be at negative y of "
                         f"the left one '{cfg.wheel_joints[1]}'")
    return wheels, 0.5 * (right + left), 0.5 * float(left[1] - right[1])


def _flipped(plant, joint):
    """The same revolute joint about the opposite axis (angles and rates change sign)."""
    for index in plant.GetJointActuatorIndices():
        if plant.get_joint_actuator(index).joint().index() == joint.index():
            raise ValueError(f"wheel joint '{joint.name()}' turns about -y and has an actuator:"
                             " flip its axis in the file")
    replacement = RevoluteJoint(
        joint.name(), joint.frame_on_parent(), joint.frame_on_child(), -joint.revolute_axis(),
        -joint.position_upper_limits()[0], -joint.position_lower_limits()[0],
        joint.default_damping())
    replacement.set_velocity_limits(-joint.velocity_upper_limits(),
                                    -joint.velocity_lower_limits())
    replacement.set_acceleration_limits(-joint.acceleration_upper_limits(),
                                        -joint.acceleration_lower_limits())
    plant.RemoveJoint(joint)
    return plant.AddJoint(replacement)


def _wheel_radius(plant, scene_graph, wheels, midpoint, cfg):
    """R and where it came from: given, a collision cylinder or sphere, the axle height."""
    if cfg.wheel_radius is not None:
        radius = cfg.wheel_radius
        if not (np.isfinite(radius) and radius > 0):
            raise ValueError(f"wheel_radius must be positive, got {radius}")
        return float(radius), "wheel_radius"
    radii = [_collision_radius(plant, scene_graph, j.child_body()) for j in wheels]
    if radii[0] is not None and radii[1] is not None and abs(radii[0] - radii[1]) > 1e-12:
        raise ValueError(f"the wheels' collision radii differ ({radii[0]}, {radii[1]}):"
                         " give wheel_radius")
    for joint, radius in zip(wheels, radii):
        if radius is not None:
            source = f"collision geometry of '{joint.child_body().name()}'"
            break
    else:
        radius, source = float(midpoint[2]), "axle height above the base origin"
    if not radius > 0:
        raise ValueError(f"wheel radius must be positive, got {radius} ({source})")
    return float(radius), source


def _base_joint(plant, base, base_joint, midpoint, radius, cfg, notes):
    """The planar joint of P: the file's, or one added at the floor under the axle
    midpoint (a FixedOffsetFrame on the base, the base's axes)."""
    if base_joint is None:
        X_BP = RigidTransform(np.array([midpoint[0], midpoint[1], midpoint[2] - radius]))
        frame_P = plant.AddFrame(FixedOffsetFrame(f"{cfg.base_body}_floor", base.body_frame(),
                                                  X_BP))
        return plant.AddJoint(PlanarJoint(f"{cfg.base_body}_planar", plant.world_frame(),
                                          frame_P, np.zeros(3))), True
    if not isinstance(base_joint, PlanarJoint):
        raise ValueError(f"base body '{cfg.base_body}' must be moved by a planar joint from "
                         f"the world or have no joint to the world, not by "
                         f"'{base_joint.name()}'")
    if base_joint.parent_body().index() != plant.world_body().index():
        raise ValueError(f"the planar joint '{base_joint.name()}' of base body "
                         f"'{cfg.base_body}' must come from the world")
    # the file's planar joint: its child frame is P, the axle midpoint on its z axis
    p_P = _pose_in_body(base_joint.frame_on_child()).inverse().multiply(midpoint)
    offset = max(abs(p_P[0]), abs(p_P[1]))
    if offset > LENGTH_TOLERANCE:
        raise ValueError(f"the wheel-axle midpoint must lie above the origin of the planar "
                         f"joint '{base_joint.name()}' (it is at x = {p_P[0]:.6g}, "
                         f"y = {p_P[1]:.6g})")
    if offset > _EXACT:
        _note(notes, f"the wheel-axle midpoint is {offset:.3g} m off the vertical through the "
                     f"origin of the planar joint '{base_joint.name()}': taken as on it "
                     f"(within {LENGTH_TOLERANCE:g} m)")
    return base_joint, False


def _check_arm_chain(plant, inboard, base, ee_frame, base_joint, cfg, followers=()):
    """The arm joints are the movable joints from the base to the end-effector frame, in
    order (fixed joints between them; others only if locked)."""
    chain = []  # movable joints from the end-effector body inwards
    body = ee_frame.body()
    while body.index() != base.index():
        joint = inboard.get(body.index())
        if joint is None:
            raise ValueError(f"end-effector frame '{cfg.end_effector_frame}' is not carried by"
                             f" base body '{cfg.base_body}'")
        if joint.name() in cfg.wheel_joints:
            raise ValueError(f"the end-effector must not move with wheel joint '{joint.name()}'")
        if not isinstance(joint, WeldJoint):
            chain.append(joint.name())
        body = joint.parent_body()
    chain.reverse()
    arm_names = list(cfg.arm_joints)
    for n in arm_names:
        if not isinstance(plant.GetJointByName(n), (RevoluteJoint, PrismaticJoint)):
            raise ValueError(f"arm joint '{n}' must be revolute or prismatic")
        if n not in chain:
            raise ValueError(f"arm joint '{n}' is not on the chain from '{cfg.base_body}' to "
                             f"the end-effector frame '{cfg.end_effector_frame}'")
    total = 3 + sum(plant.get_joint(i).num_positions() for i in plant.GetJointIndices()
                    if i != base_joint.index())
    for n in chain:
        if n not in arm_names and n not in cfg.locked_joints and n not in followers:
            raise ValueError(f"joint '{n}' moves the end-effector but is not in arm_joints (the "
                             f"model has {total} positions: list it in arm_joints, or in "
                             f"locked_joints to lock it)")
    if [n for n in chain if n in arm_names] != arm_names:
        raise ValueError(f"arm_joints must run from base to tip: "
                         f"{', '.join(n for n in chain if n in arm_names)}")


def _lock_joints(plant, keep, cfg, followers=None) -> dict:
    """Weld every movable joint not in ``keep`` at its locked position (its actuator
    goes with it), a follower of a locked joint (``followers``: name -> (leader,
    multiplier, offset)) at its leader's position mapped; name -> position."""
    locked, followers = {}, followers or {}
    later = []
    for index in list(plant.GetJointIndices()):
        joint = plant.get_joint(index)
        n = joint.name()
        if n in keep or isinstance(joint, WeldJoint):
            continue
        if n in followers and n not in cfg.locked_joints:
            later.append(n)
            continue
        if not isinstance(joint, (RevoluteJoint, PrismaticJoint)):
            raise ValueError(f"joint '{n}' ({joint.type_name()}) is neither a wheel nor an arm "
                             "joint and only revolute or prismatic joints can be locked")
        lower, upper = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if n in cfg.locked_joints:
            position = float(cfg.locked_joints[n])
            if not (np.isfinite(position) and lower <= position <= upper):
                raise ValueError(f"locked_joints: {position} for '{n}' is outside its limits "
                                 f"[{lower:g}, {upper:g}]")
        else:
            position = float(min(max(0.0, lower), upper))
        weld_joint(plant, joint, position)
        locked[n] = position
    for n in later:  # followers of locked joints
        leader, m, o = followers[n]
        joint = plant.GetJointByName(n)
        position = m * locked[leader] + o
        lower, upper = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
        if not lower <= position <= upper:
            raise ValueError(f"joint '{n}' follows locked '{leader}' to {position:g}, outside "
                             f"its limits [{lower:g}, {upper:g}]")
        weld_joint(plant, joint, position)
        locked[n] = position
    return locked


def weld_joint(plant, joint, position: float) -> None:
    """Replace a revolute or prismatic ``joint`` (before Finalize) by a weld at
    ``position``; its actuators go with it (``RemoveJoint`` + ``WeldFrames``)."""
    for a in list(plant.GetJointActuatorIndices()):
        if plant.get_joint_actuator(a).joint().index() == joint.index():
            plant.RemoveJointActuator(plant.get_joint_actuator(a))
    frame_F, frame_M = joint.frame_on_parent(), joint.frame_on_child()
    plant.RemoveJoint(joint)
    plant.WeldFrames(frame_F, frame_M, _locked_pose(joint, position))


def load_robot(model_file, config: RobotConfig, *, strict: bool = False, scene_graph=None,
               warn: bool = True) -> LoadedRobot:
    """Parse a robot file into a finalized MultibodyPlant with the package's structure.

    Parameters
    ----------
    model_file : str or Path
        URDF or SDFormat file.
    config : RobotConfig
        Names of the base body, wheels, arm joints, end-effector frame; wheel radius and
        locked positions.
    strict : bool
        Refuse the file (``ValueError``) on any parser warning.
    scene_graph : SceneGraph, optional
        Register the plant's geometry there (e.g. for visualization); otherwise a
        private one is used.
    warn : bool
        Issue each parser warning as a :class:`ModelFileWarning`.

    Raises ``ValueError`` with one line naming the joint, body or frame for a file or
    configuration that does not describe a differential-drive mobile manipulator.
    """
    model_file = Path(model_file)
    name = model_file.name
    if not model_file.is_file():
        raise ValueError(f"model file not found: {model_file}")
    cfg = config
    plant = MultibodyPlant(time_step=0.0)
    scene_graph = scene_graph if scene_graph is not None else SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    messages = parse_model_file(plant, model_file, strict)
    if warn:
        for message in messages:
            where = "" if str(model_file) in message else f"{model_file}: "
            warnings.warn(f"{where}{message}", ModelFileWarning, stacklevel=3)

    # the names of the configuration
    if not plant.HasBodyNamed(cfg.base_body):
        raise ValueError(f"base body '{cfg.base_body}' not found in {name}")
    base = plant.GetBodyByName(cfg.base_body)
    if len(cfg.wheel_joints) != 2:
        raise ValueError("wheel_joints must name exactly two joints (right, left)")
    for n in [*cfg.wheel_joints, *cfg.arm_joints]:
        _joint(plant, n, name, "joint")
    try:
        ee_frame = plant.GetFrameByName(cfg.end_effector_frame)
    except RuntimeError:
        ee_frame = None
    if ee_frame is None:
        raise ValueError(f"end-effector frame '{cfg.end_effector_frame}' not found in {name}")
    for n in cfg.locked_joints:
        if not plant.HasJointNamed(n):
            raise ValueError(f"locked_joints: joint '{n}' not found in {name}")
        if n in cfg.wheel_joints or n in cfg.arm_joints:
            raise ValueError(f"locked_joints: '{n}' is a wheel or arm joint and cannot be locked")
    coupled = couplings(model_file, cfg)
    for leader in cfg.coupled_joints:
        if leader not in cfg.arm_joints:
            raise ValueError(f"coupled_joints: leader '{leader}' must be one of arm_joints")
    for follower, (leader, _, _) in coupled.items():
        for n in (follower, leader):
            joint = _joint(plant, n, name, "coupled joint")
            if n in cfg.wheel_joints:
                raise ValueError(f"wheel joint '{n}' cannot be coupled to another joint")
            if not isinstance(joint, (RevoluteJoint, PrismaticJoint)):
                raise ValueError(f"coupled joint '{n}' must be revolute or prismatic")
        if follower in cfg.arm_joints:
            raise ValueError(f"joint '{follower}' moves with '{leader}': list only '{leader}' "
                             f"in arm_joints")
        if leader in cfg.arm_joints and follower in cfg.locked_joints:
            raise ValueError(f"locked_joints: '{follower}' moves with arm joint '{leader}' and "
                             f"cannot be locked")
    #: the joints that move with an arm joint (the others follow a locked joint)
    followers = {f: c for f, c in coupled.items() if c[0] in cfg.arm_joints}
    # the parser's coupler constraints of <mimic>: the model has the coupling in its
    # coordinates (and a plant with constraints cannot remove joints)
    for constraint in list(plant.GetConstraintIds()):
        plant.RemoveConstraint(constraint)

    notes = []
    wheels, midpoint, half_track = _wheels(plant, base, cfg, notes)
    inboard = _inboard_joints(plant)  # after _wheels, which may re-add a wheel joint
    radius, source = _wheel_radius(plant, scene_graph, wheels, midpoint, cfg)
    base_joint, added = _base_joint(plant, base, inboard.get(base.index()), midpoint, radius,
                                    cfg, notes)
    if warn:
        for message in notes:
            warnings.warn(f"{model_file}: {message}", ModelFileWarning, stacklevel=3)
    messages = [*messages, *notes]
    _check_arm_chain(plant, inboard, base, ee_frame, base_joint, cfg, followers)
    locked = _lock_joints(plant, {base_joint.name(), *cfg.wheel_joints, *cfg.arm_joints,
                                  *followers}, cfg, coupled)
    plant.Finalize()
    arm = [plant.GetJointByName(n) for n in cfg.arm_joints]
    nq = 5 + len(arm)
    n_plant = nq + len(followers)
    if plant.num_positions() != n_plant or plant.num_velocities() != n_plant:
        coupled_part = f" + {len(followers)} coupled" if followers else ""
        raise ValueError(
            f"model has {plant.num_positions()} positions; expected planar base + 2 wheels"
            f" + {len(arm)} arm joints{coupled_part} = {n_plant} (a body not attached to "
            f"'{cfg.base_body}'?)")

    # indices, limits and damping in the package's coordinates
    ordered = [*wheels, *arm]
    q_index = np.array([base_joint.position_start() + i for i in range(3)]
                       + [j.position_start() for j in ordered])
    v_index = np.array([base_joint.velocity_start() + i for i in range(3)]
                       + [j.velocity_start() for j in ordered])
    inf = np.full(3, np.inf)
    position_lower = np.r_[-inf, [j.position_lower_limits()[0] for j in ordered]]
    position_upper = np.r_[inf, [j.position_upper_limits()[0] for j in ordered]]
    velocity = np.array([min(-j.velocity_lower_limits()[0], j.velocity_upper_limits()[0])
                         for j in ordered])
    acceleration = np.array([min(-j.acceleration_lower_limits()[0],
                                 j.acceleration_upper_limits()[0]) for j in ordered])
    efforts = _urdf_efforts(model_file)
    actuated = {plant.get_joint_actuator(a).joint().name(): plant.get_joint_actuator(a)
                for a in plant.GetJointActuatorIndices()}
    effort = np.array([actuated[j.name()].effort_limit() if j.name() in actuated
                       else efforts.get(j.name(), math.inf) for j in ordered])
    damping = np.r_[base_joint.default_damping_vector(),
                    [j.default_damping_vector()[0] for j in ordered]]
    coupling = coupling_q = coupling_offset = None
    if followers:
        # v_plant = S v, q_plant = S_q q + offset; a group's limits are the tightest of its
        # members' mapped to the leader, its damping S^T diag(d) S (diagonal)
        coupling, coupling_q = np.zeros((n_plant, nq)), np.zeros((n_plant, nq))
        coupling_offset = np.zeros(n_plant)
        coupling[v_index, np.arange(nq)] = 1.0
        coupling_q[q_index, np.arange(nq)] = 1.0
        for follower, (leader, m, o) in followers.items():
            joint, k = plant.GetJointByName(follower), 5 + cfg.arm_joints.index(leader)
            coupling[joint.velocity_start(), k] = m
            coupling_q[joint.position_start(), k] = m
            coupling_offset[joint.position_start()] = o
            lo, hi = _leader_limits(joint.position_lower_limits()[0],
                                    joint.position_upper_limits()[0], m, o)
            position_lower[k] = max(position_lower[k], lo)
            position_upper[k] = min(position_upper[k], hi)
            rate = min(-joint.velocity_lower_limits()[0], joint.velocity_upper_limits()[0])
            velocity[k - 3] = min(abs(velocity[k - 3]), abs(rate) / abs(m))
            braking = min(-joint.acceleration_lower_limits()[0],
                          joint.acceleration_upper_limits()[0])
            acceleration[k - 3] = min(abs(acceleration[k - 3]), abs(braking) / abs(m))
            force = (actuated[follower].effort_limit() if follower in actuated
                     else efforts.get(follower, math.inf))
            effort[k - 3] = min(abs(effort[k - 3]), abs(force) / abs(m))
            damping[k] += m * m * joint.default_damping_vector()[0]
            if not position_lower[k] <= position_upper[k]:
                raise ValueError(f"the joints coupled to '{leader}' have no common range "
                                 f"(with '{follower}': [{position_lower[k]:g}, "
                                 f"{position_upper[k]:g}])")
    return LoadedRobot(
        plant=plant, base_body=base, base_joint=base_joint, base_joint_added=added,
        wheel_joints=wheels, arm_joints=arm, ee_frame=ee_frame, wheel_radius=radius,
        wheel_radius_source=source, half_track=half_track, locked_joints=locked,
        q_index=q_index, v_index=v_index, position_lower=position_lower,
        position_upper=position_upper, damping=damping, velocity_limits=np.abs(velocity),
        effort_limits=np.abs(effort), acceleration_limits=np.abs(acceleration),
        warnings=messages, followers=followers,
        coupling=coupling, coupling_q=coupling_q, coupling_offset=coupling_offset)
