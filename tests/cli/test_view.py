"""``rik-pin view``: a results file replayed as an offline page; its errors."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from conftest import schema_1_record
from rik_pin.cli.solve import main as solve
from rik_pin.cli.view import main as view
from rik_pin.job import JobResult, rank_result, retime
from rik_pin.solver import StopReason
from rik_pin.timing import CycleMode


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "r.npz"
    assert (
        solve(["--robot", "pend3", "--samples", "5", "--seed", "4", "--out", str(out), "--quiet"])
        == 0
    )
    return out


def test_view_writes_the_shortest_and_longest(results, tmp_path, capsys):
    html = tmp_path / "p.html"
    assert view([str(results), "--html", str(html)]) == 0
    text = html.read_text()
    assert "handle_command_bytearray" in text and "new MeshCat.Viewer" in text
    assert f"wrote {html}" in capsys.readouterr().out


def test_view_plays_chosen_candidates(results, tmp_path):
    html = tmp_path / "c.html"
    assert view([str(results), "--candidates", "0", "3", "--html", str(html)]) == 0
    assert html.stat().st_size > 100_000  # meshcat's viewer script is inlined


def test_frames_per_meter_changes_the_animation(results, tmp_path):
    few, many = tmp_path / "few.html", tmp_path / "many.html"
    assert view([str(results), "--html", str(few), "--frames-per-meter", "5"]) == 0
    assert view([str(results), "--html", str(many), "--frames-per-meter", "200"]) == 0
    assert many.stat().st_size > few.stat().st_size


@pytest.mark.parametrize("index", ["5", "-1", "99"])
def test_bad_candidate_exits_2_naming_the_valid_range(results, tmp_path, capsys, index):
    html = tmp_path / "bad.html"
    assert view([str(results), "--candidates", index, "--html", str(html)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: candidate {index} does not exist; valid indices: 0..4\n"
    assert not html.exists()


def test_no_converged_loop_exits_2(results, tmp_path, capsys):
    result = JobResult.read(results)
    stopped = tuple(dataclasses.replace(c, status=StopReason.NODE_CAP) for c in result.candidates)
    failed = tmp_path / "failed.npz"
    rank_result(dataclasses.replace(result, candidates=stopped)).write(failed)
    assert JobResult.read(failed).shortest is None
    assert view([str(failed), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert f"error: {failed}: none of its 5 loops converged (node_cap)" in err
    assert "choose loops by index with --candidates (0..4)" in err
    assert not (tmp_path / "x.html").exists()
    # a chosen candidate still plays, converged or not
    assert view([str(failed), "--candidates", "1", "--html", str(tmp_path / "x.html")]) == 0


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("r.json", None, "results file not found"),
        ("r.json", "{not json", "not a results file"),
        ("r.json", '{"schema_version": 7}', "schema version 7; this rik_pin reads 1"),
        ("r.json", '{"robot": {}}', "lacks the key"),
        ("r.npz", None, "results file not found"),
        ("r.npz", {"schema_version": 7}, "schema version 7; this rik_pin reads 2 (.npz)"),
        ("r.npz", {"schema_version": 2}, "the results file lacks"),
        ("r.npz", {}, "the .npz file lacks its 'summary.json' array"),
    ],
)
def test_bad_results_file_exits_2(tmp_path, capsys, name, content, message):
    path = tmp_path / name
    if isinstance(content, str):
        path.write_text(content)
    elif isinstance(content, dict):  # an .npz with this summary (none if empty)
        summary = np.frombuffer(json.dumps(content).encode(), dtype=np.uint8)
        np.savez(path, **({"summary.json": summary} if content else {"entries": np.zeros(2)}))
    assert view([str(path), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err


def test_relative_urdf_replays_from_another_folder(tmp_path, root, monkeypatch, capsys):
    # the results file keeps the URDF path as given on the command line (relative to the
    # folder solve ran in) and its absolute urdf_file; from another folder view uses the latter
    monkeypatch.chdir(root)
    out = tmp_path / "r.npz"
    assert solve(["--urdf", "urdf/pend3.urdf", "--samples", "2", "--out", str(out), "--quiet"]) == 0
    result = JobResult.read(out)
    record = result.robot
    assert record["urdf"] == "urdf/pend3.urdf" and result.job.arm.urdf == "urdf/pend3.urdf"
    assert Path(record["urdf_file"]).is_absolute() and Path(record["urdf_file"]).is_file()
    monkeypatch.chdir(tmp_path)
    assert view([str(out), "--html", str(tmp_path / "there.html")]) == 0
    assert (tmp_path / "there.html").stat().st_size > 0


def test_missing_urdf_is_a_clear_error(tmp_path, root, monkeypatch, capsys):
    monkeypatch.chdir(root)
    out = tmp_path / "r.npz"
    assert solve(["--urdf", "urdf/pend3.urdf", "--samples", "2", "--out", str(out), "--quiet"]) == 0
    result = JobResult.read(out)
    gone = str(tmp_path / "gone.urdf")
    robot = {**result.robot, "urdf": gone, "urdf_file": gone}
    job = dataclasses.replace(result.job, arm=dataclasses.replace(result.job.arm, urdf=gone))
    dataclasses.replace(result, job=job, robot=robot).write(out)
    capsys.readouterr()
    assert view([str(out), "--html", str(tmp_path / "there.html")]) == 2
    assert "URDF file not found" in capsys.readouterr().err


def test_view_needs_a_results_file(capsys):
    with pytest.raises(SystemExit) as exited:
        view([])
    assert exited.value.code == 2
    assert "the following arguments are required: results" in capsys.readouterr().err


def test_real_time_replays_the_fastest_and_slowest_cycles(results, tmp_path, capsys):
    """--real-time re-times the loops: the cycle times match the file's, the page differs."""
    times = JobResult.read(results).cycle_times
    assert np.count_nonzero(np.isfinite(times)) >= 2
    even, timed = tmp_path / "even.html", tmp_path / "timed.html"
    assert view([str(results), "--html", str(even)]) == 0
    assert view([str(results), "--real-time", "--html", str(timed)]) == 0
    assert timed.read_text() != even.read_text()
    capsys.readouterr()
    html = tmp_path / "chosen.html"
    assert view([str(results), "--real-time", "--cycle", "continuous", "--candidates", "1",
                 "--html", str(html)]) == 0  # fmt: skip
    assert html.exists()


