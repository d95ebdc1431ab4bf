"""The robot as a Drake MultibodyPlant with wheel-ground contact: a plant that is not the
controller's own model.

:class:`MultibodyRobot` parses the same robot file as a :class:`MobileManipulatorModel`
into a discrete ``MultibodyPlant`` (SAP, point contact) with its ``SceneGraph``, replaces
the base joint by a roll-pitch-yaw floating joint so that the platform floats on its
wheels and casters over a ground half-space with friction
(:mod:`~pathfollow_drake.plants.contact.geometry`), and wraps it with
:class:`~pathfollow_drake.plants.contact.adapter.FloatingBaseAdapter`: a diagram with the
ports of :class:`~pathfollow_drake.plants.reduced.MobileManipulatorPlant`, so the
package's controller connects to it unchanged.

With ``feedback_gains`` the velocity feedback of the law runs in Drake's PD-controlled
actuators, which SAP integrates implicitly (stable for any gain); on the explicit loop
:func:`~pathfollow_drake.plants.contact.wheel_loop.check_wheel_loop` refuses wheel gains
that would diverge at the plant's step before a run.  The ``tipping`` output feeds
:class:`~pathfollow_drake.plants.contact.tipping.TippingMonitor`.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    CollisionFilterDeclaration,
    GeometrySet,
    HalfSpace,
    ProximityProperties,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction
from pydrake.multibody.tree import PdControllerGains, RpyFloatingJoint
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    MatrixGain,
    Multiplexer,
    PassThrough,
    Saturation,
)

from ...common.drake_logging import filter_package_messages
from ...common.errors import one_line
from ...robot import MobileManipulatorModel
from ...robot.limits import effort_vector
from ...robot.loading import align_wheel_axes, parse_model_file, weld_joint
from .adapter import FloatingBaseAdapter
from .geometry import _add_contact_geometry

__all__ = ["MultibodyRobot"]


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
