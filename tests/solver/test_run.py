"""The results file of a solve run: written atomically as strict JSON, read back equal, and
every way a file can be wrong is a ResultsFileError."""

import json
import os

import numpy as np
import pytest

from rik_pin.errors import ResultsFileError, RikError
from rik_pin.loops import line, loop_from_record
from rik_pin.solver import (
    SCHEMA_VERSION,
    BandOptions,
    SolveRun,
    StopReason,
    sample_entry_configurations,
    solve_all,
)


def no_nan_constants(name):
    raise AssertionError(f"results file holds the non-JSON constant {name}")


def strict_load(path):
    return json.loads(path.read_text(), parse_constant=no_nan_constants)


@pytest.fixture(scope="module")
def run(pend3):
    loop = line([2.0, 0.1], [0.0, 0.5])
    entries = sample_entry_configurations(pend3, loop.start, 3, np.random.default_rng(4))
    candidates = np.vstack([entries.configurations, np.zeros(3)])  # the last is off the loop
    options = BandOptions()
    loops = solve_all(pend3, loop, candidates, options)
    return SolveRun(pend3.describe(), loop.describe(), options.to_dict(), tuple(loops), seed=4)


def test_the_run_has_solved_and_rejected_candidates(run):
    statuses = [c.status for c in run.candidates]
    assert statuses[:3] == [StopReason.CONVERGED] * 3 and statuses[3] is StopReason.REJECTED
    lengths = [c.length_rad for c in run.candidates[:3]]
    assert run.shortest == int(np.argmin(lengths)) and run.longest == int(np.argmax(lengths))
    assert run.ranking() == sorted(range(3), key=lambda i: lengths[i])


def test_write_then_read_gives_the_same_run(run, tmp_path):
    path = run.write(tmp_path / "out" / "run.json")  # the folder is made
    data = strict_load(path)
    assert data["schema_version"] == SCHEMA_VERSION == 1
    assert data["shortest"] == run.shortest and data["longest"] == run.longest
    rejected = data["candidates"][3]
    assert rejected["status"] == "rejected"
    assert rejected["length_rad"] is None and rejected["q_m"] == [None, None, None]
    back = SolveRun.read(path)
    assert back == run and hash(back) == hash(run)
    assert back.candidates == run.candidates
    assert np.isnan(back.candidates[3].length_rad) and np.all(np.isnan(back.candidates[3].q_m))
    for original, read in zip(run.candidates, back.candidates, strict=True):
        np.testing.assert_array_equal(read.q, original.q)
        np.testing.assert_array_equal(read.s, original.s)
    assert back.seed == 4


def test_write_is_atomic(run, tmp_path, monkeypatch):
    path = tmp_path / "run.json"
    path.write_text("old contents")
    run.write(path)
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]  # no temporary left
    first = path.read_text()

    def failing_replace(source, target):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(OSError, match="disk full"):
        run.write(path)
    assert path.read_text() == first  # the old file is whole
    assert [p.name for p in tmp_path.iterdir()] == ["run.json"]


@pytest.fixture()
def written(run, tmp_path):
    return run.write(tmp_path / "run.json")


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
    ],
)
def test_bad_files_are_results_file_errors(written, make, match):
    make(written)
    with pytest.raises(ResultsFileError, match=match) as info:
        SolveRun.read(written)
    assert isinstance(info.value, RikError)


def test_a_missing_file_is_a_results_file_error(tmp_path):
    with pytest.raises(ResultsFileError, match="not found"):
        SolveRun.read(tmp_path / "nothing.json")


def test_a_file_in_the_old_layout_loads(tmp_path):
    """The keys the old writer (rik_pin.results, schema 1) put in a file, written by hand."""
    s_max = 1.0
    old = {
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
            "s_max": s_max,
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
    path = tmp_path / "old.json"
    path.write_text(json.dumps(old, indent=1))
    run = SolveRun.read(path)
    assert run.seed == 3 and run.robot["task_map"] == "xy" and run.options["criterion"] == "max"
    solved, rejected = run.candidates
    assert solved.status is StopReason.CONVERGED and solved.length_rad == 0.5
    np.testing.assert_array_equal(solved.q, old["candidates"][0]["nodes"]["q"])
    np.testing.assert_array_equal(solved.q_m, [0.2, 0.3, 0.4])
    assert solved.newton_iterations == 7 and solved.band_steps == 1
    assert rejected.status is StopReason.REJECTED and np.isnan(rejected.length_rad)
    assert np.all(np.isnan(rejected.q_m))
    assert run.shortest == 0 == run.longest
    rebuilt = loop_from_record(run.loop)
    np.testing.assert_allclose(rebuilt.start, [2.0, 0.1])
    assert rebuilt.s_max == pytest.approx(s_max)
    # written again by this rik_pin, it reads back equal
    assert SolveRun.read(run.write(tmp_path / "again.json")) == run
