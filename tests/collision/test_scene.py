"""Obstacle scene files: the shipped example, YAML and JSON alike, and clear errors."""

import json
import pickle

import pytest

from conftest import ROOT
from rik_pin.collision import Obstacle, Scene, ShapeKind, load_scene
from rik_pin.errors import SceneFileError

EXAMPLE = ROOT / "examples" / "table.yaml"


def test_the_example_table_scene():
    scene = load_scene(EXAMPLE)
    assert scene.names == ("table", "post")
    table, post = scene.obstacles
    assert table.shape is ShapeKind.BOX and post.shape is ShapeKind.CYLINDER
    # the table's top face is z = 0, where the panda's base stands
    assert table.position[2] + table.dimensions[2] / 2 == pytest.approx(0.0)
    assert post.position[2] - post.dimensions[1] / 2 == pytest.approx(0.0)  # on the table
    assert scene.source == str(EXAMPLE)


def test_json_and_yaml_give_the_same_scene(tmp_path):
    scene = load_scene(EXAMPLE)
    path = tmp_path / "table.json"
    path.write_text(json.dumps(scene.to_dict()))
    again = load_scene(path)
    assert again.obstacles == scene.obstacles
    assert Scene.from_dict(scene.to_dict()["obstacles"]) == Scene(scene.obstacles)


def test_shapes_become_coal_geometry():
    box = Obstacle("b", ShapeKind.BOX, (0.2, 0.4, 0.6), (0.0, 0.0, 0.0), (0.0, 0.0, 1.5707963))
    assert list(box.geometry().halfSide) == pytest.approx([0.1, 0.2, 0.3])
    cylinder = Obstacle("c", ShapeKind.CYLINDER, (0.05, 1.0), (0.0, 0.0, 0.0)).geometry()
    assert (cylinder.radius, cylinder.halfLength) == pytest.approx((0.05, 0.5))
    assert Obstacle("s", ShapeKind.SPHERE, (0.3,), (1.0, 2.0, 3.0)).geometry().radius == 0.3
    placement = box.placement()
    assert placement.rotation[0, 1] == pytest.approx(-1.0)  # yaw of 90 deg about z


def entry(**overrides):
    base = {"name": "post", "shape": "cylinder", "radius": 0.03, "length": 1.0}
    base["position"] = [0.2, -0.3, 0.5]
    base.update(overrides)
    return {key: value for key, value in base.items() if value is not None}


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (entry(shape="cone"), r"obstacle 1 \('post'\): unknown shape 'cone'; valid: box, cyl"),
        (entry(radius=-0.1), r"obstacle 1 \('post'\): 'radius' must be a finite positive"),
        (entry(radius=float("nan")), r"'radius' must be a finite positive"),
        (entry(radius="thin"), r"'radius' must be a number \[m\], got 'thin'"),
        (entry(length=None), r"obstacle 1 \('post'\): missing 'length'"),
        (entry(position=[0.0, 1.0]), r"'position' must be a list of 3 numbers"),
        (entry(position=None), r"missing 'position'"),
        (entry(size=[1, 1, 1]), r"unknown key\(s\) size for a cylinder; valid: name, shape, pos"),
        (entry(rpy=[0, 0, "x"]), r"'rpy' must be a number"),
        (entry(name=""), r"obstacle 1: 'name' must be a non-empty string"),
        (entry(name="table"), r"obstacle 1 \('table'\): the name is used twice"),
        ("a box", r"obstacle 1: an entry must be a mapping"),
    ],
)
def test_a_bad_entry_is_named(bad, message):
    table = {"name": "table", "shape": "box", "size": [1, 1, 0.04], "position": [0, 0, -0.02]}
    with pytest.raises(SceneFileError, match=message) as caught:
        Scene.from_dict({"obstacles": [table, bad]}, "cell.yaml")
    assert str(caught.value).startswith("cell.yaml: ")
    assert pickle.loads(pickle.dumps(caught.value)).args == caught.value.args


def test_bad_files(tmp_path):
    with pytest.raises(SceneFileError, match="scene file not found: 'nowhere.yaml'"):
        load_scene("nowhere.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("obstacles: [ {name: a, shape: box\n")
    with pytest.raises(SceneFileError, match="broken.yaml: not valid YAML"):
        load_scene(broken)
    broken_json = tmp_path / "broken.json"
    broken_json.write_text("{")
    with pytest.raises(SceneFileError, match="not valid JSON"):
        load_scene(broken_json)
    wrong_key = tmp_path / "wrong.yaml"
    wrong_key.write_text("obstacle: []\n")
    with pytest.raises(SceneFileError, match="unknown top-level key.* obstacle; valid: obstacles"):
        load_scene(wrong_key)
    not_a_list = tmp_path / "scalar.yaml"
    not_a_list.write_text("obstacles: 3\n")
    with pytest.raises(SceneFileError, match="'obstacles' must be a list"):
        load_scene(not_a_list)
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert load_scene(empty).obstacles == ()
