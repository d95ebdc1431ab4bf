"""The figures of a run (the paper's Figs. 5-8, limits, slip) and of a study.

Every function returns a :class:`matplotlib.figure.Figure` drawn on its own Agg canvas:
no function here touches pyplot or the matplotlib backend, so a notebook's or an
application's backend stays as it was (show a figure by making it a cell's value or
with ``IPython.display.display(fig)``; save it with ``fig.savefig``).

What the figures promise:

- every axis label carries its unit; a joint's axis is labelled with its joint name and
  the unit of its joint type (rad/s and N m for a revolute joint and a wheel, m/s and N
  for a prismatic joint), read from the robot model;
- an axis never zooms in below its floor (:data:`FLOORS`: 1 mm for positions and path
  errors, 0.1 degree for the orientation error, 1 mm/s or 1 mrad/s for rates, 0.1 N or
  N m for efforts), so numerical chatter never looks like motion; no offset text
  (``1e-5 + 4.499e-1``) is used;
- the 3D path view has equal scales on its three axes;
- every line style has a legend entry;
- one panel per input or rate of any robot, in two columns beyond six joints.
"""

import io
import math
import warnings

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..systems.planner import kernels as plan_kernels

__all__ = ["FIGURES", "FLOORS", "LIMITS_FIGURE", "PlainFigure", "SLIP_FIGURE", "joint_units",
           "plot_controls", "plot_limits", "plot_path", "plot_path_errors", "plot_slip",
           "plot_velocity_errors", "save_figures"]

#: The smallest span (in the unit) an axis shows: smaller variations are drawn inside it.
FLOORS = {"m": 1e-3, "rad": 1e-3, "deg": 0.1, "m/s": 1e-3, "rad/s": 1e-3, "N": 0.1,
          "N m": 0.1, "mm/s": 1.0, "1": 0.05}

_WIDE = 6  # joints beyond which the per-joint figures use two columns


class PlainFigure(Figure):
    """A matplotlib ``Figure`` on its own Agg canvas that a notebook shows as a PNG when
    it is a cell's value (without pyplot, so without a backend)."""

    def _repr_png_(self) -> bytes:
        buffer = io.BytesIO()
        self.savefig(buffer, format="png", dpi=90)
        return buffer.getvalue()


def _figure(width, height) -> Figure:
    fig = PlainFigure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _floor(ax, values, unit, axis="y"):
    """Keep the axis span at least ``FLOORS[unit]`` around the data, with no offset text."""
    floor = FLOORS[unit]
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    lo, hi = (values.min(), values.max()) if values.size else (0.0, 0.0)
    if hi - lo < floor:
        mid = 0.5 * (lo + hi)
        (ax.set_ylim if axis == "y" else ax.set_xlim)(mid - floor / 2, mid + floor / 2)
    ax.ticklabel_format(axis=axis, useOffset=False)


def joint_units(model) -> list[tuple[str, str, str]]:
    """``(joint name, rate unit, effort unit)`` for each auxiliary velocity of ``model``
    (a :class:`~pathfollow_drake.MobileManipulatorModel`): the wheels first, then the arm
    joints; a prismatic joint moves in m/s and takes N, any other in rad/s and N m."""
    wheels = model.config.wheel_joints
    rows = [(wheels[0], "rad/s", "N m"), (wheels[1], "rad/s", "N m")]
    for z_name in model.z_names[2:]:
        name = z_name.removesuffix("_dot")
        prismatic = model.plant.GetJointByName(name).type_name() == "prismatic"
        rows.append((name, "m/s" if prismatic else "rad/s", "N" if prismatic else "N m"))
    return rows


def _model_of(result):
    """The robot model of ``result.scenario`` (None without a scenario); the file's
    warnings were reported by the run itself, so they are not repeated here."""
    scenario = getattr(result, "scenario", None)
    if scenario is None:
        return None
    from ..robot import MobileManipulatorModel, ModelFileWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        return MobileManipulatorModel(scenario.model_file or None, config=scenario.robot)


