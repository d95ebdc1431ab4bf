"""Figures that tell the truth, read from the matplotlib objects: a unit on every axis,
one labelled axis per joint of any robot with the unit of its joint type (read here
from the robot file's XML, independently of the model code), axes never below their
floor, an equal-aspect path view, a legend entry for every line style, and the user's
matplotlib backend left alone."""

import os
import re
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

from pathfollow_drake import simulate
from pathfollow_drake.robot import ModelFileWarning
from pathfollow_drake.run.figures import (
    FLOORS,
    plot_controls,
    plot_limits,
    plot_path,
    plot_path_errors,
    plot_velocity_errors,
    save_figures,
)
from pathfollow_drake.study import plot_study
from pathfollow_drake.study.figures import STUDY_MIN_ROWS

DATA = Path(__file__).parent / "data"
UNIT = re.compile(r"\[[^\]]+\]")


@pytest.fixture(scope="module")
def limited():
    return simulate("paper-limited", duration=0.2, log_rate=100)


@pytest.fixture(scope="module")
def vendor():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)  # the file's finger inertia
        return simulate(str(DATA / "vendor_mobile_manipulator.yaml"), duration=0.1,
                        log_rate=100)


def _axes(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def _labels(ax):
    labels = [ax.get_xlabel(), ax.get_ylabel()]
    if hasattr(ax, "get_zlabel"):
        labels.append(ax.get_zlabel())
    return [label for label in labels if label]


def test_every_axis_has_a_unit(limited, tmp_path):
    figures = [plot_path(limited, limited.path), plot_path_errors(limited),
               plot_velocity_errors(limited), plot_controls(limited), plot_limits(limited)]
    for fig in figures:
        for ax in _axes(fig):
            assert ax.get_ylabel(), (fig.get_suptitle(), ax)
            for label in _labels(ax):
                assert UNIT.search(label), (fig.get_suptitle(), label)


def _urdf_units(path: Path, names):
    """rate and effort unit of each joint, from the joint's type in the file's XML."""
    joints = {j.get("name"): j.get("type") for j in ET.parse(path).getroot().iter("joint")}
    return [("m/s", "N") if joints[n] == "prismatic" else ("rad/s", "N m") for n in names]


def test_vendor_robot_one_labelled_axis_per_joint(vendor):
    scenario = vendor.scenario
    names = [*scenario.robot.wheel_joints, *scenario.robot.arm_joints]
    assert len(names) == vendor.tau.shape[1] == 10
    units = _urdf_units(DATA / "vendor_mobile_manipulator.urdf", names)
    assert ("m/s", "N") in units and ("rad/s", "N m") in units  # the torso lifts
    for fig, which in ((plot_controls(vendor), 1), (plot_velocity_errors(vendor), 0)):
        axes = _axes(fig)
        assert len(axes) == 10
        for ax, name, unit in zip(axes, names, units):
            label = ax.get_ylabel()
            assert name in label and label.endswith(f"[{unit[which]}]"), (label, name, unit)
            assert len(ax.get_lines()) == 1
    fig = plot_limits(vendor)
    labels = [ax.get_ylabel() for ax in _axes(fig)]
    for name, (rate, effort) in zip(names, units):
        assert f"{name}\n[{effort}]" in labels and f"{name}\n[{rate}]" in labels, name
    for fig, n in ((plot_controls(vendor), 10), (plot_limits(vendor), 20)):  # two columns
        columns = {round(ax.get_position().x0, 3) for ax in _axes(fig)[:n]}
        assert len(columns) == 2


def test_path_view_is_equal_aspect_and_never_below_the_floor():
    result = simulate("line-arc-line", duration=0.2, log_rate=100)
    assert np.ptp(result.p[:, 2]) < FLOORS["m"]  # a flat path: z barely moves
    ax = plot_path(result, result.path).axes[0]
    spans = [np.diff(lim)[0] for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    assert spans[2] >= FLOORS["m"]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-9)  # equal scales
    assert spans[0] >= np.ptp(result.path.frame(np.linspace(0, result.path.length, 50)).r,
                              axis=0).max()
    for ax in plot_path_errors(result).axes:
        low, high = ax.get_ylim()
        assert high - low >= FLOORS["m"] * (1 - 1e-12)
        assert not ax.yaxis.get_major_formatter().get_useOffset()


def test_limits_legend_names_every_line_style(limited):
    fig = plot_limits(limited)
    texts = {t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().texts}
    assert {"commanded", "applied", "effort limit", "stop"} <= texts
    ax = fig.axes[0]
    commanded, applied = ax.get_lines()[:2]
    assert commanded.get_label() == "commanded" and applied.get_label() == "applied"
    # the commanded line is wider than the applied one drawn over it: both stay visible
    assert commanded.get_linewidth() > 2 * applied.get_linewidth()


def test_figures_leave_pyplot_and_the_backend_alone(limited, tmp_path):
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    before = plt.get_fignums()
    written = save_figures(limited, tmp_path, path=limited.path)
    assert {p.name for p in written} >= {"path.png", "controls.png", "limits.png"}
    assert plt.get_fignums() == before
    assert matplotlib.get_backend() == backend


def test_run_study_keeps_the_users_backend(tmp_path):
    """In a process whose backend is not Agg, a study's report leaves it as it was."""
    script = f"""
import matplotlib
matplotlib.use("svg")
from pathfollow_drake.study import Study, Variation, run_study
study = Study(name="backend", scenario="paper-ideal", count=1, duration=0.05, log_rate=100,
              variations=[Variation(name="m", parameter="mass_scale", body="link3",
                                    range=[0.9, 1.1])])
run_study(study, {str(tmp_path / 'out')!r}, processes=1, echo=None)
print(matplotlib.get_backend())
"""
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.strip().splitlines()[-1] == "svg"
    assert (tmp_path / "out" / "study.png").is_file()


def _table(n, seed=0):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"a": rng.uniform(0.5, 1.5, n), "b": rng.choice([0.0, 1.0], n),
                         "c": np.ones(n), "converged": rng.random(n) < 0.8,
                         "final_e_xi": rng.uniform(1e-4, 1e-2, n)})


