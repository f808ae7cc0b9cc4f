"""``rik-pin solve`` with timed trajectories: the cycle-time column, --rank-by time, the
trajectory file, the plot, the results file's cycle times, and bad options refused before
any solving."""

import json
import re

import numpy as np
import pytest

import rik_pin as rk
from rik_pin.cli.solve import main

BINDS = r"(?:\s+(?:j\d+ (?:velocity|acceleration|torque)|-))?"  # the binding limit's cell
ROW = re.compile(
    r"^\s*(\d+)\s+(\d+)\s+([\d.]+)\s+([\d.]+)" + BINDS + r"\s+[\d.e+-]+\s+\d+\s+converged(.*)$"
)


def table(text):
    """(candidate, L [deg], T [s], marks) of the ranked rows."""
    rows = []
    for line in text.splitlines():
        match = ROW.match(line)
        if match:
            _, candidate, length, duration, marks = match.groups()
            rows.append((int(candidate), float(length), float(duration), marks))
    return rows


def test_ranked_by_time_with_trajectory_plot_and_results(tmp_path, capsys, monkeypatch, root):
    monkeypatch.chdir(root)
    out, traj, plot = tmp_path / "run.npz", tmp_path / "traj.csv", tmp_path / "traj.png"
    argv = ["--urdf", "urdf/pend5.urdf", "--samples", "8", "--quiet", "--rank-by", "time"]
    code = main([*argv, "--out", str(out), "--trajectory", str(traj), "--plot", str(plot)])
    text = capsys.readouterr().out
    assert code == 0
    rows = table(text)
    durations = [r[2] for r in rows]
    assert len(rows) >= 6 and durations == sorted(durations)
    assert "fastest" in rows[0][3] and "slowest" in rows[-1][3]
    result = rk.JobResult.read(out)
    times = result.cycle_times
    fastest = result.fastest
    assert fastest == int(np.nanargmin(times)) and result.slowest == int(np.nanargmax(times))
    assert rows[0][0] == fastest and rows[0][2] == pytest.approx(times[fastest], abs=5e-4)
    assert [r[0] for r in rows] == result.order.tolist()  # the table's order is the file's
    assert result.job.rank_by is rk.job.RankBy.TIME
    np.testing.assert_array_equal(result.timing_limits.acceleration, [20.0] * 5)  # pend5's
    trajectory = rk.read_trajectory(traj)
    assert trajectory.duration == pytest.approx(times[fastest], rel=1e-6)
    assert trajectory.rate == pytest.approx(100.0)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert re.search(r"fastest T = [\d.]+ s \(candidate \d+\), slowest T = ", text)
    # the loops are the same as without timing: the results read back as before
    assert result.candidates[fastest].converged


