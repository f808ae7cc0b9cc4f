"""Loading reads the kinematics only; the arm reads its meshes when first drawn, locked alike."""

import pickle

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import Arm, load_robot, load_urdf
from rik_pin.kinematics import bundled_urdf
from rik_pin.kinematics.locking import lock_reference, reduced_geometry


def eager_visual(arm: Arm, lock: dict) -> pin.GeometryModel:
    """The visual geometry as the loaders built it before: parsed, then reduced with the model."""
    full = pin.buildModelFromUrdf(arm.urdf_file)
    geometry = pin.buildGeomFromUrdf(
        full, arm.urdf_file, pin.GeometryType.VISUAL, package_dirs=arm.package_dirs
    )
    ids, reference, _ = lock_reference(full, lock)
    model, reduced = pin.buildReducedModel(full, geometry, ids, reference)
    assert model == arm.model
    return reduced


@pytest.mark.parametrize("lock", [None, {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.01}])
def test_the_visual_geometry_is_read_on_first_access_and_locked_like_the_model(lock):
    arm = load_robot("panda", lock=lock)
    assert "_cached_visual" not in vars(arm)  # loading parsed no mesh
    visual = arm.visual_model
    assert visual is arm.visual_model  # read once, then kept
    expected = eager_visual(arm, lock or dict.fromkeys(arm.locked))
    assert [g.name for g in visual.geometryObjects] == [g.name for g in expected.geometryObjects]
    for got, want in zip(visual.geometryObjects, expected.geometryObjects, strict=True):
        assert got.parentJoint == want.parentJoint < arm.model.njoints
        assert np.allclose(got.placement.homogeneous, want.placement.homogeneous, atol=1e-12)
    # the locked fingers' meshes moved with the finger values onto the hand
    fingers = [g for g in visual.geometryObjects if "finger" in g.name]
    assert fingers and all(g.parentJoint == arm.model.njoints - 1 for g in fingers)


def test_a_pickled_arm_reads_its_visual_geometry_again(panda):
    assert panda.visual_model is not None
    copied = pickle.loads(pickle.dumps(panda))
    assert "_cached_visual" not in vars(copied)
    assert len(pickle.dumps(panda)) < 100_000  # the meshes are not in the state
    assert copied.visual_model.ngeoms == panda.visual_model.ngeoms


def test_a_given_visual_model_is_kept(pend3):
    given = pin.GeometryModel()
    arm = Arm(pend3.model, frame="tip", visual_model=given, urdf_file=pend3.urdf_file)
    assert arm.visual_model is given


def test_the_arm_is_complete_when_constructed():
    path = bundled_urdf("pend5")
    arm = Arm(
        pin.buildModelFromUrdf(str(path)),
        frame="tip",
        urdf_file=str(path),
        srdf_file=None,
        notes=("a note",),
    )
    assert (arm.urdf_file, arm.srdf_file, arm.notes) == (str(path), None, ("a note",))
    assert arm.visual_model is not None and arm.visual_model.ngeoms > 0
    assert Arm(arm.model, frame="tip").visual_model is None  # no URDF: the playback draws sticks
    loaded = load_urdf(path, frame="tip")
    assert loaded.urdf_file == str(path.resolve()) and loaded.notes == ()


def test_missing_meshes_give_no_visual_geometry(tmp_path):
    text = bundled_urdf("pend3").read_text()
    broken = tmp_path / "broken.urdf"
    marker = '<visual name="link1_body">'
    assert marker in text
    missing = '<visual><geometry><mesh filename="package://nowhere/none.stl"/></geometry></visual>'
    broken.write_text(text.replace(marker, missing + marker, 1))
    arm = load_urdf(broken, frame="tip", task_map="xy")  # the kinematics still loads
    assert arm.nv == 3 and arm.visual_model is None
    assert reduced_geometry(str(broken), (), {}, pin.GeometryType.VISUAL) is None
