"""Packed loops: a few flat arrays a numpy user can slice, unpacked equal to the loops
(solved, rejected, empty, NaN), through an .npz file too; bad arrays are refused."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rik_pin as rk
from rik_pin._io import read_npz, write_npz_atomic
from rik_pin.errors import ResultsFileError
from rik_pin.solver import QLoop, StopReason, pack_loops, unpack_loops
from rik_pin.solver.storage import LOOP_KEYS


@pytest.fixture(scope="module")
def loops(pend5):
    loop = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0])
    entries = rk.sample_entry_configurations(pend5, loop.start, 20, np.random.default_rng(0))
    solved = [rk.solve(pend5, loop, q0) for q0 in entries.configurations]
    rejected = QLoop.rejected(loop, np.zeros(pend5.nq), "entry is 1.2 m off x(0) — ünïcode")
    collision = dataclasses.replace(solved[3], status=StopReason.COLLISION, message="")
    return (*solved[:10], rejected, *solved[10:], collision)


def test_solved_and_rejected_loops_round_trip_exactly(loops):
    assert {c.status for c in loops} >= {StopReason.CONVERGED, StopReason.REJECTED}
    assert loops[0].q.shape[1] == 5 != loops[0].x.shape[1] == 2  # nq differs from m
    back = unpack_loops(pack_loops(loops))
    assert back == loops and hash(back) == hash(loops)
    rejected = back[10]
    assert rejected.status is StopReason.REJECTED and np.isnan(rejected.length_rad)
    assert np.all(np.isnan(rejected.q_m)) and rejected.message == loops[10].message
    for original, read in zip(loops, back, strict=True):
        assert type(read.newton_iterations) is int and type(read.length_rad) is float
        assert read.q.dtype == original.q.dtype and read.x.shape == original.x.shape


def test_the_layout_is_plain_numpy(loops):
    arrays = pack_loops(loops)
    assert list(arrays) == list(LOOP_KEYS)
    total = sum(c.node_count for c in loops)
    offsets = arrays["nodes_offset"]
    assert offsets.dtype == np.int64 and offsets.shape == (len(loops) + 1,)
    assert arrays["s"].shape == (total,) and arrays["q"].shape == (total, 5)
    assert arrays["x"].shape == (total, 2) and arrays["q_m"].shape == (len(loops), 5)
    names = arrays["status_names"]
    assert names.dtype.kind == "U"  # loads without pickle
    for i, c in enumerate(loops):
        rows = slice(offsets[i], offsets[i + 1])
        np.testing.assert_array_equal(arrays["q"][rows], c.q)
        np.testing.assert_array_equal(arrays["x"][rows], c.x)
        assert names[arrays["status"][i]] == c.status.value
        a, b = arrays["message_offset"][i : i + 2]
        assert arrays["message_utf8"][a:b].tobytes().decode() == c.message
        assert arrays["band_steps"][i] == c.band_steps


def test_through_an_npz_file(loops, tmp_path):
    arrays = {**pack_loops(loops, prefix="cand/"), **pack_loops(loops[:3], prefix="best/")}
    path = write_npz_atomic(tmp_path / "run.npz", arrays, {"candidates": len(loops)})
    summary, read = read_npz(path)
    assert summary == {"candidates": len(loops)}
    assert unpack_loops(read, prefix="cand/") == loops
    assert unpack_loops(read, prefix="best/") == loops[:3]


def test_no_loops():
    arrays = pack_loops([])
    assert arrays["nodes_offset"].tolist() == [0] and arrays["q"].shape == (0, 0)
    assert unpack_loops(arrays) == ()


def make_loop(nodes, nq=3, m=2, message="", status=StopReason.STALLED, length=np.nan):
    rng = np.random.default_rng(nodes)
    return QLoop(
        s=np.sort(rng.random(nodes)), q=rng.random((nodes, nq)), x=rng.random((nodes, m)),
        length_rad=length, max_error=np.inf, integral_error=-0.0, newton_iterations=2**40,
        band_steps=0, status=status, message=message, q_m=np.full(nq, np.nan),
    )  # fmt: skip


def test_zero_node_loops_and_odd_values():
    loops = (make_loop(0), make_loop(2, message="\udcff surrogate"), make_loop(0), make_loop(1))
    back = unpack_loops(pack_loops(loops))
    assert back == loops
    assert [c.node_count for c in back] == [0, 2, 0, 1] and back[0].q.shape == (0, 3)
    assert back[1].message == "\udcff surrogate" and back[1].max_error == np.inf


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.integers(0, 6),
            st.text(max_size=30),
            st.sampled_from(list(StopReason)),
            st.floats(allow_nan=True, allow_infinity=True),
        ),
        max_size=8,
    ),
    st.integers(1, 7),
    st.integers(1, 6),
)
def test_any_loops_round_trip(specs, nq, m):
    loops = tuple(
        make_loop(k, nq, m, message, status, length) for k, message, status, length in specs
    )
    assert unpack_loops(pack_loops(loops)) == loops


def test_loops_that_do_not_fit_together_are_refused():
    with pytest.raises(ValueError, match="q arrays do not fit"):
        pack_loops([make_loop(3, nq=3), make_loop(3, nq=4)])
    with pytest.raises(ValueError, match="x arrays do not fit"):
        pack_loops([make_loop(3, m=2), make_loop(3, m=3)])
    bad = dataclasses.replace(make_loop(3), q=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="one row per node"):
        pack_loops([make_loop(3), bad])
    with pytest.raises(ValueError, match="must be 1-D"):
        pack_loops([dataclasses.replace(make_loop(3), s=np.zeros((3, 1)))])


def edited(key, value):
    arrays = pack_loops([make_loop(3), make_loop(2)])
    if value is None:
        del arrays[key]
    else:
        arrays[key] = value
    return arrays


@pytest.mark.parametrize(
    "key, value, match",
    [
        ("x", None, "lack the array 'x'"),
        ("nodes_offset", np.array([0, 2, 4]), "rise from 0 to 5"),
        ("nodes_offset", np.array([0, 4, 3, 5]), "rise from 0 to 5"),
        ("nodes_offset", np.zeros((2, 2), dtype=int), "1-D array"),
        ("q", np.zeros((4, 3)), "must be"),
        ("q_m", np.zeros((3, 3)), "q_m must be"),
        ("band_steps", np.zeros(3, dtype=int), "band_steps must be"),
        ("status", np.array([0, 7], dtype=np.uint8), "outside status_names"),
        ("status_names", np.array(["converged", "exploded"]), "status_names"),
        ("message_offset", np.array([0, 1, 99]), "message_offset must rise"),
        ("message_utf8", np.frombuffer(b"\xff\xfe", dtype=np.uint8), "not UTF-8"),
    ],
)
def test_bad_arrays_are_results_file_errors(key, value, match):
    arrays = edited(key, value)
    if key == "message_utf8":
        arrays["message_offset"] = np.array([0, 1, 2])
    with pytest.raises(ResultsFileError, match=match):
        unpack_loops(arrays)
