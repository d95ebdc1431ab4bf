"""Meshcat: the robot from ``models/``, the desired path, the projected point r(s), the
end-effector trace and, with an orientation task, the desired tool frame, live and as a
recording exportable with ``Meshcat.StaticHtml()``.

The caller creates the ``Meshcat`` and passes it in; nothing here opens a browser.
"""

import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from ..systems.path_source import FRAME_SIZE, frame_from_vector

__all__ = ["DesiredFrameTriad", "PathMarkers", "add_visualization", "draw_path",
           "frame_camera", "start_recording", "stop_recording"]

PREFIX = "pathfollow"
PATH_RGBA = Rgba(0.1, 0.6, 0.2, 1.0)
TRACE_RGBA = Rgba(0.85, 0.1, 0.1, 0.9)
PROJECTION_RGBA = Rgba(0.1, 0.3, 0.9, 1.0)
TRIAD_RGBA = (Rgba(0.9, 0.1, 0.1, 0.9), Rgba(0.1, 0.75, 0.1, 0.9), Rgba(0.1, 0.2, 0.9, 0.9))
MARKER_RATE = 32.0  # Hz: the markers' publish rate, the recording's frames per second
CAMERA_FOV_DEG = 75.0  # Meshcat's default perspective camera (vertical field of view)
CAMERA_ELEVATION_DEG = 30.0


def _shape_radius(shape) -> float:
    """Radius of a sphere about the geometry's origin that holds the shape."""
    if isinstance(shape, Box):
        return 0.5 * float(np.linalg.norm(shape.size()))
    if isinstance(shape, Cylinder):
        return float(np.hypot(shape.radius(), 0.5 * shape.length()))
    if isinstance(shape, Sphere):
        return float(shape.radius())
    if isinstance(shape, Capsule):
        return float(shape.radius() + 0.5 * shape.length())
    if isinstance(shape, Ellipsoid):
        return float(max(shape.a(), shape.b(), shape.c()))
    return 0.0


def robot_points(visual, scene_graph, positions) -> np.ndarray:
    """Corners of the boxes that hold each illustration geometry of ``visual`` (a
    MultibodyPlant registered with ``scene_graph``) at ``positions``, as rows."""
    inspector = scene_graph.model_inspector()
    context = visual.CreateDefaultContext()
    visual.SetPositions(context, positions)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    points = []
    for index in range(visual.num_bodies()):
        body = visual.get_body(BodyIndex(index))
        frame_id = visual.GetBodyFrameIdIfExists(body.index())
        if frame_id is None:
            continue
        X_WB = visual.EvalBodyPoseInWorld(context, body)
        for geometry in inspector.GetGeometries(frame_id, Role.kIllustration):
            p_WG = (X_WB @ inspector.GetPoseInFrame(geometry)).translation()
            points.extend(p_WG + _shape_radius(inspector.GetShape(geometry)) * corners)
    return np.array(points).reshape(-1, 3)


def frame_camera(meshcat, points, margin: float = 1.15):
    """Point Meshcat's default camera so that all ``points`` (rows) are in view.

    The target is the centre of their bounding box; the camera looks across the points'
    main horizontal direction, from ``CAMERA_ELEVATION_DEG`` above, at the distance at
    which the box's bounding sphere (radius times ``margin``) fills the vertical field
    of view.
    """
    points = np.asarray(points, dtype=float)
    lo, hi = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (lo + hi)
    radius = margin * max(0.5 * float(np.linalg.norm(hi - lo)), 0.05)
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    _, vectors = np.linalg.eigh(xy.T @ xy)
    across = vectors[:, 0]  # the horizontal direction of least spread
    if across[1] > 0 or (across[1] == 0 and across[0] > 0):
        across = -across  # look from the -y side (world +x to the right)
    elevation = np.radians(CAMERA_ELEVATION_DEG)
    direction = np.array([*(np.cos(elevation) * across), np.sin(elevation)])
    distance = radius / np.sin(np.radians(CAMERA_FOV_DEG) / 2)
    meshcat.SetCameraPose(target + distance * direction, target)
    return target, distance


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

    def __init__(self, meshcat, duration, trace_points=200, rate=MARKER_RATE, keep_alive=()):
        LeafSystem.__init__(self)
        self._meshcat = meshcat
        self._keep_alive = keep_alive  # e.g. the plant a MultibodyPositionToGeometryPose uses
        self._p = self.DeclareVectorInputPort("ee_position", 3)
        self._frame = self.DeclareVectorInputPort("frame", FRAME_SIZE)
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


