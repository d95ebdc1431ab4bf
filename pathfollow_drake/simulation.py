"""The closed loop: the controller diagram, the scenario diagram, simulation and results."""

import contextlib
import dataclasses
import logging
import os
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus
from pydrake.systems.primitives import Adder, Sine, VectorLogSink

from .errors import one_line
from .laws import as_gain_matrix
from .limits import JointLimits, resolve_limits, saturate
from .path_following import PathFollowingController
from .path_source import PATH_STATE_MARGIN
from .paths import Path
from .planner import desired_profile
from .plant import KinematicPlant, MobileManipulatorPlant
from .robot import MobileManipulatorModel
from .scenarios import Scenario, load_scenario, make_path

__all__ = ["PathFollowingController", "Result", "build_diagram", "configure_integrator",
           "simulate", "simulate_many", "dask_client"]

LOG_FIELDS = ("t", "q", "z", "p", "xi", "xi_d", "e_xi", "z_ref", "e_z", "sigma", "tau", "d1",
              "tau_command", "progress_scale")


@dataclass
class Result:
    """A closed-loop run: logs (as in log.npz) and the summary (as in summary.json).

    Arrays: ``t`` (N), ``q`` (N, 8), ``z`` (N, 5), ``p`` (N, 3), ``xi``, ``xi_d``,
    ``e_xi`` (N, 3), ``z_ref``, ``e_z``, ``sigma``, ``tau`` (N, 5), ``d1`` (N); also
    ``singularity_margin`` and ``sigma_min_L`` (N).  In a kinematic run ``z = z_ref`` and
    ``sigma``, ``tau`` are zero.  ``tau`` is the torque applied to the robot,
    ``tau_command`` (N, 5) the controller's output (equal without effort limits);
    ``progress_scale`` (N) is ``kappa`` (ones without limits); ``limits`` the
    :class:`~pathfollow_drake.limits.JointLimits` of the run (None without).
    """

    t: np.ndarray
    q: np.ndarray
    z: np.ndarray
    p: np.ndarray
    xi: np.ndarray
    xi_d: np.ndarray
    e_xi: np.ndarray
    z_ref: np.ndarray
    e_z: np.ndarray
    sigma: np.ndarray
    tau: np.ndarray
    d1: np.ndarray
    singularity_margin: np.ndarray
    sigma_min_L: np.ndarray
    tau_command: np.ndarray | None = None
    progress_scale: np.ndarray | None = None
    limits: JointLimits | None = None
    summary: dict = field(default_factory=dict)
    scenario: Scenario | None = None
    path: Path | None = None
    #: contact plant only: wheel slip (N, 4: longitudinal, lateral of the right wheel,
    #: then of the left) in m/s and wheel normal forces (N, 2) in N
    slip: np.ndarray | None = None
    normal_forces: np.ndarray | None = None

    def arrays(self) -> dict:
        """The log.npz arrays by name (plus ``slip``, ``normal_forces`` on the contact plant)."""
        arrays = {name: getattr(self, name) for name in LOG_FIELDS}
        if self.slip is not None:
            arrays.update(slip=self.slip, normal_forces=self.normal_forces)
        return arrays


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


def _models(scenario: Scenario):
    kwargs = dict(config=scenario.robot)
    model = MobileManipulatorModel(scenario.model_file or None, **kwargs)
    n = scenario.nominal
    nominal = model.with_options(overrides=n.overrides, drop_gravity=n.drop_gravity,
                                 drop_inertia_entries=n.drop_inertia_entries,
                                 drop_coriolis=n.drop_coriolis, drop_damping=n.drop_damping)
    return model, nominal


