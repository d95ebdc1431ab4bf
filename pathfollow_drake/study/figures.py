"""A study's report figure (``study.png``): convergence and final error against each
varied parameter, drawn on its own Agg canvas like a run's figures
(:mod:`pathfollow_drake.run.figures`)."""

import numpy as np

from ..run.figures import _figure

__all__ = ["STUDY_MIN_ROWS", "plot_study"]


#: Rows a study needs before ``plot_study`` bins each varied parameter.
STUDY_MIN_ROWS = 10


def plot_study(table, parameters, threshold=None, bins=8):
    """A study's report from its table (:func:`~pathfollow_drake.study.read_table`),
    ``parameters`` its varied columns.

    With at least ``STUDY_MIN_ROWS`` rows: per varied parameter (with more than one
    value), the convergence rate and the median final ``|e_xi|`` in bins of at least
    five rows each (at most ``bins``), and a histogram of the final errors.  With fewer
    rows, binned rates would be noise: one panel shows each run's final ``|e_xi|`` (a
    hollow marker: not converged) against the threshold.
    """
    final_all = table["final_e_xi"].to_numpy(dtype=float) if len(table) else np.zeros(0)
    if len(table) < STUDY_MIN_ROWS:
        fig = _figure(6.4, 3.6)
        ax = fig.add_subplot()
        converged = table["converged"].to_numpy(dtype=bool) if len(table) else np.zeros(0, bool)
        index = np.arange(len(table))
        ok = np.isfinite(final_all) & (final_all > 0)
        ax.semilogy(index[ok & converged], final_all[ok & converged], "o", color="C0",
                    label="converged")
        ax.semilogy(index[ok & ~converged], final_all[ok & ~converged], "o", mfc="none",
                    color="C3", label="not converged")
        if threshold is not None:
            ax.axhline(threshold, color="k", ls=":", label="threshold")
        ax.set_xticks(index)
        ax.set_xlabel("run (table row) [1]")
        ax.set_ylabel("final |e_xi| [m]")
        ax.set_title(f"{len(table)} runs: too few to bin by parameter")
        ax.legend(fontsize="small")
        return fig
    bins = max(1, min(bins, len(table) // 5))
    varied = [p for p in parameters if len(np.unique(table[p].to_numpy(dtype=float))) > 1]
    n = len(varied) + 1
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig = _figure(4.2 * cols, 3.0 * rows)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    converged = table["converged"].to_numpy(dtype=float)
    for ax, name in zip(axes, varied):
        x = table[name].to_numpy(dtype=float)
        distinct = np.unique(x)
        if len(distinct) <= bins:  # a few distinct values: one bin each
            centers = distinct
            which = np.searchsorted(distinct, x)
        else:  # equal-count bins
            edges = np.quantile(x, np.linspace(0, 1, bins + 1))
            which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, bins - 1)
            centers = np.array([x[which == k].mean() if np.any(which == k) else np.nan
                                for k in range(bins)])
        rate = np.array([converged[which == k].mean() if np.any(which == k) else np.nan
                         for k in range(len(centers))])
        median = np.array([np.nanmedian(final_all[which == k]) if np.any(
            (which == k) & np.isfinite(final_all)) else np.nan for k in range(len(centers))])
        ax.plot(centers, rate, "o-", color="C0", label="convergence rate")
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(f"{name} [as varied]")
        ax.set_ylabel("convergence rate [1]", color="C0")
        twin = ax.twinx()
        twin.semilogy(centers, median, "s--", color="C3", label="median final |e_xi|")
        twin.set_ylabel("median final |e_xi| [m]", color="C3")
        ax.grid(True, alpha=0.3)
    ax = axes[len(varied)]
    final = final_all[np.isfinite(final_all) & (final_all > 0)]
    if len(final):
        ax.hist(final, bins=np.geomspace(final.min(), final.max() * 1.0001,
                                         max(5, min(20, len(final) // 5))), label="runs")
        ax.set_xscale("log")
    if threshold is not None:
        ax.axvline(threshold, color="k", ls=":", label="threshold")
    ax.legend(fontsize="small")
    ax.set_xlabel("final |e_xi| [m]")
    ax.set_ylabel("runs [1]")
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig
