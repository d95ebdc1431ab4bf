"""Live tuning in Meshcat: sliders for the gains and the desired speed and offsets, a
"push" button and a "stop" button.

:class:`MeshcatTuning` reads the controls at a fixed rate of simulated time, between the
run's ``AdvanceTo`` calls (:meth:`MeshcatTuning.advance_to`), and sets the planner's and
the controller's numeric parameters through their own ``set_gain``;
:func:`add_tuning` wires it into a closed loop (``build_diagram(..., tuning=True)``
does it for a scenario).  The caller creates the ``Meshcat``; nothing here opens a
browser.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

__all__ = ["DEFAULT_PUSH", "TUNABLES", "MeshcatTuning", "Tunable", "add_tuning"]


@dataclass(frozen=True)
class Tunable:
    """One live parameter: a Meshcat slider named ``name`` and the gain it sets.

    ``system`` names the attribute of :class:`~pathfollow_drake.PathFollowingController`
    that holds the system (``planner`` or ``controller``); that system's
    ``set_gain(context, name, value)`` receives the slider's number.  For a matrix gain
    a number means ``value * I``.  A system without that name in its
    ``parameter_index`` (e.g. a planner fed by a ``TrajectorySource``, which has no
    ``v_d``) gets no slider for it.  The slider spans ``[minimum, maximum]`` in increments
    of ``step``.
    """

    name: str
    system: str
    minimum: float
    maximum: float
    step: float


#: The sliders, in the order they appear.  A new live parameter is one more entry
#: (and a ``set_gain``/``get_gain`` name in its system).
TUNABLES = (
    Tunable("Kk", "planner", 1.0, 300.0, 1.0),                 # Eq. 27
    Tunable("Ko", "planner", 0.1, 50.0, 0.1),                  # the orientation rows
    Tunable("Kd", "controller", 1.0, 1000.0, 1.0),             # Eq. 34
    Tunable("K", "controller", 0.0, 100.0, 0.5),               # Eq. 34
    Tunable("Lambda", "controller", 0.01, 10.0, 0.01),         # Eq. 35
    Tunable("boundary_layer", "controller", 0.0, 0.5, 0.001),  # sat(sigma / phi)
    Tunable("v_d", "planner", 0.0, 0.5, 0.005),                # s_d' (Eq. 55), m/s
    Tunable("d2_d", "planner", -0.2, 0.2, 0.005),              # xi_d offsets (Eq. 55), m
    Tunable("d3_d", "planner", -0.2, 0.2, 0.005),
)

#: The default push: a shove on the arm, 500 N m about q1, 1000 N along q2, 200 N m
#: about q3 (wheels untouched), for the package's ``z = (omegaR, omegaL, q1', q2', q3')``;
#: in the ``paper-ideal`` loop it moves the end-effector about 2 cm off its course.
DEFAULT_PUSH = (0.0, 0.0, 500.0, 1000.0, 200.0)

PUSH_BUTTON = "push"
STOP_BUTTON = "stop"


def _slider_value(gain) -> float:
    """The number a slider shows for a gain: the mean of a matrix's diagonal."""
    gain = np.asarray(gain, dtype=float)
    return float(np.mean(np.diag(gain))) if gain.ndim == 2 else float(gain)


