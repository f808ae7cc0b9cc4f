"""Records: to_plain writes plain JSON and from_plain rebuilds an equal value by the type
hints; pack_value/unpack_value split a value's arrays from its record and join them back,
through JSON too; data that does not fit is a ResultsFileError naming where."""

import dataclasses
import json
from typing import NamedTuple

import numpy as np
import pytest

from rik_pin._io import to_json_value
from rik_pin.collision import CollisionOptions, CollisionSpec, EntryPrecheck
from rik_pin.errors import ResultsFileError
from rik_pin.job import Choice, from_plain, to_plain
from rik_pin.job.records import pack_value, unpack_value
from rik_pin.kinematics import ArmSpec, TaskMapKind
from rik_pin.loops import LoopFrame, LoopKind, LoopSpec
from rik_pin.scores import EntryScores, OptimizedEntry, entry_scores
from rik_pin.solver import BandOptions, ReachReport, check_loop_reach
from rik_pin.timing import CycleMode, TimingLimits, TimingOptions


def through_json(data):
    """What a results file gives back: NaN/inf as null (as the .npz summary is written)."""
    return json.loads(json.dumps(to_json_value(data), allow_nan=False))


PARTS = [
    ArmSpec(robot="panda", task_map=TaskMapKind.POSE, lock=(("panda_finger_joint1", None),)),
    ArmSpec(urdf="urdf/pend5.urdf", package_dirs=("a", "b"), lock=(("j1", 0.5),)),
    LoopSpec(LoopKind.CIRCLE, start=(1.0, 2.0, 3.0), radius=0.1),
    LoopSpec(LoopKind.RECTANGLE, LoopFrame.TOOL, width=0.1, height=0.2),
    BandOptions.faithful(tolerance=1e-4),
    BandOptions().without_limits(),
    CollisionSpec("examples/table.yaml", options=CollisionOptions(step=0.02, margin=0.01)),
    TimingOptions(CycleMode.CONTINUOUS, acceleration=(1.0, 2.0), velocity=3.0),
    TimingOptions(velocity_scale=0.5),
    Choice(select="lhat", top=None, optimize="e2", variant="0m", optimize_starts=7),
]


@pytest.mark.parametrize("value", PARTS, ids=lambda v: type(v).__name__)
def test_parts_round_trip_through_json(value):
    record = to_plain(value)
    json.dumps(record, allow_nan=False)  # plain JSON
    back = from_plain(type(value), through_json(record), "part")
    assert back == value and hash(back) == hash(value)
    assert to_plain(back) == record


def test_to_plain_converts_numpy_enums_tuples_and_dicts():
    data = {
        1: (np.float64(0.5), np.int64(3), np.bool_(True)),
        "a": np.arange(3),
        "e": CycleMode.STOP,
    }
    assert to_plain(data) == {"1": [0.5, 3, True], "a": [0, 1, 2], "e": "stop"}
    assert type(to_plain(np.int64(3))) is int


class Pair(NamedTuple):
    left: float
    right: int


@dataclasses.dataclass(frozen=True)
class Record:
    number: float
    count: int
    name: str
    flag: bool
    pair: Pair
    fixed: tuple[int, str]
    free: tuple[float, ...]
    maybe: int | None = None


def test_a_hand_written_record_round_trips():
    value = Record(1.5, 2, "x", True, Pair(0.25, 3), (1, "a"), (1.0, 2.0), None)
    back = from_plain(Record, to_plain(value))
    assert back == value and isinstance(back.pair, Pair) and isinstance(back.free, tuple)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"number": "1"}, r"rec\.number: expected a number"),
        ({"number": True}, r"rec\.number: expected a number"),
        ({"count": 2.0}, r"rec\.count: expected an integer"),
        ({"count": False}, r"rec\.count: expected an integer"),
        ({"name": 3}, r"rec\.name: expected a str"),
        ({"flag": 1}, r"rec\.flag: expected a bool"),
        ({"pair": [1.0]}, r"rec\.pair: expected 2 items"),
        ({"fixed": [1, "a", 2]}, r"rec\.fixed: expected 2 items"),
        ({"free": 1.0}, r"rec\.free: expected a list"),
        ({"maybe": "x"}, r"rec\.maybe: 'x' fits none"),
        ({"extra": 1}, r"rec: unknown keys \['extra'\] of Record"),
    ],
)
def test_data_that_does_not_fit_is_named(change, message):
    record = {**to_plain(Record(1.5, 2, "x", True, Pair(0.25, 3), (1, "a"), ())), **change}
    with pytest.raises(ResultsFileError, match=message):
        from_plain(Record, record, "rec")


def test_a_missing_required_field_is_refused():
    with pytest.raises(ResultsFileError, match="rec"):
        from_plain(Record, {"number": 1.0}, "rec")


def test_a_record_that_is_not_a_dict_is_refused():
    with pytest.raises(ResultsFileError, match=r"band: expected a BandOptions record"):
        from_plain(BandOptions, [1, 2], "band")