def _check(scenario: Scenario, model: MobileManipulatorModel):
    if not (np.isfinite(scenario.duration) and scenario.duration > 0):
        raise ValueError(f"duration must be positive, got {scenario.duration}")
    for name, value, size in (("q0", scenario.q0, model.nq), ("z0", scenario.z0, model.nz)):
        if value is None and name == "z0":
            continue  # zeros of the model's size
        arr = np.asarray(value, dtype=float)
        if arr.shape != (size,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be {size} finite numbers, got {list(value)}")
    g = scenario.gains
    for name, value, size in (("Kk", g.Kk, 3), ("Kd", g.Kd, model.nz), ("K", g.K, model.nz),
                              ("Lambda", g.Lambda, model.nz)):
        if np.ndim(value) == 1 and len(value) != size:  # or one number for every entry
            raise ValueError(f"gains.{name} must have {size} entries, got {len(value)}")
        as_gain_matrix(value, size, f"gains.{name}", allow_zero=name == "K")
    sim = scenario.simulation
    if sim.plant not in ("dynamic", "kinematic", "multibody"):
        raise ValueError("simulation.plant must be 'dynamic', 'kinematic' or 'multibody', "
                         f"got '{sim.plant}'")
    for name in ("fixed_step", "min_singularity_margin", "min_sigma_L"):
        if not getattr(sim, name) >= 0:
            raise ValueError(f"simulation.{name} must be >= 0")
    for name in ("accuracy", "max_step"):
        if not getattr(sim, name) > 0:
            raise ValueError(f"simulation.{name} must be positive")
    if scenario.controller.sample_rate < 0:
        raise ValueError("controller.sample_rate must be >= 0")
    if not (np.isfinite(scenario.controller.projection_gain)
            and scenario.controller.projection_gain >= 0):
        raise ValueError("controller.projection_gain must be >= 0")
    dist = scenario.disturbance
    if dist.amplitude:
        for name in ("amplitude", "frequency", "phase"):
            value = getattr(dist, name)
            if name != "amplitude" and not value:
                continue  # frequency and phase default to zeros
            if len(value) != model.nz or not np.all(np.isfinite(value)):
                raise ValueError(f"disturbance.{name} must be {model.nz} finite numbers, "
                                 f"got {list(value)}")
        if sim.plant == "kinematic":
            raise ValueError("a disturbance needs simulation.plant: dynamic")


def _build(scenario: Scenario, meshcat=None, path: Path | None = None, log_rate: float = 200.0,
           tuning: bool = False, tunable_profile: bool | None = None):
    model, nominal = _models(scenario)
    _check(scenario, model)
    path = path if path is not None else make_path(scenario.path)
    q0 = np.asarray(scenario.q0, dtype=float)
    s0 = path.project(model.ee_position(q0))  # s(0), Eq. 15-16
    d = scenario.desired
    desired = desired_profile(s0, speed=d.speed, length=path.length, d2=d.d2, d3=d.d3,
                              stop_time=d.stop_time)
    kinematic = scenario.simulation.plant == "kinematic"
    rate = scenario.controller.sample_rate
    g = scenario.gains
    limits = resolve_limits(model, scenario.limits)
    builder = DiagramBuilder()
    if kinematic:
        plant = builder.AddNamedSystem("plant", KinematicPlant(model, q0=q0))
    elif scenario.simulation.plant == "multibody":
        from .multibody_plant import add_multibody_robot, check_contact_config, check_wheel_loop

        check_contact_config(scenario.contact)
        check_wheel_loop(model, g.Kd, scenario.contact.time_step,
                         1.0 / rate if rate > 0 and scenario.controller.hold else None)
        plant = add_multibody_robot(builder, model, scenario.contact, q0=q0)
    elif limits is not None and limits.has_effort:
        plant = builder.AddNamedSystem("plant", MobileManipulatorPlant(
            model, q0=q0, z0=scenario.z0, effort_limits=limits.effort))
    else:
        plant = builder.AddNamedSystem(
            "plant", MobileManipulatorPlant(model, q0=q0, z0=scenario.z0))
    controller = builder.AddSystem(PathFollowingController(
        nominal, path, s0, Kk=g.Kk, Kd=g.Kd, K=g.K, Lambda=g.Lambda, desired=desired,
        boundary_layer=scenario.controller.boundary_layer,
        sample_period=1.0 / rate if rate > 0 else None, kinematic=kinematic,
        projection_gain=scenario.controller.projection_gain, limits=limits,
        hold=scenario.controller.hold,
        tunable_profile=tuning if tunable_profile is None else tunable_profile,
        # on the discrete contact plant, s steps with the plant (p only moves at its steps)
        path_sample_period=(scenario.contact.time_step
                            if scenario.simulation.plant == "multibody" else None)))
    builder.Connect(plant.GetOutputPort("state"), controller.GetInputPort("state"))
    builder.Connect(plant.GetOutputPort("ee_position"), controller.GetInputPort("ee_position"))
    builder.Connect(plant.GetOutputPort("ee_velocity"), controller.GetInputPort("ee_velocity"))
    if kinematic:
        builder.Connect(controller.GetOutputPort("z_ref"), plant.GetInputPort("z"))
    else:
        builder.Connect(controller.GetOutputPort("control"), plant.GetInputPort("control"))
    push_port = None  # where the live push button's disturbance goes (tuning)
    if not kinematic and scenario.disturbance.amplitude:
        dist = scenario.disturbance
        zeros = [0.0] * model.nz
        sine = builder.AddNamedSystem("disturbance", Sine(
            np.asarray(dist.amplitude, dtype=float),
            2.0 * np.pi * np.asarray(dist.frequency or zeros, dtype=float),
            np.asarray(dist.phase or zeros, dtype=float)))
        target = plant.GetInputPort("disturbance")
        if tuning:  # the scenario's disturbance and the push button, added
            adder = builder.AddNamedSystem("disturbances", Adder(2, model.nz))
            builder.Connect(adder.get_output_port(), target)
            target, push_port = adder.get_input_port(0), adder.get_input_port(1)
        builder.Connect(sine.get_output_port(0), target)

    period = 1.0 / log_rate
    loggers = {}

    def log(name, port):
        sink = builder.AddNamedSystem(f"log_{name}", VectorLogSink(port.size(), period))
        builder.Connect(port, sink.get_input_port())
        loggers[name] = sink

    log("state", plant.GetOutputPort("state"))
    log("p", plant.GetOutputPort("ee_position"))
    for name in ("xi", "e_xi", "z_ref", "d1", "singularity_margin", "sigma_min_L"):
        log(name, controller.GetOutputPort(name))
    if not kinematic:
        log("sigma", controller.GetOutputPort("sigma"))
        log("tau", controller.GetOutputPort("control"))
    if limits is not None and limits.plans:
        log("progress_scale", controller.GetOutputPort("progress_scale"))
    if scenario.simulation.plant == "multibody":
        log("slip", plant.GetOutputPort("slip"))
        log("normal_forces", plant.GetOutputPort("normal_forces"))
    if meshcat is not None:
        from .visualization import add_visualization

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
        from .tuning import add_tuning

        tuner = add_tuning(builder, meshcat, controller, plant, disturbance_port=push_port)
        if tuner.push_force is not None:
            log("disturbance", tuner.GetOutputPort("disturbance"))
    diagram = builder.Build()
    diagram.set_name(f"pathfollow_{scenario.name}")
    return _Built(diagram, plant, controller, loggers, s0, model, path, tuner, limits)


def build_diagram(scenario, meshcat=None, path: Path | None = None,
                  tuning: bool = False, tunable_profile: bool | None = None) -> Diagram:
    """The scenario's closed loop as a Drake diagram.

    Subsystems: ``plant`` (:class:`MobileManipulatorPlant`, or :class:`KinematicPlant`
    for ``simulation.plant: kinematic``), ``path_following_controller``
    (:class:`PathFollowingController`) and ``VectorLogSink`` loggers ``log_*``.  With a
    ``meshcat`` the robot, the path and the end-effector trace are drawn in it.  ``path``
    replaces the scenario's path (any :class:`~pathfollow_drake.paths.Path`, e.g. a
    ``ParametricCurve``).  A default context starts at the scenario's ``q0, z0``;
    ``configure_integrator(simulator, scenario)`` applies its integrator settings.
    ``tuning=True`` (needs ``meshcat``) adds live sliders and buttons, the
    :class:`~pathfollow_drake.tuning.MeshcatTuning` subsystem ``tuning`` (its push drives
    the plant's ``disturbance``, logged by ``log_disturbance``); attach it to the
    simulator's context: ``diagram.GetSubsystemByName("tuning").attach(context)``.
    ``tunable_profile`` (default: as ``tuning``) makes the desired speed and offsets
    live parameters of the planner (see :class:`PathFollowingController`); without it
    and without limits the profile is the ``TrajectorySource`` ``desired``.
    """
    return _build(load_scenario(scenario), meshcat=meshcat, path=path, tuning=tuning,
                  tunable_profile=tunable_profile).diagram


def configure_integrator(simulator, scenario):
    """Set a Simulator's integrator as the scenario's ``simulation`` section says."""
    return _configure_integrator(simulator, load_scenario(scenario).simulation)


def _configure_integrator(simulator, sim):
    try:
        integrator = ResetIntegratorFromFlags(simulator, sim.integrator,
                                              sim.fixed_step or sim.max_step)
    except Exception as err:  # noqa: BLE001 - Drake reports an unknown name as RuntimeError
        raise ValueError(f"unknown integrator '{sim.integrator}': "
                         f"{one_line(err)}") from None
    if sim.fixed_step > 0:
        integrator.set_fixed_step_mode(True)
        integrator.set_maximum_step_size(sim.fixed_step)
    else:
        try:
            integrator.set_fixed_step_mode(False)
        except Exception:  # noqa: BLE001 - e.g. runge_kutta2 has no error estimate
            raise ValueError(
                f"integrator '{sim.integrator}' needs simulation.fixed_step > 0") from None
        integrator.set_target_accuracy(sim.accuracy)
        integrator.set_maximum_step_size(sim.max_step)
    return integrator


class SimulationStopped(ValueError):
    """The monitor stopped a run (singularity margin or rank of L too small, or the
    contact plant tipped over)."""


def simulate(scenario, duration: float | None = None, meshcat=None, path: Path | None = None,
             log_rate: float = 200.0, progress=None, tuning: bool = False,
             realtime_rate: float = 0.0) -> Result:
    """Run a scenario (a name, a YAML file or a :class:`Scenario`) and return its logs.

    ``duration`` overrides the scenario's.  The run stops with ``ValueError`` naming the
    cause if ``1 - k1 d2 - k2 d3`` or the smallest singular value of ``L`` falls below
    the scenario's thresholds, or if the contact plant tips over (``contact`` section).
    ``progress(t, wall_s)`` is called about once per wall second.  With a ``meshcat``
    the run is recorded for playback.  ``tuning=True`` adds
    the live sliders and buttons of :mod:`pathfollow_drake.tuning` to the ``meshcat``
    (the run ends early, with the logs so far, when "stop" is pressed);
    ``realtime_rate > 0`` paces the run (1: real time; 0: as fast as possible).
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
    built = _build(scenario, meshcat=meshcat, path=path, log_rate=log_rate, tuning=tuning)
    diagram, plant, controller = built.diagram, built.plant, built.controller
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    if built.tuning is not None:
        built.tuning.attach(context)
    if realtime_rate > 0:
        simulator.set_target_realtime_rate(realtime_rate)
    plant.set_state(plant.GetMyMutableContextFromRoot(context), scenario.q0, scenario.z0)
    sim = scenario.simulation
    _configure_integrator(simulator, sim)

    ctrl_context = controller.GetMyContextFromRoot(context)
    # the margin from the vector the planner reads (one cached port, no extra callback)
    source_context = controller.path_source.GetMyContextFromRoot(context)
    path_state_port = controller.path_source.GetOutputPort("path_state")
    rank_port = controller.GetOutputPort("sigma_min_L")
    watch = {"margin": np.inf, "sigma": np.inf, "why": None, "next": time.perf_counter() + 1.0}
    tipping = None
    if sim.plant == "multibody":
        from .multibody_plant import TippingMonitor

        tipping = TippingMonitor(plant, plant.GetMyContextFromRoot(context))
    t_wall0 = time.perf_counter()

    def monitor(root_context):
        margin = path_state_port.Eval(source_context)[PATH_STATE_MARGIN]
        sigma = rank_port.Eval(ctrl_context)[0]
        watch["margin"] = min(watch["margin"], margin)
        watch["sigma"] = min(watch["sigma"], sigma)
        t = root_context.get_time()
        if margin < sim.min_singularity_margin:
            watch["why"] = (f"singularity: 1 - k1 d2 - k2 d3 = {margin:.3g} fell below "
                            f"{sim.min_singularity_margin:g} at t = {t:.3f} s")
        elif sigma < sim.min_sigma_L:
            watch["why"] = (f"L lost rank: smallest singular value {sigma:.3g} fell below "
                            f"{sim.min_sigma_L:g} at t = {t:.3f} s")
        elif tipping is not None:
            watch["why"] = tipping(t)
        if watch["why"]:
            return EventStatus.ReachedTermination(diagram, watch["why"])
        if progress is not None and time.perf_counter() >= watch["next"]:
            progress(t, time.perf_counter() - t_wall0)
            watch["next"] = time.perf_counter() + 1.0
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    if meshcat is not None:
        from .visualization import start_recording

        start_recording(meshcat)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration)
    wall = time.perf_counter() - t_wall0
    if meshcat is not None:
        from .visualization import stop_recording

        stop_recording(meshcat)
    if watch["why"]:
        raise SimulationStopped(watch["why"])
    if progress is not None:
        progress(context.get_time(), wall)
    return _result(built, context, scenario, wall, watch)


def available_cores() -> int:
    """The CPUs this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def warm_up(scenario, log_rate: float = 200.0, path: Path | None = None) -> None:
    """A 2 ms run of ``scenario`` in this process: it compiles numba's kernels if their
    cache is cold, so that worker processes on this machine load them from the cache
    instead of each compiling them (about 15 s)."""
    simulate(scenario, 2e-3, log_rate=log_rate, path=path)


@contextlib.contextmanager
def dask_client(client=None, workers: int | None = None, dashboard: bool = False):
    """A Dask ``distributed.Client``: the one given, or a temporary ``LocalCluster``.

    ``client`` may be a ``Client`` (used as is, left open), a scheduler address
    (``tcp://HOST:PORT``: connected for the block) or None: a ``LocalCluster`` of
    ``workers`` worker processes (default: one per core), one thread each, closed at the
    end of the block; its dashboard is served only with ``dashboard=True``.
    """
    from distributed import Client, LocalCluster

    if isinstance(client, Client):
        yield client
        return
    if client is not None:
        if not isinstance(client, str):
            raise ValueError(f"client must be a distributed.Client or a scheduler address, "
                             f"got {client!r}")
        try:
            connected = Client(client, timeout="10s")
        except Exception as err:  # noqa: BLE001 - OSError, TimeoutError, ValueError
            raise ValueError(f"cannot connect to the Dask scheduler {client}: "
                             f"{one_line(err)}") from None
        with connected:
            yield connected
        return
    workers = workers or available_cores()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0" if dashboard else None,
                           silence_logs=logging.ERROR)
    with cluster, Client(cluster) as local:
        yield local


