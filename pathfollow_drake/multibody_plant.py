"""The robot as a Drake MultibodyPlant with wheel-ground contact: a plant that is not the
controller's own model.

:func:`add_multibody_robot` parses the same robot file as a :class:`MobileManipulatorModel`
into a discrete ``MultibodyPlant`` (SAP, point contact) with its ``SceneGraph``, replaces
the base joint by a roll-pitch-yaw floating joint so that the platform floats on its
wheels and casters over a ground half-space with friction, and wraps it with :class:`FloatingBaseAdapter` into a
:class:`MultibodyRobot`: a diagram with the ports of :class:`MobileManipulatorPlant`, so
the package's controller connects to it unchanged.

While a wheel slips, its torque loop feels only the wheel's own spin inertia, not the
robot reflected through perfect rolling (Eq. 7).  With ``feedback_gains`` the velocity
feedback of the law runs in Drake's PD-controlled actuators, which SAP integrates
implicitly (stable for any gain); on the explicit loop :func:`check_wheel_loop` refuses
wheel gains that would diverge at the plant's step before a run.  The ``tipping`` output
feeds a monitor that stops a run whose base tilts or whose wheel leaves the ground.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    Capsule,
    CollisionFilterDeclaration,
    Cylinder,
    Ellipsoid,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
    RoleAssign,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ContactResults,
    CoulombFriction,
)
from pydrake.multibody.tree import (
    BodyIndex,
    PdControllerGains,
    PrismaticJoint,
    RevoluteJoint,
    RpyFloatingJoint,
    WeldJoint,
)
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, ValueProducer
from pydrake.systems.primitives import (
    Demultiplexer,
    MatrixGain,
    Multiplexer,
    PassThrough,
    Saturation,
)

from .drake_logging import filter_package_messages
from .errors import one_line
from .kernels import _cross, _dot, _mv
from .laws import as_gain_matrix
from .plants import ContactPlantConfig
from .limits import effort_vector
from .robot import MobileManipulatorModel
from .robot.loading import align_wheel_axes, parse_model_file, weld_joint

__all__ = [
    "FloatingBaseAdapter",
    "MultibodyRobot",
    "TippingMonitor",
    "add_multibody_robot",
    "check_contact_config",
    "check_wheel_loop",
    "tipping_message",
    "wheel_spin_inertia",
]

#: Bounds of Kd_wheel h / I_wheel: the wheel loop of a slipping wheel is
#: ``I w' = -Kd w``; with the law evaluated at the plant's step (no delay) the discrete
#: loop ``w+ = (1 - a) w`` is stable for ``a < 2``, with the law sampled at that step and
#: acting one step late ``w+ = w - a w-`` is stable for ``a < 1``.
WHEEL_LOOP_BOUND = {"continuous": 2.0, "sampled": 1.0}


#: kinds of the joints on the chain from the base to the end-effector
_WELD, _REVOLUTE, _PRISMATIC = 0, 1, 2


# ------------------------------------------------------------------ compiled kinematics
# The adapter's per-step numerics: the floating joint's pose, the end-effector by a walk
# down the chain of welds and arm joints, the wheels' axles.  ``x`` is the contact
# plant's state; ``rpy`` the index of the floating joint's (roll, pitch, yaw, x, y, z)
# in it and ``w`` that of its velocities (w_WB, v_WBo), both in the world frame.

@njit(cache=True)
def _base_rotation(x, rpy):
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll), as Drake's ``RollPitchYaw``."""
    cr, sr = math.cos(x[rpy]), math.sin(x[rpy])
    cp, sp = math.cos(x[rpy + 1]), math.sin(x[rpy + 1])
    cy, sy = math.cos(x[rpy + 2]), math.sin(x[rpy + 2])
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
    return R


@njit(cache=True)
def _compose(R, p, X, R_out, p_out):
    """``[R_out | p_out] = [R | p] X`` for a transform ``X`` given as ``[R | p]``."""
    for i in range(3):
        for j in range(3):
            R_out[i, j] = R[i, 0] * X[0, j] + R[i, 1] * X[1, j] + R[i, 2] * X[2, j]
        p_out[i] = p[i] + R[i, 0] * X[0, 3] + R[i, 1] * X[1, 3] + R[i, 2] * X[2, 3]


