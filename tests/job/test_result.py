"""JobResult files: a written result reads back equal (plain, timed, selected, optimised,
collision, ranked by T); the .npz opens in plain numpy without pickle; bad files are a
ResultsFileError naming the file; schema-1 JSON files still load, with their cycle times
(:mod:`rik_pin.job.legacy` reads them; ``tests/job/test_legacy.py`` tests the reader)."""

import copy
import json
import pickle
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from conftest import schema_1_record
from rik_pin._io import SUMMARY_KEY, read_npz, write_npz_atomic
from rik_pin.errors import ResultsFileError
from rik_pin.job import SCHEMA_VERSION, JobResult, RankBy, rank_result
from rik_pin.solver import StopReason
from rik_pin.timing import TimingOptions

NAMES = ["plain", "untimed", "selected", "optimised", "collision"]


@pytest.fixture(params=NAMES)
def result(request) -> JobResult:
    return request.getfixturevalue(request.param)


def test_write_read_round_trip(result, tmp_path):
    path = result.write(tmp_path / "result.npz")
    back = JobResult.read(path)
    assert back == result and hash(back) == hash(result)
    # the parts not compared come back too (wall times), the cycles do not (not written)
    assert back.seconds == result.seconds
    np.testing.assert_array_equal(back.loop_seconds, result.loop_seconds)
    assert back.cycles == ()
    # every part, one by one (a failure says which)
    for name in ("job", "robot", "reach", "precheck", "checks", "collision_model", "scores",
                 "optimum", "timing_limits", "timing_messages", "shortest", "longest",
                 "fastest", "slowest", "notes", "halvings", "interrupted"):  # fmt: skip
        assert getattr(back, name) == getattr(result, name), name
    for name in ("entries", "entry_index", "cycle_times", "order"):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert back.candidates == result.candidates
    assert (
        back.loop.point(np.linspace(0, back.loop.s_max, 7)).tolist()
        == result.loop.point(np.linspace(0, result.loop.s_max, 7)).tolist()
    )


def test_a_result_ranked_by_time_round_trips(plain, tmp_path):
    by_time = rank_result(replace(plain, job=replace(plain.job, rank_by=RankBy.TIME)))
    back = JobResult.read(by_time.write(tmp_path / "t.npz"))
    assert back == by_time and back.job.rank_by is RankBy.TIME
    np.testing.assert_array_equal(back.order, by_time.order)


def test_write_twice_reads_equal_and_overwrites(plain, untimed, tmp_path):
    path = tmp_path / "r.npz"
    plain.write(path)
    untimed.write(path)
    assert JobResult.read(path) == untimed


def test_a_result_pickles_and_deep_copies(result):
    for back in (pickle.loads(pickle.dumps(result)), copy.deepcopy(result)):
        assert back == result and hash(back) == hash(result)
        assert len(back.cycles) == len(result.cycles)


def test_numpy_opens_the_file_without_pickle(collision, tmp_path):
    path = collision.write(tmp_path / "c.npz")
    with np.load(path) as npz:  # allow_pickle=False by default
        keys = set(npz.files)
        assert {"entries", "entry_index", "cycle_times", "order", SUMMARY_KEY} <= keys
        assert {"cand/s", "cand/q", "cand/nodes_offset", "cand/status"} <= keys
        np.testing.assert_array_equal(npz["entries"], collision.entries)
        np.testing.assert_array_equal(npz["cycle_times"], collision.cycle_times)
        offsets = npz["cand/nodes_offset"]
        first = collision.converged[0]
        np.testing.assert_array_equal(
            npz["cand/q"][offsets[first] : offsets[first + 1]], collision.candidates[first].q
        )
        names = npz["cand/status_names"]
        statuses = [names[c] for c in npz["cand/status"]]
        assert statuses == [c.status.value for c in collision.candidates]
        summary = json.loads(bytes(npz[SUMMARY_KEY]))
    assert summary["schema_version"] == SCHEMA_VERSION == 2
    assert summary["job"] == collision.job.to_dict()


