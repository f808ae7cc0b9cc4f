"""Loading arms: bundled URDFs, example-robot-data robots, locking, start postures, ArmSpec."""

import dataclasses
import json
import pickle
import shutil

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from conftest import pendulum_fk
from rik_pin import (
    Arm,
    ArmSpec,
    RikError,
    TaskMapKind,
    load_robot,
    load_urdf,
    robot_names,
    start_posture,
)
from rik_pin.errors import (
    RedundancyError,
    ToolFrameError,
    UnknownChoiceError,
    UnknownFrameError,
    UnknownTaskMapError,
    UrdfNotFoundError,
)
from rik_pin.kinematics import (
    BUNDLED_ARMS,
    ROBOT_DEFAULTS,
    bundled_urdf,
    default_task_map,
    robot_name,
)


@pytest.mark.parametrize("name", BUNDLED_ARMS)
def test_bundled_urdfs_are_package_data(name):
    path = bundled_urdf(name)
    assert path.is_file() and path.name == f"{name}.urdf"
    assert path.parent.parts[-3:] == ("rik_pin", "data", "urdf")


def test_unknown_bundled_arm():
    with pytest.raises(UnknownChoiceError, match="'pend7'.*arm22, pend3, pend5"):
        bundled_urdf("pend7")


@pytest.mark.parametrize("name", BUNDLED_ARMS)
def test_yourdfpy_agrees_with_pinocchio(name, rng, request):
    arm = request.getfixturevalue(name)
    model = yourdfpy.URDF.load(str(bundled_urdf(name)), load_meshes=False)
    joint_names = model.actuated_joint_names
    assert joint_names == arm.joint_names
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        model.update_cfg(dict(zip(joint_names, q, strict=True)))
        tip = model.get_transform("tip", "base")[:3, 3]
        np.testing.assert_allclose(arm.fk(q), tip[: arm.m], atol=1e-12)


def test_bundled_arms_load_with_their_defaults():
    for name, kind in (("pend3", "xy"), ("pend5", "xy"), ("arm22", "xyz")):
        arm = load_robot(name)
        assert arm.kind is TaskMapKind(kind) and arm.frame_name == "tip"
        assert arm.source == f"robot:{name}" and robot_name(arm) == name
        by_path = load_urdf(bundled_urdf(name))  # the file name says which arm it is
        assert by_path.kind is TaskMapKind(kind) and robot_name(by_path) == name
        assert by_path.source == str(bundled_urdf(name))
    assert load_robot("pend5", task_map="xyz").kind is TaskMapKind.XYZ
    assert default_task_map("pend5") is TaskMapKind.XY
    assert default_task_map("panda") is TaskMapKind.XYZ
    assert default_task_map(None) is TaskMapKind.XYZ and default_task_map("mine") is TaskMapKind.XYZ


def test_a_renamed_urdf_is_not_a_bundled_arm(tmp_path):
    copy = tmp_path / "mine.urdf"
    shutil.copy(bundled_urdf("pend5"), copy)
    arm = load_urdf(copy)
    assert arm.kind is TaskMapKind.XYZ and robot_name(arm) is None
    assert arm.frame_name == "tip"  # the model's last frame
    with pytest.raises(RedundancyError):  # pend3 under the default xyz has no redundancy
        load_urdf(shutil.copy(bundled_urdf("pend3"), tmp_path / "other.urdf"))


def test_missing_and_broken_urdfs(tmp_path):
    with pytest.raises(UrdfNotFoundError, match="not found") as info:
        load_urdf(tmp_path / "missing.urdf")
    assert isinstance(info.value, RikError) and isinstance(info.value, FileNotFoundError)
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link></robot>")
    with pytest.raises(UrdfNotFoundError, match="cannot parse"):
        load_urdf(broken)


def test_unknown_frame_lists_frames():
    with pytest.raises(UnknownFrameError) as info:
        load_urdf(bundled_urdf("pend3"), frame="gripper")
    message = str(info.value)
    assert "'gripper'" in message and "tip" in message and "link3" in message
    assert isinstance(info.value, RikError) and isinstance(info.value, KeyError)
    assert info.value.name == "gripper"


def test_unknown_task_map_lists_choices():
    with pytest.raises(UnknownTaskMapError, match="pose, xy, xyz"):
        load_urdf(bundled_urdf("pend3"), task_map="joint")


def test_non_redundant_arms_are_errors(ur5):
    with pytest.raises(RedundancyError, match="n = 3 joints .* m = 3"):
        load_urdf(bundled_urdf("pend3"), task_map="xyz")
    with pytest.raises(RedundancyError, match="n = 6 joints .* m = 6"):
        Arm(ur5.model, frame="tool0", task_map="pose")
    arm = load_robot("pend3", task_map="xyz", check_redundancy=False)
    assert arm.redundancy == 0


