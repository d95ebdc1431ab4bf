"""The robot as a Drake MultibodyPlant with wheel-ground contact: a plant that is not the
controller's own model.

:func:`add_multibody_robot` parses the same robot file as a :class:`MobileManipulatorModel`
into a discrete ``MultibodyPlant`` (SAP, point contact) with its ``SceneGraph``, replaces
the base joint by a roll-pitch-yaw floating joint so that the platform floats on its
wheels and casters over a ground half-space with friction, and wraps it with :class:`FloatingBaseAdapter` into a
:class:`MultibodyRobot`: a diagram with the ports of :class:`MobileManipulatorPlant`, so
the package's controller connects to it unchanged.

While a wheel slips, its torque loop feels only the wheel's own spin inertia, not the
robot reflected through perfect rolling (Eq. 7): :func:`check_wheel_loop` refuses wheel
gains that would diverge at the plant's step before a run, and the ``tipping`` output
feeds a monitor that stops a run whose base tilts or whose wheel leaves the ground.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import AddContactMaterial, Cylinder, HalfSpace, ProximityProperties, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    ContactResults,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import RpyFloatingJoint
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, ValueProducer
from pydrake.systems.primitives import MatrixGain

from .laws import as_gain_matrix
from .robot import MobileManipulatorModel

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

CONTACT_MODELS = ("point", "hydroelastic_with_fallback", "hydroelastic")
DISCRETE_SOLVERS = ("sap", "similar", "lagged", "tamsi")
#: Bounds of Kd_wheel h / I_wheel: the wheel loop of a slipping wheel is
#: ``I w' = -Kd w``; with the law evaluated at the plant's step (no delay) the discrete
#: loop ``w+ = (1 - a) w`` is stable for ``a < 2``, with the law sampled at that step and
#: acting one step late ``w+ = w - a w-`` is stable for ``a < 1``.
WHEEL_LOOP_BOUND = {"continuous": 2.0, "sampled": 1.0}
_E_Z = np.array([0.0, 0.0, 1.0])


def _cross(a, b) -> np.ndarray:
    """``np.cross`` of two 3-vectors, the same products and differences without its
    axis handling (which costs more than the arithmetic)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


class _Kinematics:
    """A cache value of :class:`FloatingBaseAdapter`: a plant context at the input state
    and the outputs computed from it."""

    def __init__(self, context):
        self.context = context
        self.state = self.ee_position = self.ee_velocity = None


def _one_line(err) -> str:
    return " ".join(str(err).split())


