"""SolveJob and its parts: bad values are refused at construction with named errors; every
job survives to_dict/from_dict, pickle and deepcopy equal and with the same hash; check_files
names the file that is missing."""

import copy
import json
import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rik_pin.collision import CollisionOptions, CollisionSpec
from rik_pin.errors import (
    InvalidLoopError,
    InvalidOptionError,
    ResultsFileError,
    SceneFileError,
    UnknownChoiceError,
    UnknownScoreError,
    UrdfNotFoundError,
)
from rik_pin.job import (
    MAX_SAMPLES,
    Choice,
    GivenEntries,
    GridEntries,
    RankBy,
    SampledEntries,
    SolveJob,
)
from rik_pin.kinematics import ArmSpec, TaskMapKind
from rik_pin.loops import LoopFrame, LoopKind, LoopSpec
from rik_pin.scores import Score, Variant
from rik_pin.solver import BandOptions, Clock, Criterion, NewtonOptions
from rik_pin.timing import CycleMode, TimingOptions

PEND5 = ArmSpec(robot="pend5")


# --- bad values --------------------------------------------------------------------------
@pytest.mark.parametrize("count", [0, -1, MAX_SAMPLES + 1])
def test_sampled_count_out_of_range(count):
    with pytest.raises(InvalidOptionError, match="entry count must be in"):
        SampledEntries(count)


@pytest.mark.parametrize("count", [2.0, "3", True, None])
def test_sampled_count_not_an_integer(count):
    with pytest.raises(InvalidOptionError, match="entry count must be an integer"):
        SampledEntries(count)


@pytest.mark.parametrize("seed", [-1, -(2**40)])
def test_negative_seed(seed):
    with pytest.raises(InvalidOptionError, match="seed must be an integer >= 0"):
        SampledEntries(5, seed=seed)


@pytest.mark.parametrize("seed", [1.5, True, "0"])
def test_seed_not_an_integer(seed):
    with pytest.raises(InvalidOptionError, match="seed"):
        SampledEntries(5, seed=seed)


def test_numpy_integers_are_plain_ints():
    entries = SampledEntries(np.int64(7), np.uint8(3))
    assert type(entries.count) is int and type(entries.seed) is int
    assert entries == SampledEntries(7, 3) and hash(entries) == hash(SampledEntries(7, 3))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_given_entries_not_finite_names_the_rows(bad):
    q = np.zeros((4, 5))
    q[1, 2] = bad
    q[3, 0] = bad
    with pytest.raises(InvalidOptionError, match=r"rows \[1, 3\] are not finite"):
        GivenEntries(q)


@pytest.mark.parametrize("shape", [(0, 5), (3, 0), (2, 2, 2)])
def test_given_entries_bad_shape(shape):
    with pytest.raises(InvalidOptionError, match=r"\(N, nq\)"):
        GivenEntries(np.zeros(shape))