def test_study_figure_shows_what_the_item_count_supports():
    few = plot_study(_table(4), ["a", "b", "c"], threshold=0.02)
    assert len(_axes(few)) == 1  # no binned panels for four runs
    ax = _axes(few)[0]
    assert sum(len(line.get_xdata()) for line in ax.get_lines()[:2]) == 4
    many = plot_study(_table(40), ["a", "b", "c"], threshold=0.02)
    axes = _axes(many)
    xlabels = [ax.get_xlabel() for ax in axes]
    assert any(label.startswith("a ") for label in xlabels)
    assert any(label.startswith("b ") for label in xlabels)
    assert not any(label.startswith("c ") for label in xlabels)  # one value: no panel
    panel = next(ax for ax in axes if ax.get_xlabel().startswith("a "))
    assert len(panel.get_lines()[0].get_xdata()) <= 40 // 5  # bins of five runs or more
    assert STUDY_MIN_ROWS == 10


def test_a_notebook_shows_the_figures_without_pyplot(limited):
    """A figure is a cell's value in a notebook: it renders itself as a PNG (IPython's
    ``_repr_png_``) with no backend loaded."""
    png = plot_path_errors(limited)._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def _orientation_result(e_R):
    """A :class:`Result` of 201 samples over 2 s with the given ``e_R`` (or None) and a
    known ``e_xi``; the other arrays are zeros of their shapes."""
    from pathfollow_drake.run import Result

    t = np.linspace(0.0, 2.0, 201)
    n = t.size
    e_xi = np.column_stack([0.01 * np.exp(-t), -0.02 * np.exp(-2 * t), 0.005 * np.cos(t)])
    zeros3, zeros5 = np.zeros((n, 3)), np.zeros((n, 5))
    return Result(t=t, q=np.zeros((n, 8)), z=zeros5, p=zeros3, xi=e_xi, xi_d=zeros3,
                  e_xi=e_xi, z_ref=zeros5, e_z=zeros5, sigma=zeros5, tau=zeros5,
                  d1=np.zeros(n), singularity_margin=np.ones(n), sigma_min_L=np.ones(n),
                  e_R=e_R, R_d=None if e_R is None else np.tile(np.eye(3), (n, 1, 1)))


def test_path_errors_show_the_orientation_error_in_degrees_only_with_one():
    """With ``e_R`` the figure gets a fourth panel drawing exactly ``degrees(e_R)`` in
    degrees; without it the figure is the three panels of ``e_xi``, unchanged."""
    t = np.linspace(0.0, 2.0, 201)
    e_R = 0.3 * np.exp(-5.0 * t) + 1e-4  # rad: 17.2 degrees decaying to 0.0057
    fig = plot_path_errors(_orientation_result(e_R))
    axes = _axes(fig)
    assert len(axes) == 4
    assert [ax.get_ylabel() for ax in axes] == ["$e_s$ [m]", "$e_{d_2}$ [m]",
                                                "$e_{d_3}$ [m]", "$e_R$ [deg]"]
    (line,) = axes[3].get_lines()
    np.testing.assert_array_equal(line.get_xdata(), t)
    np.testing.assert_allclose(line.get_ydata(), e_R * 180.0 / np.pi, rtol=1e-15)
    assert axes[3].get_xlabel() == "t [s]" and axes[2].get_xlabel() == ""
    # a small, flat orientation error keeps its panel at least 0.1 degree tall
    flat = _axes(plot_path_errors(_orientation_result(np.full_like(t, 1e-5))))[3]
    assert np.diff(flat.get_ylim())[0] >= 0.1 * (1 - 1e-12)
    plain = _axes(plot_path_errors(_orientation_result(None)))
    assert len(plain) == 3 and plain[2].get_xlabel() == "t [s]"
    for with_e_R, without in zip(axes[:3], plain):
        np.testing.assert_array_equal(with_e_R.get_lines()[0].get_ydata(),
                                      without.get_lines()[0].get_ydata())