def check_contact_config(contact) -> None:
    """ValueError naming the first bad field of a scenario's ``contact`` section."""
    if not (np.isfinite(contact.time_step) and contact.time_step > 0):
        raise ValueError(f"contact.time_step must be positive, got {contact.time_step}")
    if not (np.isfinite(contact.friction) and contact.friction >= 0):
        raise ValueError(f"contact.friction must be >= 0, got {contact.friction}")
    if contact.contact_model not in CONTACT_MODELS:
        raise ValueError(f"contact.contact_model must be one of {', '.join(CONTACT_MODELS)},"
                         f" got '{contact.contact_model}'")
    if contact.discrete_solver not in DISCRETE_SOLVERS:
        raise ValueError(f"contact.discrete_solver must be one of "
                         f"{', '.join(DISCRETE_SOLVERS)}, got '{contact.discrete_solver}'")
    for caster in contact.casters:
        if len(caster) != 4 or not np.all(np.isfinite(caster)) or caster[2] <= 0 \
                or caster[3] < 0:
            raise ValueError(f"contact.casters entries are [x, y, radius > 0, lift >= 0],"
                             f" got {list(caster)}")
    for name in ("ground_stiffness", "max_tilt", "max_wheel_lift"):
        if not getattr(contact, name) > 0:
            raise ValueError(f"contact.{name} must be positive")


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
                     sample_period: float | None = None) -> float:
    """Refuse wheel damping gains that diverge on the contact plant at its step.

    The loop ``I_wheel w' = -Kd_wheel w`` of a slipping wheel, stepped at ``h``, is stable
    while ``a = Kd_wheel h / I_wheel`` stays below 2 when the law is evaluated at every
    step (``sample_period`` None: the continuous-time controller, or a sampled one that
    does not hold its output), below 1 when the law is sampled, held and acts one sample
    late (``h`` is then the longer of the step and the sample period).  Returns ``a``;
    raises a one-line ``ValueError`` naming the gain, the step, and a gain and a step
    that would work.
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
            f"above {bound:g} ({kind}); use Kd_wheel < {bound * inertia / h:.3g} at this "
            f"step or a step h < {bound * inertia / kd * 1e3:.3g} ms")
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
        - state
        - ee_position
        - ee_velocity
        - positions
        - slip
        - normal_forces
        - tipping
        - generalized_force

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
      wheel, N; ``tipping``: (roll, pitch) of the base and the larger height of a wheel
      axle above its rolling height ``R``.
    - ``generalized_force``: ``disturbance`` on the wheel and arm velocities of the plant.
      ``actuation_matrix`` maps the package's ``tau`` to the plant's actuator order
      (a ``MatrixGain`` in :class:`MultibodyRobot`).
    """

    def __init__(self, plant, model: MobileManipulatorModel):
        LeafSystem.__init__(self)
        self._plant = plant
        self._model = model
        cfg = model.config
        self.base = plant.GetBodyByName(cfg.base_body)
        self.base_joint = plant.GetJointByName(f"{cfg.base_body}_floating")
        yaw = self.base_joint.position_start() + 2  # (roll, pitch, yaw, x, y, z)
        joints = [plant.GetJointByName(n) for n in [*cfg.wheel_joints, *cfg.arm_joints]]
        self._wheels = [(j.child_body(), j.revolute_axis()) for j in joints[:2]]
        #: where (q, z) is in the plant's state (x, y of P replaced from the base pose)
        self._state_idx = np.array([yaw, yaw, yaw, *[j.position_start() for j in joints],
                                    *[plant.num_positions() + j.velocity_start()
                                      for j in joints]])
        self._v_joint = np.array([j.velocity_start() for j in joints])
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
            self.actuation_matrix[actuator_of[j.index()], k] = 1.0
        self._ee = plant.GetFrameByName(cfg.end_effector_frame)
        self._R = model.wheel_radius
        self._wheel_slot = {b.index(): k for k, (b, _) in enumerate(self._wheels)}
        nx = plant.num_positions() + plant.num_velocities()
        nq, nz = model.nq, model.nz
        self._mb_state = self.DeclareVectorInputPort("multibody_state", nx)
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._disturbance = self.DeclareVectorInputPort("disturbance", nz)
        self._kin = self.DeclareCacheEntry(
            "kinematics", ValueProducer(allocate=self._allocate_kinematics,
                                        calc=self._calc_kinematics),
            {self._mb_state.ticket()})
        state_ticket = {self._kin.ticket()}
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
            prerequisites_of_calc={self._kin.ticket(), self._wheel_contacts.ticket()})
        self.DeclareVectorOutputPort("normal_forces", 2, self._calc_normal_forces,
                                     prerequisites_of_calc={self._wheel_contacts.ticket()})
        self.DeclareVectorOutputPort("tipping", 3, self._calc_tipping,
                                     prerequisites_of_calc=state_ticket)
        self.DeclareVectorOutputPort("generalized_force", plant.num_velocities(),
                                     self._calc_generalized_force,
                                     prerequisites_of_calc={self._disturbance.ticket()})

    # ---------------------------------------------------------------- kinematics
    def _allocate_kinematics(self):
        # each context of the adapter gets its own plant context to evaluate poses in
        return AbstractValue.Make(_Kinematics(self._plant.CreateDefaultContext()))

    def _calc_kinematics(self, context, value):
        """The private plant context set to the input state, with the outputs read at
        every step: ``(q, z)``, ee position and ee velocity."""
        kin = value.get_mutable_value()
        x = self._mb_state.Eval(context)
        ctx, plant = kin.context, self._plant
        plant.SetPositionsAndVelocities(ctx, x)
        # axle midpoint A = X_WB p_BA, p_BA = (0, 0, R): P is on the floor below it
        X_WB = plant.EvalBodyPoseInWorld(ctx, self.base).GetAsMatrix34()
        state = x[self._state_idx]
        state[:2] = X_WB[:2, 2] * self._R + X_WB[:2, 3]
        kin.state = state
        kin.ee_position = self._ee.CalcPoseInWorld(ctx).translation()
        kin.ee_velocity = self._ee.CalcSpatialVelocityInWorld(ctx).translational()

    def _calc_state(self, context, output):
        output.SetFromVector(self._kin.Eval(context).state)

    def _calc_positions(self, context, output):
        q = self._kin.Eval(context).state[: self._model.nq]
        output.SetFromVector(self._model.plant_positions(q))

    def _calc_ee_position(self, context, output):
        output.SetFromVector(self._kin.Eval(context).ee_position)

    def _calc_ee_velocity(self, context, output):
        output.SetFromVector(self._kin.Eval(context).ee_velocity)

    def _calc_wheel_contacts(self, context, value):
        """Drake's contact points on each wheel and the vertical contact force on it
        (right, then left), from one pass over the contact results."""
        slot = self._wheel_slot
        points, forces = ([], []), np.zeros(2)
        results = self._contact.Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            k_A, k_B = slot.get(info.bodyA_index()), slot.get(info.bodyB_index())
            if k_A is None and k_B is None:
                continue
            f_z = info.contact_force()[2]  # on body B, in the world frame
            for k, sign in ((k_A, -1.0), (k_B, 1.0)):
                if k is not None:
                    points[k].append(info.contact_point())
                    forces[k] += sign * f_z
        value.set_value((points, forces))

    def _calc_slip(self, context, output):
        ctx = self._kin.Eval(context).context
        points = self._wheel_contacts.Eval(context)[0]
        slip = []
        for (body, axis), on_wheel in zip(self._wheels, points):
            X_WW = self._plant.EvalBodyPoseInWorld(ctx, body)
            V_WW = self._plant.EvalBodySpatialVelocityInWorld(ctx, body)
            a = X_WW.rotation().matrix() @ axis
            if len(on_wheel) == 1:  # where Drake's point contact acts (a tyre edge)
                p_WoC = on_wheel[0] - X_WW.translation()
            elif on_wheel:
                p_WoC = np.mean(on_wheel, axis=0) - X_WW.translation()
            else:  # off the floor: the point at the bottom of the tyre
                down = -(_E_Z - (_E_Z @ a) * a)
                p_WoC = self._R * down / np.linalg.norm(down)
            v_C = V_WW.translational() + _cross(V_WW.rotational(), p_WoC)
            forward = _cross(a, _E_Z)
            forward /= np.linalg.norm(forward)
            slip += [v_C @ forward, v_C @ _cross(_E_Z, forward)]
        output.SetFromVector(slip)

    def _calc_normal_forces(self, context, output):
        output.SetFromVector(self._wheel_contacts.Eval(context)[1])

    def _calc_tipping(self, context, output):
        ctx = self._kin.Eval(context).context
        R = self._plant.EvalBodyPoseInWorld(ctx, self.base).rotation().matrix()
        lift = max(self._plant.EvalBodyPoseInWorld(ctx, body).translation()[2] - self._R
                   for body, _ in self._wheels)
        # roll and pitch of the body-fixed x-y-z (roll-pitch-yaw) angles
        output.SetFromVector([math.atan2(R[2, 1], R[2, 2]),
                              math.asin(max(-1.0, min(1.0, -R[2, 0]))), lift])

    def _calc_generalized_force(self, context, output):
        f = np.zeros(self._plant.num_velocities())
        if self._disturbance.HasValue(context):
            f[self._v_joint] = self._disturbance.Eval(context)
        output.SetFromVector(f)


