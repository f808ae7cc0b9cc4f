import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from conftest import URDF, arm22_fk, pendulum_fk
from rik_pin import (
    Arm,
    DimensionError,
    RedundancyError,
    RikError,
    UnknownFrameError,
    UnknownTaskMapError,
    UrdfNotFoundError,
)


@pytest.mark.parametrize("name", ["pend3", "pend5"])
def test_pendulum_fk_matches_eq19(name, rng, request):
    arm = request.getfixturevalue(name)
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        np.testing.assert_allclose(arm.fk(q), pendulum_fk(q), atol=1e-12)


def test_arm22_fk_matches_eq23(arm22, rng):
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 4)
        np.testing.assert_allclose(arm22.fk(q), arm22_fk(q), atol=1e-12)


@pytest.mark.parametrize("name", ["pend3", "pend5", "arm22"])
def test_yourdfpy_agrees_with_pinocchio(name, rng, request):
    arm = request.getfixturevalue(name)
    model = yourdfpy.URDF.load(str(URDF / f"{name}.urdf"), load_meshes=False)
    joint_names = model.actuated_joint_names
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        model.update_cfg(dict(zip(joint_names, q, strict=True)))
        tip = model.get_transform("tip", "base")[:3, 3]
        np.testing.assert_allclose(arm.fk(q), tip[arm.rows], atol=1e-12)


@pytest.mark.parametrize("name", ["pend3", "pend5", "arm22"])
def test_jacobian_matches_finite_differences(name, rng, request):
    arm = request.getfixturevalue(name)
    h = 1e-6
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, arm.nq)
        numeric = np.column_stack(
            [(arm.fk(q + h * e) - arm.fk(q - h * e)) / (2 * h) for e in np.eye(arm.nv)]
        )
        np.testing.assert_allclose(arm.jacobian(q), numeric, atol=1e-8)


def test_batched_forms_equal_single_calls(pend5, rng):
    Q = rng.uniform(-np.pi, np.pi, (20, 5))
    np.testing.assert_allclose(pend5.fk_batch(Q), [pend5.fk(q) for q in Q], atol=1e-14)
    np.testing.assert_allclose(pend5.jacobian_batch(Q), [pend5.jacobian(q) for q in Q], atol=1e-14)


def test_interpolate_batch_equals_pinocchio(pend5, rng):
    q1, q2 = rng.uniform(-np.pi, np.pi, (2, 5))
    ts = np.linspace(0, 1, 7)
    expected = [pin.interpolate(pend5.model, q1, q2, t) for t in ts]
    np.testing.assert_allclose(pend5.interpolate_batch(q1, q2, ts), expected, atol=1e-14)
    assert pend5.distance(q1, q2) == pytest.approx(np.linalg.norm(q2 - q1))


def test_default_frame_is_last_frame_and_sizes(pend5, arm22):
    assert pend5.frame_name == "tip" and arm22.frame_name == "tip"
    assert (pend5.nq, pend5.m, pend5.redundancy) == (5, 2, 3)
    assert (arm22.nq, arm22.m, arm22.redundancy) == (4, 3, 1)
    np.testing.assert_allclose(pend5.lower, -np.pi)
    np.testing.assert_allclose(pend5.upper, np.pi)


def test_missing_urdf_raises(tmp_path):
    with pytest.raises(UrdfNotFoundError, match="not found"):
        Arm.from_urdf(tmp_path / "missing.urdf")
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link></robot>")
    with pytest.raises(UrdfNotFoundError, match="cannot parse"):
        Arm.from_urdf(broken)


def test_unknown_frame_lists_frames():
    with pytest.raises(UnknownFrameError) as info:
        Arm.from_urdf(URDF / "pend3.urdf", frame="gripper")
    message = str(info.value)
    assert "'gripper'" in message and "tip" in message and "link3" in message
    assert isinstance(info.value, RikError)


def test_unknown_task_map_lists_choices():
    with pytest.raises(UnknownTaskMapError, match="xy, xyz"):
        Arm.from_urdf(URDF / "pend3.urdf", task="joint")


def test_non_redundant_arm_is_an_error():
    with pytest.raises(RedundancyError, match="n = 3 joints .* m = 3"):
        Arm.from_urdf(URDF / "pend3.urdf", task="xyz")


def test_wrong_configuration_size(pend3):
    with pytest.raises(DimensionError, match=r"\(3,\)"):
        pend3.check_configuration(np.zeros(4))


def test_fk_jacobian_batch_equals_separate_calls(arm22, rng):
    Q = rng.uniform(-np.pi, np.pi, (7, 4))
    X, J = arm22.fk_jacobian_batch(Q)
    np.testing.assert_allclose(X, arm22.fk_batch(Q), atol=1e-14)
    np.testing.assert_allclose(J, arm22.jacobian_batch(Q), atol=1e-14)