class MeshcatTuning(LeafSystem):
    """Meshcat controls for a running closed loop.

    .. pydrake_system::

        name: MeshcatTuning
        output_ports:
        - disturbance

    The run reads the controls every ``1 / rate`` seconds of simulated time, between
    two ``Simulator.AdvanceTo`` calls (:meth:`advance_to`, which ``simulate(...,
    tuning=True)`` uses; or :meth:`poll` in a loop of your own):

    - A slider whose value changed since the last read sets its gain (see
      :data:`TUNABLES`) to ``value * I`` (a number for the boundary layer, the desired
      speed ``v_d`` and the offsets ``d2_d``, ``d3_d``; a new speed time-warps the
      profile, so ``s_d`` stays continuous, see
      :class:`~pathfollow_drake.systems.planner.system.KinematicPlanner`), through that system's own
      ``set_gain`` in its own context.  A gain given as a matrix keeps its matrix until
      its slider moves; the slider starts at the mean of its diagonal.  Untouched
      sliders change nothing.
    - "push" (each click): ``disturbance`` becomes the half-sine pulse
      ``push_force * sin(pi (t - t0) / push_duration)`` for ``t0 <= t <= t0 +
      push_duration``, ``t0`` the read that saw the click, and 0 otherwise; so each
      entry is bounded by ``|push_force|`` and lasts ``push_duration`` seconds.  Wire it
      to the plant's ``disturbance`` input (generalized forces in ``z`` coordinates).
    - "stop": the run ends at that read (:meth:`advance_to` returns True).

    The last slider values, the click counts and ``t0`` are this system's discrete
    state; no event of this system writes another system's context.  A change read at
    ``t_k`` acts exactly as a ``set_gain`` between ``AdvanceTo(t_k)`` and the next
    ``AdvanceTo``.

    Parameters
    ----------
    meshcat : Meshcat
        The viewer whose controls are added (the sliders of :data:`TUNABLES` and the
        buttons of an earlier tuned run in it are replaced).
    systems : dict
        ``Tunable.system`` name -> the system; entries whose system is missing (e.g. no
        ``controller`` in a kinematic loop) or lacks the parameter get no slider.
    context : Context
        A context of those systems to read the sliders' starting values from.
    push_force : vector, optional
        The push's peak generalized force (``n_z``); None: no push button and no
        ``disturbance`` port.
    push_duration : float
        The push's length in seconds.
    rate : float
        Reads per second of simulated time.
    tunables : sequence of Tunable
        The sliders (default :data:`TUNABLES`).
    """

    def __init__(self, meshcat, systems: dict, context, push_force=None,
                 push_duration: float = 0.2, rate: float = 20.0, tunables=TUNABLES):
        LeafSystem.__init__(self)
        if not (np.isfinite(rate) and rate > 0):
            raise ValueError(f"tuning rate must be positive, got {rate}")
        if not (np.isfinite(push_duration) and push_duration > 0):
            raise ValueError(f"push duration must be positive, got {push_duration}")
        self._meshcat = meshcat
        self._tunables = [t for t in tunables if systems.get(t.system) is not None
                          and t.name in systems[t.system].parameter_index]
        self._systems = {t.name: systems[t.system] for t in self._tunables}
        # controls of an earlier tuned run in this viewer go first
        for name in set(meshcat.GetSliderNames()) & {t.name for t in (*TUNABLES, *tunables)}:
            meshcat.DeleteSlider(name)
        for name in set(meshcat.GetButtonNames()) & {PUSH_BUTTON, STOP_BUTTON}:
            meshcat.DeleteButton(name)
        start = []
        for t in self._tunables:
            system = self._systems[t.name]
            value = _slider_value(system.get_gain(system.GetMyContextFromRoot(context), t.name))
            start.append(meshcat.AddSlider(t.name, t.minimum, t.maximum, t.step, value))
        buttons = [STOP_BUTTON] if push_force is None else [PUSH_BUTTON, STOP_BUTTON]
        for name in buttons:
            meshcat.AddButton(name)
        self.push_duration = float(push_duration)
        self.push_force = None
        n = len(self._tunables)
        # discrete state: [slider values (n), push clicks, stop clicks, t0 of the push,
        # time of the last read]
        self._n = n
        self._memory = self.DeclareDiscreteState(BasicVector(np.array(
            [*start, 0.0, 0.0, -np.inf, -np.inf])))
        if push_force is not None:
            force = np.asarray(push_force, dtype=float)
            if force.ndim != 1 or not np.all(np.isfinite(force)):
                raise ValueError(f"push force must be a vector of finite numbers, got "
                                 f"{push_force}")
            self.push_force = force
            self.DeclareVectorOutputPort(
                "disturbance", force.size, self._calc_disturbance,
                prerequisites_of_calc={self.time_ticket(), self.xd_ticket()})
        self.period = 1.0 / rate

    @property
    def slider_names(self) -> list:
        """The sliders this system reads, in order."""
        return [t.name for t in self._tunables]

    def attach(self, root_context):
        """Kept for compatibility; nothing to attach: :meth:`advance_to` and :meth:`poll`
        take the simulator or the root context."""

    def push_profile(self, t, t0) -> np.ndarray:
        """The push's generalized force at times ``t`` for a push read at ``t0``."""
        tau = np.asarray(t, dtype=float) - t0  # +inf before any push (t0 = -inf)
        active = (tau >= 0) & (tau <= self.push_duration)
        phase = np.clip(tau, 0.0, self.push_duration) / self.push_duration
        shape = np.where(active, np.sin(np.pi * phase), 0.0)
        return np.multiply.outer(shape, self.push_force)

    def _calc_disturbance(self, context, output):
        t0 = context.get_discrete_state(self._memory).GetAtIndex(self._n + 2)
        output.SetFromVector(self.push_profile(context.get_time(), t0))

    def poll(self, root_context) -> bool:
        """Read the controls once (at the root context's time): changed sliders set their
        gains, a new click of "push" starts a push now.  Returns True when "stop" was
        clicked since the last read."""
        own = self.GetMyMutableContextFromRoot(root_context)
        memory = own.get_discrete_state(self._memory).get_value().copy()
        meshcat = self._meshcat
        for i, t in enumerate(self._tunables):
            value = meshcat.GetSliderValue(t.name)
            if value != memory[i]:
                system = self._systems[t.name]
                system.set_gain(system.GetMyMutableContextFromRoot(root_context), t.name, value)
                memory[i] = value
        n = self._n
        if self.push_force is not None:
            clicks = meshcat.GetButtonClicks(PUSH_BUTTON)
            if clicks > memory[n]:
                memory[n] = clicks
                memory[n + 2] = root_context.get_time()
        stop = meshcat.GetButtonClicks(STOP_BUTTON) > memory[n + 1]
        if stop:
            memory[n + 1] = meshcat.GetButtonClicks(STOP_BUTTON)
        memory[n + 3] = root_context.get_time()
        own.SetDiscreteState(int(self._memory), memory)
        return bool(stop)

    def advance_to(self, simulator, t_final: float) -> bool:
        """``simulator.AdvanceTo(t_final)`` with a :meth:`poll` at every multiple of the
        read period on the way: the start time included if it is one not yet read,
        ``t_final`` excluded (a read there is the next call's first, so controls changed
        between two calls act at once, as a ``set_gain`` between two ``AdvanceTo``
        would).  Returns True when "stop" ended the run early (the context's time is then
        that read's), False otherwise; a monitor's termination also ends it early."""
        context = simulator.get_mutable_context()
        while True:
            t_read = self._next_read(context)
            if t_read >= t_final - 1e-12:
                break
            if t_read > context.get_time():
                status = simulator.AdvanceTo(t_read)
                if status.reason() == status.ReturnReason.kReachedTerminationCondition:
                    return False  # the run's monitor stopped it
            if self.poll(context):
                return True
        if context.get_time() < t_final:
            simulator.AdvanceTo(t_final)
        return False

    def _next_read(self, root_context) -> float:
        """The first multiple of the read period at or after the context's time that has
        not been read yet."""
        t = root_context.get_time()
        last = self.GetMyContextFromRoot(root_context).get_discrete_state(
            self._memory).GetAtIndex(self._n + 3)
        k = int(np.ceil(t / self.period - 1e-9))
        if k * self.period <= last + 1e-12:
            k += 1
        return k * self.period


