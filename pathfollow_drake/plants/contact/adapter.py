"""The contact plant's floating-base state in the package's coordinates ``(q, z)``
(:class:`FloatingBaseAdapter`), so the package's controller reads the contact plant
as it reads the reduced one.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, WeldJoint
from pydrake.systems.framework import LeafSystem, ValueProducer

from ...robot import MobileManipulatorModel
from .kernels import _PRISMATIC, _REVOLUTE, _WELD, _adapter_kinematics, _tipping, _wheel_slip

__all__ = ["FloatingBaseAdapter"]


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
