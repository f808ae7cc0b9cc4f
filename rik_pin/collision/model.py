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
every object that moves.

**Hulls as the broad phase, meshes as the verdict** (:class:`Verdict`). coal's GJK distance
on convex hulls is 60 to 500 times faster than its distance on triangle meshes, and a hull
contains its mesh, so a pair whose hulls are apart by more than the margin is apart on the
meshes too. But hulls of non-convex links (an elbow's hollow, a wrist that folds into its
neighbour's recess) touch where the meshes do not. With ``Verdict.MESH`` (the default) a
pair the hulls find within the margin is measured again on its exact meshes (a second
``pin.GeometryModel`` sharing the same BVH shapes, with the same pairs in the same order),
and that mesh distance is the pair's verdict and the distance reported. ``Verdict.HULL``
keeps the hull-only verdict (faster, with false alarms), ``convex_hulls=False`` tests the
meshes alone.

The distance :meth:`CollisionModel.distance` returns is, per pair, the mesh distance where
the hulls are within the margin and the hull distance elsewhere: never more than the mesh
distance (a lower bound of the clearance), and at most the margin exactly when the meshes'
is. So contacts are the meshes' contacts, and a clearance computed from it stays
conservative. (coal measures no penetration depth between two triangle meshes: a mesh
contact reports a distance of about 0.)

**Without an SRDF** (none found or given, or ``use_srdf=False``) a sampled collision matrix
(:mod:`.matrix`, on by default) sets aside the self pairs never in contact and those always
in contact over a few thousand random configurations, as MoveIt's setup assistant does; the
model's :attr:`~CollisionModel.matrix` and :meth:`~CollisionModel.describe` record it and
:attr:`~CollisionModel.notes` say so.
"""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import CollisionModelError
from ..kinematics import Arm
from .matrix import MatrixOptions, SampledMatrix, sample_matrix
from .scene import Scene

#: Prefix of the obstacles' geometry-object names.
OBSTACLE_PREFIX = "obstacle:"


class Verdict(Enum):
    """What decides that a pair is in contact, when meshes are tested by their hulls.

    ``mesh``: a contact on the hulls is confirmed on the exact meshes (the default; no
    false alarms from non-convex links). ``hull``: the hulls decide (faster, conservative,
    with false alarms; for speed comparisons).
    """

    MESH = "mesh"
    HULL = "hull"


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
            ``adjacent``, and ``sampled_never`` and ``sampled_always`` with a sampled matrix.
        mesh_geometry: the same objects and pairs on the exact meshes, the verdict of a hull
            contact (None: ``geometry`` decides alone, hull verdict or meshes alone).
        convex_hulls: whether ``geometry`` holds the convex hulls (else the meshes).
        verdict: ``mesh`` when the meshes decide (confirming hull contacts on
            ``mesh_geometry``, or tested alone), ``hull`` when the hulls do.
        matrix: the sampled collision matrix that set pairs aside (None: an SRDF was used,
            or the matrix is off).
        notes: sentences for the run (the sampled matrix, if any).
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
        mesh_geometry: pin.GeometryModel | None = None,
        matrix: SampledMatrix | None = None,
        convex_hulls: bool = True,
    ):
        self.arm = arm
        self.model = arm.model
        self.geometry = geometry
        self.srdf = srdf
        self.scene = scene
        self.self_pairs = self_pairs
        self.obstacle_pairs = len(geometry.collisionPairs) - self_pairs
        self.removed = dict(removed)
        self.mesh_geometry = mesh_geometry
        self.convex_hulls = convex_hulls
        self.verdict = (
            Verdict.MESH if mesh_geometry is not None or not convex_hulls else Verdict.HULL
        )
        self.matrix = matrix
        self.notes: tuple[str, ...] = (matrix.note(),) if matrix is not None else ()
        # hulls contain their meshes: the hulls' reach bounds the meshes' motion too
        self.joint_reach = _joint_reach(self.model, geometry, arm)
        self._data = self.model.createData()
        self._geometry_data = pin.GeometryData(geometry)
        self._mesh_data = pin.GeometryData(mesh_geometry) if mesh_geometry is not None else None
        #: mesh distance queries made by :meth:`distance` (hull contacts confirmed)
        self.mesh_queries = 0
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
        if self.mesh_geometry is not None:
            other._mesh_data = pin.GeometryData(self.mesh_geometry)
        other.mesh_queries = 0
        return other

    @property
    def pair_count(self) -> int:
        """Number of pairs tested."""
        return len(self._pair_names)

    @property
    def pair_names(self) -> tuple[tuple[str, str], ...]:
        """(first, second) body names of every tested pair (obstacles by their scene name)."""
        return self._pair_names

    @property
    def tested(self) -> str:
        """``hulls then meshes``, ``hulls`` or ``meshes``: what the pairs are tested on."""
        if not self.convex_hulls:
            return "meshes"
        return "hulls then meshes" if self.mesh_geometry is not None else "hulls"

    def body_of(self, index: int) -> str:
        """The link (or obstacle) geometry object ``index`` belongs to."""
        return _body(self.geometry.geometryObjects[index].name)

    def distance(self, q: np.ndarray, margin: float = 0.0) -> tuple[float, int]:
        """Smallest signed distance [m] over the pairs at q (negative: penetration), its pair.

        With the mesh verdict, every pair whose hulls are within ``margin`` [m] is measured
        on its meshes and counts by that distance; the others count by their hull distance.
        The result is at most the smallest mesh distance, and at most ``margin`` exactly
        when the smallest mesh distance is (then it is that mesh distance). Give the
        check's margin: a larger one only confirms more pairs on the meshes.

        ``(inf, -1)`` when there are no pairs.
        """
        if not self._pair_names:
            return float("inf"), -1
        results = self._geometry_data.distanceResults
        index = int(
            pin.computeDistances(self.model, self._data, self.geometry, self._geometry_data, q)
        )
        best = float(results[index].min_distance)
        if best > margin or self.mesh_geometry is None or self._mesh_data is None:
            return best, index
        # broad phase found contacts: the meshes decide those pairs
        pin.updateGeometryPlacements(self.model, self._data, self.mesh_geometry, self._mesh_data)
        best, index = float("inf"), -1
        for k in range(len(self._pair_names)):
            d = float(results[k].min_distance)
            if d <= margin:
                self.mesh_queries += 1
                d = float(pin.computeDistance(self.mesh_geometry, self._mesh_data, k).min_distance)
            if d < best:
                best, index = d, k
        return best, index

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
        """JSON-ready summary: SRDF, pairs, removed pairs, verdict, matrix, obstacles, notes."""
        return {
            "srdf": self.srdf,
            "self_pairs": self.self_pairs,
            "obstacle_pairs": self.obstacle_pairs,
            "removed_pairs": self.removed,
            "geometry": self.tested,
            "verdict": self.verdict.value,
            "sampled_matrix": None if self.matrix is None else self.matrix.to_dict(),
            "scene_file": self.scene.source,
            "obstacles": self.scene.to_dict()["obstacles"],
            "notes": list(self.notes),
        }

    def __repr__(self) -> str:
        return (
            f"CollisionModel({len(self.geometry.geometryObjects)} objects, "
            f"{self.self_pairs} self pairs, {self.obstacle_pairs} obstacle pairs, "
            f"on {self.tested})"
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
    verdict: Verdict = Verdict.MESH,
    matrix: MatrixOptions | None = None,
    margin: float = 0.0,
) -> CollisionModel:
    """Build the collision model of ``arm`` (see the module docstring).

    Args:
        arm: the arm, loaded from a URDF (``arm.urdf_file``) by the loaders.
        scene: obstacles in the base frame (default: none).
        srdf: SRDF whose ``disable_collisions`` pairs are removed (default: the robot's).
        use_srdf: False ignores the SRDF (the sampled matrix, if on, stands in for it).
        convex_hulls: test meshes by their convex hulls (the broad phase), else the meshes
            alone.
        verdict: with hulls, ``mesh`` confirms their contacts on the meshes, ``hull`` lets
            the hulls decide.
        matrix: the sampled collision matrix used when no SRDF is (default
            ``MatrixOptions()``: 2000 samples, seed 0; ``samples=0`` tests every pair).
        margin: what counts as a contact for the matrix [m] (the checks' margin).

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
    removed = {"srdf": total - after_srdf, "same_body": same, "adjacent": adjacent}
    verdict = Verdict(verdict)
    matrix = MatrixOptions() if matrix is None else matrix
    meshes = geometry.copy()  # the same BVH shapes, objects and pairs
    hulls = None
    if convex_hulls or (srdf_file is None and matrix.samples > 0):
        hulls = geometry.copy()
        _use_convex_hulls(hulls)
    sampled = None
    if srdf_file is None and matrix.samples > 0 and len(geometry.collisionPairs) > 0:
        assert hulls is not None
        never, always, sampled = sample_matrix(
            model,
            arm.random_configuration,
            hulls,
            None if convex_hulls and verdict is Verdict.HULL else meshes,
            _object_pair_names(geometry),
            matrix,
            margin,
            _matrix_key(arm, geometry),
        )
        drop = set(never) | set(always)
        for g in (geometry, meshes, hulls):
            _keep_pairs(g, drop)
        removed["sampled_never"] = len(never)
        removed["sampled_always"] = len(always)
    self_pairs = len(geometry.collisionPairs)
    tested = hulls if convex_hulls and hulls is not None else meshes
    confirm = meshes if convex_hulls and verdict is Verdict.MESH else None
    for g in (tested, confirm):
        if g is not None:
            _add_obstacles(g, scene)
    return CollisionModel(
        arm, tested, srdf_file, scene, self_pairs, removed, confirm, sampled, convex_hulls
    )


def _object_pair_names(geometry: pin.GeometryModel) -> tuple[tuple[str, str], ...]:
    names = [o.name for o in geometry.geometryObjects]
    return tuple((_body(names[p.first]), _body(names[p.second])) for p in geometry.collisionPairs)


def _matrix_key(arm: Arm, geometry: pin.GeometryModel) -> tuple[Any, ...]:
    """What identifies an arm's self pairs and the configurations drawn, for the cache."""
    urdf = Path(str(arm.urdf_file))
    names = [o.name for o in geometry.geometryObjects]
    return (
        str(urdf.resolve()),
        urdf.stat().st_mtime_ns,
        tuple(arm.package_dirs),
        tuple(sorted((k, float(v)) for k, v in arm.locked.items())),
        tuple(np.concatenate(arm.limits.sampling_box()).tolist()),  # the box sampled
        tuple((names[p.first], names[p.second]) for p in geometry.collisionPairs),
    )


def _keep_pairs(geometry: pin.GeometryModel, drop: set[int]) -> None:
    """Remove the pairs whose indices are in ``drop``, keeping the others' order."""
    pairs = [(int(p.first), int(p.second)) for p in geometry.collisionPairs]
    geometry.removeAllCollisionPairs()
    for k, (first, second) in enumerate(pairs):
        if k not in drop:
            geometry.addCollisionPair(pin.CollisionPair(first, second))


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
