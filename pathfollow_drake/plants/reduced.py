"""The reduced-model plants: the simulated robot as Drake LeafSystems, and their kinds.

:class:`MobileManipulatorPlant` integrates the constrained dynamics of Eq. 7 (true model)
in the state ``(q, z)``; :class:`KinematicPlant` is the velocity-controlled robot of the
kinematic level (``z = z_ref`` imposed), used for Theorem 1 and fast planning.
:class:`DynamicPlantConfig` and :class:`KinematicPlantConfig` are their config parts
(``plant: !DynamicPlantConfig {}``, ``plant: !KinematicPlantConfig {}``), with their
checks and how each is added to a builder and driven.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, ContinuousStateIndex, LeafSystem

from ..robot import MobileManipulatorModel
from ..robot import kernels as robot_kernels
from ..robot.limits import effort_vector, saturate
from ..systems.gains import as_gain_matrix

__all__ = ["DynamicPlantConfig", "JointStops", "KinematicPlant", "KinematicPlantConfig",
           "MobileManipulatorPlant"]


@dataclass(frozen=True)
class JointStops:
    """End stops of the joints whose rates are ``z`` (entry ``i`` is the joint of
    ``q[3 + i]``: the wheels, then the arm), as the hardware has them.

    ``lower``, ``upper`` (``n_z``; ``-inf``/``inf`` where none); for the dynamic plant a
    unilateral linear spring-damper at each stop, ``stiffness`` and ``damping``
    (``n_z``): beyond the upper stop by ``d = q_i - upper_i > 0`` the joint feels
    ``f_i = -max(0, k_i d + c_i z_i)`` (it pushes, never pulls), at the lower stop the
    mirror image; for the kinematic plant ``rate`` (1/s): a rate into a stop is clipped
    to ``rate`` times the distance left, so a step of ``h <= 1 / rate`` of any explicit
    Runge-Kutta scheme ends at the stop at most.
    """

    lower: np.ndarray
    upper: np.ndarray
    stiffness: np.ndarray | None = None
    damping: np.ndarray | None = None
    rate: float | None = None

    @classmethod
    def from_limits(cls, model, limits, step: float, q0=None, frequency: float | None = None,
                    damping_ratio: float = 1.0) -> "JointStops | None":
        """The stops of ``limits`` (a :class:`~pathfollow_drake.robot.limits.JointLimits`, or
        None) for a plant integrated at ``step`` seconds, None when there are none.

        Each stop is a critically damped (``damping_ratio`` 1) oscillator on the inertia
        the joint feels with every other joint free, ``m_i = 1 / (Q*(q0)^-1)_ii``:
        ``k_i = m_i w^2``, ``c_i = 2 zeta m_i w``.  Joints that press their stops together
        couple: with ``rho`` the largest eigenvalue of ``Q*^-1 diag(m)`` over the joints
        that have stops (1 for one joint, up to their number for serial joints along one
        axis), their modes reach ``w sqrt(rho)`` and their damping rates
        ``2 zeta w rho``, so the default ``w = min(0.5 / (h sqrt(rho)), 1 / (2 zeta h
        rho))`` keeps both inside an explicit Runge-Kutta step's stability (``h`` the
        ``step``; ``frequency`` overrides it).  A force ``F`` then presses the joint
        ``F / (m_i w^2)`` into its stop, and a joint that hits it at speed ``v`` goes at
        most ``v / (e w)`` past it.  The kinematic plant's ``rate`` is ``1 / step``."""
        if limits is None:
            return None
        lower, upper = limits.lower[3:].copy(), limits.upper[3:].copy()
        stopped = np.isfinite(lower) | np.isfinite(upper)
        if not stopped.any():
            return None
        if not (np.isfinite(step) and step > 0):
            raise ValueError(f"joint stops need a positive step, got {step}")
        q = np.zeros(model.nq) if q0 is None else np.asarray(q0, dtype=float)
        Q_inv = np.linalg.inv(model.Q_star(q))
        m = 1.0 / np.diag(Q_inv)
        sub = Q_inv[np.ix_(stopped, stopped)] * np.sqrt(np.outer(m[stopped], m[stopped]))
        rho = max(float(np.max(np.linalg.eigvalsh(sub))), 1.0)
        if frequency is None:
            w = min(0.5 / (step * np.sqrt(rho)), 1.0 / (2.0 * damping_ratio * step * rho))
        else:
            w = float(frequency)
        if not (np.isfinite(w) and w > 0):
            raise ValueError(f"stop frequency must be positive, got {frequency}")
        return cls(lower, upper, m * w**2, 2.0 * damping_ratio * m * w, 1.0 / step)

    def force(self, q, z) -> np.ndarray:
        """The stops' generalized forces (``n_z``) at ``(q, z)``."""
        qj = q[3:]
        above, below = qj - self.upper, self.lower - qj
        k, c = self.stiffness, self.damping
        push_down = np.where(above > 0, np.maximum(0.0, k * above + c * z), 0.0)
        push_up = np.where(below > 0, np.maximum(0.0, k * below - c * z), 0.0)
        return push_up - push_down

    def clip(self, q, z) -> np.ndarray:
        """The rates ``z`` with each rate into a stop at most ``rate`` times the distance
        left to it (so zero at the stop)."""
        qj = q[3:]
        return np.clip(z, self.rate * (self.lower - qj), self.rate * (self.upper - qj))