@njit(cache=True)
def _axis_rotation(a, angle, X):
    """``X[:, :3]``: the rotation by ``angle`` about the unit vector ``a`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    X[0, 0], X[0, 1], X[0, 2] = c + t * a[0] * a[0], t * a[0] * a[1] - s * a[2], \
        t * a[0] * a[2] + s * a[1]
    X[1, 0], X[1, 1], X[1, 2] = t * a[0] * a[1] + s * a[2], c + t * a[1] * a[1], \
        t * a[1] * a[2] - s * a[0]
    X[2, 0], X[2, 1], X[2, 2] = t * a[0] * a[2] - s * a[1], t * a[1] * a[2] + s * a[0], \
        c + t * a[2] * a[2]


@njit(cache=True)
def _adapter_kinematics(x, state_idx, state_sign, rpy, w, p_BA, X, axis, kind, iq, iv):
    """``(q, z, p_WE, v_WE)`` at the plant state ``x``, as one vector; ``(q, z)`` is
    ``state_sign * x[state_idx]`` (-1 for a wheel whose joint turns about -y), with
    ``(x, y)`` those of the wheel-axle midpoint A, ``p_BA`` in the base frame (P on the
    floor below it: ``p_BA = P_in_base + (0, 0, R)``).

    The chain joint ``j`` (base side first) has ``X[j, 0]`` = X_PF (its frame on the
    parent body, a weld's X_FM folded in) and ``X[j, 1]`` = X_MC (the child body in its
    frame on the child), each as ``[R | p]``; ``axis[j]`` in F, ``kind[j]``, and its
    position and velocity at ``x[iq[j]]``, ``x[iv[j]]``.  The last entry is a weld to
    the end-effector frame.
    """
    R = _base_rotation(x, rpy)
    p = x[rpy + 3:rpy + 6].copy()
    p_WBo = p.copy()
    # P on the floor below the axle midpoint A = X_WB p_BA
    m = state_idx.shape[0]
    out = np.empty(m + 6)
    out[:m] = state_sign * x[state_idx]
    out[0] = p[0] + R[0, 0] * p_BA[0] + R[0, 1] * p_BA[1] + R[0, 2] * p_BA[2]
    out[1] = p[1] + R[1, 0] * p_BA[0] + R[1, 1] * p_BA[1] + R[1, 2] * p_BA[2]
    n = kind.shape[0]
    a_W = np.empty((n, 3))  # joint axes and the origins of their frames F, in W
    o_W = np.empty((n, 3))
    R_F, p_F = np.empty((3, 3)), np.empty(3)
    X_FM = np.zeros((3, 4))
    for j in range(n):
        _compose(R, p, X[j, 0], R_F, p_F)  # X_WF = X_WP X_PF
        for i in range(3):
            a_W[j, i] = R_F[i, 0] * axis[j, 0] + R_F[i, 1] * axis[j, 1] + R_F[i, 2] * axis[j, 2]
            o_W[j, i] = p_F[i]
        if kind[j] == _REVOLUTE:  # X_WM = X_WF X_FM(q), into (R, p)
            _axis_rotation(axis[j], x[iq[j]], X_FM)
            _compose(R_F, p_F, X_FM, R, p)
        else:
            R[:, :] = R_F
            p[:] = p_F
            if kind[j] == _PRISMATIC:
                p += x[iq[j]] * a_W[j]
        _compose(R, p, X[j, 1], R_F, p_F)  # X_WC = X_WM X_MC
        R, R_F = R_F, R
        p, p_F = p_F, p
    w_WB = x[w:w + 3]
    v = x[w + 3:w + 6] + _cross(w_WB, p - p_WBo)
    for j in range(n):
        if kind[j] == _REVOLUTE:
            rate, d = x[iv[j]], p - o_W[j]
            v[0] += rate * (a_W[j, 1] * d[2] - a_W[j, 2] * d[1])
            v[1] += rate * (a_W[j, 2] * d[0] - a_W[j, 0] * d[2])
            v[2] += rate * (a_W[j, 0] * d[1] - a_W[j, 1] * d[0])
        elif kind[j] == _PRISMATIC:
            v += x[iv[j]] * a_W[j]
    out[m:m + 3] = p
    out[m + 3:] = v
    return out


@njit(cache=True)
def _wheel_slip(x, rpy, w, axles, rates, signs, point_sums, counts, radius):
    """Longitudinal and lateral velocity of each wheel's material point at its contact
    point: the mean of the wheel's ``counts[k]`` contact points (summed in
    ``point_sums[k]``), or the bottom of the tyre when it has none.  ``axles[k]`` holds
    the axle point A and direction (towards +y of the base) in the base frame,
    ``signs[k] * x[rates[k]]`` the wheel's rate about that direction.
    The base's motion at C plus the wheel's spin about its axle:
    ``v_C = v_WBo + w_WB x (p_C - p_WBo) + omega a x (p_C - p_WA)``."""
    R_WB = _base_rotation(x, rpy)
    p_WBo = x[rpy + 3:rpy + 6]
    w_WB, v_WBo = x[w:w + 3], x[w + 3:w + 6]
    e_z = np.array([0.0, 0.0, 1.0])
    slip = np.empty(4)
    for k in range(2):
        a = _mv(R_WB, axles[k, 1])
        p_WA = p_WBo + _mv(R_WB, axles[k, 0])
        if counts[k] > 0:  # where Drake's point contact acts (a tyre edge)
            p_C = point_sums[k] / counts[k]
        else:  # off the floor: the point at the bottom of the tyre
            down = a[2] * a - e_z
            p_C = p_WA + radius * down / math.sqrt(_dot(down, down))
        v_C = v_WBo + _cross(w_WB, p_C - p_WBo) + signs[k] * x[rates[k]] * _cross(
            a, p_C - p_WA)
        forward = _cross(a, e_z)
        forward = forward / math.sqrt(_dot(forward, forward))
        slip[2 * k] = _dot(v_C, forward)
        slip[2 * k + 1] = _dot(v_C, _cross(e_z, forward))
    return slip


@njit(cache=True)
def _tipping(x, rpy, axles, radius):
    """(roll, pitch) of the base's rotation (body-fixed x-y-z angles) and the larger
    height of a wheel's axle point above ``radius``."""
    R = _base_rotation(x, rpy)
    lift = -np.inf
    for k in range(axles.shape[0]):
        lift = max(lift, x[rpy + 5] + _dot(R[2], axles[k, 0]) - radius)
    return np.array([math.atan2(R[2, 1], R[2, 2]),
                     math.asin(max(-1.0, min(1.0, -R[2, 0]))), lift])



def check_contact_config(contact) -> None:
    """ValueError naming the first bad field of a contact plant's config
    (:class:`~pathfollow_drake.plants.ContactPlantConfig`, or the deprecated
    ``ContactConfig``)."""
    _as_plant_config(contact).check()


def _as_plant_config(contact) -> ContactPlantConfig:
    if isinstance(contact, ContactPlantConfig):
        return contact
    return ContactPlantConfig.from_contact_config(contact)  # the deprecated contact: section


def wheel_spin_inertia(model: MobileManipulatorModel) -> float:
    """The smaller of the two wheels' moments of inertia about their own axles, kg m^2:
    all that a wheel's torque loop feels while the wheel slips."""
    inertias = []
    for name in model.config.wheel_joints:
        joint = model.plant.GetJointByName(name)
        M_BBo_B = joint.child_body().default_spatial_inertia()
        X_BM = joint.frame_on_child().GetFixedPoseInBodyFrame()
        axis_B = X_BM.rotation().multiply(joint.revolute_axis())
        I_BM_B = M_BBo_B.Shift(X_BM.translation()).CalcRotationalInertia()
        inertias.append(float(axis_B @ I_BM_B.CopyToFullMatrix3() @ axis_B))
    return min(inertias)


def check_wheel_loop(model: MobileManipulatorModel, Kd, time_step: float,
                     sample_period: float | None = None, explicit: str | None = None) -> float:
    """Refuse wheel damping gains that diverge on the contact plant's explicit loop at its
    step (the whole law on the actuation input; with implicit feedback the loop is
    stable for any gain, :class:`~pathfollow_drake.plants.ContactPlantConfig`).

    The loop ``I_wheel w' = -Kd_wheel w`` of a slipping wheel, stepped at ``h``, is stable
    while ``a = Kd_wheel h / I_wheel`` stays below 2 when the law is evaluated at every
    step (``sample_period`` None: the continuous-time controller, or a sampled one that
    does not hold its output), below 1 when the law is sampled, held and acts one sample
    late (``h`` is then the longer of the step and the sample period).  Returns ``a``;
    raises a one-line ``ValueError`` naming the gain, the step, a gain and a step that
    would work, and ``explicit``: why the loop is the explicit one.
    """
    kd = float(np.max(np.diag(as_gain_matrix(Kd, model.nz, "Kd"))[:2]))  # the wheels' gains
    inertia = wheel_spin_inertia(model)
    sampled = sample_period is not None and sample_period > 0
    h = max(time_step, sample_period) if sampled else time_step
    bound = WHEEL_LOOP_BOUND["sampled" if sampled else "continuous"]
    a = kd * h / inertia
    if not a < bound:
        kind = "sampled law, one step late" if sampled else "law at every step"
        raise ValueError(
            f"wheel loop unstable on the contact plant: Kd_wheel = {kd:g} at h = "
            f"{h * 1e3:g} ms gives Kd h / I_wheel = {a:.3g} (I_wheel = {inertia:.4g} kg m^2), "
            f"above {bound:g} ({kind}, explicit loop"
            f"{': ' + explicit if explicit else ''}); use Kd_wheel < "
            f"{bound * inertia / h:.3g} at this step or a step h < "
            f"{bound * inertia / kd * 1e3:.3g} ms")
    return a