def _check_structure(model: MobileManipulatorModel) -> None:
    """The contact plant takes the file as it is: its base origin is P and every joint
    is a wheel or arm joint (locked joints and an offset base are not rebuilt here)."""
    if model.locked_joints:
        raise ValueError("the contact plant cannot lock joints yet: "
                         f"{', '.join(model.locked_joints)} would move freely")
    if not np.allclose(model.P_in_base, 0.0, atol=1e-12):
        raise ValueError(f"the contact plant needs the base origin of '{model.config.base_body}'"
                         " on the floor under the axle midpoint")


def _add_contact_geometry(plant, model, contact):
    """Wheel cylinders from the model's wheel radius and the scenario's casters, for a
    robot file without ``<collision>`` elements."""
    cfg = model.config
    mu = CoulombFriction(contact.friction, contact.friction)
    for name in cfg.wheel_joints:
        joint = plant.GetJointByName(name)
        axis = joint.revolute_axis()
        # cylinder axis (z) along the wheel axle
        R_BG = RotationMatrix.MakeFromOneVector(axis, 2)
        plant.RegisterCollisionGeometry(
            joint.child_body(), RigidTransform(R_BG, np.zeros(3)),
            Cylinder(model.wheel_radius, 0.25 * model.wheel_radius), f"{name}_tyre", mu)
    base = plant.GetBodyByName(cfg.base_body)
    for k, (x, y, radius, lift) in enumerate(contact.casters):
        plant.RegisterCollisionGeometry(
            base, RigidTransform([x, y, radius + lift]), Sphere(radius), f"caster_{k}",
            CoulombFriction(0.0, 0.0))


