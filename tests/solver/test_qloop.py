"""The QLoop value: properties, equality by value, rejected loops and the JSON record."""

import json
from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

from rik_pin.loops import line
from rik_pin.solver import QLoop, StopReason, sample_entry_configurations, solve


@pytest.fixture(scope="module")
def loop():
    return line([2.0, 0.1], [0.0, 0.5])


@pytest.fixture(scope="module")
def solved(pend3, loop):
    q0 = sample_entry_configurations(pend3, loop.start, 1, np.random.default_rng(4)).configurations[
        0
    ]
    return solve(pend3, loop, q0)


def strict_json(record):
    """JSON text that refuses NaN and infinities, as a results file must."""
    return json.dumps(record, allow_nan=False)


def test_properties_of_a_solved_loop(solved, loop):
    assert solved.converged and solved.status is StopReason.CONVERGED
    assert solved.node_count == len(solved.s) == len(solved.q) == len(solved.x)
    assert solved.length_deg == pytest.approx(np.degrees(solved.length_rad))
    np.testing.assert_array_equal(solved.q0, solved.q[0])
    assert solved.s[-1] == loop.s_max


def test_qloop_compares_and_hashes_by_value(solved):
    copy = replace(solved, q=solved.q.copy(), s=solved.s.copy())
    assert copy is not solved and copy == solved and hash(copy) == hash(solved)
    q = solved.q.copy()
    q[1, 0] += 1e-12
    assert replace(solved, q=q) != solved
    assert replace(solved, status=StopReason.NODE_CAP) != solved
    assert replace(solved, message="other") != solved
    assert len({solved, copy}) == 1
    with pytest.raises(FrozenInstanceError):
        solved.message = "changed"  # type: ignore[misc]


def test_record_round_trip_is_equal(solved):
    record = json.loads(strict_json(solved.to_dict()))
    assert record["status"] == "converged" and record["node_count"] == solved.node_count
    assert record["length_deg"] == pytest.approx(solved.length_deg)
    back = QLoop.from_dict(record)
    assert back == solved
    np.testing.assert_array_equal(back.q, solved.q)
    assert back.status is StopReason.CONVERGED


def test_rejected_loop_has_nan_fields_that_survive_json(loop):
    q0 = np.array([0.1, 0.2, 0.3])
    rejected = QLoop.rejected(loop, q0, "entry rejected: reason")
    assert rejected.status is StopReason.REJECTED and not rejected.converged
    np.testing.assert_array_equal(rejected.q, [q0, q0])
    np.testing.assert_array_equal(rejected.s, [0.0, loop.s_max])
    assert np.isnan(rejected.length_rad) and np.isnan(rejected.max_error)
    assert np.all(np.isnan(rejected.q_m)) and rejected.q_m.shape == (3,)
    record = json.loads(strict_json(rejected.to_dict()))
    assert record["length_rad"] is None and record["q_m"] == [None, None, None]
    back = QLoop.from_dict(record)
    assert back == rejected  # NaN equals NaN in a QLoop value
    assert np.isnan(back.length_rad) and np.all(np.isnan(back.q_m))
    assert back.message == "entry rejected: reason"


def test_record_of_an_older_writer_without_counts_reads(solved):
    record = json.loads(strict_json(solved.to_dict()))
    for key in ("newton_iterations", "band_steps", "message"):
        del record[key]
    back = QLoop.from_dict(record)
    assert back.newton_iterations == 0 and back.band_steps == 0 and back.message == ""
    np.testing.assert_array_equal(back.q, solved.q)


def test_stop_reasons_are_the_documented_strings():
    assert {r.value for r in StopReason} == {
        "collision",  # set by the collision check, never by the band
        "converged",
        "joint_limits",
        "newton_failed",
        "node_cap",
        "rejected",
        "stalled",
    }
    assert StopReason("node_cap") is StopReason.NODE_CAP
