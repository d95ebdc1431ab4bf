"""Meshcat: the desired tool frame of an orientation task is drawn as a triad whose axes
are the columns of ``R_d``, at r(s), and the recording (the replay) moves it along the
path as the run's logs have it."""

import base64
import re
import warnings
from pathlib import Path

import msgpack
import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from pathfollow_drake import simulate
from pathfollow_drake.robot import ModelFileWarning
from pathfollow_drake.visualization.meshcat import MARKER_RATE, DesiredFrameTriad

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat(MeshcatParams(host="localhost", port=0))


def _transform(meshcat, path) -> np.ndarray:
    """The 4x4 transform Meshcat holds for ``path`` (its message's column-major list)."""
    message = msgpack.unpackb(meshcat._GetPackedTransform(path), raw=False)
    return np.reshape(message["matrix"], (4, 4), order="F")


def _recorded_tracks(html: str) -> dict:
    """path -> {track name: [(frame, value)]} of the animation in ``StaticHtml()``."""
    tracks = {}
    for blob in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html):
        message = msgpack.unpackb(base64.b64decode(blob), raw=False)
        if message.get("type") != "set_animation":
            continue
        for animation in message["animations"]:
            for track in animation["clip"]["tracks"]:
                tracks.setdefault(animation["path"], {})[track["name"]] = [
                    (key["time"], np.asarray(key["value"])) for key in track["keys"]]
    return tracks


def test_triad_axes_are_the_columns_of_R_d_at_r(meshcat):
    """Each axis cylinder (length L along its own z) lies along its column of ``R_d``
    (row-major input), from r to r + L R_d[:, i], in the world."""
    R_d = RollPitchYaw(0.3, -0.5, 1.2).ToRotationMatrix().matrix()
    r = np.array([1.0, -2.0, 0.7])
    builder = DiagramBuilder()
    triad = builder.AddSystem(DesiredFrameTriad(meshcat, length=0.2))
    frame = builder.AddSystem(ConstantVectorSource(np.concatenate([r, np.arange(13.0)])))
    rotation = builder.AddSystem(ConstantVectorSource(R_d.ravel()))  # row-major
    builder.Connect(frame.get_output_port(), triad.GetInputPort("frame"))
    builder.Connect(rotation.get_output_port(), triad.GetInputPort("R_d"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.1)
    X_WT = _transform(meshcat, triad.path)
    np.testing.assert_allclose(X_WT[:3, :3], R_d, atol=1e-15)
    np.testing.assert_allclose(X_WT[:3, 3], r, atol=1e-15)
    for i, axis in enumerate("xyz"):
        X_WA = X_WT @ _transform(meshcat, f"{triad.path}/{axis}-axis")
        np.testing.assert_allclose(X_WA[:3, 2], R_d[:, i], atol=1e-15)  # the cylinder's axis
        np.testing.assert_allclose(X_WA[:3, 3], r + 0.1 * R_d[:, i], atol=1e-15)  # its middle


def test_no_triad_without_an_orientation_task(meshcat):
    """A run without an orientation task (its controller has no ``R_d``) draws no triad,
    and removes the one an earlier run on the same Meshcat left."""
    DesiredFrameTriad(meshcat)  # an earlier run's triad
    assert meshcat.HasPath("pathfollow/desired_frame/x-axis")
    simulate("paper-ideal", duration=0.05, meshcat=meshcat)
    assert meshcat.HasPath("pathfollow/projection")
    assert not meshcat.HasPath("pathfollow/desired_frame")
    tracks = _recorded_tracks(meshcat.StaticHtml())
    assert "/drake/pathfollow/projection" in tracks  # the recording is read
    assert not [path for path in tracks if "desired_frame" in path]


def test_replay_moves_the_triad_as_the_run_logs_it(meshcat):
    """The recording holds the triad's pose at every marker frame (32 Hz): at r(s) of the
    logged arc length (the path's own frame) with the logged ``R_d``, moving along the
    path."""
    duration, per_frame = 0.25, 5  # the log at 5 samples per recorded frame
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)  # the file's finger inertia
        result = simulate(str(DATA / "vendor_mobile_manipulator_helix_tool.yaml"),
                          duration=duration, meshcat=meshcat,
                          log_rate=per_frame * MARKER_RATE)
    tracks = _recorded_tracks(meshcat.StaticHtml())["/drake/pathfollow/desired_frame"]
    positions, quaternions = dict(tracks[".position"]), dict(tracks[".quaternion"])
    frames = round(duration * MARKER_RATE)
    assert sorted(positions) == sorted(quaternions) == list(range(frames + 1))
    for k in range(frames + 1):
        i = per_frame * k
        assert result.t[i] == pytest.approx(k / MARKER_RATE, abs=1e-12)
        np.testing.assert_allclose(positions[k], result.path.frame(result.xi[i, 0]).r,
                                   atol=1e-12)
        x, y, z, w = quaternions[k]  # three.js order
        R = RotationMatrix(Quaternion(w, x, y, z)).matrix()
        np.testing.assert_allclose(R, result.R_d[i], atol=1e-12)
    moved = np.linalg.norm(positions[frames] - positions[0])
    assert moved > 0.5 * 0.25 * duration  # about v_d t along the helix
