"""The schema-1 JSON results files of earlier rik_pin versions: read into typed values (the
job rebuilt from the file's arm and options, candidate i as entry i, the cycle times and timing
record when the file has them), and every way a file can be wrong is a ResultsFileError
naming the file."""

import json
import zipfile

import numpy as np
import pytest

from conftest import schema_1_record
from rik_pin.errors import ResultsFileError, RikError
from rik_pin.job import GivenEntries, JobResult
from rik_pin.job.legacy import is_legacy_file, read_legacy
from rik_pin.solver import Criterion, StopReason
from rik_pin.timing import TimingOptions

S_MAX = 1.0

#: The keys the old writer (rik_pin.results, schema 1) put in a file, written by hand.
OLD_LAYOUT = {
    "schema_version": 1,
    "robot": {
        "urdf": "urdf/pend3.urdf",
        "tip_frame": "tip",
        "task_map": "xy",
        "orientation_weight": 0.1,
        "locked": {},
        "package_dirs": [],
        "joints": ["joint1", "joint2", "joint3"],
        "nq": 3,
        "nv": 3,
        "m": 2,
    },
    "loop": {
        "kind": "line",
        "parameters": {"start": [2.0, 0.1], "delta": [0.0, 0.5]},
        "s_max": S_MAX,
        "directions": [[0.0, 1.0]],
        "weights": [1.0],
        "sampled": {"s": [0.0, 0.5, 1.0], "x": [[2.0, 0.1], [2.0, 0.6], [2.0, 0.1]]},
    },
    "options": {
        "tolerance": 0.001,
        "criterion": "max",
        "newton": {
            "tolerance": 1e-10,
            "max_iterations": 100,
            "xi": 1.0,
            "eta": 0.1,
            "eta_decay": 0.5,
            "max_step": 0.25,
            "damping": 1e-9,
        },
        "max_nodes": 2000,
        "points_per_segment": 16,
        "resolution": 256,
        "min_segment": 1e-7,
        "entry_tolerance": 0.001,
    },
    "seed": 3,
    "candidates": [
        {
            "q0": [0.1, 0.2, 0.3],
            "status": "converged",
            "message": "tracking error 0.0009 within tolerance 0.001",
            "length_rad": 0.5,
            "length_deg": float(np.degrees(0.5)),
            "max_error": 0.0009,
            "integral_error": 0.0004,
            "newton_iterations": 7,
            "band_steps": 1,
            "node_count": 3,
            "q_m": [0.2, 0.3, 0.4],
            "nodes": {
                "s": [0.0, 0.5, 1.0],
                "q": [[0.1, 0.2, 0.3], [0.2, 0.3, 0.4], [0.1, 0.2, 0.3]],
                "x": [[2.0, 0.1], [2.0, 0.6], [2.0, 0.1]],
            },
        },
        {
            "q0": [0.0, 0.0, 0.0],
            "status": "rejected",
            "message": "entry configuration q0 = [0.0, 0.0, 0.0] is off the loop",
            "length_rad": None,
            "length_deg": None,
            "max_error": None,
            "integral_error": None,
            "newton_iterations": 0,
            "band_steps": 0,
            "node_count": 2,
            "q_m": [None, None, None],
            "nodes": {
                "s": [0.0, 1.0],
                "q": [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
                "x": [[2.0, 0.1], [2.0, 0.1]],
            },
        },
    ],
    "shortest": 0,
    "longest": 0,
}


def test_a_file_in_the_old_layout_loads(tmp_path):
    path = tmp_path / "old.json"
    path.write_text(json.dumps(OLD_LAYOUT, indent=1))
    run = read_legacy(path)
    assert run.robot["task_map"] == "xy" and run.job.arm.urdf == "urdf/pend3.urdf"
    assert run.job.band.criterion is Criterion.MAX and run.job.band.newton.max_step == 0.25
    assert run.job.timing is None and run.timing_limits is None
    solved, rejected = run.candidates
    assert solved.status is StopReason.CONVERGED and solved.length_rad == 0.5
    np.testing.assert_array_equal(solved.q, OLD_LAYOUT["candidates"][0]["nodes"]["q"])
    np.testing.assert_array_equal(solved.q_m, [0.2, 0.3, 0.4])
    assert solved.newton_iterations == 7 and solved.band_steps == 1
    assert rejected.status is StopReason.REJECTED and np.isnan(rejected.length_rad)
    assert np.all(np.isnan(rejected.q_m))
    # candidate i is entry i: the entries are the candidates' q0, given
    np.testing.assert_array_equal(run.entries, [[0.1, 0.2, 0.3], [0.0, 0.0, 0.0]])
    assert isinstance(run.job.entries, GivenEntries)
    np.testing.assert_array_equal(run.job.entries.configurations, run.entries)
    assert np.all(np.isnan(run.cycle_times)) and run.cycle_times.shape == (2,)
    np.testing.assert_allclose(run.loop.start, [2.0, 0.1])
    assert run.loop.s_max == pytest.approx(S_MAX)
    # as a JobResult: ranked, and it writes and reads back equal as today's .npz
    result = JobResult.read(path)
    assert result.order.tolist() == [0] and result.shortest == 0 == result.longest
    assert result.notes == ("read from a schema-1 JSON results file",)
    assert JobResult.read(result.write(tmp_path / "new.npz")) == result


def test_a_file_with_no_candidates_loads(tmp_path):
    path = tmp_path / "empty.json"
    path.write_text(json.dumps({**OLD_LAYOUT, "candidates": [], "shortest": None}))
    run = read_legacy(path)
    assert run.candidates == () and run.entries.shape == (0, 0)
    assert JobResult.read(path).order.tolist() == []


def test_cycle_times_and_the_timing_record_are_read(plain, tmp_path):
    """The old command line wrote each candidate's ``cycle_time`` and a ``timing`` record."""
    record = schema_1_record(plain)
    times = plain.cycle_times.copy()
    times[[0, 4]] = np.nan  # untimed candidates: null in the file
    for candidate, t in zip(record["candidates"], times, strict=True):
        candidate["cycle_time"] = None if np.isnan(t) else float(t)
    options = TimingOptions(velocity_scale=0.5)
    record["timing"] = {"options": options.to_dict(), "limits": plain.timing_limits.to_dict()}
    path = tmp_path / "timed.json"
    path.write_text(json.dumps(record))
    run = read_legacy(path)
    np.testing.assert_array_equal(run.cycle_times, times)
    assert run.timing_limits == plain.timing_limits and run.job.timing == options
    assert run.candidates == plain.candidates and run.job.band == plain.job.band


def test_the_old_layout_is_told_from_an_npz(untimed, tmp_path):
    old = tmp_path / "old.json"
    old.write_text(json.dumps(schema_1_record(untimed)))
    assert is_legacy_file(old)
    npz = untimed.write(tmp_path / "new.npz")
    assert zipfile.is_zipfile(npz) and not is_legacy_file(npz)
    truncated = tmp_path / "cut.npz"
    truncated.write_bytes(npz.read_bytes()[:2])  # the start of a zip is still a zip
    assert not is_legacy_file(truncated)
    (tmp_path / "empty").write_bytes(b"")
    assert not is_legacy_file(tmp_path / "empty")
    assert not is_legacy_file(tmp_path / "nothing.json")


@pytest.fixture()
def written(untimed, tmp_path):
    path = tmp_path / "run.json"
    path.write_text(json.dumps(schema_1_record(untimed)))
    return path


def rewrite(path, edit):
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00"), "not a results file"),
        (lambda p: p.write_text("hello, not json"), "not a results file"),
        (lambda p: p.write_text(p.read_text()[: len(p.read_text()) // 2]), "not a results file"),
        (lambda p: p.write_text("[1, 2, 3]"), "JSON object is expected"),
        (lambda p: rewrite(p, lambda d: d.pop("candidates")), "lacks the key 'candidates'"),
        (lambda p: rewrite(p, lambda d: d.pop("robot")), "lacks the key 'robot'"),
        (lambda p: rewrite(p, lambda d: d["candidates"][0].pop("nodes")), "lacks the key 'nodes'"),
        (lambda p: rewrite(p, lambda d: d.update(schema_version=2)), "schema version 2"),
        (
            lambda p: rewrite(p, lambda d: d["candidates"][1].update(status="exploded")),
            "malformed",
        ),
        (lambda p: rewrite(p, lambda d: d.update(candidates=None)), "malformed"),
        (lambda p: rewrite(p, lambda d: d.update(timing={"options": None})), "timing record"),
    ],
)
def test_bad_files_are_results_file_errors(written, make, match):
    make(written)
    for read in (read_legacy, JobResult.read):
        with pytest.raises(ResultsFileError, match=match) as info:
            read(written)
        assert isinstance(info.value, RikError) and "run.json" in str(info.value)


def test_a_missing_file_is_a_results_file_error(tmp_path):
    with pytest.raises(ResultsFileError, match="not found"):
        read_legacy(tmp_path / "nothing.json")


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda d: d["robot"].pop("urdf"), "the robot record lacks the key 'urdf'"),
        (lambda d: d["robot"].update(task_map="xyzzy"), "malformed results file"),
        (lambda d: d["loop"].update(kind="spiral"), "malformed results file"),
        (lambda d: d["loop"].pop("parameters"), "malformed results file"),
        (lambda d: d["options"].update(tolerance=-1.0), r"malformed results file \(options"),
        (lambda d: d["candidates"][0].update(cycle_time="fast"), "malformed results file"),
        (lambda d: d.update(timing=[1, 2]), "malformed timing record"),
    ],
)
def test_a_bad_record_is_a_results_file_error_naming_the_file(written, edit, match):
    """The records the job is rebuilt from (arm, loop, band options, cycle times) too."""
    rewrite(written, edit)
    for read in (read_legacy, JobResult.read):
        with pytest.raises(ResultsFileError, match=match) as info:
            read(written)
        assert str(info.value).startswith(str(written))