def _default_state(model, q0, z0):
    q = np.zeros(model.nq) if q0 is None else np.asarray(q0, dtype=float)
    z = np.zeros(model.nz) if z0 is None else np.asarray(z0, dtype=float)
    if q.shape != (model.nq,) or z.shape != (model.nz,):
        raise ValueError(f"state needs q of {model.nq} and z of {model.nz} entries,"
                         f" got {q.shape} and {z.shape}")
    return q, z


class _RobotOutputs(LeafSystem):
    """Output ports shared by both plants; subclasses provide ``_q_z(context)``."""

    def _declare_outputs(self):
        model = self._model
        ticket = {self.xc_ticket()} if self._continuous_z else {self.all_sources_ticket()}
        # the state itself: copied by Drake, no Python callback
        self._state_port = self.DeclareStateOutputPort("state", ContinuousStateIndex(0))
        self.DeclareVectorOutputPort(
            "ee_position", 3, self._calc_ee_position, prerequisites_of_calc={self.xc_ticket()}
        )
        self.DeclareVectorOutputPort(
            "ee_velocity", 3, self._calc_ee_velocity, prerequisites_of_calc=ticket
        )
        self.DeclareVectorOutputPort(
            "positions", model.nq, self._calc_positions, prerequisites_of_calc={self.xc_ticket()}
        )

    @property
    def model(self) -> MobileManipulatorModel:
        """The robot model this plant integrates."""
        return self._model

    def _calc_ee_position(self, context, output):
        q = self._state_port.Eval(context)[: self._model.nq]
        output.SetFromVector(self._model.ee_position(q))

    def _calc_ee_velocity(self, context, output):
        q, z = self._q_z(context)
        _, _, Jv, Gb = self._model.kinematics(q)
        output.SetFromVector(robot_kernels.ee_velocity(Jv, Gb, z))  # p' = J* z (Eq. 26)

    def _calc_positions(self, context, output):
        q = self._state_port.Eval(context)[: self._model.nq]
        output.SetFromVector(self._model.plant_positions(q))