class FloatingBaseAdapter(LeafSystem):
    """The contact plant's floating-base state in the package's coordinates ``(q, z)``, and
    the package's disturbance forces as the plant's generalized forces.

    .. pydrake_system::

        name: FloatingBaseAdapter
        input_ports:
        - multibody_state
        - contact_results
        - disturbance (optional)
        output_ports:
        - kinematics
        - state
        - ee_position
        - ee_velocity
        - positions
        - slip
        - normal_forces
        - tipping
        - generalized_force

    - ``kinematics``: ``(q, z, ee_position, ee_velocity)`` in one vector, the outputs read
      at every step from one evaluation (:class:`MultibodyRobot` splits it with a
      ``Demultiplexer``).
    - ``state``: ``q = (x, y, phi, thetaR, thetaL, q_arm)`` with ``(x, y)`` the point on
      the floor under the wheel-axle midpoint, ``phi`` the heading of the base's +x axis
      (the yaw of the base's roll-pitch-yaw floating joint: never wrapped), wheel angles
      relative to the base; ``z = (omegaR, omegaL, q_arm')``.
    - ``ee_position``, ``ee_velocity``: of the end-effector frame in the contact plant.
    - ``positions``: ``q`` in the reduced model's MultibodyPlant order (as
      :class:`MobileManipulatorPlant`).
    - ``slip``: longitudinal and lateral velocity of the wheel's material point at its
      contact point (Drake's point contact: on the deepest tyre edge, not in the wheel's
      mid-plane), right, then left, m/s; ``normal_forces``: vertical contact force on each
      wheel, N; ``tipping``: (roll, pitch) of the base and the larger height of a wheel's
      axle point (its body origin projected on its axle) above its rolling height ``R``.
    - ``generalized_force``: ``disturbance`` on the wheel and arm velocities of the plant.
      ``actuation_matrix`` maps the package's ``tau`` to the plant's actuator order
      (a ``MatrixGain`` in :class:`MultibodyRobot`).

    Every output follows from the plant's state alone by compiled kinematics (the
    floating joint's pose, the fixed transforms and axes of the welds and arm joints from
    the base to the end-effector, the wheels' axles on the base), taken from the plant
    once here; ``slip`` and ``normal_forces`` also read Drake's contact results.
    """

    def __init__(self, plant, model: MobileManipulatorModel):
        LeafSystem.__init__(self)
        self._plant = plant
        self._model = model
        cfg = model.config
        self.base = plant.GetBodyByName(cfg.base_body)
        self.base_joint = plant.GetJointByName(f"{cfg.base_body}_floating")
        nq_plant = plant.num_positions()
        #: the floating joint in the plant's state: (roll, pitch, yaw, x, y, z), then
        #: (w_WB, v_WBo), both in the world frame
        self._rpy = self.base_joint.position_start()
        self._w = nq_plant + self.base_joint.velocity_start()
        yaw = self._rpy + 2
        joints = [plant.GetJointByName(n) for n in [*cfg.wheel_joints, *cfg.arm_joints]]
        #: where (q, z) is in the plant's state (x, y of P replaced from the base pose)
        self._state_idx = np.array([yaw, yaw, yaw, *[j.position_start() for j in joints],
                                    *[nq_plant + j.velocity_start() for j in joints]])
        self._v_joint = np.array([j.velocity_start() for j in joints])
        # a wheel joint about -y of the base (the reduced model re-adds it about +y) turns
        # the other way: its angle, rate, torque and disturbance change sign here
        axles = [self._axle(plant, j) for j in joints[:2]]
        self.joint_signs = np.ones(len(joints))
        for k, (_, a_B) in enumerate(axles):
            self.joint_signs[k] = 1.0 if a_B[1] > 0 else -1.0
        n_q = model.nq
        self._state_sign = np.ones(len(self._state_idx))
        self._state_sign[3:n_q] = self.joint_signs
        self._state_sign[n_q:] = self.joint_signs
        actuator_of = {}
        for index in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(index)
            actuator_of[actuator.joint().index()] = actuator.input_start()
        missing = [j.name() for j in joints if j.index() not in actuator_of]
        if missing:
            raise ValueError(f"no actuator on joint(s) {', '.join(missing)} of the contact plant")
        #: the plant's actuation from the package's tau: u = actuation_matrix @ tau
        self.actuation_matrix = np.zeros((plant.num_actuated_dofs(), len(joints)))
        for k, j in enumerate(joints):
            self.actuation_matrix[actuator_of[j.index()], k] = self.joint_signs[k]
        self._R = model.wheel_radius
        #: the axle midpoint A in the base frame (P, on the floor below it, anywhere in it)
        self._p_BA = np.asarray(model.P_in_base, dtype=float) + [0.0, 0.0, self._R]
        self._chain = self._ee_chain(plant, plant.GetFrameByName(cfg.end_effector_frame))
        self._axles = np.array([(p_BA, self.joint_signs[k] * a_B)
                                for k, (p_BA, a_B) in enumerate(axles)])
        self._wheel_rate = np.array([nq_plant + j.velocity_start() for j in joints[:2]])
        self._wheel_slot = {int(j.child_body().index()): k for k, j in enumerate(joints[:2])}
        nx = nq_plant + plant.num_velocities()
        nq, nz = model.nq, model.nz
        self._mb_state = self.DeclareVectorInputPort("multibody_state", nx)
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._disturbance = self.DeclareVectorInputPort("disturbance", nz)
        self._n_state = nq + nz
        self._kinematics = self.DeclareVectorOutputPort(
            "kinematics", nq + nz + 6, self._calc_kinematics,
            prerequisites_of_calc={self._mb_state.ticket()})
        # the adapter's own state ports read the (cached) kinematics port
        state_ticket = {self._mb_state.ticket()}
        self._state_out = self.DeclareVectorOutputPort(
            "state", nq + nz, self._calc_state, prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("ee_position", 3, self._calc_ee_position,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("ee_velocity", 3, self._calc_ee_velocity,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("positions", model.plant.num_positions(),
                                     self._calc_positions, prerequisites_of_calc=state_ticket)
        self._wheel_contacts = self.DeclareCacheEntry(
            "wheel_contacts", ValueProducer(allocate=AbstractValue.Make(object()).Clone,
                                            calc=self._calc_wheel_contacts),
            {self._contact.ticket()})
        self.DeclareVectorOutputPort(
            "slip", 4, self._calc_slip,
            prerequisites_of_calc={self._mb_state.ticket(), self._wheel_contacts.ticket()})
        self.DeclareVectorOutputPort("normal_forces", 2, self._calc_normal_forces,
                                     prerequisites_of_calc={self._wheel_contacts.ticket()})
        self.DeclareVectorOutputPort("tipping", 3, self._calc_tipping,
                                     prerequisites_of_calc={self._mb_state.ticket()})
        self.DeclareVectorOutputPort("generalized_force", plant.num_velocities(),
                                     self._calc_generalized_force,
                                     prerequisites_of_calc={self._disturbance.ticket()})

    # ------------------------------------------------------------ fixed geometry
    def _ee_chain(self, plant, ee_frame):
        """The joints from the base body to the end-effector frame as the arrays of
        :func:`_adapter_kinematics`: welds, revolute and prismatic joints."""
        inboard = {}
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            inboard[joint.child_body().index()] = joint
        eye = np.eye(3, 4)
        entries = [(_WELD, ee_frame.GetFixedPoseInBodyFrame().GetAsMatrix34(), eye,
                    np.zeros(3), 0, 0)]
        body = ee_frame.body()
        while body.index() != self.base.index():
            joint = inboard.get(body.index())
            if joint is None or joint.index() == self.base_joint.index():
                raise ValueError(f"end-effector frame '{ee_frame.name()}' is not carried by "
                                 f"the base body '{self.base.name()}' of the contact plant")
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_MC = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
            if isinstance(joint, WeldJoint):
                kind, axis = _WELD, np.zeros(3)
                X_PF = X_PF.multiply(joint.X_FM())
            elif isinstance(joint, RevoluteJoint):
                kind, axis = _REVOLUTE, joint.revolute_axis()
            elif isinstance(joint, PrismaticJoint):
                kind, axis = _PRISMATIC, joint.translation_axis()
            else:
                raise ValueError(f"joint '{joint.name()}' ({joint.type_name()}) moves the "
                                 "end-effector of the contact plant: only welds, revolute "
                                 "and prismatic joints can")
            iq = joint.position_start() if kind != _WELD else 0
            iv = plant.num_positions() + joint.velocity_start() if kind != _WELD else 0
            entries.append((kind, X_PF.GetAsMatrix34(), X_MC.GetAsMatrix34(),
                            np.asarray(axis, dtype=float), iq, iv))
            body = joint.parent_body()
        entries.reverse()
        kind, X_PF, X_MC, axis, iq, iv = zip(*entries)
        X = np.ascontiguousarray(np.stack([np.stack(X_PF), np.stack(X_MC)], axis=1))
        return (X, np.array(axis), np.array(kind, dtype=np.int64),
                np.array(iq, dtype=np.int64), np.array(iv, dtype=np.int64))

    def _axle(self, plant, joint):
        """``(p_BA, a_B)``: the wheel's axle point A (its body origin projected on the
        axle) and the axle direction, in the base frame; fixed, since the wheel's joint
        sits on a body welded to the base."""
        parent = joint.parent_body()
        if parent.index() not in {b.index() for b in plant.GetBodiesWeldedTo(self.base)}:
            raise ValueError(f"the contact plant needs wheel joint '{joint.name()}' on a body"
                             f" welded to the base '{self.base.name()}'")
        X_BF = plant.CalcRelativeTransform(plant.CreateDefaultContext(),
                                           self.base.body_frame(), joint.frame_on_parent())
        axis_F = np.asarray(joint.revolute_axis(), dtype=float)
        p_MCo = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse().translation()
        p_BA = X_BF.multiply(axis_F * (axis_F @ p_MCo))
        return p_BA, X_BF.rotation().multiply(axis_F)

    # ---------------------------------------------------------------- kinematics
    def _calc_kinematics(self, context, output):
        """``(q, z)``, ee position and ee velocity at the input state: the outputs read at
        every step."""
        output.SetFromVector(_adapter_kinematics(
            self._mb_state.Eval(context), self._state_idx, self._state_sign, self._rpy,
            self._w, self._p_BA, *self._chain))

    def _calc_state(self, context, output):
        output.SetFromVector(self._kinematics.Eval(context)[: self._n_state])

    def _calc_positions(self, context, output):
        q = self._kinematics.Eval(context)[: self._model.nq]
        output.SetFromVector(self._model.plant_positions(q))

    def _calc_ee_position(self, context, output):
        output.SetFromVector(self._kinematics.Eval(context)[self._n_state:self._n_state + 3])

    def _calc_ee_velocity(self, context, output):
        output.SetFromVector(self._kinematics.Eval(context)[self._n_state + 3:])

    def _calc_wheel_contacts(self, context, value):
        """The sum and number of Drake's contact points on each wheel and the vertical
        contact force on it (right, then left), from one pass over the contact results."""
        slot = self._wheel_slot
        sums, counts, forces = np.zeros((2, 3)), np.zeros(2), np.zeros(2)
        results = self._contact.Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            k_A, k_B = slot.get(int(info.bodyA_index())), slot.get(int(info.bodyB_index()))
            if k_A is None and k_B is None:
                continue
            f_z = info.contact_force()[2]  # on body B, in the world frame
            p_C = info.contact_point()
            for k, sign in ((k_A, -1.0), (k_B, 1.0)):
                if k is not None:
                    sums[k] += p_C
                    counts[k] += 1.0
                    forces[k] += sign * f_z
        value.set_value((sums, counts, forces))

    def _calc_slip(self, context, output):
        sums, counts, _ = self._wheel_contacts.Eval(context)
        output.SetFromVector(_wheel_slip(self._mb_state.Eval(context), self._rpy, self._w,
                                         self._axles, self._wheel_rate, self.joint_signs,
                                         sums, counts,
                                         self._R))

    def _calc_normal_forces(self, context, output):
        output.SetFromVector(self._wheel_contacts.Eval(context)[2])

    def _calc_tipping(self, context, output):
        output.SetFromVector(_tipping(self._mb_state.Eval(context), self._rpy, self._axles,
                                      self._R))

    def _calc_generalized_force(self, context, output):
        f = np.zeros(self._plant.num_velocities())
        if self._disturbance.HasValue(context):
            f[self._v_joint] = self.joint_signs * self._disturbance.Eval(context)
        output.SetFromVector(f)


#: A non-wheel collision geometry whose lowest point is at most this high above the floor
#: at ``q0`` is one of the file's casters, m.
CASTER_CONTACT = 1e-3


def _lowest_point(shape, X_WG) -> float | None:
    """The lowest height of a primitive shape at pose ``X_WG``, or None (meshes, ...)."""
    R, p = X_WG.rotation().matrix(), X_WG.translation()
    n = R[2]  # the world's z axis in the geometry frame
    if isinstance(shape, Sphere):
        return float(p[2] - shape.radius())
    if isinstance(shape, Box):
        return float(p[2] - 0.5 * (abs(n[0]) * shape.width() + abs(n[1]) * shape.depth()
                                   + abs(n[2]) * shape.height()))
    if isinstance(shape, (Cylinder, Capsule)):
        half, radius = 0.5 * shape.length(), shape.radius()
        if isinstance(shape, Capsule):
            return float(p[2] - half * abs(n[2]) - radius)
        return float(p[2] - half * abs(n[2]) - radius * math.sqrt(max(0.0, 1.0 - n[2] ** 2)))
    if isinstance(shape, Ellipsoid):
        return float(p[2] - math.sqrt((shape.a() * n[0]) ** 2 + (shape.b() * n[1]) ** 2
                                      + (shape.c() * n[2]) ** 2))
    return None


def _drake_proximity_given(model_file) -> dict:
    """``(link name, k)`` -> whether the k-th ``<collision>`` of that link in the file has
    ``<drake:proximity_properties>`` (URDF and SDFormat)."""
    from .robot.loading import model_file_root

    given = {}
    try:
        root = model_file_root(model_file)
    except (ValueError, OSError):
        return given
    for link in root.iter("link"):
        for k, collision in enumerate(c for c in link if c.tag == "collision"):
            given[(link.get("name"), k)] = any(
                str(child.tag).endswith("proximity_properties") for child in collision)
    return given


def _collision_heights(plant, scene_graph, model, q0, bodies):
    """``(body, k, geometry, low)`` for the k-th collision geometry of each of
    ``bodies`` other than the world and the wheels: ``low`` its lowest height above the
    floor at ``q0`` (from the reduced model's poses), None where the shape does not say
    (a mesh)."""
    inspector = scene_graph.model_inspector()
    wheels = {plant.GetJointByName(n).child_body().index() for n in model.config.wheel_joints}
    for body in bodies:
        if body.index() in wheels or body.index() == plant.world_body().index() \
                or not model.plant.HasBodyNamed(body.name()):
            continue
        X_WB = model.body_pose(q0, body.name())
        for k, geometry in enumerate(plant.GetCollisionGeometriesForBody(body)):
            yield body, k, geometry, _lowest_point(
                inspector.GetShape(geometry), X_WB.multiply(inspector.GetPoseInFrame(geometry)))


def _file_casters(plant, scene_graph, model, q0) -> tuple[list, list]:
    """The file's casters (the collision geometries of bodies other than the wheels whose
    lowest point at ``q0`` is within :data:`CASTER_CONTACT` of the floor, from the
    reduced model's poses), split into those with Drake proximity properties in the file
    and those without."""
    given = _drake_proximity_given(model.model_file)
    own, bare = [], []
    bodies = [plant.get_body(BodyIndex(index)) for index in range(plant.num_bodies())]
    for body, k, geometry, low in _collision_heights(plant, scene_graph, model, q0, bodies):
        if low is not None and low <= CASTER_CONTACT:
            (own if given.get((body.name(), k)) else bare).append(geometry)
    return own, bare


def _base_supports(plant, scene_graph, model, q0) -> list:
    """The collision geometries of the base and the bodies welded to it, the wheels'
    excepted, that reach below the wheel axles at ``q0`` (from the reduced model's
    poses): what the base can lean on when it pitches about its axle (casters, lifted or
    not, a skid).  A shape whose lowest point is not known (a mesh) counts."""
    base = plant.GetBodyByName(model.config.base_body)
    return [geometry for _, _, geometry, low in _collision_heights(
                plant, scene_graph, model, q0, plant.GetBodiesWeldedTo(base))
            if low is None or low < model.wheel_radius]


def _add_contact_geometry(plant, scene_graph, model, contact, q0):
    """The contact geometry of the rules of :class:`~.plants.ContactPlantConfig`: wheel
    cylinders for wheels without collision geometry; the file's casters frictionless
    unless the file gives their Drake proximity properties; ``contact.casters`` where
    the file has no caster, or instead of them with ``contact.replace_casters``.
    ValueError when the base has nothing besides its wheels to lean on
    (:func:`_base_supports`, ``contact.casters``): it would pitch over on its wheels.
    Returns the geometries of the file's casters to keep off the ground (replaced)."""
    import warnings

    cfg = model.config
    mu = CoulombFriction(contact.friction, contact.friction)
    for name in cfg.wheel_joints:
        joint = plant.GetJointByName(name)
        if plant.GetCollisionGeometriesForBody(joint.child_body()):
            continue
        axis = joint.revolute_axis()
        # cylinder axis (z) along the wheel axle
        R_BG = RotationMatrix.MakeFromOneVector(axis, 2)
        plant.RegisterCollisionGeometry(
            joint.child_body(), RigidTransform(R_BG, np.zeros(3)),
            Cylinder(model.wheel_radius, 0.25 * model.wheel_radius), f"{name}_tyre", mu)
    own, bare = _file_casters(plant, scene_graph, model, q0)
    if not contact.casters:  # something besides the wheels to lean on
        file_casters = set(own + bare)
        kept = [g for g in _base_supports(plant, scene_graph, model, q0)
                if not (contact.replace_casters and g in file_casters)]
        if not kept:
            why = ("plant.replace_casters takes the file's casters off the ground"
                   if contact.replace_casters and file_casters else
                   f"{model.model_file.name} has no collision geometry on the base below "
                   "its wheel axles")
            raise ValueError(f"the contact plant's base has only its two wheels to stand "
                             f"on and would pitch over: {why}; give plant.casters: [[x, y, "
                             "radius, lift], ...] (m, from the floor point below the axle "
                             "midpoint along the base's axes)")
    inspector = scene_graph.model_inspector()
    for geometry in bare:  # a caster's friction for Gazebo only: Drake's default is 1
        properties = ProximityProperties(inspector.GetProximityProperties(geometry))
        properties.UpdateProperty("material", "coulomb_friction", CoulombFriction(0.0, 0.0))
        scene_graph.AssignRole(plant.get_source_id(), geometry, properties, RoleAssign.kReplace)
    replaced = []
    if own or bare:
        if contact.replace_casters:
            replaced = own + bare
        elif contact.casters:
            warnings.warn(f"plant.casters ignored: {model.model_file.name} has its own casters "
                          f"({', '.join(inspector.GetName(g) for g in own + bare)}); "
                          "plant.replace_casters: true uses plant.casters instead",
                          UserWarning, stacklevel=4)
            return replaced
    base = plant.GetBodyByName(cfg.base_body)
    X_BP = RigidTransform(np.asarray(model.P_in_base, dtype=float))
    for k, (x, y, radius, lift) in enumerate(contact.casters):
        plant.RegisterCollisionGeometry(
            base, X_BP.multiply(RigidTransform([x, y, radius + lift])), Sphere(radius),
            f"caster_{k}", CoulombFriction(0.0, 0.0))
    return replaced


class MultibodyRobot(Diagram):
    """The robot as a discrete MultibodyPlant with contact, with the ports of
    :class:`MobileManipulatorPlant`.

    .. pydrake_system::

        name: MultibodyRobot
        input_ports:
        - control
        - z_ref (implicit feedback)
        - disturbance (optional)
        output_ports:
        - state
        - ee_position
        - ee_velocity
        - actuation
        - positions
        - slip
        - normal_forces
        - tipping
        - contact_results
        - query_object
        - multibody_state

    Made by :func:`add_multibody_robot`; ports as in :class:`FloatingBaseAdapter`
    (``state``, ``ee_position`` and ``ee_velocity`` split by a ``Demultiplexer`` from
    the adapter's ``kinematics``; ``contact_results`` and ``query_object`` of the plant
    and its SceneGraph, for ``ContactVisualizer`` and ``MeshcatVisualizer``;
    ``multibody_state`` the plant's own state; ``actuation`` the torques the actuators
    apply, in ``z`` order).

    Without ``feedback_gains`` (the explicit loop) ``control`` clipped to
    ``effort_limits`` is the plant's actuation and ``actuation``.  With
    ``feedback_gains`` ``D`` (n_z, the diagonal of the law's ``Kd``) the actuators are
    Drake's PD-controlled joint actuators with damping ``D`` and no position gain, their
    desired velocities the input ``z_ref``: the feed-forward is
    ``control - D (z_ref - z)`` at the current state, unclipped, SAP adds
    ``D (z_ref - z+)`` at the velocity ``z+`` after the step (implicitly, stable for any
    gain) and clamps the total to the actuators' effort limits (the smaller of the
    file's and ``effort_limits``); ``actuation`` is the plant's net actuation.  A
    coupled joint (``<mimic>``, ``robot.coupled_joints``) follows its leader by Drake's
    coupler constraint: the leader's actuator carries the feedback of the group's rate,
    as the law's torque acts on it; a follower's actuator, if the file has one, gets no
    gain and no input.  Attributes: ``plant``, ``scene_graph``, ``adapter``, ``model``,
    ``contact`` (its :class:`~pathfollow_drake.plants.ContactPlantConfig`),
    ``effort_limits``, ``feedback_gains`` (None for the explicit loop).
    """

    def __init__(self, model: MobileManipulatorModel, contact, q0=None, effort_limits=None,
                 position_limits=None, strict: bool | None = None, feedback_gains=None):
        Diagram.__init__(self)
        contact = _as_plant_config(contact)
        contact.check()
        self.model, self.contact = model, contact
        q0 = np.zeros(model.nq) if q0 is None else np.asarray(q0, dtype=float)
        if q0.shape != (model.nq,):
            raise ValueError(f"q0 must have {model.nq} entries, got shape {q0.shape}")
        builder = DiagramBuilder()
        # outputs from the current state, not sampled: the step is then a plain discrete
        # update, computed from the same context as a sampled controller's (one law
        # evaluation per step), and it stores no sampled outputs (reaction forces, ...);
        # contact results at a state are the contact solve of the step from that state
        plant, scene_graph = AddMultibodyPlant(contact.plant_config, builder)
        # parsed as the reduced model's loader parses it (its warnings, its strictness)
        #: Drake's parser warnings for the file, one line each (as the model's).
        self.parser_warnings = parse_model_file(
            plant, model.model_file, model.strict if strict is None else bool(strict))
        cfg = model.config
        base = plant.GetBodyByName(cfg.base_body)
        for constraint in list(plant.GetConstraintIds()):  # <mimic>'s, re-added below
            plant.RemoveConstraint(constraint)
        for index in list(plant.GetJointIndices()):
            joint = plant.get_joint(index)
            if joint.child_body().index() == base.index() and \
                    joint.parent_body().index() == plant.world_body().index():
                plant.RemoveJoint(joint)  # the base floats on its wheels and casters
        for name, position in model.locked_joints.items():  # as the reduced model locks them
            weld_joint(plant, plant.GetJointByName(name), position)
        align_wheel_axes(plant, cfg.wheel_joints)
        for follower, (leader, multiplier, offset) in model.coupled_joints.items():
            try:  # Drake's coupler constraint (SAP): q_follower = m q_leader + offset
                plant.AddCouplerConstraint(plant.GetJointByName(follower),
                                           plant.GetJointByName(leader), multiplier, offset)
            except RuntimeError as err:
                raise ValueError(f"the contact plant cannot couple '{follower}' to '{leader}'"
                                 f" (plant_config.discrete_contact_approximation: sap, similar"
                                 f" or lagged): {one_line(err)}") from None
        # roll-pitch-yaw floating joint: its yaw is a coordinate, never wrapped
        # (a quaternion's yaw would need unwrapping for paths that turn the robot)
        plant.AddJoint(RpyFloatingJoint(f"{cfg.base_body}_floating", plant.world_frame(),
                                        base.body_frame()))
        replaced = _add_contact_geometry(plant, scene_graph, model, contact, q0)
        if position_limits is not None:  # the scenario's stops as Drake's joint limits
            lower, upper = (np.asarray(a, dtype=float) for a in position_limits)
            for k, name in enumerate(cfg.arm_joints):  # wheels turn freely
                i = 3 + len(cfg.wheel_joints) + k
                if np.isfinite(lower[i]) or np.isfinite(upper[i]):
                    plant.GetJointByName(name).set_position_limits([lower[i]], [upper[i]])
        if plant.num_actuators() == 0:
            for name in [*cfg.wheel_joints, *cfg.arm_joints]:  # the package's order
                plant.AddJointActuator(f"{name}_actuator", plant.GetJointByName(name))
        effort = effort_vector(effort_limits, model.nz)
        gains = _feedback_gains(feedback_gains, model.nz)
        if gains is not None:
            _pd_actuators(plant, [*cfg.wheel_joints, *cfg.arm_joints], gains, effort)
        ground = ProximityProperties()
        AddContactMaterial(point_stiffness=contact.ground_stiffness,
                           friction=CoulombFriction(contact.friction, contact.friction),
                           properties=ground)
        ground_id = plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform(), HalfSpace(), "ground", ground)
        # Drake says that a rigid half space gets no deformable contact: this plant has
        # no deformable body, so the message is noise to the user (drake_logging)
        filter_package_messages()
        if replaced:  # the file's casters replaced by contact.casters: off the ground
            scene_graph.collision_filter_manager().Apply(
                CollisionFilterDeclaration().ExcludeBetween(GeometrySet(ground_id),
                                                            GeometrySet(replaced)))
        plant.Finalize()
        self.plant = plant
        adapter = builder.AddNamedSystem("adapter", FloatingBaseAdapter(plant, model))
        self.adapter = adapter
        self._set_defaults(q0)
        builder.Connect(plant.get_state_output_port(), adapter.GetInputPort("multibody_state"))
        builder.Connect(plant.get_contact_results_output_port(),
                        adapter.GetInputPort("contact_results"))
        builder.Connect(adapter.GetOutputPort("generalized_force"),
                        plant.get_applied_generalized_force_input_port())
        # the outputs read at every step, split from one evaluation of the adapter
        split = builder.AddNamedSystem(
            "kinematics", Demultiplexer([model.nq + model.nz, 3, 3]))
        builder.Connect(adapter.GetOutputPort("kinematics"), split.get_input_port())
        self.feedback_gains = gains
        if gains is None:
            actuation = builder.AddNamedSystem("actuation",
                                               MatrixGain(adapter.actuation_matrix))
            builder.Connect(actuation.get_output_port(), plant.get_actuation_input_port())
            if effort is None:
                applied = builder.AddNamedSystem("actuators", PassThrough(model.nz))
            else:  # the actuators saturate, as on the reduced plant
                applied = builder.AddNamedSystem("actuators", Saturation(-effort, effort))
            builder.Connect(applied.get_output_port(), actuation.get_input_port())
            builder.ExportInput(applied.get_input_port(), "control")
            builder.ExportOutput(applied.get_output_port(), "actuation")
        else:
            self._implicit_feedback(builder, plant, adapter, split.get_output_port(0), gains)
        self.effort_limits = effort
        builder.ExportInput(adapter.GetInputPort("disturbance"), "disturbance")
        for k, name in enumerate(("state", "ee_position", "ee_velocity")):
            builder.ExportOutput(split.get_output_port(k), name)
        for name in ("positions", "slip", "normal_forces", "tipping"):
            builder.ExportOutput(adapter.GetOutputPort(name), name)
        builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
        builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
        builder.ExportOutput(plant.get_state_output_port(), "multibody_state")
        self.scene_graph = scene_graph
        builder.BuildInto(self)

    def _implicit_feedback(self, builder, plant, adapter, state_port, gains):
        """The velocity feedback in the actuators: ``control`` (the law's ``tau``, Eq. 34)
        less ``D (z_ref - z)`` at the current state is the feed-forward, ``z_ref`` the
        desired velocity of PD actuators of damping ``D`` (``_pd_actuators``), so the
        actuators apply ``tau + D (z - z+)`` with ``z+`` the velocity after the step,
        clamped to their effort limits; ``actuation`` is the plant's net actuation."""
        model, A = self.model, adapter.actuation_matrix
        nq, nz = model.nq, model.nz
        # u_ff = A (tau - D z_ref + D z) from [tau; z_ref; (q, z)]
        AD = A * gains
        feed = np.hstack([A, -AD, np.zeros((A.shape[0], nq)), AD])
        inputs = builder.AddNamedSystem("feedback_inputs", Multiplexer([nz, nz, nq + nz]))
        feedforward = builder.AddNamedSystem("feedforward", MatrixGain(feed))
        builder.Connect(inputs.get_output_port(), feedforward.get_input_port())
        builder.Connect(feedforward.get_output_port(), plant.get_actuation_input_port())
        builder.Connect(state_port, inputs.get_input_port(2))
        builder.ExportInput(inputs.get_input_port(0), "control")
        builder.ExportInput(inputs.get_input_port(1), "z_ref")
        for instance, desired in _desired_state_gains(plant, A).items():
            # xd = [qd, vd] of the instance's actuators: qd unused (no position gain)
            gain = builder.AddNamedSystem(f"desired_state_{int(instance)}",
                                          MatrixGain(desired))
            builder.ConnectInput("z_ref", gain.get_input_port())
            builder.Connect(gain.get_output_port(),
                            plant.get_desired_state_input_port(instance))
        applied = builder.AddNamedSystem("actuation", MatrixGain(A.T))
        builder.Connect(plant.get_net_actuation_output_port(), applied.get_input_port())
        builder.ExportOutput(applied.get_output_port(), "actuation")

    def _set_defaults(self, q):
        plant, model = self.plant, self.model
        if q.shape != (model.nq,):
            raise ValueError(f"q0 must have {model.nq} entries, got shape {q.shape}")
        base = plant.GetJointByName(f"{model.config.base_body}_floating")
        base.set_default_angles([0.0, 0.0, q[2]])
        base.set_default_translation(self._base_origin(q))
        for name, value, sign in zip([*model.config.wheel_joints, *model.config.arm_joints],
                                     q[3:], self.adapter.joint_signs):
            plant.GetJointByName(name).set_default_positions([sign * value])
        for follower, (leader, multiplier, offset) in model.coupled_joints.items():
            value = q[5 + model.config.arm_joints.index(leader)]
            plant.GetJointByName(follower).set_default_positions([multiplier * value + offset])

    def set_state(self, context, q, z=None):
        """Start the robot at ``(q, z)`` of the package (``z`` defaults to zero): the
        base on the floor at ``(x, y, phi)``, rolling without slip at the wheel rates."""
        model, plant = self.model, self.plant
        q = np.asarray(q, dtype=float)
        z = np.zeros(model.nz) if z is None else np.asarray(z, dtype=float)
        if q.shape != (model.nq,) or z.shape != (model.nz,):
            raise ValueError(f"state needs q of {model.nq} and z of {model.nz} entries,"
                             f" got {q.shape} and {z.shape}")
        plant_context = self.GetMutableSubsystemContext(plant, context)
        base = self.adapter.base_joint
        base.set_angles(plant_context, [0.0, 0.0, q[2]])
        base.SetTranslation(plant_context, self._base_origin(q))
        positions = plant.GetPositions(plant_context)
        velocities = plant.GetVelocities(plant_context)
        for name, value, rate, sign in zip(
                [*model.config.wheel_joints, *model.config.arm_joints], q[3:], z,
                self.adapter.joint_signs):
            joint = plant.GetJointByName(name)
            positions[joint.position_start()] = sign * value
            velocities[joint.velocity_start()] = sign * rate
        for follower, (leader, multiplier, offset) in model.coupled_joints.items():
            k = model.config.arm_joints.index(leader)
            joint = plant.GetJointByName(follower)
            positions[joint.position_start()] = multiplier * q[5 + k] + offset
            velocities[joint.velocity_start()] = multiplier * z[2 + k]
        plant.SetPositions(plant_context, positions)
        plant.SetVelocities(plant_context, velocities)
        R, L = model.wheel_radius, model.half_track
        speed, turn = 0.5 * R * (z[0] + z[1]), 0.5 * R / L * (z[0] - z[1])  # Eq. 3
        heading = np.array([math.cos(q[2]), math.sin(q[2]), 0.0])
        base.set_angular_velocity(plant_context, [0.0, 0.0, turn])
        # v_WBo = v_WP + w_WB x p_PBo (P rolls at the speed of the axle midpoint)
        p_PBo = self._base_origin(q) - [q[0], q[1], 0.0]
        base.set_translational_velocity(
            plant_context, speed * heading + np.cross([0.0, 0.0, turn], p_PBo))

    def _base_origin(self, q) -> np.ndarray:
        """p_WBo of the base at ``q`` standing on the floor: P at ``(x, y, 0)``,
        ``p_WBo = p_WP - R_z(phi) P_in_base``."""
        c, s = math.cos(q[2]), math.sin(q[2])
        P = self.model.P_in_base
        return np.array([q[0] - (c * P[0] - s * P[1]), q[1] - (s * P[0] + c * P[1]),
                         0.0 - P[2]])


def _feedback_gains(gains, nz: int) -> np.ndarray | None:
    if gains is None:
        return None
    D = np.asarray(gains, dtype=float)
    if D.shape != (nz,) or not np.all(np.isfinite(D)) or np.any(D < 0):
        raise ValueError(f"feedback_gains must be {nz} finite gains >= 0 (diag Kd), got "
                         f"{np.array2string(np.ravel(D), separator=', ')}")
    return D


def _pd_actuators(plant, joints, gains, effort) -> None:
    """The actuators of ``joints`` as Drake's PD-controlled actuators with no position
    gain and damping ``gains`` (SAP's implicit velocity feedback), their effort limits
    the smaller of the file's and ``effort`` (Drake clamps feedback plus feed-forward to
    it)."""
    for k, name in enumerate(joints):
        joint = plant.GetJointByName(name)
        for index in plant.GetJointActuatorIndices():
            actuator = plant.get_mutable_joint_actuator(index)
            if actuator.joint().index() != joint.index():
                continue
            if gains[k] > 0:
                actuator.set_controller_gains(PdControllerGains(p=0.0, d=float(gains[k])))
            if effort is not None and effort[k] < actuator.effort_limit():
                actuator.set_effort_limit(float(effort[k]))


def _desired_state_gains(plant, A) -> dict:
    """Per model instance with actuators, the matrix from ``z_ref`` (the package's order)
    to the desired state ``[qd, vd]`` of its actuators (in JointActuatorIndex order;
    ``A`` maps the package's ``tau`` onto the actuation vector, signs included)."""
    out = {}
    for index in plant.GetJointActuatorIndices():
        instance = plant.get_joint_actuator(index).model_instance()
        if instance in out:
            continue
        actuators = plant.GetJointActuatorIndices(instance)
        desired = np.zeros((2 * len(actuators), A.shape[1]))
        for row, a in enumerate(actuators):
            desired[len(actuators) + row] = A[plant.get_joint_actuator(a).input_start()]
        out[instance] = desired
    return out


def add_multibody_robot(builder, model: MobileManipulatorModel, contact, q0=None,
                        name: str = "plant", effort_limits=None,
                        position_limits=None, strict: bool | None = None,
                        feedback_gains=None) -> MultibodyRobot:
    """Add the robot of ``model``'s file as a contact plant to ``builder``.

    Parameters
    ----------
    builder : DiagramBuilder
        The caller's builder; the :class:`MultibodyRobot` is added to it under ``name``.
    model : MobileManipulatorModel
        Its ``model_file`` and ``config`` are parsed again into a discrete MultibodyPlant
        (the base joint removed: the platform floats); its wheel radius and half track
        define the package's coordinates.
    contact : ContactPlantConfig
        Drake's ``MultibodyPlantConfig`` (step, contact model, discrete approximation),
        friction, casters and tipping thresholds
        (:class:`pathfollow_drake.plants.ContactPlantConfig`; the deprecated
        :class:`pathfollow_drake.scenarios.ContactConfig` is converted).
    q0 : array, optional
        Default configuration in the package's coordinates (the base on the floor, at
        rest); ``set_state`` sets ``(q, z)`` in a context.
    effort_limits : array, optional
        The actuators' limits (``n_z``, ``inf`` where none): on the explicit loop
        ``control`` is clipped to them (a ``Saturation``) before it reaches the plant,
        and ``actuation`` is what the plant gets; with ``feedback_gains`` they are the
        actuators' effort limits, which bound feedback plus feed-forward.
    feedback_gains : array, optional
        ``n_z`` damping gains (the diagonal of the law's ``Kd``): the velocity feedback
        in the actuators, implicit in SAP, with the input ``z_ref`` as the desired
        velocity (see :class:`MultibodyRobot`); None (default): the explicit loop.
    position_limits : (lower, upper), optional
        Stops over ``q`` (``inf`` where none): the arm joints' stops become Drake's joint
        position limits (SAP enforces them as constraints); the file's own limits stay
        where none is given.

    strict : bool, optional
        Refuse the file on any parser warning; default: as ``model`` was loaded (lenient
        unless ``strict=True``), with the same warnings (``parser_warnings``).

    Notes
    -----
    The file is rebuilt as the reduced model has it: its locked joints welded at their
    positions, wheel axes within the loader's tolerance of y made parallel to it, the
    base origin anywhere on the base (P in the adapter's kinematics and in
    ``set_state``), the file's joint limits kept.  Contact geometry as the rules of
    :class:`~pathfollow_drake.plants.ContactPlantConfig` say; actuators are added in the
    package's order if the file has none; the ground is a half-space with friction
    ``contact.friction``.
    """
    robot = MultibodyRobot(model, contact, q0=q0, effort_limits=effort_limits,
                           position_limits=position_limits, strict=strict,
                           feedback_gains=feedback_gains)
    return builder.AddNamedSystem(name, robot)


class TippingMonitor:
    """``monitor(t)``: :func:`tipping_message` at most once per ``period`` of simulated
    time (a robot takes tens of milliseconds to tip; checking every step costs more)."""

    def __init__(self, robot: MultibodyRobot, context, period: float = 5e-3):
        self._contact, self._context, self._period = robot.contact, context, period
        self._tipping = robot.GetOutputPort("tipping")
        self._next = -np.inf

    def __call__(self, t: float) -> str | None:
        if t < self._next:
            return None
        self._next = t + self._period
        return _tipping_why(self._contact, self._tipping.Eval(self._context), t)


def tipping_message(robot: MultibodyRobot, context, t: float) -> str | None:
    """Why the run must stop (the base tilted, a wheel left the ground, the state blew
    up), or None; ``context`` is the robot's."""
    return _tipping_why(robot.contact, robot.GetOutputPort("tipping").Eval(context), t)


def _tipping_why(contact, tipping, t: float) -> str | None:
    roll, pitch, lift = tipping
    if not (math.isfinite(roll) and math.isfinite(pitch) and math.isfinite(lift)):
        return f"the contact plant's state is not finite at t = {t:.3f} s"
    tilt = max(abs(roll), abs(pitch))
    if tilt > contact.max_tilt:
        return (f"the robot tipped over: base roll {roll:.3g} rad, pitch {pitch:.3g} rad "
                f"beyond plant.max_tilt = {contact.max_tilt:g} at t = {t:.3f} s")
    if lift > contact.max_wheel_lift:
        return (f"a wheel left the ground: {lift * 1e3:.3g} mm above rolling height, beyond "
                f"plant.max_wheel_lift = {contact.max_wheel_lift:g} m at t = {t:.3f} s")
    return None
