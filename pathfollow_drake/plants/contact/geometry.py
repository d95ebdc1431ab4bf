"""The contact plant's contact geometry: the wheels, the file's casters and the base's
supports found from the file's collision geometry at ``q0``, Drake's proximity
properties where the file gives them, and the ground.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    ProximityProperties,
    RoleAssign,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import BodyIndex

#: A non-wheel collision geometry whose lowest point is at most this high above the floor
#: at ``q0`` is one of the file's casters, m.
CASTER_CONTACT = 1e-3


def _lowest_point(shape, X_WG) -> float | None:
    """The lowest height of a primitive shape at pose ``X_WG``, or None (meshes, ...)."""
    R, p = X_WG.rotation().matrix(), X_WG.translation()
    n = R[2]  # the world's z axis in the geometry frame
    if isinstance(shape, Sphere):
        return float(p[2] - shape.radius())
    if isinstance(shape, Box):
        return float(p[2] - 0.5 * (abs(n[0]) * shape.width() + abs(n[1]) * shape.depth()
                                   + abs(n[2]) * shape.height()))
    if isinstance(shape, (Cylinder, Capsule)):
        half, radius = 0.5 * shape.length(), shape.radius()
        if isinstance(shape, Capsule):
            return float(p[2] - half * abs(n[2]) - radius)
        return float(p[2] - half * abs(n[2]) - radius * math.sqrt(max(0.0, 1.0 - n[2] ** 2)))
    if isinstance(shape, Ellipsoid):
        return float(p[2] - math.sqrt((shape.a() * n[0]) ** 2 + (shape.b() * n[1]) ** 2
                                      + (shape.c() * n[2]) ** 2))
    return None


def _drake_proximity_given(model_file) -> dict:
    """``(link name, k)`` -> whether the k-th ``<collision>`` of that link in the file has
    ``<drake:proximity_properties>`` (URDF and SDFormat)."""
    from ...robot.loading import model_file_root

    given = {}
    try:
        root = model_file_root(model_file)
    except (ValueError, OSError):
        return given
    for link in root.iter("link"):
        for k, collision in enumerate(c for c in link if c.tag == "collision"):
            given[(link.get("name"), k)] = any(
                str(child.tag).endswith("proximity_properties") for child in collision)
    return given


def _collision_heights(plant, scene_graph, model, q0, bodies):
    """``(body, k, geometry, low)`` for the k-th collision geometry of each of
    ``bodies`` other than the world and the wheels: ``low`` its lowest height above the
    floor at ``q0`` (from the reduced model's poses), None where the shape does not say
    (a mesh)."""
    inspector = scene_graph.model_inspector()
    wheels = {plant.GetJointByName(n).child_body().index() for n in model.config.wheel_joints}
    for body in bodies:
        if body.index() in wheels or body.index() == plant.world_body().index() \
                or not model.plant.HasBodyNamed(body.name()):
            continue
        X_WB = model.body_pose(q0, body.name())
        for k, geometry in enumerate(plant.GetCollisionGeometriesForBody(body)):
            yield body, k, geometry, _lowest_point(
                inspector.GetShape(geometry), X_WB.multiply(inspector.GetPoseInFrame(geometry)))


def _file_casters(plant, scene_graph, model, q0) -> tuple[list, list]:
    """The file's casters (the collision geometries of bodies other than the wheels whose
    lowest point at ``q0`` is within :data:`CASTER_CONTACT` of the floor, from the
    reduced model's poses), split into those with Drake proximity properties in the file
    and those without."""
    given = _drake_proximity_given(model.model_file)
    own, bare = [], []
    bodies = [plant.get_body(BodyIndex(index)) for index in range(plant.num_bodies())]
    for body, k, geometry, low in _collision_heights(plant, scene_graph, model, q0, bodies):
        if low is not None and low <= CASTER_CONTACT:
            (own if given.get((body.name(), k)) else bare).append(geometry)
    return own, bare


def _base_supports(plant, scene_graph, model, q0) -> list:
    """The collision geometries of the base and the bodies welded to it, the wheels'
    excepted, that reach below the wheel axles at ``q0`` (from the reduced model's
    poses): what the base can lean on when it pitches about its axle (casters, lifted or
    not, a skid).  A shape whose lowest point is not known (a mesh) counts."""
    base = plant.GetBodyByName(model.config.base_body)
    return [geometry for _, _, geometry, low in _collision_heights(
                plant, scene_graph, model, q0, plant.GetBodiesWeldedTo(base))
            if low is None or low < model.wheel_radius]


def _add_contact_geometry(plant, scene_graph, model, contact, q0):
    """The contact geometry of the rules of :class:`~.plants.ContactPlantConfig`: wheel
    cylinders for wheels without collision geometry; the file's casters frictionless
    unless the file gives their Drake proximity properties; ``contact.casters`` where
    the file has no caster, or instead of them with ``contact.replace_casters``.
    ValueError when the base has nothing besides its wheels to lean on
    (:func:`_base_supports`, ``contact.casters``): it would pitch over on its wheels.
    Returns the geometries of the file's casters to keep off the ground (replaced)."""
    import warnings

    cfg = model.config
    mu = CoulombFriction(contact.friction, contact.friction)
    for name in cfg.wheel_joints:
        joint = plant.GetJointByName(name)
        if plant.GetCollisionGeometriesForBody(joint.child_body()):
            continue
        axis = joint.revolute_axis()
        # cylinder axis (z) along the wheel axle
        R_BG = RotationMatrix.MakeFromOneVector(axis, 2)
        plant.RegisterCollisionGeometry(
            joint.child_body(), RigidTransform(R_BG, np.zeros(3)),
            Cylinder(model.wheel_radius, 0.25 * model.wheel_radius), f"{name}_tyre", mu)
    own, bare = _file_casters(plant, scene_graph, model, q0)
    if not contact.casters:  # something besides the wheels to lean on
        file_casters = set(own + bare)
        kept = [g for g in _base_supports(plant, scene_graph, model, q0)
                if not (contact.replace_casters and g in file_casters)]
        if not kept:
            why = ("plant.replace_casters takes the file's casters off the ground"
                   if contact.replace_casters and file_casters else
                   f"{model.model_file.name} has no collision geometry on the base below "
                   "its wheel axles")
            raise ValueError(f"the contact plant's base has only its two wheels to stand "
                             f"on and would pitch over: {why}; give plant.casters: [[x, y, "
                             "radius, lift], ...] (m, from the floor point below the axle "
                             "midpoint along the base's axes)")
    inspector = scene_graph.model_inspector()
    for geometry in bare:  # a caster's friction for Gazebo only: Drake's default is 1
        properties = ProximityProperties(inspector.GetProximityProperties(geometry))
        properties.UpdateProperty("material", "coulomb_friction", CoulombFriction(0.0, 0.0))
        scene_graph.AssignRole(plant.get_source_id(), geometry, properties, RoleAssign.kReplace)
    replaced = []
    if own or bare:
        if contact.replace_casters:
            replaced = own + bare
        elif contact.casters:
            warnings.warn(f"plant.casters ignored: {model.model_file.name} has its own casters "
                          f"({', '.join(inspector.GetName(g) for g in own + bare)}); "
                          "plant.replace_casters: true uses plant.casters instead",
                          UserWarning, stacklevel=4)
            return replaced
    base = plant.GetBodyByName(cfg.base_body)
    X_BP = RigidTransform(np.asarray(model.P_in_base, dtype=float))
    for k, (x, y, radius, lift) in enumerate(contact.casters):
        plant.RegisterCollisionGeometry(
            base, X_BP.multiply(RigidTransform([x, y, radius + lift])), Sphere(radius),
            f"caster_{k}", CoulombFriction(0.0, 0.0))
    return replaced