def test_continuous_json_export_of_a_chosen_candidate(tmp_path, capsys):
    traj = tmp_path / "traj.json"
    argv = ["--robot", "ur5", "--samples", "3", "--quiet", "--cycle", "continuous"]
    assert main([*argv, "--trajectory", str(traj), "--trajectory-candidate", "1"]) == 0
    assert "wrote" in capsys.readouterr().out
    data = json.loads(traj.read_text())
    assert data["rik_pin"]["mode"] == "continuous"
    first, last = data["points"][0], data["points"][-1]
    assert np.allclose(first["velocities"], last["velocities"], atol=1e-8)
    assert np.any(np.abs(first["velocities"]) > 1e-3)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--rate", "0"], r"argument --rate: got 0; expected a finite number in \(0, 10000\]"),
        (["--rate", "nan"], r"argument --rate: got nan"),
        (["--accel-limit", "-1"], r"argument --accel-limit: got -1; expected a finite number > 0"),
        (["--accel-limit", "1", "2"], "2 acceleration limits for 5 joints"),
        (["--velocity-limit", "inf"], r"argument --velocity-limit: got inf"),
        (["--velocity-scale", "1.5"], r"argument --velocity-scale: got 1.5; .* in \(0, 1\]"),
        (["--velocity-scale", "0"], r"argument --velocity-scale: got 0"),
        (["--trajectory", "out.txt"], r"unknown file type '.txt'; valid: .csv, .json"),
        (["--plot", "out.jpg"], r"unknown file type '.jpg'; valid: .png"),
        (["--no-timing", "--rank-by", "time"], "--no-timing cannot be combined"),
        (
            ["--trajectory", "t.csv", "--trajectory-candidate", "-1"],
            "--trajectory-candidate must be an index",
        ),
    ],
)
def test_bad_options_exit_2_before_solving(extra, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(["--robot", "pend5", "--samples", "3", "--quiet", *extra])
    except SystemExit as stop:  # argparse's range checks
        code = stop.code
    captured = capsys.readouterr()
    assert code == 2
    assert re.search(message, captured.err), captured.err
    assert "loops converged" not in captured.out  # nothing was solved


def test_a_missing_velocity_limit_names_the_joint_and_the_option(tmp_path, capsys, root):
    urdf = (root / "urdf" / "pend5.urdf").read_text()
    broken = re.sub(r'velocity="10.0"', 'velocity="0"', urdf, count=3)
    path = tmp_path / "pend5_nolimit.urdf"
    path.write_text(broken)
    code = main(["--urdf", str(path), "--samples", "3", "--quiet", "--trajectory", "t.csv"])
    err = capsys.readouterr().err
    assert code == 2
    assert "joint 'joint1' has no usable velocity limit" in err and "--velocity-limit" in err
    # without an output that needs it, the run goes on untimed and says why
    code = main(["--urdf", str(path), "--samples", "3", "--quiet"])
    captured = capsys.readouterr()
    assert code == 0 and "note: loops not timed: joint 'joint1'" in captured.out
    assert "T [s]" not in captured.out and "Traceback" not in captured.err
    # the option supplies it
    code = main(["--urdf", str(path), "--samples", "3", "--quiet", "--velocity-limit", "5"])
    assert code == 0 and "T [s]" in capsys.readouterr().out


def test_torque_limits_bind_in_the_table_the_results_and_the_csv(tmp_path, capsys, root):
    out, traj = tmp_path / "run.npz", tmp_path / "traj.csv"
    argv = ["--urdf", str(root / "urdf/pend5.urdf"), "--samples", "4", "--quiet"]
    argv += ["--torque-limits", "--effort-limit", "joint3=0.5", "joint1=40", "--payload", "1"]
    assert main([*argv, "--out", str(out), "--trajectory", str(traj)]) == 0
    text = capsys.readouterr().out
    assert " binds " in text and "j3 torque" in text
    assert "cycle is bound by the torque limit of joint 'joint3'" in text
    result = rk.JobResult.read(out)
    assert result.timing_limits.torque.tolist() == [40.0, 10.0, 0.5, 10.0, 10.0]
    assert result.timing_limits.payload == 1.0 and result.job.timing.payload == 1.0
    timed = [b for b in result.bindings if b is not None]
    assert timed and all((b.joint, b.kind) == ("joint3", "torque") for b in timed)
    header = traj.read_text().splitlines()[0].split(",")
    assert header[0] == "t" and header[-1] == "joint5_effort"
    trajectory = rk.read_trajectory(traj)
    assert trajectory.binding == result.bindings[result.fastest]
    assert np.max(np.abs(trajectory.effort[:, 2])) <= 0.5 * (1 + 1e-6)


def test_a_loop_the_payload_makes_infeasible_reads_not_timed_with_its_reason(capsys, root):
    # panda's wrist (12 N m) cannot hold 8 kg at the tool frame everywhere on most loops:
    # the table says so in the binds column, a warning names the joint, the torque and the s
    argv = ["--robot", "panda", "--samples", "8", "--quiet", "--torque-limits", "--payload", "8"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    rows = [line for line in captured.out.splitlines() if " converged" in line]
    untimed = [line for line in rows if " not timed " in line]
    assert untimed and all(line.split()[3] == "-" for line in untimed)  # T is '-' there
    warnings = [line for line in captured.err.splitlines() if "infeasible even at rest" in line]
    assert len(warnings) == len(untimed)
    assert all(re.search(r"panda_joint\d is [\d.]+ N m at s = ", line) for line in warnings)
