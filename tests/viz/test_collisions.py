"""Obstacles and the first contact in the playback scene (recorded, no browser)."""

import meshcat
import numpy as np
import pytest
import umsgpack

from rik_pin import load_robot, start_posture
from rik_pin.collision import (
    Obstacle,
    Scene,
    ShapeKind,
    check_path,
    collision_model,
)
from rik_pin.loops import line
from rik_pin.solver import QLoop, StopReason
from rik_pin.viz import PlaybackOptions, RecordingWindow, build_scene
from rik_pin.viz.collisions import CONTACT_COLOR, OBSTACLE_COLOR, obstacle_geometry


@pytest.fixture(scope="module")
def panda_contact():
    """A panda path from its ready posture into the base, its check and a post nearby."""
    arm = load_robot("panda")
    ready = start_posture(arm)
    folded = ready.copy()
    folded[1], folded[3], folded[5] = 1.0, -3.0, 0.0
    s = np.array([0.0, 0.1, 0.2])
    q = np.array([ready, folded, ready])
    post = Obstacle("post", ShapeKind.CYLINDER, (0.03, 1.0), (0.5, -0.4, 0.5))
    check = check_path(collision_model(arm, Scene((post,))), s, q)
    assert check.collides
    nan = np.full(arm.nq, np.nan)
    loop = QLoop(s, q, np.zeros((3, 3)), 1.0, 0.0, 0.0, 0, 0, StopReason.COLLISION, "", nan)
    return arm, loop, check, post


def recorded(arm, loop, entries, options):
    window = RecordingWindow()
    build_scene(meshcat.Visualizer(window=window), arm, loop, entries, options)
    return [umsgpack.unpackb(c) for c in window.commands]


def objects_under(commands, node):
    return {
        c["path"]: c["object"] for c in commands if c["type"] == "set_object" and node in c["path"]
    }


def test_the_colliding_pair_is_drawn_red_and_obstacles_grey(panda_contact):
    arm, loop, check, post = panda_contact
    x_loop = line(start=[0.3, 0.0, 0.5], delta=[0.0, 0.0, 0.1])
    options = PlaybackOptions(obstacles=(post,), contacts=(check, None), frames_per_meter=20)
    commands = recorded(arm, x_loop, [("a: colliding", loop), ("b: other", loop)], options)
    obstacles = objects_under(commands, "/obstacles/")
    assert sorted(obstacles) == ["/meshcat/rik/a/obstacles/post", "/meshcat/rik/b/obstacles/post"]
    for obj in obstacles.values():
        assert obj["materials"][0]["color"] == OBSTACLE_COLOR
    contact = objects_under(commands, "/contact/")
    assert contact and all(path.startswith("/meshcat/rik/a/contact/") for path in contact)
    drawn = {path.rsplit("/", 1)[1] for path in contact}
    bodies = {name.rpartition("_")[0] for name in drawn}
    assert bodies == set(check.contact_pair)  # the two bodies of the pair, nothing else
    for obj in contact.values():
        assert obj["materials"][0]["color"] == CONTACT_COLOR


def test_without_collision_data_nothing_extra_is_drawn(panda_contact):
    arm, loop, _, _ = panda_contact
    x_loop = line(start=[0.3, 0.0, 0.5], delta=[0.0, 0.0, 0.1])
    commands = recorded(arm, x_loop, [("a", loop)], PlaybackOptions(frames_per_meter=20))
    assert not objects_under(commands, "/obstacles/") and not objects_under(commands, "/contact/")


def test_scene_cylinders_stand_along_z():
    post = Obstacle("post", ShapeKind.CYLINDER, (0.03, 1.0), (0.5, -0.4, 0.5))
    _, transform = obstacle_geometry(post)
    # meshcat's cylinder axis (y) is mapped onto the scene's z
    np.testing.assert_allclose(transform[:3, :3] @ [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(transform[:3, 3], [0.5, -0.4, 0.5])