def test_given_entries_are_a_frozen_copy():
    q = np.zeros((2, 5))
    given_ = GivenEntries(q)
    q[0, 0] = 1.0
    assert given_.configurations[0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        given_.configurations[0, 0] = 2.0
    assert GivenEntries(np.zeros(5)).configurations.shape == (1, 5)  # one row


@pytest.mark.parametrize("step", [0.0, -1.0, 361.0, np.nan, np.inf])
def test_grid_step_out_of_range(step):
    with pytest.raises(InvalidOptionError, match="grid step"):
        GridEntries(step)


@pytest.mark.parametrize("top", [0, -3])
def test_top_below_one_with_select(top):
    with pytest.raises(InvalidOptionError, match="top must be at least 1 with select"):
        Choice(select="lhat", top=top)
    with pytest.raises(InvalidOptionError, match="top must be at least 1"):
        Choice.selecting("lhat", top)


def test_top_zero_is_fine_with_optimize_but_not_negative():
    assert Choice.optimizing("lhat").top == 0
    with pytest.raises(InvalidOptionError, match="top must be at least 0"):
        Choice.optimizing("lhat", also=-1)


@pytest.mark.parametrize("top", [2.5, "3", True, np.nan])
def test_top_not_an_integer(top):
    with pytest.raises(InvalidOptionError, match="top must be an integer"):
        Choice(select="e1", top=top)


@pytest.mark.parametrize("starts", [0, -2, 2.5, "3", True, np.nan])
def test_optimize_starts_a_whole_number_at_least_one(starts):
    with pytest.raises(InvalidOptionError, match="optimize_starts must be an integer, at least 1"):
        Choice(optimize="lhat", optimize_starts=starts)


def test_whole_numbers_are_stored_as_ints_so_the_job_round_trips():
    """top=3.0 or threads=np.int64(2) are accepted as 3 and 2: a float top would break the
    slicing of the ranking and the record's int field."""
    job = SolveJob(
        PEND5,
        choice=Choice(select="lhat", top=3.0, optimize="e1", optimize_starts=np.int64(2)),
        threads=2.0,
    )
    assert type(job.choice.top) is int and type(job.choice.optimize_starts) is int
    assert type(job.threads) is int and job.threads == 2
    assert SolveJob.from_dict(json.loads(json.dumps(job.to_dict()))) == job


def test_the_clock_is_parsed_and_round_trips():
    job = SolveJob(PEND5, threads=1, clock="cpu")
    assert job.clock is Clock.CPU and SolveJob(PEND5).clock is Clock.WALL
    assert SolveJob.from_dict(json.loads(json.dumps(job.to_dict()))) == job


def test_unknown_score_lists_the_scores():
    with pytest.raises(UnknownScoreError) as caught:
        Choice(select="e9")
    assert isinstance(caught.value, UnknownChoiceError)
    assert caught.value.valid == sorted(s.value for s in Score)
    assert "e9" in str(caught.value) and "lhat" in str(caught.value)
    with pytest.raises(UnknownScoreError):
        Choice.optimizing("fast")


def test_unknown_variant_lists_the_variants():
    with pytest.raises(UnknownChoiceError) as caught:
        Choice(select="lhat", variant="middle")
    assert caught.value.valid == sorted(v.value for v in Variant)
    with pytest.raises(UnknownChoiceError, match="score variant"):
        SolveJob(PEND5, score_all="nowhere")


def test_unknown_rank_by_lists_the_choices():
    with pytest.raises(UnknownChoiceError) as caught:
        SolveJob(PEND5, rank_by="speed")
    assert caught.value.valid == ["length", "time"]
    assert "rank by" in str(caught.value)


def test_rank_by_time_needs_timing():
    with pytest.raises(InvalidOptionError, match="rank_by time needs timing"):
        SolveJob(PEND5, rank_by="time", timing=None)
    assert SolveJob(PEND5, rank_by="time").rank_by is RankBy.TIME


@pytest.mark.parametrize("name", ["", "   ", "\t"])
def test_empty_robot_name(name):
    with pytest.raises(InvalidOptionError, match="robot name is empty"):
        SolveJob(ArmSpec(robot=name))


def test_arm_needs_a_source_and_must_be_a_spec():
    with pytest.raises(InvalidOptionError, match="URDF file or a robot name"):
        SolveJob(ArmSpec())
    with pytest.raises(InvalidOptionError, match="arm must be an ArmSpec"):
        SolveJob("pend5")  # type: ignore[arg-type]


def test_bad_loop_and_entries_types():
    with pytest.raises(InvalidOptionError, match="loop must be a LoopSpec"):
        SolveJob(PEND5, loop="line")  # type: ignore[arg-type]
    with pytest.raises(InvalidOptionError, match="entries must be"):
        SolveJob(PEND5, entries=np.zeros((2, 5)))  # type: ignore[arg-type]


@pytest.mark.parametrize("q", [(0.0, np.nan), (np.inf, 0.0, 1.0)])
def test_q_start_not_finite(q):
    with pytest.raises(InvalidOptionError, match="q_start must be finite"):
        SolveJob(PEND5, q_start=q)


@pytest.mark.parametrize("threads", [0, -1, 1.5, True, "4", np.nan])
def test_bad_threads(threads):
    with pytest.raises(InvalidOptionError, match="threads must be an integer >= 1"):
        SolveJob(PEND5, threads=threads)


def test_strings_become_members():
    job = SolveJob(
        PEND5, choice=Choice(select="lhat", variant="0m"), rank_by="length", score_all="q0"
    )
    assert job.choice.select is Score.LHAT and job.choice.variant is Variant.ZERO_M
    assert job.rank_by is RankBy.LENGTH and job.score_all is Variant.Q0
    assert job == SolveJob(
        PEND5,
        choice=Choice(select=Score.LHAT, variant=Variant.ZERO_M),
        rank_by=RankBy.LENGTH,
        score_all=Variant.Q0,
    )


def test_choice_views():
    assert not Choice().scores and Choice().score is None
    assert Choice.selecting("e2", 3).score is Score.E2
    both = Choice(select="e1", optimize="lhat")
    assert both.scores and both.score is Score.E1  # select ranks, optimize minimises


def test_a_job_is_frozen():
    job = SolveJob(PEND5)
    with pytest.raises(AttributeError):
        job.threads = 2  # type: ignore[misc]


# --- round trips over many jobs -----------------------------------------------------------
finite = st.floats(-5, 5, allow_nan=False, allow_infinity=False)
positive = st.floats(1e-6, 10, allow_nan=False, allow_infinity=False)


@st.composite
def arm_specs(draw) -> ArmSpec:
    if draw(st.booleans()):
        base = dict(robot=draw(st.sampled_from(["pend3", "pend5", "arm22", "panda", "ur5"])))
    else:
        base = dict(urdf=draw(st.sampled_from(["urdf/pend5.urdf", "/tmp/x y/ü.urdf"])))
    lock = draw(
        st.none()
        | st.lists(
            st.tuples(st.sampled_from(["j1", "j2", "finger"]), st.none() | finite),
            max_size=2,
            unique_by=lambda pair: pair[0],  # a joint locked twice is refused
        ).map(tuple)
    )
    return ArmSpec(
        **base,
        frame=draw(st.none() | st.sampled_from(["tool0", "panda_hand"])),
        task_map=draw(st.none() | st.sampled_from(list(TaskMapKind))),
        package_dirs=tuple(draw(st.lists(st.sampled_from(["/a", "b/c"]), max_size=2))),
        lock=lock,
        orientation_weight=draw(positive),
        check_redundancy=draw(st.booleans()),
    )


@st.composite
def loop_specs(draw) -> LoopSpec | None:
    kind = draw(st.sampled_from(["none", "line", "rectangle", "circle", "tool", "csv", "para"]))
    point = st.lists(finite, min_size=2, max_size=3).map(tuple)
    if kind == "none":
        return None
    if kind == "line":
        return LoopSpec(LoopKind.LINE, start=draw(point), delta=draw(point))
    if kind == "rectangle":
        return LoopSpec("rectangle", start=draw(point), width=draw(positive), height=draw(positive))
    if kind == "circle":
        return LoopSpec(LoopKind.CIRCLE, start=draw(point), radius=draw(positive))
    if kind == "tool":
        return LoopSpec(LoopKind.RECTANGLE, LoopFrame.TOOL, width=draw(positive), height=0.1)
    if kind == "para":
        return LoopSpec(LoopKind.PARALLELOGRAM, start=draw(point), side1=(1, 0), side2=(0, 1))
    return LoopSpec(LoopKind.CSV, csv="waypoints.csv", close=draw(st.booleans()))


@st.composite
def entry_sources(draw):
    kind = draw(st.sampled_from(["sampled", "given", "grid"]))
    if kind == "sampled":
        return SampledEntries(draw(st.integers(1, MAX_SAMPLES)), draw(st.integers(0, 2**63)))
    if kind == "grid":
        return GridEntries(draw(st.floats(1e-3, 360)))
    rows, cols = draw(st.integers(1, 4)), draw(st.integers(1, 7))
    values = draw(st.lists(finite, min_size=rows * cols, max_size=rows * cols))
    return GivenEntries(np.array(values).reshape(rows, cols))


@st.composite
def choices(draw) -> Choice:
    score = st.sampled_from(list(Score))
    variant = draw(st.sampled_from(list(Variant)))
    kind = draw(st.sampled_from(["all", "select", "optimize", "both"]))
    if kind == "all":
        return Choice()
    if kind == "select":
        return Choice.selecting(draw(score), draw(st.integers(1, 50)), variant)
    if kind == "optimize":
        return Choice.optimizing(draw(score), variant, draw(st.none() | st.integers(0, 9)))
    return Choice(
        select=draw(score),
        top=draw(st.none() | st.integers(1, 9)),
        optimize=draw(score),
        variant=variant,
        optimize_starts=draw(st.integers(1, 8)),
    )


@st.composite
def bands(draw) -> BandOptions:
    newton = NewtonOptions(
        tolerance=draw(st.floats(1e-12, 1e-6)),
        max_iterations=draw(st.integers(1, 300)),
        max_step=draw(st.none() | st.floats(0.01, 1.0)),
        joint_limits=draw(st.booleans()),
    )
    return BandOptions(
        tolerance=draw(st.floats(1e-6, 1e-2)),
        criterion=draw(st.sampled_from(list(Criterion))),
        newton=newton,
        max_nodes=draw(st.integers(3, 10_000)),
        points_per_segment=draw(st.integers(2, 64)),
        entry_tolerance=draw(st.floats(1e-6, 1e-1)),
    )


@st.composite
def timings(draw) -> TimingOptions | None:
    if draw(st.booleans()):
        return None
    limit = st.none() | positive | st.lists(positive, min_size=1, max_size=7).map(tuple)
    return TimingOptions(
        mode=draw(st.sampled_from(list(CycleMode))),
        acceleration=draw(limit),
        velocity=draw(limit),
        velocity_scale=draw(st.floats(0.01, 1.0)),
        grid_per_segment=draw(st.integers(2, 20)),
    )


@st.composite
def collision_specs(draw) -> CollisionSpec | None:
    if draw(st.booleans()):
        return None
    return CollisionSpec(
        obstacles=draw(st.none() | st.just("examples/table.yaml")),
        srdf=draw(st.none() | st.just("robot.srdf")),
        use_srdf=draw(st.booleans()),
        convex_hulls=draw(st.booleans()),
        options=CollisionOptions(
            step=draw(positive), margin=draw(st.floats(0, 0.1)), stop_at_contact=draw(st.booleans())
        ),
    )


@st.composite
def jobs(draw) -> SolveJob:
    timing = draw(timings())
    return SolveJob(
        arm=draw(arm_specs()),
        loop=draw(loop_specs()),
        q_start=draw(st.none() | st.lists(finite, min_size=1, max_size=7).map(tuple)),
        allow_unreachable=draw(st.booleans()),
        entries=draw(entry_sources()),
        choice=draw(choices()),
        band=draw(bands()),
        collisions=draw(collision_specs()),
        timing=timing,
        require_timing=draw(st.booleans()),
        rank_by=RankBy.LENGTH if timing is None else draw(st.sampled_from(list(RankBy))),
        score_all=draw(st.none() | st.sampled_from(list(Variant))),
        threads=draw(st.none() | st.integers(1, 64)),
    )


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(jobs())
def test_to_dict_from_dict_gives_an_equal_job(job):
    record = job.to_dict()
    text = json.dumps(record, allow_nan=False)  # plain JSON, no NaN
    back = SolveJob.from_dict(json.loads(text))
    assert back == job and hash(back) == hash(job)
    assert back.to_dict() == record


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(jobs())
def test_pickle_and_deepcopy_give_an_equal_job(job):
    for back in (pickle.loads(pickle.dumps(job)), copy.deepcopy(job)):
        assert back == job and hash(back) == hash(job)
        assert type(back.entries) is type(job.entries)


def test_given_entries_stay_read_only_through_pickle_and_deepcopy():
    job = SolveJob(PEND5, entries=GivenEntries(np.zeros((2, 5))))
    for back in (pickle.loads(pickle.dumps(job)), copy.deepcopy(job)):
        assert back == job
        with pytest.raises(ValueError, match="read-only"):
            back.entries.configurations[0, 0] = 1.0


def test_different_jobs_differ():
    a = SolveJob(PEND5, entries=SampledEntries(12, seed=1))
    assert a != SolveJob(PEND5, entries=SampledEntries(12, seed=2))
    assert a != SolveJob(PEND5, entries=SampledEntries(12, seed=1), timing=None)
    given_ = SolveJob(PEND5, entries=GivenEntries(np.zeros((1, 5))))
    other = SolveJob(PEND5, entries=GivenEntries(np.full((1, 5), 1e-300)))
    assert given_ != other


def test_given_entries_keep_every_bit_through_json():
    q = np.array([[0.1, 1 / 3, np.pi, -1e-300, 5e-324]])
    job = SolveJob(PEND5, entries=GivenEntries(q))
    back = SolveJob.from_dict(json.loads(json.dumps(job.to_dict())))
    assert isinstance(back.entries, GivenEntries)
    assert back.entries.configurations.tobytes() == job.entries.configurations.tobytes()


# --- records that are not jobs -------------------------------------------------------------
def test_from_dict_refuses_bad_records():
    record = SolveJob(PEND5).to_dict()
    with pytest.raises(ResultsFileError, match="not a job record"):
        SolveJob.from_dict([])  # type: ignore[arg-type]
    with pytest.raises(ResultsFileError, match="unknown kind"):
        SolveJob.from_dict({**record, "entries": {"kind": "random", "count": 3}})
    with pytest.raises(ResultsFileError, match="unknown key 'colour'"):
        SolveJob.from_dict({**record, "colour": "red"})
    with pytest.raises(ResultsFileError, match=r"job\.threads"):
        SolveJob.from_dict({**record, "threads": "many"})


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"entries": {"kind": "sampled", "count": 0, "seed": 0}}, r"job\.entries.*entry count"),
        ({"entries": {"kind": "given"}}, "lacks 'configurations'"),
        ({"entries": {"kind": "given", "configurations": [[1.0, None]]}}, "not finite"),
        ({"entries": {"kind": "given", "configurations": "abc"}}, r"job\.entries"),
        ({"rank_by": "speed"}, r"job\.rank_by.*length, time"),
        ({"band": {"tolerance": -1.0}}, r"job\.band.*tolerance"),
        ({"choice": {"select": "lhat", "top": 0}}, r"job\.choice.*top"),
        ({"timing": {"mode": "stop", "velocity_scale": 2.0}}, r"job\.timing"),
    ],
)
def test_from_dict_names_values_the_parts_refuse(change, message):
    """A record whose values a part refuses is not a job record: ResultsFileError, never the
    part's own InvalidOptionError, ValueError or KeyError."""
    record = {**SolveJob(PEND5).to_dict(), **change}
    with pytest.raises(ResultsFileError, match=message):
        SolveJob.from_dict(record)


