"""Meshcat: the robot from ``models/``, the desired path, the projected point r(s) and the
end-effector trace, live and as a recording exportable with ``Meshcat.StaticHtml()``.

The caller creates the ``Meshcat`` and passes it in; nothing here opens a browser.
"""

import numpy as np
from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Rgba, SceneGraph, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from .path_source import frame_from_vector

__all__ = ["PathMarkers", "add_visualization", "draw_path", "start_recording", "stop_recording"]

PREFIX = "pathfollow"
PATH_RGBA = Rgba(0.1, 0.6, 0.2, 1.0)
TRACE_RGBA = Rgba(0.85, 0.1, 0.1, 0.9)
PROJECTION_RGBA = Rgba(0.1, 0.3, 0.9, 1.0)


def draw_path(meshcat, path, s_range=None, samples=400):
    """Draw the path as a line (static geometry: call before recording starts)."""
    lo, hi = s_range if s_range is not None else (0.0, path.length)
    s = np.linspace(lo, hi, samples)
    meshcat.SetLine(f"{PREFIX}/path", path.frame(s).r.T, line_width=3.0, rgba=PATH_RGBA)


class PathMarkers(LeafSystem):
    """Moves the projected-point marker r(s) and drops end-effector trace markers.

    .. pydrake_system::

        name: PathMarkers
        input_ports:
        - ee_position
        - frame

    ``trace_points`` spheres are created hidden and revealed one per
    ``duration / trace_points`` seconds at the end-effector's position, so a recording
    replays the growing trace.
    """

    def __init__(self, meshcat, duration, trace_points=200, rate=32.0, keep_alive=()):
        LeafSystem.__init__(self)
        self._meshcat = meshcat
        self._keep_alive = keep_alive  # e.g. the plant a MultibodyPositionToGeometryPose uses
        self._p = self.DeclareVectorInputPort("ee_position", 3)
        self._frame = self.DeclareVectorInputPort("frame", 16)
        self._n = int(trace_points)
        self._spacing = duration / max(self._n, 1)
        meshcat.SetObject(f"{PREFIX}/projection", Sphere(0.015), PROJECTION_RGBA)
        for i in range(self._n):
            meshcat.SetObject(f"{PREFIX}/trace/{i}", Sphere(0.006), TRACE_RGBA)
            meshcat.SetProperty(f"{PREFIX}/trace/{i}", "visible", False)
        self.DeclarePeriodicPublishEvent(1.0 / rate, 0.0, self._publish)
        self._shown = 0

    def _publish(self, context):
        t = context.get_time()
        f = frame_from_vector(self._frame.Eval(context))
        self._meshcat.SetTransform(f"{PREFIX}/projection", RigidTransform(f.r), t)
        while self._shown < self._n and t >= self._shown * self._spacing:
            path = f"{PREFIX}/trace/{self._shown}"
            self._meshcat.SetTransform(path, RigidTransform(self._p.Eval(context)), t)
            self._meshcat.SetProperty(path, "visible", True, t)
            self._shown += 1


def add_visualization(builder, plant, model, path, controller, meshcat, duration,
                      s_range=None):
    """Add SceneGraph + MeshcatVisualizer for the robot and the path markers.

    A contact plant (:class:`~pathfollow_drake.multibody_plant.MultibodyRobot`) is drawn
    by its own SceneGraph, with Drake's ContactVisualizer for the contact forces.
    """
    params = MeshcatVisualizerParams()
    params.prefix = f"{PREFIX}/robot"
    if plant.HasOutputPort("contact_results"):
        visual = None
        query = plant.GetOutputPort("query_object")
        MeshcatVisualizer.AddToBuilder(builder, query, meshcat, params)
        contact = ContactVisualizerParams()
        contact.prefix = f"{PREFIX}/contact_forces"
        contact.newtons_per_meter = 1000.0
        ContactVisualizer.AddToBuilder(builder, plant.GetOutputPort("contact_results"), query,
                                       meshcat, contact)
    else:
        scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
        visual = MultibodyPlant(time_step=0.0)
        visual.RegisterAsSourceForSceneGraph(scene_graph)
        Parser(visual).AddModels(str(model.model_file))
        visual.Finalize()
        to_pose = builder.AddNamedSystem("to_pose", MultibodyPositionToGeometryPose(visual))
        builder.Connect(plant.GetOutputPort("positions"), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(
            visual.get_source_id()))
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    meshcat.Delete(f"{PREFIX}/path")
    draw_path(meshcat, path, s_range)
    lo, hi = s_range if s_range is not None else (0.0, path.length)
    target = path.frame(0.5 * (lo + hi)).r
    meshcat.SetCameraPose(target + np.array([-1.2, -1.8, 1.2]), target)
    markers = builder.AddNamedSystem("path_markers", PathMarkers(
        meshcat, duration, keep_alive=(visual,) if visual is not None else ()))
    builder.Connect(plant.GetOutputPort("ee_position"), markers.GetInputPort("ee_position"))
    builder.Connect(controller.GetOutputPort("frame"), markers.GetInputPort("frame"))
    return markers


def start_recording(meshcat, live=True):
    """Record what follows (transforms and properties) for playback."""
    meshcat.DeleteRecording()
    meshcat.StartRecording(frames_per_second=32.0, set_visualizations_while_recording=live)


def stop_recording(meshcat):
    """Stop recording and load the recording into the viewer (and ``StaticHtml``)."""
    meshcat.StopRecording()
    meshcat.PublishRecording()