def simulate_many(scenarios, duration: float | None = None, processes: int | None = None,
                  log_rate: float = 200.0, path: Path | None = None,
                  client=None) -> list[Result]:
    """Run several scenarios in parallel on Dask distributed (a sweep over gains or model
    errors).

    Each item is what :func:`simulate` takes: a name, a YAML file or a :class:`Scenario`
    (e.g. ``dataclasses.replace`` of a loaded one).  Every item runs as
    ``simulate(item, duration, log_rate=log_rate, path=path)`` as one Dask task, and the
    results come back in the order of the items, equal bit for bit to runs in this
    process.  ``client`` is a ``distributed.Client`` (or a scheduler address) of a cluster
    whose workers have the package installed; when None, a temporary ``LocalCluster``
    runs ``processes`` worker processes (default: one per core, at most one per item),
    one thread each.  ``processes=1`` without a client runs the items here, one after the
    other.  A ``path`` goes to the workers by cloudpickle (a ``ParametricCurve`` of a
    lambda does too).  Drake's ``MonteCarloSimulation`` runs serially from Python, hence
    Dask.

    All items are loaded and checked before any run starts.  A run that fails raises its
    ``ValueError`` (e.g. :class:`SimulationStopped`) with the item's index and name; the
    runs not yet finished are cancelled.  Local workers are started by ``spawn``: from a
    script, call this under ``if __name__ == "__main__":``.
    """
    if isinstance(scenarios, (str, os.PathLike, Scenario)):
        scenarios = [scenarios]
    loaded = [load_scenario(item) for item in scenarios]
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be positive, got {duration}")
    if not (np.isfinite(log_rate) and log_rate > 0):
        raise ValueError(f"log rate must be positive, got {log_rate}")
    if processes is None:
        processes = available_cores()
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ValueError(f"processes must be a positive integer, got {processes!r}")
    processes = min(processes, max(len(loaded), 1))
    if path is not None and not isinstance(path, Path):
        raise ValueError("path must be a pathfollow_drake.paths.Path")
    in_process = processes == 1 and client is None
    if path is not None and not in_process:
        import cloudpickle

        try:
            cloudpickle.dumps(path)
        except Exception as err:  # noqa: BLE001 - pickle raises several kinds
            raise ValueError(f"the path cannot be sent to worker processes ({err}); "
                             "use processes=1") from None

    def failed(k, err):
        message = f"scenario {k} ('{loaded[k].name}'): {err}"
        try:
            return type(err)(message)
        except Exception:  # noqa: BLE001 - a subclass with another signature
            return ValueError(message)

    if in_process:
        results = []
        for k, scenario in enumerate(loaded):
            try:
                results.append(simulate(scenario, duration, log_rate=log_rate, path=path))
            except ValueError as err:
                raise failed(k, err) from None
        return results
    try:  # compile numba's kernels here, once, if their cache is cold
        warm_up(loaded[0], log_rate=log_rate, path=path)
    except ValueError as err:
        raise failed(0, err) from None
    with dask_client(client, workers=processes) as dask:
        futures = [dask.submit(simulate, scenario, duration, log_rate=log_rate, path=path,
                               pure=False) for scenario in loaded]
        results = []
        try:
            for k, future in enumerate(futures):
                try:
                    results.append(future.result())
                except ValueError as err:
                    raise failed(k, err) from None
        finally:
            dask.cancel(futures)
    return results


