"""The collision model: pairs against an independent count from the URDF and SRDF XML,
a locked hand keeping its geometry, the motion bound, and the errors."""

import xml.etree.ElementTree as ET
from collections import Counter
from itertools import combinations

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import load_robot
from rik_pin.collision import MatrixOptions, Scene, ShapeKind, collision_model, loop_samples
from rik_pin.collision.scene import Obstacle
from rik_pin.errors import CollisionModelError


def expected_pairs(urdf: str, srdf: str | None, locked: set[str]) -> Counter:
    """Link-name pairs of the objects to test, from the XML alone.

    Each <collision> element is one object of its link. A link's *body* is the nearest
    link up the tree reached through a movable, unlocked joint (or the root). Pairs on one
    body, on a body and its parent body, and SRDF-disabled link pairs are left out.
    """
    root = ET.parse(urdf).getroot()
    objects = [link.get("name") for link in root.findall("link") for _ in link.findall("collision")]
    parent_of: dict[str, tuple[str, bool]] = {}
    for joint in root.findall("joint"):
        moving = joint.get("type") != "fixed" and joint.get("name") not in locked
        parent_of[joint.find("child").get("link")] = (joint.find("parent").get("link"), moving)

    def body(link: str) -> str:
        while link in parent_of and not parent_of[link][1]:
            link = parent_of[link][0]
        return link

    def parent_body(b: str) -> str | None:
        return body(parent_of[b][0]) if b in parent_of else None

    disabled = set()
    if srdf is not None:
        for item in ET.parse(srdf).getroot().findall("disable_collisions"):
            disabled.add(frozenset((item.get("link1"), item.get("link2"))))
    pairs: Counter = Counter()
    for a, b in combinations(objects, 2):
        ba, bb = body(a), body(b)
        if ba == bb or parent_body(ba) == bb or parent_body(bb) == ba:
            continue
        if frozenset((a, b)) in disabled:
            continue
        pairs[frozenset((a, b))] += 1
    return pairs


def pairs_of(model) -> Counter:
    return Counter(frozenset(pair) for pair in model.pair_names)


@pytest.mark.parametrize("use_srdf", [True, False])
def test_panda_pairs_match_an_independent_count(panda_xyz, use_srdf):
    # the sampled matrix off: it sets pairs aside by sampling (tests/collision/test_matrix.py)
    model = collision_model(panda_xyz, use_srdf=use_srdf, matrix=MatrixOptions(samples=0))
    srdf = panda_xyz.srdf_file if use_srdf else None
    expected = expected_pairs(panda_xyz.urdf_file, srdf, set(panda_xyz.locked))
    assert pairs_of(model) == expected
    assert model.self_pairs == sum(expected.values())
    # the SRDF disables most pairs; without it the adjacency rule removes some itself
    assert (model.self_pairs < 60) == use_srdf
    assert (model.srdf is not None) == use_srdf
    if not use_srdf:
        assert model.removed["adjacent"] > 0 and model.removed["same_body"] > 0


@pytest.mark.parametrize("name", ["ur5", "kinova"])
def test_other_arms_pairs_match_an_independent_count(name):
    arm = load_robot(name)
    model = collision_model(arm, matrix=MatrixOptions(samples=0))
    assert pairs_of(model) == expected_pairs(arm.urdf_file, arm.srdf_file, set(arm.locked))
    if arm.srdf_file is None:  # kinova ships none: only adjacency is removed
        assert model.removed["srdf"] == 0 and model.removed["adjacent"] > 0


def test_given_srdf_replaces_the_robots(panda_xyz, tmp_path):
    srdf = tmp_path / "one.srdf"
    srdf.write_text(
        '<robot name="panda"><disable_collisions link1="panda_link0" link2="panda_link5"'
        ' reason="test"/></robot>'
    )
    everything = collision_model(panda_xyz, use_srdf=False, matrix=MatrixOptions(samples=0))
    one = collision_model(panda_xyz, srdf=srdf)
    assert one.srdf == str(srdf)
    assert frozenset(("panda_link0", "panda_link5")) in pairs_of(everything)
    assert frozenset(("panda_link0", "panda_link5")) not in pairs_of(one)
    assert one.self_pairs == everything.self_pairs - 1


def test_bad_srdf_is_an_error(panda_xyz, tmp_path):
    with pytest.raises(CollisionModelError, match="SRDF file not found"):
        collision_model(panda_xyz, srdf=tmp_path / "missing.srdf")
    broken = tmp_path / "broken.srdf"
    broken.write_text("<robot><disable_collisions")
    with pytest.raises(CollisionModelError, match="not an SRDF"):
        collision_model(panda_xyz, srdf=broken)


