"""One study unit, its unit file (through the production writer), and resumable sweeps."""

import dataclasses
import json
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from conftest import ROOT
from rik_pin._io import write_json_atomic
from rik_pin.collision import CollisionSpec
from rik_pin.kinematics import ArmSpec
from rik_pin.scores import Score
from rik_pin.study import (
    CustomTask,
    StudyOptions,
    UnitResult,
    correlations,
    load_unit,
    paper_task,
    run_sweep,
    run_unit,
    unit_key,
)
from rik_pin.study.runner import COST_METHOD


def test_unit_records_every_candidate(unit_task1):
    unit = unit_task1
    n = len(unit.q0)
    assert n > 20
    assert unit.task == 1 and unit.R == 0.1 and unit.key == "task1_R0.100"
    assert unit.scores_q0.shape == unit.scores_qm.shape == (n, len(Score))
    assert unit.scores_band.shape == (2, n, len(Score))
    assert unit.q_m.shape == unit.q0.shape and len(unit.status) == n
    assert unit.converged.all()
    assert np.all(unit.length_deg > 0)
    assert np.all(unit.solve_seconds > 0) and unit.timings.first_steps > 0
    assert np.isfinite(unit.optimized_length_deg) and unit.optimize_seconds > 0
    # the optimiser starts from the best-scored entries: its loop is no longer than theirs
    assert unit.optimized_length_deg <= np.max(unit.length_deg)


def test_entries_lie_on_the_self_motion_manifold_of_x0(unit_task1):
    task = paper_task(1)
    arm = task.spec.build()
    start = task.loop(0.1).start
    np.testing.assert_allclose(arm.fk_batch(unit_task1.q0), np.tile(start, (len(unit_task1.q0), 1)))


def test_task1_coarse_grid_gives_finite_correlations(unit_task1):
    rows = correlations(unit_task1)
    assert len(rows) == 3 * len(Score)  # every score, every variant
    for row in rows:
        assert math.isfinite(row.pearson) and math.isfinite(row.spearman), row
        assert -1.0 <= row.pearson <= 1.0 and -1.0 <= row.spearman <= 1.0
        assert row.count == int(unit_task1.converged.sum())


def test_custom_task_on_ur5_runs(ur5_task, unit_ur5):
    unit = unit_ur5
    assert unit.task == 100 and unit.R == 0.05 and unit.key == "task100_R0.050"
    assert len(unit.q0) == 25 and unit.converged.sum() >= 20
    arm = ur5_task.spec.build()
    start = ur5_task.loop(0.05, arm).start
    np.testing.assert_allclose(arm.fk_batch(unit.q0), np.tile(start, (25, 1)), atol=1e-6)
    assert np.all(np.isfinite(unit.length_deg[unit.converged]))
    assert np.all(np.isnan(unit.length_deg[~unit.converged]))


# --- unit files -----------------------------------------------------------------------------


def with_gaps(unit: UnitResult) -> UnitResult:
    """The unit with a rejected entry, a NaN score and a failed optimum: NaN in every kind."""
    length = unit.length_deg.copy()
    length[1] = np.nan
    scores = unit.scores_q0.copy()
    scores[2, Score.E2.column] = np.nan
    band = unit.scores_band.copy()
    band[0, 3, Score.LHAT.column] = np.nan
    q_m = unit.q_m.copy()
    q_m[1] = np.nan
    status = list(unit.status)
    status[1] = "rejected: entry 1.5 m from the loop start"
    return dataclasses.replace(
        unit,
        length_deg=length,
        scores_q0=scores,
        scores_band=band,
        q_m=q_m,
        status=tuple(status),
        optimized_length_deg=float("nan"),
    )


