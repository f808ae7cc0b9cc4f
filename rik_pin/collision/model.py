"""The collision model of an arm: its URDF collision geometry, the pairs to test, obstacles.

:func:`collision_model` reads the URDF's ``<collision>`` geometry with
``pin.buildGeomFromUrdf`` (the arm's ``package_dirs`` find the meshes), takes every pair of
geometry objects, removes the pairs the SRDF disables (``pin.removeCollisionPairs``; the
robot's own SRDF for an example-robot-data arm), locks the same joints as the arm with
``pin.buildReducedModel(model, geometry, locked, q_ref)`` so a locked hand keeps its
geometry, and removes the pairs that cannot or must not be tested:

* two objects on the same joint (one rigid body, e.g. a locked finger and the hand),
* two objects on adjacent joints (parent and child in the kinematic tree), which touch
  at their shared joint by design.

Obstacles of a :class:`~.scene.Scene` are added on the universe (joint 0) and paired with
every object that moves. Meshes are replaced by their convex hulls by default (coal's
GJK distance on hulls is about 200 times faster than on triangle meshes and never smaller
than the mesh distance's contact, so the check stays conservative).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import CollisionModelError
from ..kinematics import Arm
from .scene import Scene

#: Prefix of the obstacles' geometry-object names.
OBSTACLE_PREFIX = "obstacle:"


class CollisionModel:
    """The collision geometry of one arm, with its pairs, obstacles and motion bound.

    Build it with :func:`collision_model`. It owns one ``pin.Data`` and one
    ``pin.GeometryData`` (use :meth:`copy` for another thread).

    Attributes:
        arm: the arm (its reduced model is ``model``).
        geometry: Pinocchio's geometry model (the pairs to test are its collision pairs).
        srdf: the SRDF file whose disabled pairs were removed, if any.
        scene: the obstacles.
        self_pairs: number of pairs between the arm's own bodies.
        obstacle_pairs: number of (obstacle, arm body) pairs.
        removed: pairs removed from all pairs of the arm: ``srdf``, ``same_body``,
            ``adjacent``.
        joint_reach: per tangent coordinate v_i, an upper bound w_i on how far [m per rad,
            or m per m] any collision point moves per unit of v_i (see :meth:`motion_bound`).
    """

    def __init__(
        self,
        arm: Arm,
        geometry: pin.GeometryModel,
        srdf: str | None,
        scene: Scene,
        self_pairs: int,
        removed: dict[str, int],
    ):
        self.arm = arm
        self.model = arm.model
        self.geometry = geometry
        self.srdf = srdf
        self.scene = scene
        self.self_pairs = self_pairs
        self.obstacle_pairs = len(geometry.collisionPairs) - self_pairs
        self.removed = dict(removed)
        self.joint_reach = _joint_reach(self.model, geometry, arm)
        self._data = self.model.createData()
        self._geometry_data = pin.GeometryData(geometry)
        names = [o.name for o in geometry.geometryObjects]
        self._pair_names = tuple(
            (_body(names[p.first]), _body(names[p.second])) for p in geometry.collisionPairs
        )

    def copy(self) -> CollisionModel:
        """The same model with its own data (for use in another thread)."""
        other = object.__new__(CollisionModel)
        other.__dict__.update(self.__dict__)
        other._data = self.model.createData()
        other._geometry_data = pin.GeometryData(self.geometry)
        return other

    @property
    def pair_count(self) -> int:
        """Number of pairs tested."""
        return len(self._pair_names)

    @property
    def pair_names(self) -> tuple[tuple[str, str], ...]:
        """(first, second) body names of every tested pair (obstacles by their scene name)."""
        return self._pair_names

    def body_of(self, index: int) -> str:
        """The link (or obstacle) geometry object ``index`` belongs to."""
        return _body(self.geometry.geometryObjects[index].name)

    def distance(self, q: np.ndarray) -> tuple[float, int]:
        """Smallest signed distance [m] over the pairs at q (negative: penetration), its pair.

        ``(inf, -1)`` when there are no pairs.
        """
        if not self._pair_names:
            return float("inf"), -1
        index = int(
            pin.computeDistances(self.model, self._data, self.geometry, self._geometry_data, q)
        )
        return float(self._geometry_data.distanceResults[index].min_distance), index

    def placements(self, q: np.ndarray) -> list[pin.SE3]:
        """World placements of every geometry object at q, copies."""
        pin.updateGeometryPlacements(self.model, self._data, self.geometry, self._geometry_data, q)
        return [m.copy() for m in self._geometry_data.oMg]

    def motion_bound(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """Upper bound [m] on how far any collision point moves from q1 to q2 (straight path).

        M = sum_i w_i |v_i| with v = difference(q1, q2) and w = :attr:`joint_reach`: a
        revolute joint turning by |v_i| moves a point at distance r from its axis by at
        most r |v_i|, a prismatic joint moves it by |v_i|, and the motions add up along
        the straight interpolation.
        """
        v = self.arm.difference(q1, q2)
        return float(np.dot(self.joint_reach, np.abs(v)))

    def describe(self) -> dict[str, Any]:
        """JSON-ready summary: SRDF, pair counts, removed pairs, obstacles."""
        return {
            "srdf": self.srdf,
            "self_pairs": self.self_pairs,
            "obstacle_pairs": self.obstacle_pairs,
            "removed_pairs": self.removed,
            "scene_file": self.scene.source,
            "obstacles": self.scene.to_dict()["obstacles"],
        }

    def __repr__(self) -> str:
        return (
            f"CollisionModel({len(self.geometry.geometryObjects)} objects, "
            f"{self.self_pairs} self pairs, {self.obstacle_pairs} obstacle pairs)"
        )


def _body(object_name: str) -> str:
    """The link (or obstacle) an object belongs to: URDF objects are named ``<link>_<k>``."""
    if object_name.startswith(OBSTACLE_PREFIX):
        return object_name[len(OBSTACLE_PREFIX) :]
    link, _, suffix = object_name.rpartition("_")
    return link if link and suffix.isdigit() else object_name


def default_srdf(arm: Arm) -> str | None:
    """The SRDF its loader found for the arm (example-robot-data robots), else None."""
    return arm.srdf_file


def collision_model(
    arm: Arm,
    scene: Scene | None = None,
    srdf: str | Path | None = None,
    use_srdf: bool = True,
    convex_hulls: bool = True,
) -> CollisionModel:
    """Build the collision model of ``arm`` (see the module docstring).

    Args:
        arm: the arm, loaded from a URDF (``arm.urdf_file``) by the loaders.
        scene: obstacles in the base frame (default: none).
        srdf: SRDF whose ``disable_collisions`` pairs are removed (default: the robot's).
        use_srdf: False keeps every pair the SRDF would disable.
        convex_hulls: test meshes by their convex hulls (faster, conservative).

    Raises:
        CollisionModelError: the arm has no URDF file, its collision geometry cannot be
            read, the SRDF is missing or malformed, or the reduced geometry does not match
            the arm's model.
    """
    scene = scene or Scene()
    urdf = arm.urdf_file
    if urdf is None or not Path(urdf).is_file():
        raise CollisionModelError(
            f"the arm {arm.source!r} has no URDF file to read collision geometry from"
        )
    full = pin.buildModelFromUrdf(urdf)
    dirs = list(arm.package_dirs) or [str(Path(urdf).parent)]
    try:
        geometry = pin.buildGeomFromUrdf(full, urdf, pin.GeometryType.COLLISION, package_dirs=dirs)
    except (RuntimeError, ValueError) as exc:
        raise CollisionModelError(f"cannot read the collision geometry of {urdf!r}: {exc}") from exc
    if len(geometry.geometryObjects) == 0 and not scene.obstacles:
        raise CollisionModelError(
            f"the URDF {urdf!r} has no <collision> geometry and no obstacles were given"
        )
    geometry.addAllCollisionPairs()
    total = len(geometry.collisionPairs)
    srdf_file = None
    if use_srdf:
        srdf_file = str(srdf) if srdf is not None else default_srdf(arm)
    if srdf_file is not None:
        _remove_srdf_pairs(full, geometry, srdf_file)
    after_srdf = len(geometry.collisionPairs)
    model, geometry = _reduce(full, geometry, arm)
    if model.nq != arm.nq or list(model.names) != list(arm.model.names):
        raise CollisionModelError(
            f"the reduced collision model of {urdf!r} (joints {list(model.names)[1:]}) does not "
            f"match the arm's (joints {arm.joint_names})"
        )
    same, adjacent = _remove_inseparable_pairs(model, geometry)
    self_pairs = len(geometry.collisionPairs)
    if convex_hulls:
        _use_convex_hulls(geometry)
    _add_obstacles(geometry, scene)
    removed = {"srdf": total - after_srdf, "same_body": same, "adjacent": adjacent}
    return CollisionModel(arm, geometry, srdf_file, scene, self_pairs, removed)


def validate_srdf(path: str | Path) -> None:
    """Check that an SRDF file exists and is XML with a ``<robot>`` root.

    Raises:
        CollisionModelError: it is missing or malformed.
    """
    import xml.etree.ElementTree as ET

    path = Path(path)
    if not path.is_file():
        raise CollisionModelError(f"SRDF file not found: {str(path)!r}")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise CollisionModelError(f"{path}: not an SRDF (XML) file ({exc})") from None
    if root.tag != "robot":
        raise CollisionModelError(f"{path}: not an SRDF file (root <{root.tag}>, not <robot>)")


def _remove_srdf_pairs(full: pin.Model, geometry: pin.GeometryModel, srdf: str) -> None:
    validate_srdf(srdf)
    try:
        pin.removeCollisionPairs(full, geometry, srdf, False)
    except (RuntimeError, ValueError) as exc:
        raise CollisionModelError(f"{srdf}: Pinocchio cannot read the SRDF ({exc})") from exc


def _reduce(
    full: pin.Model, geometry: pin.GeometryModel, arm: Arm
) -> tuple[pin.Model, pin.GeometryModel]:
    """The model and geometry with the arm's locked joints fixed at the arm's values."""
    if not arm.locked:
        return full, geometry
    reference = pin.neutral(full)
    ids = []
    for name, value in arm.locked.items():
        joint_id = full.getJointId(name)
        joint = full.joints[joint_id]
        i = joint.idx_q
        if joint.nq == 2 and joint.nv == 1:  # continuous: recorded by its angle
            reference[i : i + 2] = np.cos(value), np.sin(value)
        else:
            reference[i] = value
        ids.append(joint_id)
    return pin.buildReducedModel(full, geometry, ids, reference)


def _remove_inseparable_pairs(model: pin.Model, geometry: pin.GeometryModel) -> tuple[int, int]:
    """Remove pairs on one rigid body and pairs on adjacent joints; how many of each."""
    objects = geometry.geometryObjects
    same = adjacent = 0
    # copies of the indices: the bound pairs are references into a vector that shrinks
    pairs = [(int(p.first), int(p.second)) for p in geometry.collisionPairs]
    keep = []
    for first, second in pairs:
        a, b = objects[first].parentJoint, objects[second].parentJoint
        if a == b:
            same += 1
        elif model.parents[a] == b or model.parents[b] == a:
            adjacent += 1
        else:
            keep.append((first, second))
    geometry.removeAllCollisionPairs()
    for first, second in keep:
        geometry.addCollisionPair(pin.CollisionPair(first, second))
    return same, adjacent


def _use_convex_hulls(geometry: pin.GeometryModel) -> None:
    import coal

    for obj in geometry.geometryObjects:
        shape = obj.geometry
        if isinstance(shape, coal.BVHModelBase) and shape.num_vertices >= 4:
            shape.buildConvexHull(True, "Qt")
            obj.geometry = shape.convex


def _add_obstacles(geometry: pin.GeometryModel, scene: Scene) -> None:
    """Add the obstacles on the universe, each paired with every object that moves."""
    moving = [i for i, o in enumerate(geometry.geometryObjects) if o.parentJoint != 0]
    for obstacle in scene.obstacles:
        obj = pin.GeometryObject(
            OBSTACLE_PREFIX + obstacle.name, 0, 0, obstacle.placement(), obstacle.geometry()
        )
        index = geometry.addGeometryObject(obj)
        for other in moving:
            geometry.addCollisionPair(pin.CollisionPair(other, index))


def _joint_reach(model: pin.Model, geometry: pin.GeometryModel, arm: Arm) -> np.ndarray:
    """Per tangent coordinate, the bound w_i [m/rad or m/m] of :meth:`motion_bound`.

    For a revolute (or continuous) joint j, w = r_j: the largest distance from joint j's
    origin (so from its axis) to any point of a geometry object below it, bounded by the
    link offsets on the way, r_j <= sum_k |offset_k| + (prismatic travel) + |p_g| + |c_g| +
    rho_g, with p_g the object's offset from its joint, c_g and rho_g the centre and
    radius of its local bounding sphere. A prismatic joint has w = 1; other joint types
    w = 1 + r_j on each coordinate.
    """
    radii: dict[int, list[float]] = {}
    for obj in geometry.geometryObjects:
        if obj.parentJoint == 0:
            continue
        shape = obj.geometry
        shape.computeLocalAABB()
        extent = float(np.linalg.norm(shape.aabb_center)) + float(shape.aabb_radius)
        reach = float(np.linalg.norm(obj.placement.translation)) + extent
        radii.setdefault(obj.parentJoint, []).append(reach)
    travel = np.zeros(model.njoints)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        offset = float(np.linalg.norm(model.jointPlacements[j].translation))
        if joint.shortname().startswith("JointModelP") and joint.nq == 1:
            i = joint.idx_q
            offset += float(max(abs(arm.limits.lower[i]), abs(arm.limits.upper[i])))
        travel[j] = offset
    weights = np.zeros(model.nv)
    for j in range(1, model.njoints):
        r_j = 0.0
        for g_joint, reaches in radii.items():
            chain = _chain_length(model, travel, j, g_joint)
            if chain is not None:
                r_j = max(r_j, chain + max(reaches))
        joint = model.joints[j]
        name = joint.shortname()
        if joint.nv == 1 and name.startswith("JointModelR"):  # revolute, continuous
            w = r_j
        elif joint.nv == 1 and name.startswith("JointModelP"):
            w = 1.0
        else:
            w = 1.0 + r_j
        weights[joint.idx_v : joint.idx_v + joint.nv] = w
    return weights


def _chain_length(model: pin.Model, travel: np.ndarray, top: int, joint: int) -> float | None:
    """Sum of the offsets and prismatic travels of the joints below ``top`` down to ``joint``.

    None if ``joint`` is neither ``top`` nor below it.
    """
    length = 0.0
    while joint != top:
        if joint == 0:
            return None
        length += travel[joint]
        joint = model.parents[joint]
    return length