def test_the_file_is_a_zip_of_npy_members(plain, tmp_path):
    path = plain.write(tmp_path / "p.npz")
    with zipfile.ZipFile(path) as archive:
        assert all(name.endswith(".npy") for name in archive.namelist())


# --- bad files ---------------------------------------------------------------------------------
def test_a_truncated_file_names_the_file(plain, tmp_path):
    path = plain.write(tmp_path / "whole.npz")
    data = path.read_bytes()
    for size in (2, 100, len(data) // 2, len(data) - 10):
        cut = tmp_path / f"cut{size}.npz"
        cut.write_bytes(data[:size])
        # named as a truncated .npz, not as a JSON file that does not parse
        with pytest.raises(ResultsFileError, match=rf"cut{size}\.npz: truncated"):
            JobResult.read(cut)


def test_a_file_of_another_schema_names_the_file_and_the_version(plain, tmp_path):
    summary, arrays = read_npz(plain.write(tmp_path / "p.npz"))
    other = tmp_path / "other.npz"
    write_npz_atomic(other, arrays, {**summary, "schema_version": 99})
    with pytest.raises(ResultsFileError, match=r"other\.npz: schema version 99"):
        JobResult.read(other)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, a=np.zeros(3))  # an .npz of someone else: no summary
    with pytest.raises(ResultsFileError, match=r"foreign\.npz.*summary\.json"):
        JobResult.read(foreign)


@pytest.mark.parametrize("key", ["order", "cand/s", "entries"])
def test_a_missing_array_names_the_file(plain, tmp_path, key):
    summary, arrays = read_npz(plain.write(tmp_path / "p.npz"))
    del arrays[key]
    path = tmp_path / "lacking.npz"
    write_npz_atomic(path, arrays, summary)
    with pytest.raises(ResultsFileError, match=r"lacking\.npz"):
        JobResult.read(path)


@pytest.mark.parametrize("key", ["job", "checks", "reach", "notes"])
def test_a_missing_summary_key_names_the_file(plain, tmp_path, key):
    summary, arrays = read_npz(plain.write(tmp_path / "p.npz"))
    del summary[key]
    path = tmp_path / "lacking.npz"
    write_npz_atomic(path, arrays, summary)
    with pytest.raises(ResultsFileError, match=r"lacking\.npz"):
        JobResult.read(path)


def test_a_bad_job_record_names_the_file(plain, tmp_path):
    summary, arrays = read_npz(plain.write(tmp_path / "p.npz"))
    summary["job"]["band"]["tolerance"] = -1.0
    path = tmp_path / "badjob.npz"
    write_npz_atomic(path, arrays, summary)
    with pytest.raises(ResultsFileError, match=r"badjob\.npz.*tolerance"):
        JobResult.read(path)