def test_example_robot_data_arms(ur5, panda, kinova):
    assert (ur5.nv, ur5.m, ur5.redundancy, ur5.frame_name) == (6, 3, 3, "tool0")
    assert (panda.nv, panda.m, panda.redundancy) == (7, 6, 1)
    assert panda.frame_name == "panda_hand_tcp"
    assert set(panda.locked) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert "panda_finger_joint1" not in panda.joint_names
    assert (kinova.nq, kinova.nv, kinova.is_vector_space) == (9, 6, False)
    assert kinova.frame_name == "j2s6s200_end_effector"
    for arm in (ur5, panda, kinova):
        assert arm.visual_model is not None and arm.visual_model.ngeoms > 0  # meshes found


def test_robot_names():
    names = robot_names()
    assert names == sorted(names)
    assert {"pend3", "pend5", "arm22", "ur5", "panda", "kinova"} <= set(names)


def test_unknown_robot_lists_names():
    with pytest.raises(UnknownChoiceError, match="unknown robot 'ur6'.*ur5"):
        load_robot("ur6")


def test_unknown_joint_to_lock_lists_joints():
    with pytest.raises(UnknownChoiceError, match="unknown joint to lock 'hand'.*joint1, joint2"):
        load_robot("pend5", lock=["hand"])


def test_locking_at_values_and_at_neutral(rng):
    """Pinocchio's reduced model: pend5 with joint 4 locked at 0.5 is eq. (19) with q4 = 0.5."""
    arm = load_robot("pend5", lock={"joint4": 0.5, "joint2": None})
    assert arm.locked == {"joint4": 0.5, "joint2": 0.0}
    assert (arm.nv, arm.joint_names) == (3, ["joint1", "joint3", "joint5"])
    assert arm.describe()["locked"] == {"joint4": 0.5, "joint2": 0.0}
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 3)
        full = np.array([q[0], 0.0, q[1], 0.5, q[2]])
        np.testing.assert_allclose(arm.fk(q), pendulum_fk(full), atol=1e-12)
    by_name = load_robot("pend5", lock=["joint5"])
    assert by_name.locked == {"joint5": 0.0} and by_name.nv == 4
    rebuilt = ArmSpec.from_record(arm.describe()).build()
    assert rebuilt.locked == arm.locked
    q = rng.uniform(-np.pi, np.pi, 3)
    np.testing.assert_allclose(rebuilt.fk(q), arm.fk(q), atol=1e-12)


def test_locking_a_continuous_joint_records_its_angle(kinova):
    """A continuous joint (nq = 2) locks at an angle and is recorded by that angle."""
    arm = load_robot("kinova", lock={"j2s6s200_joint_1": 0.3})
    assert (arm.nq, arm.nv) == (7, 5)
    assert arm.locked == {"j2s6s200_joint_1": pytest.approx(0.3)}
    rest = np.array([3.4, 1.6, 0.5, 1.2, 0.7])
    np.testing.assert_allclose(
        arm.fk(arm.configuration_from_angles(rest)),
        kinova.fk(kinova.configuration_from_angles([0.3, *rest])),
        atol=1e-12,
    )
    rebuilt = ArmSpec.from_record(arm.describe()).build()
    q = arm.configuration_from_angles(rest)
    np.testing.assert_allclose(rebuilt.fk(q), arm.fk(q), atol=1e-12)
    assert rebuilt.locked == arm.locked


def test_start_postures_of_the_known_arms(ur5, panda, kinova):
    np.testing.assert_allclose(start_posture(ur5), ROBOT_DEFAULTS["ur5"].start)
    np.testing.assert_allclose(start_posture(panda), ROBOT_DEFAULTS["panda"].start)
    np.testing.assert_allclose(start_posture(ur5, "ur5"), start_posture(ur5))
    q = start_posture(kinova)
    assert q.shape == (9,)
    np.testing.assert_allclose(
        kinova.difference(kinova.neutral(), q), ROBOT_DEFAULTS["kinova"].start
    )
    for arm in (ur5, panda, kinova):
        q = start_posture(arm)
        assert arm.limits.contains(q)
        # away from singularities: every task direction is reachable
        assert np.linalg.svd(arm.jacobian(q), compute_uv=False).min() > 0.05


def test_start_posture_is_clamped_into_the_limits(ur5):
    model = pin.Model(ur5.model)
    upper = model.upperPositionLimit.copy()
    upper[1] = -1.5  # tighten the shoulder below its start angle -1.2
    model.upperPositionLimit = upper
    narrow = Arm(model, frame="tool0", task_map="xyz", source="robot:ur5")
    q = start_posture(narrow, "ur5")
    assert q[1] == -1.5 and narrow.limits.contains(q)


def test_bundled_start_postures_are_bent_and_nonsingular(pend3, pend5, arm22):
    for arm in (pend3, pend5, arm22):
        q = start_posture(arm)
        assert np.linalg.svd(arm.jacobian(q), compute_uv=False).min() > 0.1
        assert np.linalg.norm(arm.fk(q)[:2]) < 0.95 * arm.reach  # not stretched


