"""Sampled trajectories: files that re-read into the same trajectory, and exports checked
against a fresh Pinocchio forward kinematics of the file's positions."""

import csv
import json

import numpy as np
import pinocchio as pin
import pytest

import rik_pin as rk
from rik_pin.timing import CycleMode, TimingOptions, read_trajectory, time_loop


def sampled(case, mode=CycleMode.CONTINUOUS, rate=100.0):
    arm, loop, qloop = case
    return time_loop(arm, loop, qloop, TimingOptions(mode=mode)).sample(rate)


@pytest.mark.parametrize("suffix", [".csv", ".json"])
@pytest.mark.parametrize("mode", list(CycleMode))
def test_files_re_read_into_the_same_trajectory(ur5_case, tmp_path, suffix, mode):
    trajectory = sampled(ur5_case, mode)
    path = trajectory.write(tmp_path / f"cycle{suffix}")
    again = read_trajectory(path)
    assert again == trajectory and hash(again) == hash(trajectory)
    assert not list(tmp_path.glob(".*.tmp"))  # written through a temporary file


def test_sampling_is_at_the_rate_from_0_to_the_cycle_time(pend5_case):
    trajectory = sampled(pend5_case, CycleMode.STOP, rate=250.0)
    assert trajectory.t[0] == 0.0 and trajectory.t[-1] == pytest.approx(trajectory.duration)
    steps = np.diff(trajectory.t)
    assert np.allclose(steps[:-1], 1 / 250.0, atol=1e-9) and 0 < steps[-1] <= 1 / 250.0 + 1e-9
    assert trajectory.rate == pytest.approx(250.0)
    with pytest.raises(rk.errors.InvalidOptionError, match="rate"):
        time_loop(*pend5_case).sample(0.0)


def test_json_is_shaped_like_a_ros_joint_trajectory(ur5_case, tmp_path):
    trajectory = sampled(ur5_case)
    data = json.loads(trajectory.write(tmp_path / "cycle.json").read_text())
    assert data["joint_names"] == list(ur5_case.arm.joint_names)
    point = data["points"][7]
    assert set(point) >= {"positions", "velocities", "accelerations", "time_from_start"}
    stamp = point["time_from_start"]
    assert isinstance(stamp["sec"], int) and 0 <= stamp["nanosec"] < 10**9
    assert stamp["sec"] + stamp["nanosec"] * 1e-9 == pytest.approx(trajectory.t[7], abs=1e-9)
    assert data["rik_pin"]["mode"] == "continuous"
    assert data["rik_pin"]["limits"]["velocity"] == trajectory.limits.velocity.tolist()
    assert data["rik_pin"]["cycle_time"] == trajectory.duration


def test_csv_starts_with_its_header_and_the_rest_is_numbers(ur5_case, tmp_path):
    trajectory = sampled(ur5_case)
    path = trajectory.write(tmp_path / "cycle.csv")
    lines = path.read_text().splitlines()
    header = next(csv.reader(lines[:1]))
    names = list(ur5_case.arm.joint_names)
    assert header == [
        "t", *names, *(f"{n}_vel" for n in names), *(f"{n}_acc" for n in names)
    ]  # fmt: skip
    rows = [[float(v) for v in row] for row in csv.reader(lines[1:])]  # every cell a float
    assert len(rows) == len(trajectory.t) and all(len(r) == len(header) for r in rows)
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert np.array_equal(table[:, 0], trajectory.t)
    assert np.array_equal(table[:, 1 : 1 + len(names)], trajectory.q)
    meta = json.loads((tmp_path / "cycle.meta.json").read_text())  # the sidecar
    assert meta["mode"] == "continuous" and meta["cycle_time"] == trajectory.duration
    assert meta["columns"] == header and meta["binding"]["kind"] in {"velocity", "acceleration"}