class MultibodyRobot(Diagram):
    """The robot as a discrete MultibodyPlant with contact, with the ports of
    :class:`MobileManipulatorPlant`.

    .. pydrake_system::

        name: MultibodyRobot
        input_ports:
        - control
        - disturbance (optional)
        output_ports:
        - state
        - ee_position
        - ee_velocity
        - positions
        - slip
        - normal_forces
        - tipping
        - contact_results
        - query_object
        - multibody_state

    Made by :func:`add_multibody_robot`; ports as in :class:`FloatingBaseAdapter`
    (``contact_results`` and ``query_object`` of the plant and its SceneGraph, for
    ``ContactVisualizer`` and ``MeshcatVisualizer``; ``multibody_state`` the plant's own
    state).  Attributes: ``plant``, ``scene_graph``, ``adapter``, ``model``, ``contact``.
    """

    def __init__(self, model: MobileManipulatorModel, contact, q0=None):
        Diagram.__init__(self)
        check_contact_config(contact)
        _check_structure(model)
        self.model, self.contact = model, contact
        builder = DiagramBuilder()
        config = MultibodyPlantConfig(
            time_step=contact.time_step, discrete_contact_approximation=contact.discrete_solver,
            contact_model=contact.contact_model)
        plant, scene_graph = AddMultibodyPlant(config, builder)
        parser = Parser(plant)
        parser.SetStrictParsing()
        try:
            parser.AddModels(str(model.model_file))
        except RuntimeError as err:
            raise ValueError(f"cannot parse model file {model.model_file}: "
                             f"{_one_line(err)}") from None
        cfg = model.config
        base = plant.GetBodyByName(cfg.base_body)
        for index in list(plant.GetJointIndices()):
            joint = plant.get_joint(index)
            if joint.child_body().index() == base.index() and \
                    joint.parent_body().index() == plant.world_body().index():
                plant.RemoveJoint(joint)  # the base floats on its wheels and casters
        # roll-pitch-yaw floating joint: its yaw is a coordinate, never wrapped
        # (a quaternion's yaw would need unwrapping for paths that turn the robot)
        plant.AddJoint(RpyFloatingJoint(f"{cfg.base_body}_floating", plant.world_frame(),
                                        base.body_frame()))
        if not any(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(name))
                   for name in [cfg.base_body, *[plant.GetJointByName(j).child_body().name()
                                                 for j in cfg.wheel_joints]]):
            _add_contact_geometry(plant, model, contact)
        if plant.num_actuators() == 0:
            for name in [*cfg.wheel_joints, *cfg.arm_joints]:  # the package's order
                plant.AddJointActuator(f"{name}_actuator", plant.GetJointByName(name))
        ground = ProximityProperties()
        AddContactMaterial(point_stiffness=contact.ground_stiffness,
                           friction=CoulombFriction(contact.friction, contact.friction),
                           properties=ground)
        plant.RegisterCollisionGeometry(
            plant.world_body(), RigidTransform(), HalfSpace(), "ground", ground)
        plant.Finalize()
        self.plant = plant
        if q0 is not None:
            self._set_defaults(np.asarray(q0, dtype=float))
        adapter = builder.AddNamedSystem("adapter", FloatingBaseAdapter(plant, model))
        builder.Connect(plant.get_state_output_port(), adapter.GetInputPort("multibody_state"))
        builder.Connect(plant.get_contact_results_output_port(),
                        adapter.GetInputPort("contact_results"))
        actuation = builder.AddNamedSystem("actuation", MatrixGain(adapter.actuation_matrix))
        builder.Connect(actuation.get_output_port(), plant.get_actuation_input_port())
        builder.Connect(adapter.GetOutputPort("generalized_force"),
                        plant.get_applied_generalized_force_input_port())
        builder.ExportInput(actuation.get_input_port(), "control")
        builder.ExportInput(adapter.GetInputPort("disturbance"), "disturbance")
        for name in ("state", "ee_position", "ee_velocity", "positions", "slip",
                     "normal_forces", "tipping"):
            builder.ExportOutput(adapter.GetOutputPort(name), name)
        builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
        builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
        builder.ExportOutput(plant.get_state_output_port(), "multibody_state")
        self.scene_graph, self.adapter = scene_graph, adapter
        builder.BuildInto(self)

    def _set_defaults(self, q):
        plant, model = self.plant, self.model
        if q.shape != (model.nq,):
            raise ValueError(f"q0 must have {model.nq} entries, got shape {q.shape}")
        base = plant.GetJointByName(f"{model.config.base_body}_floating")
        base.set_default_angles([0.0, 0.0, q[2]])
        base.set_default_translation([q[0], q[1], 0.0])
        for name, value in zip([*model.config.wheel_joints, *model.config.arm_joints], q[3:]):
            plant.GetJointByName(name).set_default_positions([value])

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
        base.SetTranslation(plant_context, [q[0], q[1], 0.0])
        positions = plant.GetPositions(plant_context)
        velocities = plant.GetVelocities(plant_context)
        for name, value, rate in zip([*model.config.wheel_joints, *model.config.arm_joints],
                                     q[3:], z):
            joint = plant.GetJointByName(name)
            positions[joint.position_start()] = value
            velocities[joint.velocity_start()] = rate
        plant.SetPositions(plant_context, positions)
        plant.SetVelocities(plant_context, velocities)
        R, L = model.wheel_radius, model.half_track
        speed, turn = 0.5 * R * (z[0] + z[1]), 0.5 * R / L * (z[0] - z[1])  # Eq. 3
        heading = np.array([math.cos(q[2]), math.sin(q[2]), 0.0])
        base.set_angular_velocity(plant_context, [0.0, 0.0, turn])
        base.set_translational_velocity(plant_context, speed * heading)