# --- files ----------------------------------------------------------------------------------
def test_construction_does_not_read_files(tmp_path):
    SolveJob(
        ArmSpec(urdf=str(tmp_path / "missing.urdf")),
        loop=LoopSpec(LoopKind.CSV, csv=str(tmp_path / "missing.csv")),
        collisions=CollisionSpec(obstacles=str(tmp_path / "missing.yaml")),
    )


def test_check_files_names_a_missing_urdf(tmp_path):
    path = tmp_path / "gone.urdf"
    with pytest.raises(UrdfNotFoundError, match="gone.urdf"):
        SolveJob(ArmSpec(urdf=str(path))).check_files()
    with pytest.raises(UrdfNotFoundError, match="is a directory"):
        SolveJob(ArmSpec(urdf=str(tmp_path))).check_files()


def test_check_files_names_a_missing_csv(tmp_path):
    job = SolveJob(PEND5, loop=LoopSpec(LoopKind.CSV, csv=str(tmp_path / "path.csv")))
    with pytest.raises(InvalidLoopError, match="path.csv"):
        job.check_files()


def test_check_files_names_a_missing_scene(tmp_path):
    job = SolveJob(PEND5, collisions=CollisionSpec(obstacles=str(tmp_path / "scene.yaml")))
    with pytest.raises(SceneFileError, match="scene.yaml"):
        job.check_files()


def test_check_files_passes_on_present_files(tmp_path):
    csv = tmp_path / "square.csv"
    csv.write_text("x,y\n3.5,0.1\n3.5,0.2\n3.4,0.2\n3.5,0.1\n")
    SolveJob(
        PEND5,
        loop=LoopSpec(LoopKind.CSV, csv=str(csv)),
        collisions=CollisionSpec(obstacles="examples/table.yaml"),
    ).check_files()