def test_real_time_cycles_equal_the_solve_runs(results):
    result = JobResult.read(results)
    arm = result.job.arm.build()
    again = retime(result, arm)
    written = result.cycle_times
    assert np.count_nonzero(np.isfinite(written)) >= 2
    np.testing.assert_array_equal(np.isnan(again.cycle_times), np.isnan(written))
    np.testing.assert_allclose(again.cycle_times, written, rtol=1e-9)
    assert again.fastest == result.fastest and again.slowest == result.slowest


@pytest.fixture
def spy_retime(monkeypatch):
    """The results ``rik-pin view`` re-timed, in the order it re-timed them."""
    import rik_pin.cli.view as module

    seen = []

    def spy(result, arm, mode=None):
        seen.append(retime(result, arm, mode))
        return seen[-1]

    monkeypatch.setattr(module, "retime", spy)
    return seen


def test_real_time_uses_the_options_the_loops_were_solved_with(tmp_path, spy_retime):
    # non-default timing options: view --real-time must time with them, not with the defaults
    out = tmp_path / "scaled.npz"
    argv = ["--robot", "pend3", "--samples", "5", "--seed", "4", "--quiet"]
    argv += ["--cycle", "continuous", "--velocity-scale", "0.5", "--accel-limit", "12"]
    assert solve([*argv, "--out", str(out)]) == 0
    solved = JobResult.read(out)
    timing = solved.job.timing
    assert timing is not None and timing.mode is CycleMode.CONTINUOUS
    assert timing.velocity_scale == 0.5 and timing.acceleration == (12.0,)
    assert np.count_nonzero(np.isfinite(solved.cycle_times)) >= 2
    assert view([str(out), "--real-time", "--html", str(tmp_path / "p.html")]) == 0
    (played,) = spy_retime
    assert played.job.timing == timing
    np.testing.assert_array_equal(np.isnan(played.cycle_times), np.isnan(solved.cycle_times))
    np.testing.assert_allclose(played.cycle_times, solved.cycle_times, rtol=1e-9)
    # the defaults would give other times: the options really were carried over
    arm = solved.job.arm.build()
    default = retime(
        dataclasses.replace(solved, job=dataclasses.replace(solved.job, timing=None)), arm
    )
    finite = np.isfinite(solved.cycle_times)
    assert np.all(default.cycle_times[finite] < 0.9 * solved.cycle_times[finite])
    # --cycle overrides the mode only: the velocity scale and the limits stay the job's
    assert (
        view([str(out), "--real-time", "--cycle", "stop", "--html", str(tmp_path / "s.html")]) == 0
    )
    stop = spy_retime[-1]
    assert stop.job.timing == dataclasses.replace(timing, mode=CycleMode.STOP)
    assert not np.allclose(stop.cycle_times[finite], solved.cycle_times[finite], rtol=1e-3)


def test_an_earlier_json_results_file_plays_in_real_time_with_its_options(tmp_path, spy_retime):
    # a schema-1 file as rik-pin solve wrote it before the .npz: the run's record, each
    # candidate's cycle_time and the timing record (options, limits, fastest, slowest)
    out = tmp_path / "scaled.npz"
    argv = ["--robot", "pend3", "--samples", "4", "--seed", "4", "--quiet"]
    assert (
        solve([*argv, "--cycle", "continuous", "--velocity-scale", "0.5", "--out", str(out)]) == 0
    )
    solved = JobResult.read(out)
    record = schema_1_record(solved)
    for candidate, duration in zip(record["candidates"], solved.cycle_times, strict=True):
        candidate["cycle_time"] = None if np.isnan(duration) else float(duration)
    record["timing"] = {
        "options": solved.job.timing.to_dict(),
        "limits": solved.timing_limits.to_dict(),
        "fastest": solved.fastest,
        "slowest": solved.slowest,
    }
    old = tmp_path / "old.json"
    old.write_text(json.dumps(record))
    read = JobResult.read(old)
    np.testing.assert_array_equal(read.cycle_times, solved.cycle_times)
    assert view([str(old), "--html", str(tmp_path / "even.html")]) == 0
    assert view([str(old), "--real-time", "--html", str(tmp_path / "timed.html")]) == 0
    (played,) = spy_retime
    assert played.job.timing == solved.job.timing
    np.testing.assert_allclose(played.cycle_times, solved.cycle_times, rtol=1e-9)
