"""The results of a run: the logged signals as arrays, and its summary."""

from dataclasses import dataclass, field

import numpy as np

from ..common.errors import RunWarning
from ..paths import Path
from ..robot.limits import JointLimits
from ..scenario import Scenario

__all__ = ["LOG_FIELDS", "Result", "RunWarning", "limits_summary", "make_result",
           "physical_warnings"]


#: The part of a run counted as its transient in the summary's ``*_after_transient``.
TRANSIENT_FRACTION = 0.5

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
    :class:`~pathfollow_drake.robot.limits.JointLimits` of the run (None without).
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
    #: with an orientation task only: the orientation error angle (N) in rad and the
    #: desired end-effector rotation in the world (N, 3, 3)
    e_R: np.ndarray | None = None
    R_d: np.ndarray | None = None

    def arrays(self) -> dict:
        """The log.npz arrays by name (plus ``slip``, ``normal_forces`` on the contact
        plant, ``e_R``, ``R_d`` with an orientation task)."""
        arrays = {name: getattr(self, name) for name in LOG_FIELDS}
        if self.slip is not None:
            arrays.update(slip=self.slip, normal_forces=self.normal_forces)
        if self.e_R is not None:
            arrays.update(e_R=self.e_R, R_d=self.R_d)
        return arrays



def make_result(built, context, scenario, wall: float, watch) -> Result:
    """The :class:`Result` of a finished run: its loggers' data at ``context``, the
    summary with the wall time ``wall`` and the extremes the run's ``watch``
    (:class:`~pathfollow_drake.run.monitor.RunMonitor`) saw between log samples."""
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
    tau = zeros if kinematic else data("actuation")  # what the plant's actuators apply
    kappa = (data("progress_scale")[:, 0] if "progress_scale" in built.loggers
             else np.ones_like(t))
    r = Result(
        t=t, q=q, z=z, p=data("p"), xi=xi, xi_d=xi - e_xi, e_xi=e_xi, z_ref=z_ref,
        e_z=z - z_ref, sigma=zeros if kinematic else data("sigma"),
        tau=tau, d1=data("d1")[:, 0],
        singularity_margin=data("singularity_margin")[:, 0],
        sigma_min_L=data("sigma_min_L")[:, 0], tau_command=tau_command,
        progress_scale=kappa, limits=limits, scenario=scenario, path=built.path)
    for name in built.plant_logs:  # what the plant kind logs beyond the common signals
        setattr(r, name, data(name))
    if "e_R" in built.loggers:  # an orientation task
        r.e_R = data("e_R")[:, 0]
        r.R_d = data("R_d").reshape(-1, 3, 3)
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
        "min_singularity_margin": float(min(watch.min_margin, r.singularity_margin.min())),
        "min_sigma_L": float(min(watch.min_sigma_L, r.sigma_min_L.min())),
    }
    if r.e_R is not None:  # rad; the transient: the first half of the run
        late = r.t >= TRANSIENT_FRACTION * scenario.duration
        r.summary["final_e_R"] = float(r.e_R[-1])
        r.summary["max_e_R_after_transient"] = float(np.max(r.e_R[late])) if late.any() \
            else float(r.e_R[-1])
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


def physical_warnings(result: Result, stops=None) -> dict:
    """Warn one line each (:class:`RunWarning`) for what is physically meaningless in a
    run, and return the counts for summary.json: log samples with the end-effector below
    the floor (``z < 0``) and, with ``stops`` (a
    :class:`~pathfollow_drake.robot.limits.JointLimits` of the file's stops in a run that does
    not enforce them), samples with a joint beyond its stop."""
    import warnings

    counts = {}
    below = result.p[:, 2] < 0.0
    counts["end_effector_below_floor"] = int(below.sum())
    if below.any():
        k = int(np.argmin(result.p[:, 2]))
        warnings.warn(f"the end-effector went below the floor: z = {result.p[k, 2]:.3f} m at "
                      f"t = {result.t[k]:.2f} s ({below.sum()} of {below.size} log samples)",
                      RunWarning, stacklevel=3)
    if stops is not None:
        beyond = (result.q < stops.lower - 1e-9) | (result.q > stops.upper + 1e-9)
        counts["beyond_stops"] = int(beyond.any(axis=1).sum())
        if beyond.any():
            names = list(stops.q_names) or [f"q[{i}]" for i in range(beyond.shape[1])]
            joints = [names[i] for i in np.flatnonzero(beyond.any(axis=0))]
            warnings.warn(f"joints beyond their stops (limits not enforced): "
                          f"{', '.join(joints)} ({counts['beyond_stops']} of {beyond.shape[0]}"
                          " log samples)", RunWarning, stacklevel=3)
    return counts