class MobileManipulatorPlant(_RobotOutputs):
    """Dynamics of the mobile manipulator in the auxiliary velocities (Eq. 7).

    .. pydrake_system::

        name: MobileManipulatorPlant
        input_ports:
        - control
        - disturbance (optional)
        output_ports:
        - state
        - ee_position
        - ee_velocity
        - positions
        - actuation

    Continuous state ``(q, z)``: ``q = (x, y, phi, thetaR, thetaL, q1, q2, q3)`` and
    ``z = (omegaR, omegaL, q1', q2', q3')`` for the package's robot (13 numbers; in
    general ``n_q + n_z`` with the sizes of :class:`MobileManipulatorModel`).

    - ``control``: ``tau`` (``n_z``): wheel torques, then arm joint torques/forces.
      With ``effort_limits`` each entry saturates at its limit, as an actuator does:
      the robot gets ``clip(tau, -effort_limits, effort_limits)``.
    - ``disturbance``: generalized forces added to ``B* tau`` in the z coordinates
      (zero when unconnected), for robustness studies; added after the actuator.
    - ``state``: ``(q, z)``; ``ee_position``: ``p(q)``; ``ee_velocity``: ``p' = J* z``;
      ``positions``: q in the MultibodyPlant's own order (for visualization);
      ``actuation``: the torques the actuators apply (``control``, saturated).

    Derivatives: ``q' = Gbar(q) z`` and ``Q* z' = B* tau + disturbance - C* z - D*``.
    The plant integrates the true model: a model with dropped terms is refused.
    ``q0``, ``z0`` set the default state (zeros when omitted); ``effort_limits`` (``n_z``,
    ``inf`` where none) the actuators' largest ``|tau_i|`` (None: no saturation).
    """

    _continuous_z = True

    def __init__(self, model: MobileManipulatorModel | None = None, q0=None, z0=None,
                 effort_limits=None, stops: JointStops | None = None):
        LeafSystem.__init__(self)
        model = model if model is not None else MobileManipulatorModel()
        if not model.is_exact:
            raise ValueError("the plant needs a model without dropped terms (a true model)")
        self._model = model
        nz = model.nz
        self._effort = effort_vector(effort_limits, nz)
        self.stops = stops
        # (q, z) as plain continuous state (z is not q'); default: (q0, z0), else zeros
        self.DeclareContinuousState(BasicVector(np.concatenate(_default_state(model, q0, z0))))
        self._control = self.DeclareVectorInputPort("control", nz)
        self._disturbance = self.DeclareVectorInputPort("disturbance", nz)
        self._declare_outputs()
        self.DeclareVectorOutputPort(
            "actuation", nz, self._calc_actuation,
            prerequisites_of_calc={self.input_port_ticket(self._control.get_index())})

    def _q_z(self, context):
        x = self._state_port.Eval(context)
        return x[: self._model.nq], x[self._model.nq :]

    def DoCalcTimeDerivatives(self, context, derivatives):
        model = self._model
        q, z = self._q_z(context)
        tau = self._control.Eval(context)
        if self._effort is not None:
            tau = saturate(tau, self._effort)  # the actuator, before the disturbance
        if self._disturbance.HasValue(context):
            tau = tau + self._disturbance.Eval(context)
        if self.stops is not None:
            tau = tau + self.stops.force(q, z)  # the end stops, as on the robot
        derivatives.SetFromVector(model._state_derivatives(q, z, tau))  # Eqs. 3 and 7

    def _calc_actuation(self, context, output):
        tau = self._control.Eval(context)
        output.SetFromVector(tau if self._effort is None else saturate(tau, self._effort))

    def set_state(self, context, q, z=None):
        """Set ``(q, z)`` in this system's context (``z`` defaults to zero)."""
        context.SetContinuousState(np.concatenate(_default_state(self._model, q, z)))

    @property
    def effort_limits(self) -> np.ndarray | None:
        """The actuators' limits (``n_z``), or None without saturation."""
        return self._effort


class KinematicPlant(_RobotOutputs):
    """The velocity-controlled robot: ``z`` is an input, ``q' = Gbar(q) z``.

    .. pydrake_system::

        name: KinematicPlant
        input_ports:
        - z
        output_ports:
        - state
        - ee_position
        - ee_velocity
        - positions

    Continuous state ``q`` (``n_q``), which is also the ``state`` output: ``z`` is the
    input, and ``state`` does not depend on it, so a planner fed by ``state`` can drive
    ``z`` without an algebraic loop.  ``ee_velocity`` is ``J*(q) z`` (direct feedthrough).
    """

    _continuous_z = False

    def __init__(self, model: MobileManipulatorModel | None = None, q0=None,
                 stops: JointStops | None = None):
        LeafSystem.__init__(self)
        model = model if model is not None else MobileManipulatorModel()
        self._model = model
        self.stops = stops
        self.DeclareContinuousState(BasicVector(_default_state(model, q0, None)[0]))
        self._z = self.DeclareVectorInputPort("z", model.nz)
        self._declare_outputs()

    def _q_z(self, context):
        q, z = self._state_port.Eval(context), self._z.Eval(context)
        if self.stops is not None:
            z = self.stops.clip(q, z)  # a joint at a stop stays at it
        return q, z

    def DoCalcTimeDerivatives(self, context, derivatives):
        q, z = self._q_z(context)
        derivatives.SetFromVector(self._model.Gbar(q) @ z)  # Eq. 3

    def set_state(self, context, q, z=None):
        """Set ``q`` in this system's context (``z`` is an input here and is ignored)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self._model.nq,):
            raise ValueError(f"q must have {self._model.nq} entries, got shape {q.shape}")
        context.SetContinuousState(q)


def _positive(name: str, value) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number, got {value}")


class _ReducedPlant:
    """What the two reduced-model kinds share: the package's own plant systems."""

    def stiffest_rate(self, scenario, model):
        """``(rate, what)``: the fastest decay rate of the loop the scenario's integrator
        must step, 1/s, and what it is."""
        raise NotImplementedError

    def log_ports(self, plant) -> dict:
        """Extra signals to log (none beyond the common ones)."""
        return {}

    def monitor(self, plant, root_context):
        """A per-step check of the plant (none)."""
        return None