def test_missing_empty_and_foreign_files(tmp_path):
    with pytest.raises(ResultsFileError, match="not found"):
        JobResult.read(tmp_path / "nothing.npz")
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(ResultsFileError, match="empty.npz"):
        JobResult.read(tmp_path / "empty.npz")
    (tmp_path / "text.json").write_text("this is not JSON")
    with pytest.raises(ResultsFileError, match="text.json"):
        JobResult.read(tmp_path / "text.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ResultsFileError, match="list.json"):
        JobResult.read(tmp_path / "list.json")


# --- schema-1 JSON files ------------------------------------------------------------------------
def write_schema_1(record: dict, path: Path) -> Path:
    """``record`` written as the old command line wrote its results file."""
    path.write_text(json.dumps(record))
    return path


def test_a_schema_1_file_loads(untimed, tmp_path):
    back = JobResult.read(write_schema_1(schema_1_record(untimed), tmp_path / "old.json"))
    assert back.candidates == untimed.candidates
    assert back.entry_index.tolist() == list(range(12))
    np.testing.assert_array_equal(back.entries, [c.q0 for c in untimed.candidates])
    assert back.job.band == untimed.job.band and back.job.arm.robot == "pend5"
    assert np.all(np.isnan(back.cycle_times)) and not back.timed
    assert back.order.tolist() == untimed.order.tolist()
    assert (back.shortest, back.longest) == (untimed.shortest, untimed.longest)
    # and it is a result like any other: it writes and reads back equal
    assert JobResult.read(back.write(tmp_path / "new.npz")) == back


def test_a_schema_1_file_with_cycle_times(plain, tmp_path):
    """The old command line wrote each candidate's ``cycle_time`` and a ``timing`` record."""
    options = TimingOptions(velocity_scale=0.5, acceleration=3.0)
    record = schema_1_record(plain)
    times = plain.cycle_times.copy()
    times[3] = np.nan  # one untimed candidate: null in the file
    for candidate, t in zip(record["candidates"], times, strict=True):
        candidate["cycle_time"] = None if np.isnan(t) else float(t)
    record["timing"] = {
        "options": options.to_dict(),
        "limits": plain.timing_limits.to_dict(),
        "fastest": plain.fastest,
        "slowest": plain.slowest,
    }
    path = tmp_path / "old_timed.json"
    path.write_text(json.dumps(record))
    back = JobResult.read(path)
    np.testing.assert_array_equal(back.cycle_times, times)
    assert back.timed and back.timing_limits == plain.timing_limits
    # the options the old file was timed with, so that retime gives its T
    assert back.job.timing == options
    finite = [i for i in range(12) if np.isfinite(times[i])]
    assert back.fastest == min(finite, key=lambda i: times[i])


def test_a_schema_1_file_with_a_rejected_candidate(untimed, tmp_path):
    record = schema_1_record(untimed)
    rejected = replace(untimed.candidates[2], status=StopReason.REJECTED, message="no")
    record["candidates"][2] = rejected.to_dict()
    back = JobResult.read(write_schema_1(record, tmp_path / "old.json"))
    assert back.candidates[2].status is StopReason.REJECTED
    assert 2 not in back.order.tolist()


def test_a_schema_1_file_of_another_version_is_refused(untimed, tmp_path):
    record = schema_1_record(untimed)
    record["schema_version"] = 7
    path = tmp_path / "v7.json"
    path.write_text(json.dumps(record))
    with pytest.raises(ResultsFileError, match=r"v7\.json: schema version 7"):
        JobResult.read(path)


def test_a_relative_urdf_is_found_from_another_folder(tmp_path, monkeypatch):
    from conftest import ROOT
    from rik_pin.job import JobResult, SampledEntries, SolveJob, run_job
    from rik_pin.kinematics import ArmSpec

    monkeypatch.chdir(ROOT)
    job = SolveJob(ArmSpec(urdf="urdf/pend3.urdf"), entries=SampledEntries(2), timing=None)
    path = run_job(job).write(tmp_path / "rel.npz")
    monkeypatch.chdir(tmp_path)  # urdf/pend3.urdf does not resolve here
    result = JobResult.read(path)
    assert result.job.arm.urdf == "urdf/pend3.urdf"  # the job as it was given
    spec = result.arm_spec()
    assert spec.urdf is not None and spec.urdf != "urdf/pend3.urdf"
    assert spec.build().nq == 3


def test_a_file_whose_nodes_do_not_fit_its_entries_is_named(tmp_path):
    import numpy as np
    import pytest

    from rik_pin._io import read_npz, write_npz_atomic
    from rik_pin.errors import ResultsFileError
    from rik_pin.job import JobResult, SampledEntries, SolveJob, run_job
    from rik_pin.kinematics import ArmSpec

    result = run_job(SolveJob(ArmSpec(robot="pend3"), entries=SampledEntries(2), timing=None))
    summary, arrays = read_npz(result.write(tmp_path / "good.npz"))
    arrays["cand/q"] = np.hstack([arrays["cand/q"], np.zeros((len(arrays["cand/q"]), 2))])
    path = write_npz_atomic(tmp_path / "bad.npz", arrays, summary)
    with pytest.raises(ResultsFileError, match=r"bad.npz: candidate 0 has configurations"):
        JobResult.read(path)