class DesiredFrameTriad(LeafSystem):
    """Draws the desired end-effector frame ``R_d`` at the projected point r(s) as a
    triad: its x, y, z axes as red, green, blue cylinders ``length`` long (Drake's
    ``AddFrameTriadIllustration`` colours).

    .. pydrake_system::

        name: DesiredFrameTriad
        input_ports:
        - frame
        - R_d

    ``frame`` is the controller's ``frame`` port (r(s) its first three entries), ``R_d``
    its desired rotation in the world (row-major 3x3).  The triad's pose is set at
    ``rate`` Hz, with the simulation time, so a recording replays it moving along the
    path.
    """

    def __init__(self, meshcat, length=0.12, radius=0.004, rate=MARKER_RATE):
        LeafSystem.__init__(self)
        self._meshcat = meshcat
        self.DeclareVectorInputPort("frame", FRAME_SIZE)
        self.DeclareVectorInputPort("R_d", 9)
        self.path = f"{PREFIX}/desired_frame"
        # a cylinder's axis is its z: turn it onto each axis, centred halfway along it
        turns = (RotationMatrix.MakeYRotation(np.pi / 2),
                 RotationMatrix.MakeXRotation(-np.pi / 2), RotationMatrix())
        for axis, turn, rgba, unit in zip("xyz", turns, TRIAD_RGBA, np.eye(3)):
            meshcat.SetObject(f"{self.path}/{axis}-axis", Cylinder(radius, length), rgba)
            meshcat.SetTransform(f"{self.path}/{axis}-axis",
                                 RigidTransform(turn, 0.5 * length * unit))
        self.DeclarePeriodicPublishEvent(1.0 / rate, 0.0, self._publish)

    def pose(self, context) -> RigidTransform:
        """The triad's pose in the world at ``context``: ``R_d`` at r(s)."""
        r = self.get_input_port(0).Eval(context)[:3]
        R_d = np.reshape(self.get_input_port(1).Eval(context), (3, 3))  # row-major
        return RigidTransform(RotationMatrix(R_d), r)

    def _publish(self, context):
        self._meshcat.SetTransform(self.path, self.pose(context), context.get_time())


def add_visualization(builder, plant, model, path, controller, meshcat, duration,
                      s_range=None):
    """Add SceneGraph + MeshcatVisualizer for the robot and the path markers.

    A contact plant (:class:`~pathfollow_drake.plants.MultibodyRobot`) is drawn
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
        visual = model.build_plant(scene_graph)  # the model's structure: same position order
        to_pose = builder.AddNamedSystem("to_pose", MultibodyPositionToGeometryPose(visual))
        builder.Connect(plant.GetOutputPort("positions"), to_pose.get_input_port())
        builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(
            visual.get_source_id()))
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    meshcat.Delete(f"{PREFIX}/path")
    draw_path(meshcat, path, s_range)
    lo, hi = s_range if s_range is not None else (0.0, path.length)
    # the first view holds the drawn path and the robot at its start
    positions = plant.GetOutputPort("positions").Eval(plant.CreateDefaultContext())
    if visual is None:  # the contact plant: the model's structure, only to frame the view
        scene_graph = SceneGraph()
        shape = model.build_plant(scene_graph)
    else:
        shape = visual
    frame_camera(meshcat, np.vstack([path.frame(np.linspace(lo, hi, 100)).r,
                                     robot_points(shape, scene_graph, positions)]))
    markers = builder.AddNamedSystem("path_markers", PathMarkers(
        meshcat, duration, keep_alive=(visual,) if visual is not None else ()))
    builder.Connect(plant.GetOutputPort("ee_position"), markers.GetInputPort("ee_position"))
    builder.Connect(controller.GetOutputPort("frame"), markers.GetInputPort("frame"))
    meshcat.Delete(f"{PREFIX}/desired_frame")
    if controller.HasOutputPort("R_d"):  # an orientation task: the desired tool frame
        triad = builder.AddNamedSystem("desired_frame_triad", DesiredFrameTriad(meshcat))
        builder.Connect(controller.GetOutputPort("frame"), triad.GetInputPort("frame"))
        builder.Connect(controller.GetOutputPort("R_d"), triad.GetInputPort("R_d"))
    return markers


def start_recording(meshcat, live=True):
    """Record what follows (transforms and properties) for playback."""
    meshcat.DeleteRecording()
    meshcat.StartRecording(frames_per_second=MARKER_RATE, set_visualizations_while_recording=live)


def stop_recording(meshcat):
    """Stop recording and load the recording into the viewer (and ``StaticHtml``)."""
    meshcat.StopRecording()
    meshcat.PublishRecording()