def test_start_posture_of_an_unknown_arm_maximises_the_smallest_singular_value(pend5, kinova):
    for arm in (pend5, kinova):
        q = start_posture(arm, "no-such-robot")
        assert arm.limits.contains(q)
        best = np.linalg.svd(arm.jacobian(q), compute_uv=False).min()
        rng = np.random.default_rng(123)  # other draws do not beat the chosen one by much
        others = [np.linalg.svd(arm.jacobian(arm.random_configuration(rng)), compute_uv=False).min()
                  for _ in range(64)]  # fmt: skip
        assert best >= np.percentile(others, 95)
        np.testing.assert_array_equal(q, start_posture(arm, "no-such-robot"))  # reproducible


def test_arm_spec_rebuilds_the_same_arm(panda):
    rebuilt = ArmSpec.from_record(panda.describe()).build()
    q = start_posture(panda, "panda")
    np.testing.assert_allclose(rebuilt.fk(q), panda.fk(q))
    assert rebuilt.locked == panda.locked and rebuilt.frame_name == panda.frame_name
    assert rebuilt.kind is TaskMapKind.POSE and rebuilt.source == "robot:panda"


def test_arm_spec_of_a_urdf_file(tmp_path):
    copy = tmp_path / "mine.urdf"
    shutil.copy(bundled_urdf("pend5"), copy)
    arm = load_urdf(copy, task_map="xy")
    spec = ArmSpec.from_record(arm.describe())
    assert spec == ArmSpec(
        urdf=str(copy), frame="tip", task_map=TaskMapKind.XY, lock=(), check_redundancy=False
    )
    assert spec.name == "mine"
    rebuilt = spec.build()
    assert rebuilt.source == str(copy) and rebuilt.kind is TaskMapKind.XY
    weighted = ArmSpec(urdf=str(copy), task_map=TaskMapKind.POSE, orientation_weight=0.3)
    weighted = dataclasses.replace(weighted, check_redundancy=False).build()
    assert weighted.orientation_weight == 0.3 and weighted.describe()["orientation_weight"] == 0.3


def test_arm_spec_is_a_picklable_hashable_json_value():
    spec = ArmSpec(robot="pend5", task_map=TaskMapKind.XYZ, lock=(("joint5", 0.5),))
    assert pickle.loads(pickle.dumps(spec)) == spec
    same = ArmSpec(robot="pend5", task_map=TaskMapKind.XYZ, lock=(("joint5", 0.5),))
    assert {spec: 1}[same] == 1 and hash(spec) == hash(same)
    assert spec != ArmSpec(robot="pend5", task_map=TaskMapKind.XYZ)
    record = json.loads(json.dumps(dataclasses.asdict(spec)))
    assert record["task_map"] == "xyz" and record["robot"] == "pend5"
    assert spec.name == "pend5" and ArmSpec().name == "arm"
    assert ArmSpec(urdf="/some/where/mine.urdf").name == "mine"
    arm = spec.build()
    assert (arm.nv, arm.kind, arm.locked) == (4, TaskMapKind.XYZ, {"joint5": 0.5})


def test_arm_spec_lock_none_takes_the_robot_defaults(panda):
    """lock=None: the robot's default locks (panda's fingers); lock=(): none."""
    spec = ArmSpec(robot="panda", task_map=TaskMapKind.XYZ)
    assert spec.lock is None
    arm = spec.build()
    assert arm.kind is TaskMapKind.XYZ and arm.locked == panda.locked
    assert ArmSpec(robot="pend5", lock=()).build().locked == {}
    assert ArmSpec(urdf=str(bundled_urdf("pend5"))).build().kind is TaskMapKind.XY


def test_arm_spec_needs_a_source():
    with pytest.raises(UnknownChoiceError, match="arm source"):
        ArmSpec().build()


def test_off_chain_joints_are_locked_and_noted():
    arm = load_robot("baxter", frame="left_gripper")
    assert arm.nv == 7 and all(name.startswith("left_") for name in arm.joint_names)
    assert "right_s0" in arm.locked and "head_pan" in arm.locked
    assert any("not on the chain" in note for note in arm.notes)


@pytest.mark.parametrize("name", ["baxter", "tiago"])
def test_a_robot_without_a_known_tool_frame_names_the_candidates(name):
    with pytest.raises(ToolFrameError, match="--frame") as raised:
        load_robot(name)
    assert raised.value.candidates  # the tool frames to choose from
    for frame in raised.value.candidates:  # each one is a real, moving tool frame
        assert load_robot(name, frame=frame).redundancy > 0


def test_a_frame_no_joint_moves_is_refused():
    with pytest.raises(ToolFrameError, match="sonar_ring.*Jacobian is zero"):
        load_robot("baxter", frame="sonar_ring")


def test_frame_candidates_of_single_arms():
    assert load_robot("xarm7").frame_name == "link_eef"
    assert load_robot("so100").frame_name == "jaw"