def add_tuning(builder, meshcat, controller, plant=None, push_force=None,
               push_duration: float = 0.2, rate: float = 20.0, tunables=TUNABLES,
               disturbance_port=None):
    """Add a :class:`MeshcatTuning` named ``tuning`` for ``controller`` (a
    :class:`~pathfollow_drake.PathFollowingController` in ``builder``).

    With a ``plant`` that has a ``disturbance`` input, the push button drives it (or
    drives ``disturbance_port``, e.g. an input of an ``Adder`` that also carries another
    disturbance into the plant);
    ``push_force`` defaults to :data:`DEFAULT_PUSH` (generalized forces in ``z``
    coordinates; a robot with another ``n_z`` gets no push button unless given one).
    Returns the system; run the simulation with its :meth:`~MeshcatTuning.advance_to`
    (``tuning.advance_to(simulator, t)`` in place of ``simulator.AdvanceTo(t)``).
    """
    systems = {"planner": controller.planner, "controller": controller.controller}
    context = controller.CreateDefaultContext()
    if disturbance_port is None and plant is not None and plant.HasInputPort("disturbance"):
        disturbance_port = plant.GetInputPort("disturbance")
    pushable = disturbance_port is not None
    if pushable and push_force is None:
        # the default fits the package's robot; another robot needs its own push_force
        pushable = disturbance_port.size() == len(DEFAULT_PUSH)
        push_force = DEFAULT_PUSH
    tuning = builder.AddNamedSystem("tuning", MeshcatTuning(
        meshcat, systems, context, push_force=push_force if pushable else None,
        push_duration=push_duration, rate=rate, tunables=tunables))
    if pushable:
        size = disturbance_port.size()
        if tuning.push_force.size != size:
            raise ValueError(f"push force must have {size} entries, got "
                             f"{tuning.push_force.size}")
        builder.Connect(tuning.GetOutputPort("disturbance"), disturbance_port)
    return tuning

