"""The paper's Figs. 5-8 for a run: path, path-following errors, velocity errors, controls."""

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["FIGURES", "LIMITS_FIGURE", "SLIP_FIGURE", "plot_controls", "plot_limits",
           "plot_path", "plot_path_errors", "plot_slip", "plot_study", "plot_velocity_errors",
           "save_figures"]


def plot_path(result, path=None):
    """Fig. 5: the desired path and the end-effector trace in 3D."""
    fig = plt.figure(figsize=(6.4, 5.2))
    ax = fig.add_subplot(projection="3d")
    if path is not None:
        lo = min(0.0, result.xi[:, 0].min()) if path.is_finite else result.xi[:, 0].min() - 0.2
        hi = path.length if path.is_finite else result.xi[:, 0].max() + 0.2
        r = path.frame(np.linspace(lo, hi, 400)).r
        ax.plot(r[:, 0], r[:, 1], r[:, 2], "g-", lw=2, label="desired path")
    ax.plot(result.p[:, 0], result.p[:, 1], result.p[:, 2], "r--", lw=1.5,
            label="end-effector")
    ax.scatter(*result.p[0], color="k", s=15, label="start")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left")
    ax.set_title("Path followed by the mobile manipulator")
    return fig


def _components(t, values, labels, ylabel, title):
    fig, axes = plt.subplots(len(labels), 1, sharex=True, figsize=(7.0, 1.6 * len(labels) + 0.8))
    for ax, column, label in zip(np.atleast_1d(axes), values.T, labels):
        ax.plot(t, column, lw=1.0)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    np.atleast_1d(axes)[-1].set_xlabel("t [s]")
    fig.suptitle(f"{title} [{ylabel}]")
    fig.tight_layout()
    return fig


def plot_path_errors(result):
    """Fig. 6: e_xi = xi - xi_d."""
    return _components(result.t, result.e_xi, ["$e_s$ [m]", "$e_{d_2}$ [m]", "$e_{d_3}$ [m]"],
                       "m", "Path following errors")


def plot_velocity_errors(result):
    """Fig. 7: e_z = z - z_ref."""
    labels = ["$e_{\\omega_R}$", "$e_{\\omega_L}$", "$e_{\\dot q_1}$", "$e_{\\dot q_2}$",
              "$e_{\\dot q_3}$"][: result.e_z.shape[1]]
    return _components(result.t, result.e_z, labels, "rad/s, m/s", "Velocity profile errors")


def plot_controls(result):
    """Fig. 8: tau."""
    labels = ["$\\tau_R$ [Nm]", "$\\tau_L$ [Nm]", "$\\tau_1$ [Nm]", "$\\tau_2$ [N]",
              "$\\tau_3$ [Nm]"][: result.tau.shape[1]]
    return _components(result.t, result.tau, labels, "N, Nm", "Control signals")


def plot_slip(result):
    """Contact plant: longitudinal and lateral slip of each wheel and its normal force."""
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7.0, 6.4))
    for k, side in enumerate(("right", "left")):
        axes[0].plot(result.t, 1e3 * result.slip[:, 2 * k], lw=1.0, label=f"{side} wheel")
        axes[1].plot(result.t, 1e3 * result.slip[:, 2 * k + 1], lw=1.0, label=f"{side} wheel")
        axes[2].plot(result.t, result.normal_forces[:, k], lw=1.0, label=f"{side} wheel")
    for ax, label in zip(axes, ("longitudinal slip [mm/s]", "lateral slip [mm/s]",
                                "normal force [N]")):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("Wheel slip and normal forces (contact plant)")
    fig.tight_layout()
    return fig


#: The figure of a run on the contact plant (``simulation.plant: multibody``).
SLIP_FIGURE = "slip.png"

#: File name -> figure function, the four figures of a run.
FIGURES = {
    "path.png": plot_path,
    "path_errors.png": plot_path_errors,
    "velocity_errors.png": plot_velocity_errors,
    "controls.png": plot_controls,
}