def test_unit_file_round_trips_nan_as_null(unit_task1, tmp_path):
    unit = with_gaps(unit_task1)
    path = write_json_atomic(tmp_path / f"{unit.key}.json", unit.to_dict())
    text = path.read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)  # strict JSON: NaN is written as null
    assert data["length_deg"][1] is None and data["optimized_length_deg"] is None
    assert data["scores_q0"][2][Score.E2.column] is None
    assert data["q_m"][1] == [None] * unit.q0.shape[1]
    back = load_unit(path)
    assert back == unit  # value equality: arrays by content, NaN equals NaN
    assert np.isnan(back.length_deg[1]) and np.isnan(back.optimized_length_deg)
    assert np.isnan(back.scores_q0[2, Score.E2.column]) and np.isnan(
        back.scores_band[0, 3, Score.LHAT.column]
    )
    np.testing.assert_array_equal(back.length_deg, unit.length_deg)
    np.testing.assert_array_equal(back.scores_band, unit.scores_band)
    assert back.status == unit.status and not back.converged[1]
    assert back.timings == unit.timings
    assert back.q0.dtype == np.float64 and back.q0.shape == unit.q0.shape


def test_unit_with_no_gaps_round_trips_exactly(unit_task1, tmp_path):
    path = write_json_atomic(tmp_path / "unit.json", unit_task1.to_dict())
    back = load_unit(path)
    assert back == unit_task1
    np.testing.assert_array_equal(back.q0, unit_task1.q0)  # repr of floats is exact


# --- sweeps ---------------------------------------------------------------------------------


class CountingPool(ThreadPoolExecutor):
    """A thread pool that records the (task, R) of every unit it is asked to run."""

    def __init__(self):
        super().__init__(max_workers=1)
        self.submitted = []

    def submit(self, fn, *args, **kwargs):
        self.submitted.append(args[:2])
        return super().submit(fn, *args, **kwargs)


def test_sweep_resumes_without_recomputing_and_records_failures(tmp_path, small_options):
    units = [(1, 0.1), (99, 0.1)]  # task 99 does not exist: recorded, the sweep goes on
    with CountingPool() as pool:
        results = run_sweep(units, tmp_path, executor=pool, options=small_options, progress=False)
    assert pool.submitted == units
    assert [r.key for r in results] == [unit_key(1, 0.1)]
    error = (tmp_path / "units" / f"{unit_key(99, 0.1)}.error.txt").read_text()
    assert "unknown paper task 99" in error and "valid choices" in error
    saved = tmp_path / "units" / f"{unit_key(1, 0.1)}.json"
    stamp = saved.stat().st_mtime_ns

    with CountingPool() as pool:
        again = run_sweep(units, tmp_path, executor=pool, options=small_options, progress=False)
    assert pool.submitted == [(99, 0.1)], "a finished unit was run again"
    assert saved.stat().st_mtime_ns == stamp
    assert again == results  # the finished unit is read back from its file, unchanged