def _result(built: _Built, context, scenario, wall, watch) -> Result:
    def data(name):
        return built.loggers[name].FindLog(context).data().T

    log_state = built.loggers["state"].FindLog(context)
    t = log_state.sample_times()
    state = log_state.data().T
    nq = built.model.nq
    q = state[:, :nq]
    z_ref = data("z_ref")
    kinematic = "tau" not in built.loggers
    z = z_ref.copy() if kinematic else state[:, nq:]
    zeros = np.zeros_like(z_ref)
    xi, e_xi = data("xi"), data("e_xi")
    limits = built.limits
    tau_command = zeros if kinematic else data("tau")
    tau = tau_command
    if limits is not None and limits.has_effort and not kinematic:
        tau = saturate(tau_command, limits.effort)  # what the plant applies
    kappa = (data("progress_scale")[:, 0] if "progress_scale" in built.loggers
             else np.ones_like(t))
    r = Result(
        t=t, q=q, z=z, p=data("p"), xi=xi, xi_d=xi - e_xi, e_xi=e_xi, z_ref=z_ref,
        e_z=z - z_ref, sigma=zeros if kinematic else data("sigma"),
        tau=tau, d1=data("d1")[:, 0],
        singularity_margin=data("singularity_margin")[:, 0],
        sigma_min_L=data("sigma_min_L")[:, 0], tau_command=tau_command,
        progress_scale=kappa, limits=limits, scenario=scenario, path=built.path)
    if "slip" in built.loggers:
        r.slip, r.normal_forces = data("slip"), data("normal_forces")
    simulated = float(context.get_time())
    r.summary = {
        "scenario": scenario.name,
        "duration_s": simulated,
        "wall_time_s": wall,
        "realtime_factor": simulated / wall if wall > 0 else 0.0,
        "s0": built.s0,
        "final_e_xi": r.e_xi[-1].tolist(),
        "final_e_z_norm": float(np.linalg.norm(r.e_z[-1])),
        "max_abs_d1": float(np.max(np.abs(r.d1))),
        "max_abs_tau": np.max(np.abs(r.tau), axis=0).tolist(),
        "min_singularity_margin": float(min(watch["margin"], r.singularity_margin.min())),
        "min_sigma_L": float(min(watch["sigma"], r.sigma_min_L.min())),
    }
    if limits is not None:
        r.summary.update(limits_summary(r, limits))
    return r


def limits_summary(result: Result, limits: JointLimits) -> dict:
    """The summary entries of a run with limits: seconds each actuator spent saturated
    (``|tau_command| >= effort``, counted over the log samples), the smallest
    ``progress_scale``, and the smallest distance of each joint to its stops over the
    run (``q`` order; ``null`` for a coordinate without stops)."""
    t = result.t
    dt = np.diff(t, append=t[-1]) if len(t) > 1 else np.zeros_like(t)
    saturated = np.abs(result.tau_command) >= limits.effort
    distance = np.minimum(result.q - limits.lower, limits.upper - result.q).min(axis=0)
    return {
        "time_saturated_s": (dt @ saturated).tolist(),
        "min_progress_scale": float(result.progress_scale.min()),
        "min_distance_to_stops": [float(d) if np.isfinite(d) else None for d in distance],
    }