def plot_limits(result):
    """A run with limits: applied vs commanded torque per actuator (dashed: the effort
    limit), ``progress_scale`` and each limited joint's distance to its nearer stop."""
    limits = result.limits
    nz = result.tau.shape[1]
    lower, upper = limits.lower, limits.upper
    stopped = [i for i in range(len(lower)) if np.isfinite(lower[i]) or np.isfinite(upper[i])]
    fig, axes = plt.subplots(nz + 2, 1, sharex=True, figsize=(7.0, 1.4 * (nz + 2) + 0.8))
    t = result.t
    for i, ax in enumerate(axes[:nz]):
        ax.plot(t, result.tau_command[:, i], color="0.6", lw=1.0, label="commanded")
        ax.plot(t, result.tau[:, i], lw=1.0, label="applied")
        if np.isfinite(limits.effort[i]):
            for sign in (-1, 1):
                ax.axhline(sign * limits.effort[i], color="r", ls="--", lw=0.8)
            span = 1.5 * limits.effort[i]
            ax.set_ylim(-span, span)
        ax.set_ylabel(limits.joint_names[i] if limits.joint_names else f"tau[{i}]",
                      fontsize="small")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right", fontsize="small")
    axes[nz].plot(t, result.progress_scale, lw=1.0)
    axes[nz].set_ylabel("$\\kappa$")
    axes[nz].set_ylim(-0.05, 1.05)
    axes[nz].grid(True, alpha=0.3)
    ax = axes[nz + 1]
    for i in stopped:
        margin = np.minimum(result.q[:, i] - lower[i], upper[i] - result.q[:, i])
        ax.plot(t, margin, lw=1.0, label=limits.q_names[i] if limits.q_names else f"q[{i}]")
    ax.axhline(0.0, color="r", ls="--", lw=0.8)
    if stopped:
        ax.legend(loc="upper right", fontsize="small")
    ax.set_ylabel("to stop")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("t [s]")
    fig.suptitle("Limits: torques [N, Nm], progress scale, joint margins [m, rad]")
    fig.tight_layout()
    return fig


#: The extra figure of a run with limits.
LIMITS_FIGURE = "limits.png"


def save_figures(result, out_dir, path=None, dpi=110):
    """Write the four PNG figures into ``out_dir``, ``limits.png`` for a run with limits
    (``result.limits`` set) and ``slip.png`` for a run on the contact plant; returns
    their paths."""
    written = []
    figures = dict(FIGURES)
    if getattr(result, "limits", None) is not None:
        figures[LIMITS_FIGURE] = plot_limits
    for name, fn in figures.items():
        fig = fn(result, path) if fn is plot_path else fn(result)
        target = out_dir / name
        fig.savefig(target, dpi=dpi)
        plt.close(fig)
        written.append(target)
    if getattr(result, "slip", None) is not None:
        fig = plot_slip(result)
        fig.savefig(out_dir / SLIP_FIGURE, dpi=dpi)
        plt.close(fig)
        written.append(out_dir / SLIP_FIGURE)
    return written


def plot_study(table, parameters, threshold=None, bins=8):
    """A study's report: convergence rate and median final |e_xi| against each varied
    parameter (binned), and a histogram of the final errors.  ``table`` is the study's
    DataFrame (``read_table``), ``parameters`` its varied columns."""
    n = len(parameters) + 1
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False)
    axes = axes.ravel()
    for ax, name in zip(axes, parameters):
        x = table[name].to_numpy(dtype=float)
        converged = table["converged"].to_numpy(dtype=float)
        final = table["final_e_xi"].to_numpy(dtype=float)
        edges = np.unique(x) if len(np.unique(x)) <= bins else np.linspace(x.min(), x.max(),
                                                                            bins + 1)
        if len(np.unique(x)) <= bins:  # a few distinct values: one bin each
            which = np.searchsorted(edges, x)
            centers = edges
        else:
            which = np.clip(np.digitize(x, edges) - 1, 0, bins - 1)
            centers = 0.5 * (edges[:-1] + edges[1:])
        rate = np.array([converged[which == k].mean() if np.any(which == k) else np.nan
                         for k in range(len(centers))])
        median = np.array([np.nanmedian(final[which == k]) if np.any(
            (which == k) & np.isfinite(final)) else np.nan for k in range(len(centers))])
        ax.plot(centers, rate, "o-", color="C0")
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(name)
        ax.set_ylabel("convergence rate", color="C0")
        twin = ax.twinx()
        twin.semilogy(centers, median, "s--", color="C3")
        twin.set_ylabel("median final |e_xi| [m]", color="C3")
        ax.grid(True, alpha=0.3)
    ax = axes[len(parameters)]
    final = table["final_e_xi"].to_numpy(dtype=float) if len(table) else np.zeros(0)
    final = final[np.isfinite(final) & (final > 0)]
    if len(final):
        ax.hist(final, bins=np.geomspace(final.min(), final.max() * 1.0001, 20))
        ax.set_xscale("log")
    if threshold is not None:
        ax.axvline(threshold, color="k", ls=":", label="threshold")
        ax.legend()
    ax.set_xlabel("final |e_xi| [m]")
    ax.set_ylabel("runs")
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.tight_layout()
    return fig