def test_sweep_writes_each_unit_file_through_the_writer(tmp_path, small_options):
    [unit] = run_sweep([(1, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)
    files = sorted(p.name for p in (tmp_path / "units").iterdir())
    assert files == [f"{unit.key}.json"]  # no temporary files left behind
    assert load_unit(tmp_path / "units" / files[0]) == unit


@pytest.mark.parametrize(
    "content", ['{"task": 1, "R": 0.1}', '{"task": 1, "R": 0.1, "q0": [[0.1', "not json"]
)
def test_sweep_recomputes_a_broken_or_outdated_unit_file(tmp_path, small_options, content):
    path = tmp_path / "units" / f"{unit_key(1, 0.1)}.json"
    path.parent.mkdir(parents=True)
    path.write_text(content)
    with CountingPool() as pool:
        [unit] = run_sweep(
            [(1, 0.1)], tmp_path, executor=pool, options=small_options, progress=False
        )
    assert pool.submitted == [(1, 0.1)]
    assert load_unit(path) == unit


def test_failed_unit_is_retried_and_its_error_file_removed(tmp_path, small_options):
    error = tmp_path / "units" / f"{unit_key(1, 0.1)}.error.txt"
    error.parent.mkdir(parents=True)
    error.write_text("RuntimeError: an earlier failure\n")
    [unit] = run_sweep([(1, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)
    assert unit.key == unit_key(1, 0.1)
    assert not error.exists()


def _table(units):
    return [(u.task, u.R, u.status, u.length_deg.tolist(), u.scores_q0.tolist()) for u in units]


def test_process_pool_and_dask_give_the_same_table(tmp_path, small_options):
    import distributed  # the test extra installs it: no silent skip

    units = [(1, 0.1), (4, 0.2)]
    local = run_sweep(units, tmp_path / "pool", jobs=2, options=small_options, progress=False)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run_sweep(
            units,
            tmp_path / "dask",
            executor=client.get_executor(),
            options=small_options,
            progress=False,
        )
    assert [u.key for u in local] == [unit_key(1, 0.1), unit_key(4, 0.2)]
    assert _table(local) == _table(dask)


def test_a_unit_of_other_parameters_is_not_reused(tmp_path, small_options):
    from dataclasses import replace

    from rik_pin.errors import StudyFolderError

    [first] = run_sweep([(1, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)
    other = replace(small_options, pend3_grid_deg=small_options.pend3_grid_deg * 2)
    with CountingPool() as pool, pytest.raises(StudyFolderError, match="pend3_grid_deg differ"):
        run_sweep([(1, 0.1)], tmp_path, executor=pool, options=other, progress=False)
    assert pool.submitted == [], "a unit ran although the folder was refused"
    assert load_unit(tmp_path / "units" / f"{first.key}.json") == first  # left as it was
    with CountingPool() as pool:
        [again] = run_sweep(
            [(1, 0.1)], tmp_path, executor=pool, options=other, progress=False, force=True
        )
    assert pool.submitted == [(1, 0.1)]
    assert len(again.q0) != len(first.q0)  # a coarser grid: fewer entries
    stored = json.loads((tmp_path / "units" / f"{again.key}.json").read_text())
    assert stored["parameters"]["options"]["pend3_grid_deg"] == other.pend3_grid_deg


def test_a_custom_task_of_another_arm_is_not_reused(tmp_path, small_options):
    from rik_pin.errors import StudyFolderError
    from rik_pin.kinematics import ArmSpec
    from rik_pin.study import CustomTask

    pend5 = CustomTask(ArmSpec(robot="pend5"), kind="line", r_values=(0.1,), samples=3)
    pend3 = CustomTask(ArmSpec(robot="pend3"), kind="line", r_values=(0.1,), samples=3)
    run_sweep([(pend5, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)
    with pytest.raises(StudyFolderError, match=r"task\.spec\.robot"):
        run_sweep([(pend3, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)


def test_unit_files_without_parameters_are_refused_unless_forced(tmp_path, small_options):
    from rik_pin.errors import StudyFolderError

    [unit] = run_sweep([(1, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)
    path = tmp_path / "units" / f"{unit.key}.json"
    write_json_atomic(path, unit.to_dict())  # as an older release wrote it
    with pytest.raises(StudyFolderError, match="no parameters recorded"):
        run_sweep([(1, 0.1)], tmp_path, jobs=1, options=small_options, progress=False)
    [again] = run_sweep(
        [(1, 0.1)], tmp_path, jobs=1, options=small_options, progress=False, force=True
    )
    np.testing.assert_array_equal(again.q0, unit.q0)  # the same unit, computed again
    np.testing.assert_array_equal(again.length_deg, unit.length_deg)
    assert "parameters" in json.loads(path.read_text())


def test_failed_units_are_listed_with_their_cause(tmp_path, small_options):
    from rik_pin.study import failed_units, write_outputs

    units = [(1, 0.1), (99, 0.1)]
    results = run_sweep(units, tmp_path, jobs=1, options=small_options, progress=False)
    failed = failed_units(units, tmp_path)
    assert list(failed) == [unit_key(99, 0.1)]
    assert "UnknownChoiceError: unknown paper task 99" in failed[unit_key(99, 0.1)]
    report = write_outputs(results, tmp_path, failed=failed).read_text()
    assert "**1 units failed" in report and f"`{unit_key(99, 0.1)}`: UnknownChoiceError" in report
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failed_units"] == failed


def test_a_unit_with_collision_checks_sets_colliding_loops_aside():
    task = CustomTask(ArmSpec(robot="panda"), r_values=(0.1,), samples=24, seed=0)
    spec = CollisionSpec(obstacles=str(ROOT / "examples" / "table.yaml"))
    unit = run_unit(task, 0.1, StudyOptions(collisions=spec))
    plain = run_unit(task, 0.1, StudyOptions())
    assert np.array_equal(unit.q0, plain.q0)  # the same entries, only the statuses differ
    collided = unit.collided
    assert collided.any() and not plain.collided.any()
    assert np.isnan(unit.length_deg[collided]).all()
    early = [s for s in unit.status if s.startswith("collision: pre-check")]
    assert early and all(" collide at q" in s for s in early)
    pre = np.array([s.startswith("collision: pre-check") for s in unit.status])
    assert (unit.solve_seconds[pre] == 0).all()  # rejected before solving
    # a loop free of collisions is the same loop either way
    same = ~collided & plain.converged
    np.testing.assert_array_equal(unit.length_deg[same], plain.length_deg[same])


def test_the_collision_checks_are_part_of_a_units_parameters():
    from rik_pin.study import fingerprint, unit_parameters

    spec = CollisionSpec(obstacles=str(ROOT / "examples" / "table.yaml"))
    plain = unit_parameters(1, 0.1, StudyOptions())
    checked = unit_parameters(1, 0.1, StudyOptions(collisions=spec))
    assert fingerprint(plain) != fingerprint(checked)
    assert checked["options"]["collisions"]["obstacles"].endswith("table.yaml")
    assert fingerprint(plain) == fingerprint(unit_parameters(1, 0.1, StudyOptions()))


def test_cost_side_is_cpu_time_of_the_core_measured_once(monkeypatch, small_options):
    """A unit's scoring seconds are the job's one scoring call (after a warm-up that is not
    timed), by the CPU clock; each loop's seconds are its thread's CPU time in the core, so
    together they are within the process's CPU time for the unit."""
    import time

    import rik_pin.job.run as run_module
    from rik_pin.scores import entry_scores
    from rik_pin.solver import Clock

    calls = []

    def scored(*args, clock=Clock.WALL, **kwargs):
        result = entry_scores(*args, clock=clock, **kwargs)
        calls.append((clock, len(args[2]), result.timings))
        return result

    monkeypatch.setattr(run_module, "entry_scores", scored)
    begin = time.process_time()
    unit = run_unit(1, 0.1, small_options)
    spent = time.process_time() - begin
    assert [(clock, n) for clock, n, _ in calls] == [(Clock.CPU, len(unit.q0))]
    assert unit.timings == calls[0][2]
    assert runner_module_clock(small_options, unit) is Clock.CPU
    assert unit.cost_method == COST_METHOD and "CPU" in unit.cost_method
    assert np.all(unit.solve_seconds > 0)
    assert unit.solve_seconds.sum() + unit.timings.total("band") < spent


def runner_module_clock(options, unit):
    import rik_pin.study.runner as runner_module

    return runner_module.unit_job(paper_task(1), 0.1, options, unit.q0).clock


def test_a_unit_file_without_a_cost_method_keeps_its_totals(unit_task1, tmp_path):
    """Old unit files held the scores at one set of nodes and the Newton runs alone."""
    from rik_pin.study.runner import LEGACY_COST_METHOD

    data = unit_task1.to_dict()
    del data["cost_method"]
    data |= {"score_seconds": 1.0, "qm_seconds": 10.0, "band_seconds": 100.0}
    back = UnitResult.from_dict(json.loads(json.dumps(data, default=list)))
    assert back.cost_method == LEGACY_COST_METHOD
    assert back.timings.total("q0") == 1.0
    assert back.timings.total("0m") == 2 * 1.0 + 10.0  # the old totals
    assert back.timings.total("band") == 4 * 1.0 + 10.0 + 100.0