def _units(result, model=None):
    """The joints of ``result`` as :func:`joint_units` rows, from ``model`` or the model
    of ``result.scenario``."""
    nz = result.z.shape[1]
    model = model or _model_of(result)
    if model is not None:
        rows = joint_units(model)
        if len(rows) == nz:
            return rows
    if nz == 5:  # the paper's robot (Table 1): two wheels, then q1, q2 (prismatic), q3
        return [("omegaR", "rad/s", "N m"), ("omegaL", "rad/s", "N m"),
                ("q1", "rad/s", "N m"), ("q2", "m/s", "N"), ("q3", "rad/s", "N m")]
    raise ValueError(f"figures: the run has {nz} velocities; pass model= (its robot) to "
                     "name them and their units")


def _joint_axes(n, title, extra_rows=0, cols=None):
    """A figure with ``n`` axes filled column by column (one column up to ``_WIDE``
    axes, else two) and ``extra_rows`` full-width axes below them, all sharing t."""
    cols = cols or (1 if n <= _WIDE else 2)
    rows = math.ceil(n / cols)
    fig = _figure(7.0 if cols == 1 else 10.0, 1.45 * (rows + extra_rows) + 0.9)
    grid = fig.add_gridspec(rows + extra_rows, cols)
    first = fig.add_subplot(grid[0, 0])
    axes = [first] + [fig.add_subplot(grid[k % rows, k // rows], sharex=first)
                      for k in range(1, n)]
    extra = [fig.add_subplot(grid[rows + k, :], sharex=first) for k in range(extra_rows)]
    bottom = extra[-1:] if extra else [ax for k, ax in enumerate(axes)
                                       if k % rows == rows - 1 or k == n - 1]
    for ax in axes + extra:
        if ax in bottom:
            ax.set_xlabel("t [s]")
        else:
            ax.tick_params(labelbottom=False)
    fig.suptitle(title)
    return fig, axes, extra


def plot_path(result, path=None):
    """Fig. 5: the desired path and the end-effector trace in 3D, equal scales on x, y, z
    (so a flat path looks flat)."""
    fig = _figure(6.4, 5.6)
    ax = fig.add_subplot(projection="3d")
    points = [result.p]
    if path is not None:
        lo = min(0.0, result.xi[:, 0].min()) if path.is_finite else result.xi[:, 0].min() - 0.2
        hi = path.length if path.is_finite else result.xi[:, 0].max() + 0.2
        r = path.frame(np.linspace(lo, hi, 400)).r
        ax.plot(r[:, 0], r[:, 1], r[:, 2], "g-", lw=2, label="desired path")
        points.append(r)
    ax.plot(result.p[:, 0], result.p[:, 1], result.p[:, 2], "r--", lw=1.5,
            label="end-effector")
    ax.scatter(*result.p[0], color="k", s=15, label="start")
    points = np.vstack(points)
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    half = max(0.5 * np.ptp(points, axis=0).max(), FLOORS["m"] / 2)
    ax.set_xlim(center[0] - half, center[0] + half)
    ax.set_ylim(center[1] - half, center[1] + half)
    ax.set_zlim(center[2] - half, center[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left")
    ax.set_title("Path followed by the end-effector")
    return fig


def plot_path_errors(result):
    """Fig. 6: ``e_xi = xi - xi_d`` (each axis at least 1 mm tall); with an orientation
    task (``result.e_R`` set) a fourth panel below: the orientation error angle ``e_R``
    in degrees (at least 0.1 degree tall)."""
    e_R = getattr(result, "e_R", None)
    fig, axes, _ = _joint_axes(3 if e_R is None else 4, "Path following errors")
    for ax, column, label in zip(axes, result.e_xi.T,
                                 ("$e_s$ [m]", "$e_{d_2}$ [m]", "$e_{d_3}$ [m]")):
        ax.plot(result.t, column, lw=1.0)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        _floor(ax, column, "m")
    if e_R is not None:
        ax = axes[3]
        degrees = np.degrees(e_R)
        ax.plot(result.t, degrees, lw=1.0, color="C1")
        ax.set_ylabel("$e_R$ [deg]")
        ax.grid(True, alpha=0.3)
        _floor(ax, degrees, "deg")
    return fig


def _per_joint(result, values, model, which, title, symbol):
    units = _units(result, model)
    fig, axes, _ = _joint_axes(len(units), title)
    for ax, column, (name, rate, effort) in zip(axes, values.T, units):
        unit = rate if which == "rate" else effort
        ax.plot(result.t, column, lw=1.0)
        ax.set_ylabel(f"{symbol} {name}\n[{unit}]", fontsize="small")
        ax.grid(True, alpha=0.3)
        _floor(ax, column, unit)
    return fig


def plot_velocity_errors(result, model=None):
    """Fig. 7: ``e_z = z - z_ref``, one axis per joint in its unit (rad/s or m/s)."""
    return _per_joint(result, result.e_z, model, "rate", "Velocity profile errors $e_z$",
                      "$e_z$")


def plot_controls(result, model=None):
    """Fig. 8: the applied inputs ``tau``, one axis per joint in its unit (N m or N)."""
    return _per_joint(result, result.tau, model, "effort", "Control signals $\\tau$",
                      "$\\tau$")


def plot_slip(result):
    """Contact plant: longitudinal and lateral slip of each wheel and its normal force."""
    fig = _figure(7.0, 6.4)
    axes = fig.subplots(3, 1, sharex=True)
    for k, side in enumerate(("right", "left")):
        axes[0].plot(result.t, 1e3 * result.slip[:, 2 * k], lw=1.0, label=f"{side} wheel")
        axes[1].plot(result.t, 1e3 * result.slip[:, 2 * k + 1], lw=1.0, label=f"{side} wheel")
        axes[2].plot(result.t, result.normal_forces[:, k], lw=1.0, label=f"{side} wheel")
    for ax, label, unit, data in zip(
            axes, ("longitudinal slip [mm/s]", "lateral slip [mm/s]", "normal force [N]"),
            ("mm/s", "mm/s", "N"),
            (1e3 * result.slip[:, 0::2], 1e3 * result.slip[:, 1::2], result.normal_forces)):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
        _floor(ax, data, unit)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Wheel slip and normal forces (contact plant)")
    return fig


#: The figure of a run on the contact plant.
SLIP_FIGURE = "slip.png"

#: File name -> figure function, the four figures of every run.
FIGURES = {
    "path.png": plot_path,
    "path_errors.png": plot_path_errors,
    "velocity_errors.png": plot_velocity_errors,
    "controls.png": plot_controls,
}


def plot_limits(result, model=None):
    """A run with limits.  Per joint, on the left: the commanded
    torque (wide, light) under the applied torque (thin, dark) with the effort limit
    (dashed red); on the right: its rate with its velocity limit (dashed red); below, the progress
    scale ``kappa`` (shaded where the plan holds a rate at its hard bound) and each
    limited coordinate's distance to its nearer stop (m and rad apart; the stop is the
    red line at 0, the braking zone, where the planner's rate bound falls to zero,
    shaded)."""
    limits = result.limits
    units = _units(result, model)
    nz = len(units)
    lower, upper = limits.lower, limits.upper
    stopped = [i for i in range(len(lower)) if np.isfinite(lower[i]) or np.isfinite(upper[i])]
    q_units = ["m", "m", "rad", "rad", "rad"] + ["m" if r == "m/s" else "rad"
                                                  for _, r, _ in units[2:]]
    groups = [u for u in ("m", "rad") if any(q_units[i] == u for i in stopped)]
    # the left column: each joint's input; the right column: its rate
    fig, axes, extra = _joint_axes(2 * nz, "Limits: inputs, rates, progress, stops",
                                   extra_rows=1 + len(groups), cols=2)
    t = result.t
    for i, (name, rate, effort) in enumerate(units):
        ax = axes[i]
        ax.plot(t, result.tau_command[:, i], color="C0", alpha=0.35, lw=3.0,
                label="commanded")
        ax.plot(t, result.tau[:, i], color="k", lw=0.9, label="applied")
        values = [result.tau_command[:, i], result.tau[:, i]]
        if np.isfinite(limits.effort[i]):
            for sign in (-1, 1):
                ax.axhline(sign * limits.effort[i], color="r", ls="--", lw=0.8,
                           label="effort limit" if sign > 0 else None)
            span = 1.5 * limits.effort[i]
            ax.set_ylim(-span, span)
        else:
            _floor(ax, np.concatenate(values), effort)
        ax.set_ylabel(f"{name}\n[{effort}]", fontsize="small")
        ax.grid(True, alpha=0.3)
        ax = axes[nz + i]
        ax.plot(t, result.z[:, i], color="C2", lw=1.0, label="rate")
        if np.isfinite(limits.velocity[i]):
            for sign in (-1, 1):
                ax.axhline(sign * limits.velocity[i], color="r", ls="--", lw=0.8,
                           label="velocity limit" if sign > 0 else None)
        _floor(ax, result.z[:, i], rate)
        ax.set_ylabel(f"{name}\n[{rate}]", fontsize="small")
        ax.grid(True, alpha=0.3)
    # one legend per column: every line style of the column, drawn with an effort or
    # velocity limit where a joint has one
    for column in (axes[:nz], axes[nz:]):
        handles = {}
        for ax in column:
            for handle, label in zip(*ax.get_legend_handles_labels()):
                handles.setdefault(label, handle)
        column[0].legend(handles.values(), handles.keys(), loc="upper right",
                         fontsize="x-small")
    axes[0].set_title("input $\\tau$ (commanded, applied)", fontsize="small")
    axes[nz].set_title("rate $z$", fontsize="small")
    ax = extra[0]
    ax.plot(t, result.progress_scale, lw=1.0, label="$\\kappa$")
    active = _bound_active(result)
    if active.any():  # when the plan holds some rate at its bound
        ax.fill_between(t, -0.05, 1.05, where=active, color="r", alpha=0.12, lw=0,
                        label="a bound active")
    ax.set_ylabel("$\\kappa$ [1]")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="x-small")
    for ax, unit in zip(extra[1:], groups):
        data, braking = [], 0.0
        for i in (i for i in stopped if q_units[i] == unit):
            margin = np.minimum(result.q[:, i] - lower[i], upper[i] - result.q[:, i])
            ax.plot(t, margin, lw=1.0, label=limits.q_names[i] if limits.q_names else f"q[{i}]")
            data.append(margin)
            if i >= 3 and np.isfinite(limits.velocity[i - 3]):  # stop_bound(d) = v
                v, a = limits.velocity[i - 3], limits.acceleration[i - 3]
                braking = max(braking, v * limits.brake_time, v * v / (2.0 * a))
        if braking > 0:  # where the planner's bound of a rate falls to zero at the stop
            ax.axhspan(0.0, braking, color="orange", alpha=0.15, lw=0,
                       label="braking zone")
        ax.axhline(0.0, color="r", ls="--", lw=0.8, label="stop")
        ax.set_ylabel(f"to stop [{unit}]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small")
        _floor(ax, np.concatenate(data + [np.zeros(1)]), unit)
    return fig


def _bound_active(result) -> np.ndarray:
    """Per log sample, whether some planned rate is at its hard bound: the velocity
    limit (at ``velocity_margin`` of it), or a stop's rate bound, as the planner's
    ``plan_kernels.rate_bounds`` has them."""
    limits = result.limits
    at = np.zeros(result.t.size, dtype=bool)
    for k, (q, z_ref) in enumerate(zip(result.q[:, 3:], result.z_ref)):
        lo, hi, _, _ = plan_kernels.rate_bounds(q, limits.lower[3:], limits.upper[3:],
                                                limits.velocity, limits.acceleration,
                                                limits.velocity_margin, limits.brake_time)
        tol = 1e-9 * (1.0 + np.abs(z_ref))
        at[k] = bool((((z_ref >= hi - tol) & np.isfinite(hi))
                      | ((z_ref <= lo + tol) & np.isfinite(lo))).any())
    return at


#: The extra figure of a run with limits.
LIMITS_FIGURE = "limits.png"


def save_figures(result, out_dir, path=None, dpi=110, model=None):
    """Write the four PNG figures into ``out_dir``, ``limits.png`` for a run with limits
    (``result.limits`` set) and ``slip.png`` for a run on the contact plant; returns
    their paths.  ``model`` names the joints (default: the model of ``result.scenario``)."""
    from pathlib import Path

    out_dir = Path(out_dir)
    model = model or _model_of(result)
    figures = dict(FIGURES)
    if getattr(result, "limits", None) is not None:
        figures[LIMITS_FIGURE] = plot_limits
    if getattr(result, "slip", None) is not None:
        figures[SLIP_FIGURE] = plot_slip
    written = []
    for name, fn in figures.items():
        if fn is plot_path:
            fig = fn(result, path)
        elif fn in (plot_path_errors, plot_slip):
            fig = fn(result)
        else:
            fig = fn(result, model=model)
        fig.savefig(out_dir / name, dpi=dpi)
        written.append(out_dir / name)
    return written