def add_multibody_robot(builder, model: MobileManipulatorModel, contact, q0=None,
                        name: str = "plant") -> MultibodyRobot:
    """Add the robot of ``model``'s file as a contact plant to ``builder``.

    Parameters
    ----------
    builder : DiagramBuilder
        The caller's builder; the :class:`MultibodyRobot` is added to it under ``name``.
    model : MobileManipulatorModel
        Its ``model_file`` and ``config`` are parsed again into a discrete MultibodyPlant
        (the base joint removed: the platform floats); its wheel radius and half track
        define the package's coordinates.
    contact : ContactConfig
        Step, friction, contact model, discrete solver, casters and tipping thresholds
        (:class:`pathfollow_drake.scenarios.ContactConfig`).
    q0 : array, optional
        Default configuration in the package's coordinates (the base on the floor, at
        rest); ``set_state`` sets ``(q, z)`` in a context.

    The file's ``<collision>`` elements are used where the wheels or the base have any,
    else wheel cylinders of the model's wheel radius and ``contact.casters``; actuators
    are added in the package's order if the file has none; the ground is a half-space
    with friction ``contact.friction``.
    """
    robot = MultibodyRobot(model, contact, q0=q0)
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
                f"beyond contact.max_tilt = {contact.max_tilt:g} at t = {t:.3f} s")
    if lift > contact.max_wheel_lift:
        return (f"a wheel left the ground: {lift * 1e3:.3g} mm above rolling height, beyond "
                f"contact.max_wheel_lift = {contact.max_wheel_lift:g} m at t = {t:.3f} s")
    return None
