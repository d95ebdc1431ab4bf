"""The closed loop of a scenario: its diagram (assembly) and its run.

:func:`build_diagram` assembles a scenario's loop: the plant its ``plant:`` kind adds
(:mod:`pathfollow_drake.plants`), the :class:`PathFollowingController`, an optional
disturbance, the loggers and the visualization.  :func:`simulate` runs it with Drake's
``Simulator`` and returns a :class:`~pathfollow_drake.run.results.Result`.  Sweeps on Dask
live in :mod:`pathfollow_drake.study`, results in :mod:`pathfollow_drake.run.results`.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Sine, VectorLogSink

from ..common.errors import one_line
from ..common.signals import signals_outside_kernels
from ..paths import Path
from ..robot import MobileManipulatorModel
from ..robot.limits import JointLimits, resolve_limits
from ..scenario import Scenario, check_simulator_config, load_scenario, make_path
from ..systems.path_following import PathFollowingController
from ..systems.planner.system import desired_profile
from .auto_gains import gains_line, resolve_gains
from .monitor import RunMonitor, SimulationStalled, SimulationStopped, StepStability
from .reachability import check_scenario
from .results import Result, make_result, physical_warnings

__all__ = ["PathFollowingController", "Result", "SimulationStopped", "build_diagram",
           "configure_integrator", "simulate"]


@dataclass
class _Built:
    diagram: Diagram
    plant: object
    controller: PathFollowingController
    loggers: dict
    s0: float
    model: MobileManipulatorModel
    path: Path
    tuning: object = None
    limits: JointLimits | None = None
    plant_logs: tuple = ()
    scenario: Scenario | None = None  # as run: with gains: {auto: true}, the computed gains


def _models(scenario: Scenario):
    """The true model (the plant's) and the controller's nominal model."""
    model = MobileManipulatorModel(scenario.model_file or None, config=scenario.robot)
    n = scenario.nominal
    nominal = model.with_options(overrides=n.overrides, drop_gravity=n.drop_gravity,
                                 drop_inertia_entries=n.drop_inertia_entries,
                                 drop_coriolis=n.drop_coriolis, drop_damping=n.drop_damping)
    return model, nominal


def _controller(scenario: Scenario, nominal, path: Path, s0: float, limits, tunable_profile):
    d, g, c = scenario.desired, scenario.gains, scenario.controller
    orientation = scenario.orientation.task(nominal, path, scenario.q0, s0)
    desired = desired_profile(s0, speed=d.speed, length=path.length, d2=d.d2, d3=d.d3,
                              stop_time=d.stop_time)
    return PathFollowingController(
        nominal, path, s0, Kk=g.Kk, Kd=g.Kd, K=g.K, Lambda=g.Lambda, desired=desired,
        boundary_layer=c.boundary_layer, sample_period=c.sample_period,
        projection_gain=c.projection_gain, limits=limits, hold=c.hold,
        tunable_profile=tunable_profile, orientation=orientation,
        **scenario.plant.controller_options(scenario))


def _add_disturbance(builder, scenario: Scenario, model, plant, tuning: bool):
    """The scenario's sinusoidal disturbance into the plant's ``disturbance`` input;
    returns where a live push goes (with ``tuning``), or None."""
    dist = scenario.disturbance
    if not dist.amplitude or not plant.HasInputPort("disturbance"):
        return None
    zeros = [0.0] * model.nz
    sine = builder.AddNamedSystem("disturbance", Sine(
        np.asarray(dist.amplitude, dtype=float),
        2.0 * np.pi * np.asarray(dist.frequency or zeros, dtype=float),
        np.asarray(dist.phase or zeros, dtype=float)))
    target, push_port = plant.GetInputPort("disturbance"), None
    if tuning:  # the scenario's disturbance and the push button, added
        adder = builder.AddNamedSystem("disturbances", Adder(2, model.nz))
        builder.Connect(adder.get_output_port(), target)
        target, push_port = adder.get_input_port(0), adder.get_input_port(1)
    builder.Connect(sine.get_output_port(0), target)
    return push_port


def _add_loggers(builder, plant, controller, plant_logs: dict, log_rate: float) -> dict:
    """``VectorLogSink`` loggers ``log_<name>`` of the logged signals, by name."""
    period, loggers = 1.0 / log_rate, {}

    def log(name, port):
        sink = builder.AddNamedSystem(f"log_{name}", VectorLogSink(port.size(), period))
        builder.Connect(port, sink.get_input_port())
        loggers[name] = sink

    log("state", plant.GetOutputPort("state"))
    log("p", plant.GetOutputPort("ee_position"))
    for name in ("xi", "e_xi", "z_ref", "d1", "singularity_margin", "sigma_min_L"):
        log(name, controller.GetOutputPort(name))
    if controller.HasOutputPort("control"):
        log("sigma", controller.GetOutputPort("sigma"))
        log("tau", controller.GetOutputPort("control"))
        log("actuation", plant.GetOutputPort("actuation"))
    if controller.HasOutputPort("progress_scale"):
        log("progress_scale", controller.GetOutputPort("progress_scale"))
    if controller.HasOutputPort("e_R"):  # an orientation task
        log("e_R", controller.GetOutputPort("e_R"))
        log("R_d", controller.GetOutputPort("R_d"))
    for name, port in plant_logs.items():
        log(name, port)
    return loggers


def _build(scenario: Scenario, meshcat=None, path: Path | None = None, log_rate: float = 200.0,
           tuning: bool = False, tunable_profile: bool | None = None) -> _Built:
    model, nominal = _models(scenario)
    scenario = resolve_gains(scenario, model)  # gains: {auto: true}
    scenario.check(model)
    path = path if path is not None else make_path(scenario.path)
    s0 = path.project(model.ee_position(np.asarray(scenario.q0, dtype=float)))  # Eq. 15-16
    limits = resolve_limits(model, scenario.limits)
    kind = scenario.plant
    builder = DiagramBuilder()
    plant = kind.add_to_builder(builder, model, scenario, limits)
    controller = builder.AddSystem(_controller(
        scenario, nominal, path, s0, limits,
        tuning if tunable_profile is None else tunable_profile))
    for name in ("state", "ee_position", "ee_velocity"):
        builder.Connect(plant.GetOutputPort(name), controller.GetInputPort(name))
    kind.connect(builder, controller, plant)
    push_port = _add_disturbance(builder, scenario, model, plant, tuning)
    plant_logs = kind.log_ports(plant)
    loggers = _add_loggers(builder, plant, controller, plant_logs, log_rate)
    if meshcat is not None:
        from ..visualization.meshcat import add_visualization

        d = scenario.desired
        if path.is_finite:
            s_range = (0.0, path.length)
        else:
            s_range = (s0 - 0.3, s0 + d.speed * scenario.duration + 0.3)
        add_visualization(builder, plant, model, path, controller, meshcat,
                          scenario.duration, s_range)
    tuner = None
    if tuning:
        if meshcat is None:
            raise ValueError("live tuning needs a meshcat (its sliders live there)")
        from ..visualization.tuning import add_tuning

        tuner = add_tuning(builder, meshcat, controller, plant, disturbance_port=push_port)
        if tuner.push_force is not None:
            log_sink = builder.AddNamedSystem("log_disturbance", VectorLogSink(
                tuner.push_force.size, 1.0 / log_rate))
            builder.Connect(tuner.GetOutputPort("disturbance"), log_sink.get_input_port())
            loggers["disturbance"] = log_sink
    diagram = builder.Build()
    diagram.set_name(f"pathfollow_{scenario.name}")
    return _Built(diagram, plant, controller, loggers, s0, model, path, tuner, limits,
                  tuple(plant_logs), scenario)


def build_diagram(scenario, meshcat=None, path: Path | None = None,
                  tuning: bool = False, tunable_profile: bool | None = None) -> Diagram:
    """The scenario's closed loop as a Drake diagram.

    Subsystems: ``plant`` (added by the scenario's plant kind:
    :class:`~pathfollow_drake.plants.reduced.MobileManipulatorPlant`,
    :class:`~pathfollow_drake.plants.reduced.KinematicPlant` or
    :class:`~pathfollow_drake.plants.MultibodyRobot`),
    ``path_following_controller`` (:class:`PathFollowingController`) and
    ``VectorLogSink`` loggers ``log_*``.  With a ``meshcat`` the robot, the path and the
    end-effector trace are drawn in it.  ``path`` replaces the scenario's path (any
    :class:`~pathfollow_drake.paths.Path`, e.g. a ``ParametricCurve``).  A default
    context starts at the scenario's ``q0, z0``; ``configure_integrator(simulator,
    scenario)`` applies its ``simulator:`` settings.
    ``tuning=True`` (needs ``meshcat``) adds live sliders and buttons, the
    :class:`~pathfollow_drake.visualization.tuning.MeshcatTuning` subsystem ``tuning`` (its push
    drives
    the plant's ``disturbance``, logged by ``log_disturbance``); run it with
    ``diagram.GetSubsystemByName("tuning").advance_to(simulator, t)``, which reads the
    controls between ``AdvanceTo`` calls.
    ``tunable_profile`` (default: as ``tuning``) makes the desired speed and offsets
    live parameters of the planner (see :class:`PathFollowingController`); without it
    and without limits the profile is the ``TrajectorySource`` ``desired``.
    """
    return _build(load_scenario(scenario), meshcat=meshcat, path=path, tuning=tuning,
                  tunable_profile=tunable_profile).diagram


def configure_integrator(simulator, scenario):
    """Apply the scenario's ``simulator:`` settings (Drake's ``SimulatorConfig``) to a
    ``Simulator``; returns its integrator."""
    return _configure_integrator(simulator, load_scenario(scenario).simulator)


def _configure_integrator(simulator, config: SimulatorConfig):
    """``ApplySimulatorConfig``, with one-line errors for an unknown scheme and for error
    control asked of an integrator without an error estimate."""
    try:
        ApplySimulatorConfig(config, simulator)
    except Exception as err:  # noqa: BLE001 - Drake reports an unknown name as RuntimeError
        raise ValueError(f"unknown integrator '{config.integration_scheme}': "
                         f"{one_line(err)}") from None
    integrator = simulator.get_mutable_integrator()
    if config.use_error_control and integrator.get_fixed_step_mode():  # no error estimate
        raise ValueError(f"integrator '{config.integration_scheme}' has no error estimate: "
                         "use simulator.use_error_control: false (a fixed step)")
    return integrator


def _check_steps(scenario: Scenario, log_rate: float) -> None:
    """A fixed step longer than a period of the loop's events would be shortened to it
    silently: refuse it, naming both."""
    config = scenario.simulator
    check_simulator_config(config)
    if config.use_error_control:
        return
    h = config.max_step_size
    periods = [("the log period", 1.0 / log_rate, f"log at {1.0 / h:.6g} Hz or less")]
    if scenario.controller.sample_period is not None:
        periods.append(("the controller's sample period", scenario.controller.sample_period,
                        f"sample at {1.0 / h:.6g} Hz or less"))
    for what, period, fix in periods:
        if h > period * (1 + 1e-9):
            raise ValueError(f"simulator.max_step_size = {h:g} s (a fixed step) is longer "
                             f"than {what} {period:g} s, which would shorten every step; "
                             f"use a step <= {period:g} s or {fix}")


def _step_stability(scenario: Scenario, built) -> StepStability | None:
    """The fixed step against the loop's stiffest mode (None with error control), with
    how far the end-effector starts from the path."""
    config = scenario.simulator
    if config.use_error_control:
        return None
    rate, what = scenario.plant.stiffest_rate(scenario, built.model)
    p0 = built.model.ee_position(np.asarray(scenario.q0, dtype=float))
    distance = float(np.linalg.norm(p0 - built.path.frame(built.s0).r))
    return StepStability(config.integration_scheme, config.max_step_size, rate, what,
                         start_distance=distance)


def simulate(scenario, duration: float | None = None, meshcat=None, path: Path | None = None,
             log_rate: float = 200.0, progress=None, tuning: bool = False,
             realtime_rate: float = 0.0) -> Result:
    """Run a scenario (a name, a YAML file or a :class:`Scenario`) and return its logs.

    ``duration`` overrides the scenario's.  The run stops with ``ValueError``
    (:class:`SimulationStopped`) naming the cause if ``1 - k1 d2 - k2 d3`` or the
    smallest singular value of ``L`` falls below the scenario's thresholds, or if the
    contact plant tips over.  ``progress(t, wall_s)`` is called about once per wall
    second.  With a ``meshcat`` the run is recorded for playback.  ``tuning=True`` adds
    the live sliders and buttons of :mod:`pathfollow_drake.visualization.tuning` to the ``meshcat``
    (the run ends early, with the logs so far, when "stop" is pressed);
    ``realtime_rate > 0`` paces the run (1: real time; 0: the scenario's
    ``simulator.target_realtime_rate``, as fast as possible by default).
    """
    scenario = load_scenario(scenario)
    if duration is not None:
        if not (np.isfinite(duration) and duration > 0):
            raise ValueError(f"duration must be positive, got {duration}")
        scenario = dataclasses.replace(scenario, duration=float(duration))
    if not (np.isfinite(log_rate) and log_rate > 0):
        raise ValueError(f"log rate must be positive, got {log_rate}")
    if not (np.isfinite(realtime_rate) and realtime_rate >= 0):
        raise ValueError(f"realtime rate must be >= 0, got {realtime_rate}")
    _check_steps(scenario, log_rate)
    built = _build(scenario, meshcat=meshcat, path=path, log_rate=log_rate, tuning=tuning)
    auto_gains = scenario.gains.auto
    scenario = built.scenario  # the gains as run
    reach = check_scenario(scenario, built.model, built.path, built.limits, built.s0)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    built.plant.set_state(built.plant.GetMyMutableContextFromRoot(context), scenario.q0,
                          scenario.z0)
    _configure_integrator(simulator, scenario.simulator)
    if realtime_rate > 0:
        simulator.set_target_realtime_rate(realtime_rate)
    monitor = RunMonitor(built.diagram, built.controller, context, scenario.simulation,
                         scenario.plant.monitor(built.plant, context), progress,
                         stability=_step_stability(scenario, built),
                         state_port=built.plant.GetOutputPort("state"),
                         rates=built.model.nz if built.controller.HasOutputPort("control")
                         else 0, limits=built.limits, stall_time=scenario.limits.stall_time)
    simulator.set_monitor(monitor)
    if meshcat is not None:
        from ..visualization.meshcat import start_recording

        start_recording(meshcat)
    try:
        with signals_outside_kernels():  # an interrupt is never lost inside a kernel
            simulator.Initialize()
            if built.tuning is not None:  # the controls are read between AdvanceTo calls
                built.tuning.advance_to(simulator, scenario.duration)
            else:
                simulator.AdvanceTo(scenario.duration)
    except (ValueError, RuntimeError) as err:  # e.g. the planner's rank loss
        why = monitor.explain(err, context.get_time())
        try:
            partial = make_result(built, context, scenario, monitor.wall_time(), monitor)
        except Exception:  # noqa: BLE001 - no log sample yet
            partial = None
        raise SimulationStopped(why, partial) from None
    wall = monitor.wall_time()
    if meshcat is not None:
        from ..visualization.meshcat import stop_recording

        stop_recording(meshcat)
    result = make_result(built, context, scenario, wall, monitor)
    result.summary["reachability"] = reach.summary()
    if auto_gains:  # the computed gains, as one line of YAML to paste
        result.summary["gains"] = gains_line(scenario.gains)
    result.summary["stalled"] = monitor.stalled
    result.summary["warnings"] = physical_warnings(result, _unenforced_stops(scenario, built))
    if monitor.why:
        kind = SimulationStalled if monitor.stalled else SimulationStopped
        raise kind(monitor.why, result)
    if progress is not None:
        progress(context.get_time(), wall)
    return result


def _unenforced_stops(scenario: Scenario, built: _Built):
    """The file's stops when the scenario does not enforce them (for the warning), else
    None."""
    if scenario.limits.enforce:
        return None
    stops = resolve_limits(built.model, dataclasses.replace(scenario.limits, enforce=True))
    return stops if stops is not None and stops.has_position else None