def test_older_csv_with_comment_lines_is_still_read(ur5_case, tmp_path):
    trajectory = sampled(ur5_case)
    names = list(trajectory.joint_names)
    meta = trajectory.metadata()
    old = [
        "# rik_pin timed trajectory", f"# mode: {meta['mode']}",
        f"# cycle_time: {trajectory.duration!r}", f"# limits: {json.dumps(meta['limits'])}",
        ",".join(["t", *names, *(f"{n}.velocity" for n in names)]
                 + [f"{n}.acceleration" for n in names]),
    ]  # fmt: skip
    table = np.hstack([trajectory.t[:, None], trajectory.q, trajectory.qd, trajectory.qdd])
    old += [",".join(repr(float(v)) for v in row) for row in table]
    path = tmp_path / "old.csv"
    path.write_text("\n".join(old) + "\n")
    again = read_trajectory(path)
    assert np.array_equal(again.q, trajectory.q) and np.array_equal(again.qdd, trajectory.qdd)
    assert again.duration == trajectory.duration and again.mode is trajectory.mode
    assert again.effort is None and again.binding is None


def test_csv_without_its_sidecar_is_named(ur5_case, tmp_path):
    path = sampled(ur5_case).write(tmp_path / "cycle.csv")
    (tmp_path / "cycle.meta.json").unlink()
    with pytest.raises(rk.errors.TrajectoryFileError, match=r"cycle\.meta\.json' is missing"):
        read_trajectory(path)


def test_bad_files_are_named(tmp_path):
    with pytest.raises(rk.errors.TrajectoryFileError, match="not found"):
        read_trajectory(tmp_path / "missing.csv")
    (tmp_path / "cycle.txt").write_text("t\n")
    with pytest.raises(rk.errors.TrajectoryFileError, match=r"\.csv, \.json"):
        read_trajectory(tmp_path / "cycle.txt")
    (tmp_path / "bad.json").write_text("{}")
    with pytest.raises(rk.errors.TrajectoryFileError, match="not a rik_pin trajectory"):
        read_trajectory(tmp_path / "bad.json")


def fresh_tracking(case, trajectory_file):
    """Tip points of a file's positions by Pinocchio alone, and the X-loop's closest point."""
    arm, loop, _ = case
    data = json.loads(trajectory_file.read_text())
    model = arm.model.copy()  # a fresh model and data: nothing of rik_pin's kinematics
    data_pin = model.createData()
    frame = model.getFrameId(arm.frame_name)
    tips, rotations = [], []
    for point in data["points"]:
        angles = np.array(point["positions"])
        q = pin.integrate(model, pin.neutral(model), angles)
        pin.framesForwardKinematics(model, data_pin, q)
        tips.append(data_pin.oMf[frame].translation.copy())
        rotations.append(data_pin.oMf[frame].rotation.copy())
    s = np.linspace(0.0, loop.s_max, 20001)
    targets = loop.point(s)
    distances = np.linalg.norm(np.array(tips)[:, None, :] - targets[None, :, :3], axis=2)
    nearest = np.argmin(distances, axis=1)
    return np.min(distances, axis=1), np.array(rotations), targets[nearest], s[nearest]


def test_ur5_square_export_tracks_the_loop_by_a_fresh_fk(ur5_case, tmp_path):
    path = sampled(ur5_case, rate=200.0).write(tmp_path / "ur5.json")
    distance, _, _, s = fresh_tracking(ur5_case, path)
    assert distance.max() <= rk.BandOptions().tolerance
    # the tip goes round the whole square, in order, once
    assert s[0] == 0.0 and np.all(np.diff(s[:-1]) >= 0) and s[-2] > 0.95 * ur5_case.loop.s_max


def test_panda_pose_loop_export_holds_the_orientation_by_a_fresh_fk(panda_case, tmp_path):
    path = sampled(panda_case, CycleMode.STOP, rate=200.0).write(tmp_path / "panda.json")
    distance, rotations, targets, _ = fresh_tracking(panda_case, path)
    assert distance.max() <= rk.BandOptions().tolerance
    held = targets[:, 3:].reshape(-1, 3, 3)  # the pose target's rotation, row-major
    angles = [np.linalg.norm(pin.log3(r.T @ h)) for r, h in zip(rotations, held, strict=True)]
    weight = panda_case.arm.orientation_weight
    assert max(angles) * weight <= rk.BandOptions().tolerance
