"""Checks along a Q-loop: a self-colliding panda loop, a loop through a box, a free loop."""

import json

import coal
import numpy as np
import pytest

from rik_pin import StopReason
from rik_pin.collision import (
    CollisionOptions,
    LoopCollisions,
    Obstacle,
    Scene,
    ShapeKind,
    check_loop,
    check_loops,
    collision_model,
    loop_samples,
    mark_collision,
)
from rik_pin.errors import InvalidOptionError


def closest_pair_by_coal(model, q):
    """(distance, body pair) of the closest tested pair at q, from coal's own distance call."""
    placements = model.placements(q)
    objects = model.geometry.geometryObjects
    best = (np.inf, None)
    for k, pair in enumerate(model.geometry.collisionPairs):
        a, b = objects[pair.first], objects[pair.second]
        result = coal.DistanceResult()
        distance = coal.distance(
            a.geometry,
            coal.Transform3s(placements[pair.first].rotation, placements[pair.first].translation),
            b.geometry,
            coal.Transform3s(placements[pair.second].rotation, placements[pair.second].translation),
            coal.DistanceRequest(),
            result,
        )
        if distance < best[0]:
            best = (distance, model.pair_names[k])
    return best


def test_a_folding_loop_self_collides_with_the_right_pair(
    panda_collisions, ready, folded, path_loop
):
    """Ready -> elbow folded into the base -> ready: flagged at the first contact."""
    model = panda_collisions
    loop = path_loop([ready, folded, ready])
    result = check_loop(model, loop)
    assert result.collides and result.min_distance <= 0
    assert 0 < result.contact_s < 0.5  # on the way to the fold
    distance, pair = closest_pair_by_coal(model, result.contact_q)
    assert distance <= 0 and set(pair) == set(result.contact_pair)
    assert {"panda_link0", "panda_link1"} & set(pair)  # the base is hit ...
    assert {"panda_link5", "panda_link6", "panda_link7", "panda_hand"} & set(pair)  # by the wrist
    # the check before the first contact (at most `step` of link motion earlier) was free
    samples_s, samples_q, _ = loop_samples(model, loop.s, loop.q, CollisionOptions().step)
    index = int(np.flatnonzero(samples_s == result.contact_s)[0])
    assert index == result.checks - 1 and index > 0
    assert model.distance(samples_q[index - 1])[0] > 0
    assert np.array_equal(samples_q[index], result.contact_q)
    marked = mark_collision(loop, result)
    assert marked.status is StopReason.COLLISION and not marked.converged
    assert f"between {pair[0]} and {pair[1]}" in marked.message or (
        f"between {pair[1]} and {pair[0]}" in marked.message
    )
    assert f"s = {result.contact_s:.4g} m" in marked.message


def test_a_free_loop_is_not_flagged(panda_collisions, square_loop):
    result = check_loop(panda_collisions, square_loop)
    assert not result.collides and result.contact_pair is None
    assert np.isnan(result.contact_s) and result.contact_q.shape == (0,)
    assert result.min_distance > 0.05  # the ready posture keeps well clear of itself
    assert result.checks > square_loop.node_count
    assert result.max_motion <= CollisionOptions().step
    assert mark_collision(square_loop, result) is square_loop
    assert "collision-free" in result.message
    # the closest pair is the one coal finds at the reported s
    index = int(np.argmin(np.abs(square_loop.s - result.s_min)))
    if np.isclose(square_loop.s[index], result.s_min):
        distance, _ = closest_pair_by_coal(panda_collisions, square_loop.q[index])
        assert distance == pytest.approx(result.min_distance, abs=1e-9)


def test_a_loop_through_a_box_is_flagged(panda_xyz, square_loop):
    """A 3 cm box on the tool's path at s = 0.2 m (the square's opposite corner)."""
    corner = panda_xyz.fk(square_loop.q[np.argmin(np.abs(square_loop.s - 0.2))])
    box = Obstacle("box", ShapeKind.BOX, (0.03, 0.03, 0.03), tuple(corner))
    model = collision_model(panda_xyz, Scene((box,)))
    result = check_loop(model, square_loop)
    assert result.collides and "box" in result.contact_pair
    assert 0.1 < result.contact_s <= 0.2  # touched on the way to the corner
    loops, checks = check_loops(model, [square_loop, square_loop])
    assert [c.status for c in loops] == [StopReason.COLLISION] * 2
    assert checks[0] == result  # results are values: the same check compares equal


def test_finer_steps_check_more(panda_collisions, square_loop):
    coarse = check_loop(panda_collisions, square_loop, CollisionOptions(step=0.02))
    fine = check_loop(panda_collisions, square_loop, CollisionOptions(step=0.005))
    assert 3 < fine.checks / coarse.checks < 5  # about 4: the count follows the motion bound
    assert fine.min_distance <= coarse.min_distance + 1e-12
    assert fine.max_motion <= 0.005 and coarse.max_motion <= 0.02


def test_margin_counts_near_misses(panda_collisions, square_loop):
    free = check_loop(panda_collisions, square_loop)
    strict = check_loop(panda_collisions, square_loop, CollisionOptions(margin=1.0))
    assert not free.collides and strict.collides and strict.contact_s == 0.0


def test_unconverged_loops_are_not_checked(panda_collisions, square_loop):
    import dataclasses

    capped = dataclasses.replace(square_loop, status=StopReason.NODE_CAP)
    loops, checks = check_loops(panda_collisions, [capped])
    assert loops == (capped,) and checks == (None,)


@pytest.mark.parametrize(
    "bad", [{"step": 0.0}, {"step": -1.0}, {"step": float("nan")}, {"step": float("inf")},
            {"margin": -0.01}, {"margin": float("nan")}]
)  # fmt: skip
def test_options_are_validated(bad):
    with pytest.raises(InvalidOptionError, match="collision (step|margin)"):
        CollisionOptions(**bad)


def test_results_record_as_json(panda_collisions, ready, folded, path_loop):
    result = check_loop(panda_collisions, path_loop([ready, folded, ready]))
    record = json.loads(json.dumps(result.to_dict()))
    assert record["collides"] is True and len(record["contact_pair"]) == 2
    assert record["message"] == result.message
    assert LoopCollisions.from_dict(record) == result  # a results file's check reads back
    free = check_loop(panda_collisions, path_loop([ready, ready]))
    assert LoopCollisions.from_dict(json.loads(json.dumps(free.to_dict()))) == free
    assert hash(result) == hash(check_loop(panda_collisions, path_loop([ready, folded, ready])))