def test_values_a_part_refuses_are_a_results_file_error():
    record = {**to_plain(BandOptions()), "tolerance": -1.0}
    with pytest.raises(ResultsFileError, match=r"band: tolerance must be a positive"):
        from_plain(BandOptions, record, "band")
    with pytest.raises(ResultsFileError, match=r"mode: 'fast' is not one of"):
        from_plain(CycleMode, "fast", "mode")


# --- pack_value / unpack_value on the values a result holds ---------------------------------
@pytest.fixture(scope="module")
def values(pend5):
    loop = LoopSpec(LoopKind.LINE, start=(3.5, 0.1), delta=(0.0, 1.0)).build()
    entries = np.array(
        [[0.3, -0.2, 0.5, 0.1, -0.4], [0.1, 0.2, -0.3, 0.4, 0.1]]
    )  # not on the loop: the scores are defined anywhere
    scores = entry_scores(pend5, loop, entries, "band")
    reach = check_loop_reach(pend5, loop, samples=8)
    limits = TimingLimits.for_arm(pend5, TimingOptions(acceleration=2.0))
    precheck = EntryPrecheck(
        np.array([True, False]),
        np.array([-0.01, np.inf]),
        ("q_m", ""),
        (("link1", "post"), None),
        0.25,
    )
    optimum = OptimizedEntry(entries[0], 1.25, np.array([1.5, np.nan]), entries, True, "ok", 0.5)
    return {"scores": scores, "reach": reach, "limits": limits, "precheck": precheck,
            "optimum": optimum}  # fmt: skip


@pytest.mark.parametrize("name", ["scores", "reach", "limits", "precheck", "optimum"])
def test_pack_unpack_round_trip(values, name):
    value = values[name]
    record, arrays = pack_value(value, f"{name}/")
    assert arrays and all(k.startswith(f"{name}/") for k in arrays)
    for key, array in arrays.items():  # every array field is one array, not in the record
        field = key.removeprefix(f"{name}/")
        assert record[field] == {"array": key}
        assert array is getattr(value, field)
    back = unpack_value(type(value), through_json(record), arrays, name)
    assert back == value and hash(back) == hash(value)
    for f in dataclasses.fields(value):  # fields not compared (wall times) are kept too
        if not f.compare:
            assert getattr(back, f.name) == getattr(value, f.name)


def test_unpack_names_a_missing_array(values):
    record, arrays = pack_value(values["reach"], "reach/")
    del arrays["reach/residual"]
    with pytest.raises(ResultsFileError, match=r"reach: the array 'reach/residual' is missing"):
        unpack_value(ReachReport, record, arrays, "reach")


def test_unpack_names_a_missing_field_but_takes_defaults(values):
    record, arrays = pack_value(values["scores"], "s/")
    without_default = {k: v for k, v in record.items() if k != "at_q0"}
    with pytest.raises(ResultsFileError, match=r"scores: lacks 'at_q0'"):
        unpack_value(EntryScores, without_default, arrays, "scores")
    record, arrays = pack_value(values["precheck"], "p/")
    del record["seconds"]  # has a default
    back = unpack_value(EntryPrecheck, record, arrays, "precheck")
    assert back == values["precheck"] and back.seconds == 0.0


def test_unpack_refuses_a_record_that_is_not_a_dict():
    with pytest.raises(ResultsFileError, match="expected a ReachReport record"):
        unpack_value(ReachReport, [1], {}, "reach")


def test_non_finite_floats_survive_a_json_record(values):
    """A score, a tolerance or a range bound may be NaN or inf; the JSON summary writes them
    as null, so the record must still read back (and equal)."""
    optimum = dataclasses.replace(values["optimum"], score=float("nan"), success=False)
    record, arrays = pack_value(optimum, "optimum/")
    assert unpack_value(OptimizedEntry, through_json(record), arrays, "optimum") == optimum
    reach = dataclasses.replace(
        values["reach"], reachable=False, unreachable_ranges=((0.0, 0.5, float("inf")),)
    )
    record, arrays = pack_value(reach, "reach/")
    assert unpack_value(ReachReport, through_json(record), arrays, "reach") == reach


def test_non_finite_floats_are_strings_in_a_record():
    assert to_plain([np.nan, np.float32(np.inf), -np.inf, 1.0]) == ["nan", "inf", "-inf", 1.0]
    assert to_plain(np.array([[1.0, np.nan]])) == [[1.0, "nan"]]
    assert to_plain(np.array(["a", "b"])) == ["a", "b"]
    assert np.isnan(from_plain(float, "nan")) and from_plain(float, "-inf") == -np.inf
    with pytest.raises(ResultsFileError, match="expected a number"):
        from_plain(float, "NaN?")


def test_an_uncapped_newton_step_given_as_inf_round_trips():
    """max_step = inf is a valid cap (> 0); JSON would make it null, i.e. None, another value."""
    from rik_pin.job import SolveJob
    from rik_pin.solver import NewtonOptions

    band = BandOptions(newton=NewtonOptions(max_step=float("inf")))
    job = SolveJob(ArmSpec(robot="pend5"), band=band)
    back = SolveJob.from_dict(through_json(job.to_dict()))
    assert back == job and back.band.newton.max_step == float("inf")