@dataclass
class DynamicPlantConfig(_ReducedPlant):
    """The reduced model of Eq. 7 (perfect rolling, no lateral slip: the paper's plant),
    driven by the sliding-mode controller; integrated by the scenario's ``simulator``.

    The actuators saturate at the scenario's effort limits (``limits``).  ``stops``
    (default true): each joint stop of the limits is an end stop of the plant, a
    critically damped unilateral spring-damper on the inertia the joint feels with every
    other joint free, ``m_i = 1 / (Q*(q0)^-1)_ii``, at ``stop_frequency`` rad/s (0: as
    stiff as the simulator's step allows, ``0.5 / max_step_size`` for a joint alone,
    less for joints that press their stops together), so a force ``F`` presses a joint
    ``F / (m_i w^2)`` into its stop (:class:`JointStops`)."""

    stops: bool = True
    stop_frequency: float = 0.0

    def check(self, scenario, model) -> None:
        """The stop frequency is >= 0."""
        if not self.stop_frequency >= 0:
            raise ValueError(f"plant.stop_frequency must be >= 0, got {self.stop_frequency}")

    def controller_options(self, scenario) -> dict:
        """The loop has the sliding-mode controller."""
        return {"kinematic": False}

    def stiffest_rate(self, scenario, model):
        """The largest eigenvalue of ``Q*(q0)^-1 Kd``: on the sliding surface the velocity
        error obeys ``Q* e_z' = -Kd e_z`` (Eq. 34 with Property 1)."""
        Kd = as_gain_matrix(scenario.gains.Kd, model.nz, "Kd")
        Q = model.Q_star(np.asarray(scenario.q0, dtype=float))
        return float(np.max(np.linalg.eigvals(np.linalg.solve(Q, Kd)).real)), "eig(Q*^-1 Kd)"

    def add_to_builder(self, builder, model, scenario, limits):
        """Add :class:`MobileManipulatorPlant` named ``plant``."""
        effort = limits.effort if limits is not None and limits.has_effort else None
        stops = None
        if self.stops:
            stops = JointStops.from_limits(model, limits, scenario.simulator.max_step_size,
                                           q0=scenario.q0,
                                           frequency=self.stop_frequency or None)
        return builder.AddNamedSystem("plant", MobileManipulatorPlant(
            model, q0=scenario.q0, z0=scenario.z0, effort_limits=effort, stops=stops))

    def connect(self, builder, controller, plant) -> None:
        """The controller's torques drive the plant."""
        builder.Connect(controller.GetOutputPort("control"), plant.GetInputPort("control"))


@dataclass
class KinematicPlantConfig(_ReducedPlant):
    """A velocity-controlled robot, ``z = z_ref`` (the kinematic level alone: Theorem 1);
    the loop has no sliding-mode controller and no torques.  ``stops`` (default true):
    a rate into a joint stop of the limits is clipped to the distance left over the
    simulator's step, so no joint passes its stop
    (:class:`JointStops`)."""

    stops: bool = True

    def check(self, scenario, model) -> None:
        """A disturbance is a force: this plant has none to add it to."""
        if scenario.disturbance.amplitude:
            raise ValueError("a disturbance needs a dynamic plant (plant: "
                             "!DynamicPlantConfig or !ContactPlantConfig)")

    def controller_options(self, scenario) -> dict:
        """The planner alone, its ``state`` input ``q`` only."""
        return {"kinematic": True}

    def stiffest_rate(self, scenario, model):
        """The largest eigenvalue of ``Kk``: ``e_xi' = -Kk e_xi`` (Eq. 28)."""
        Kk = as_gain_matrix(scenario.gains.Kk, 3, "Kk")
        return float(np.max(np.linalg.eigvals(Kk).real)), "eig(Kk)"

    def add_to_builder(self, builder, model, scenario, limits):
        """Add :class:`KinematicPlant` named ``plant``."""
        stops = None
        if self.stops:
            stops = JointStops.from_limits(model, limits, scenario.simulator.max_step_size,
                                           q0=scenario.q0)
        return builder.AddNamedSystem("plant", KinematicPlant(model, q0=scenario.q0,
                                                              stops=stops))

    def connect(self, builder, controller, plant) -> None:
        """The planned velocities drive the plant."""
        builder.Connect(controller.GetOutputPort("z_ref"), plant.GetInputPort("z"))
