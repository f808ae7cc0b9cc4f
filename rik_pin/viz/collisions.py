"""Obstacles and the first contact of a colliding loop in the playback scene.

Obstacles are drawn translucent grey in every arm copy. For a loop whose collision check
found a contact, the two bodies of the colliding pair are drawn in red, as the collision
geometry that was tested (convex hulls, primitive shapes), at the configuration of the
first contact, with a red marker label giving s and the pair; the animated arm passes
through that pose at the same s.
"""

from __future__ import annotations

from collections.abc import Sequence

import meshcat
import meshcat.geometry as mg
import numpy as np

from ..collision import CollisionModel, LoopCollisions, Obstacle, Scene, ShapeKind
from ..collision import collision_model as build_collision_model
from ..kinematics import Arm

OBSTACLE_COLOR = 0x8C8C8C  # grey: obstacles
CONTACT_COLOR = 0xFF0000  # red: the colliding pair at the first contact
#: meshcat's cylinders run along y, coal's along z: +90 deg about x.
_Z_FROM_Y = np.array([[1.0, 0, 0, 0], [0, 0, -1.0, 0], [0, 1.0, 0, 0], [0, 0, 0, 1.0]])


def obstacle_geometry(obstacle: Obstacle) -> tuple[mg.Geometry, np.ndarray]:
    """The meshcat geometry of an obstacle and its transform (4, 4) in the base frame.

    meshcat's cylinder runs along its y axis, the scene file's along z: it is turned.
    """
    transform = obstacle.placement().homogeneous
    if obstacle.shape is ShapeKind.BOX:
        return mg.Box(list(obstacle.dimensions)), transform
    if obstacle.shape is ShapeKind.SPHERE:
        return mg.Sphere(obstacle.dimensions[0]), transform
    radius, length = obstacle.dimensions
    return mg.Cylinder(length, radius), transform @ _Z_FROM_Y


def draw_obstacles(base: meshcat.Visualizer, obstacles: Sequence[Obstacle]) -> list[str]:
    """Draw the obstacles under ``base`` (translucent grey); their node names."""
    names = []
    for obstacle in obstacles:
        geometry, transform = obstacle_geometry(obstacle)
        node = base["obstacles"][obstacle.name]
        node.set_object(
            geometry, mg.MeshPhongMaterial(color=OBSTACLE_COLOR, opacity=0.45, transparent=True)
        )
        node.set_transform(transform)
        names.append(obstacle.name)
    return names


def shape_geometry(shape: object) -> tuple[mg.Geometry, np.ndarray] | None:
    """A meshcat geometry of a coal shape and its transform (4, 4) in the shape's frame.

    None for shapes that are not drawn (cones, capsules, height fields, ...).
    """
    import coal

    if isinstance(shape, coal.Cylinder):
        return mg.Cylinder(2 * float(shape.halfLength), float(shape.radius)), _Z_FROM_Y
    identity = np.eye(4)

    if isinstance(shape, coal.Convex):
        points = np.asarray(shape.points(), dtype=float)
        faces = np.array(
            [[shape.polygons(i)[k] for k in range(3)] for i in range(shape.num_polygons)],
            dtype=np.uint32,
        )
        return mg.TriangularMeshGeometry(points, faces), identity
    if isinstance(shape, coal.Box):
        return mg.Box(list(2 * np.asarray(shape.halfSide))), identity
    if isinstance(shape, coal.Sphere):
        return mg.Sphere(float(shape.radius)), identity
    return None


def draw_contact(
    base: meshcat.Visualizer,
    model: CollisionModel,
    contact: LoopCollisions,
) -> list[str]:
    """Draw the colliding pair of ``contact`` in red at its first-contact configuration.

    Returns the geometry objects drawn (empty if the loop does not collide).
    """
    if not contact.collides or contact.contact_pair is None:
        return []
    bodies = set(contact.contact_pair)
    placements = model.placements(contact.contact_q)
    material = mg.MeshPhongMaterial(color=CONTACT_COLOR, opacity=0.8, transparent=True)
    drawn = []
    for index, obj in enumerate(model.geometry.geometryObjects):
        body = model.body_of(index)
        if body not in bodies:
            continue
        drawable = shape_geometry(obj.geometry)
        if drawable is None:
            continue
        geometry, local = drawable
        node = base["contact"][obj.name.replace(":", "_")]
        node.set_object(geometry, material)
        node.set_transform(placements[index].homogeneous @ local)
        drawn.append(obj.name)
    return drawn


def contact_model(arm: Arm, scene: Scene | None) -> CollisionModel | None:
    """The collision model the contacts are drawn from (None if the arm has no geometry)."""
    from ..errors import CollisionModelError

    try:
        return build_collision_model(arm, scene)
    except CollisionModelError:
        return None