def test_locked_fingers_keep_the_hands_geometry(panda_xyz, panda_collisions, rng):
    """The reduced model's objects sit where the full model puts them with the fingers at
    their locked values."""
    model = panda_collisions
    names = [o.name for o in model.geometry.geometryObjects]
    fingers = [n for n in names if "finger" in n]
    assert len(fingers) == 8 and "panda_hand_0" in names
    last = panda_xyz.model.njoints - 1
    assert {model.geometry.geometryObjects[names.index(n)].parentJoint for n in fingers} == {last}
    tested = {body for pair in model.pair_names for body in pair}
    assert {"panda_hand", "panda_leftfinger", "panda_rightfinger"} <= tested
    full = pin.buildModelFromUrdf(panda_xyz.urdf_file)
    geometry = pin.buildGeomFromUrdf(
        full, panda_xyz.urdf_file, pin.GeometryType.COLLISION, package_dirs=panda_xyz.package_dirs
    )
    data, geometry_data = full.createData(), pin.GeometryData(geometry)
    for _ in range(5):
        q = panda_xyz.random_configuration(rng)
        q_full = pin.neutral(full)
        for name in panda_xyz.joint_names:
            joint = full.joints[full.getJointId(name)]
            q_full[joint.idx_q] = q[panda_xyz.model.joints[panda_xyz.model.getJointId(name)].idx_q]
        for name, value in panda_xyz.locked.items():
            q_full[full.joints[full.getJointId(name)].idx_q] = value
        pin.updateGeometryPlacements(full, data, geometry, geometry_data, q_full)
        reduced = model.placements(q)
        for name in fingers + ["panda_hand_0", "panda_link3_0"]:
            expected = geometry_data.oMg[geometry.getGeometryId(name)]
            got = reduced[names.index(name)]
            np.testing.assert_allclose(got.homogeneous, expected.homogeneous, atol=1e-12)


def test_obstacles_pair_with_every_moving_object(panda_xyz):
    scene = Scene(
        (
            Obstacle("table", ShapeKind.BOX, (1.0, 1.0, 0.04), (0.3, 0.0, -0.02)),
            Obstacle("ball", ShapeKind.SPHERE, (0.05,), (0.5, 0.5, 0.5)),
        )
    )
    model = collision_model(panda_xyz, scene)
    moving = sum(1 for o in model.geometry.geometryObjects if o.parentJoint != 0) - 0
    assert model.obstacle_pairs == 2 * moving
    pairs = [p for p in model.pair_names if "table" in p]
    assert len(pairs) == moving and ("panda_link0", "table") not in pairs  # the base is fixed


def test_an_arm_without_collision_geometry_needs_obstacles(pend5):
    with pytest.raises(CollisionModelError, match="no <collision> geometry"):
        collision_model(pend5)
    ball = Scene((Obstacle("ball", ShapeKind.SPHERE, (0.1,), (3.0, 0.0, 0.0)),))
    model = collision_model(pend5, ball)
    assert model.pair_count == 0  # no link has geometry: nothing to test against the ball
    assert model.distance(pend5.neutral()) == (float("inf"), -1)


def aabb_corners(shape) -> np.ndarray:
    shape.computeLocalAABB()
    box = shape.aabb_local
    low, high = np.array(box.min_), np.array(box.max_)
    return np.array([[(low, high)[b >> k & 1][k] for k in range(3)] for b in range(8)])


@pytest.mark.parametrize("name", ["panda", "ur5", "kinova"])
def test_no_link_point_moves_more_than_the_step_between_checks(name, rng):
    """Against FK of the geometry placements: every corner of every object's bounding box
    (points at least as far out as the geometry) moves at most ``step`` between checks."""
    arm = load_robot(name)
    model = collision_model(arm)
    objects = [
        (i, aabb_corners(o.geometry))
        for i, o in enumerate(model.geometry.geometryObjects)
        if o.parentJoint != 0
    ]
    step = 0.02
    for _ in range(3):
        q = np.array([arm.random_configuration(rng) for _ in range(3)])
        q = np.vstack([q, q[:1]])
        s, samples, largest = loop_samples(model, np.arange(len(q), dtype=float), q, step)
        assert largest <= step + 1e-12 and len(samples) > len(q)
        previous = None
        worst = 0.0
        for config in samples:
            placements = model.placements(config)
            points = np.vstack(
                [c @ placements[i].rotation.T + placements[i].translation for i, c in objects]
            )
            if previous is not None:
                worst = max(worst, float(np.max(np.linalg.norm(points - previous, axis=1))))
            previous = points
        assert worst <= step + 1e-9
        assert worst > 0.2 * step  # the bound is not vacuous: points do move about a step


def test_motion_bound_is_sharp_enough(panda_xyz, panda_collisions, ready):
    """Turning joint 1 alone moves the farthest point by about its reach times the angle."""
    q2 = ready.copy()
    q2[0] += 0.1
    bound = panda_collisions.motion_bound(ready, q2)
    assert bound == pytest.approx(0.1 * panda_collisions.joint_reach[0])
    assert 0.05 < bound < 0.2  # the panda reaches about 0.6 to 1.2 m from its first axis
