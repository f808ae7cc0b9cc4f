"""The study's sweep: one *unit* per (task, R), run on any executor, resumable.

A unit samples the entry configurations of the task's arm on the self-motion manifold of
x(0), scores every entry (at q0, q_m and the coarse band), solves every loop, optimises the
score over the manifold from the best-scored entries, and records the time of each step.
Units run on any ``concurrent.futures.Executor`` (a process pool by default, a Dask cluster
through ``distributed.Client(...).get_executor()``); each finished unit is written to
``<out>/units/`` atomically, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .._io import from_json_array, from_json_float, write_json_atomic, write_text_atomic
from .._values import ArrayValue
from ..errors import RikError
from ..kinematics import Arm
from ..scores import Score, ScoreTimings, Variant, combine, entry_scores, optimize_entry
from ..solver import (
    Backend,
    BandOptions,
    Problem,
    StopReason,
    pendulum_grid,
    sample_entry_configurations,
    solve,
    solve_each,
    use_threads,
)
from ..timing import TimingOptions, time_loop
from .tasks import CustomTask, StudyTask, resolve_task

#: The paper's R for the scatter plot and the posture figure (Fig. 2 and 3).
SCATTER_R = {1: 0.2, 2: 0.2, 3: 0.5, 4: 0.3, 5: 0.3, 0: 3.5}


@dataclass(frozen=True)
class StudyOptions:
    """Options of the study.

    Attributes:
        band: elastic-band options (default: joint limits ignored, as in the paper).
        pend3_grid_deg: grid step [deg] of pend3's first joint (Tasks 1 and 2); 2 deg gives
            152 entries at x(0) = (2, 0.1), the paper's "150".
        pend5_grid_deg: grid step [deg] of pend5's first three joints (Task 3, Table 1);
            22.5 deg gives 618 entries at (3.5, 0.1), the paper's "about 600".
        arm22_samples: random entries of arm22 (Tasks 4 and 5; the paper gives no count).
        seed: seed of arm22's sampling.
        top_k: the k of "solve the best k by score" in the regret table.
        optimize_score, optimize_variant: the score the optimiser minimises over the
            self-motion manifold, from the ``optimize_starts`` best-scored entries.
        backend: ``native`` (C++) or ``python`` (the reference) for solving and scoring.
        timing: time every converged loop's cycle with these options (cycle time T [s] per
            candidate; about 12 ms per loop); None (the default) leaves T out.
    """

    band: BandOptions = field(default_factory=lambda: BandOptions().without_limits())
    pend3_grid_deg: float = 2.0
    pend5_grid_deg: float = 22.5
    arm22_samples: int = 300
    seed: int = 0
    top_k: tuple[int, ...] = (1, 5)
    optimize_score: Score = Score.LHAT
    optimize_variant: Variant = Variant.BAND
    optimize_starts: int = 3
    backend: Backend = Backend.NATIVE
    timing: TimingOptions | None = None


@dataclass(frozen=True, eq=False)
class UnitResult(ArrayValue):
    """Everything measured for one (task, R).

    Attributes:
        task: task number (0 = Table 1, 1..5 the paper's, 100 on custom).
        R: the task's parameter [m].
        q0: entry configurations (N, nq).
        q_m: first band steps (N, nq).
        status: stop reason of each loop (``rejected: why`` for a rejected entry).
        length_deg: L of each loop [deg] (NaN unless converged).
        scores_q0: scores at q0 (N, 5), columns in :class:`~rik_pin.scores.Score` order.
        scores_qm: scores at q_m (N, 5).
        scores_band: scores at the coarse band's two half-way nodes (2, N, 5).
        solve_seconds: time to solve each loop [s].
        timings: time of the batched scoring steps [s].
        optimized_q0: entry found by minimising the study's score over the manifold.
        optimized_length_deg: L of its loop [deg] (NaN unless converged).
        optimize_seconds: time of the optimisation and of solving its loop [s].
        cycle_time: time-optimal cycle time T of each loop [s] (NaN unless converged and
            timed); None if the unit was run without timing.
    """

    task: int
    R: float
    q0: np.ndarray
    q_m: np.ndarray
    status: tuple[str, ...]
    length_deg: np.ndarray
    scores_q0: np.ndarray
    scores_qm: np.ndarray
    scores_band: np.ndarray
    solve_seconds: np.ndarray
    timings: ScoreTimings
    optimized_q0: np.ndarray
    optimized_length_deg: float
    optimize_seconds: float
    cycle_time: np.ndarray | None = None

    @property
    def key(self) -> str:
        """File stem of this unit."""
        return unit_key(self.task, self.R)

    @property
    def converged(self) -> np.ndarray:
        """Mask of converged loops."""
        return np.array([s == StopReason.CONVERGED.value for s in self.status], dtype=bool)

    def scores(self, variant: Variant | str) -> np.ndarray:
        """Scores (N, 5) of ``variant``."""
        return combine(variant, self.scores_q0, self.scores_qm, self.scores_band)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy (times flat, as unit files have always held them)."""
        return {
            "task": self.task,
            "R": self.R,
            "q0": self.q0,
            "q_m": self.q_m,
            "status": list(self.status),
            "length_deg": self.length_deg,
            "scores_q0": self.scores_q0,
            "scores_qm": self.scores_qm,
            "scores_band": self.scores_band,
            "solve_seconds": self.solve_seconds,
            "score_seconds": self.timings.scores,
            "qm_seconds": self.timings.first_steps,
            "band_seconds": self.timings.band_steps,
            "optimized_q0": self.optimized_q0,
            "optimized_length_deg": self.optimized_length_deg,
            "optimize_seconds": self.optimize_seconds,
            "cycle_time": self.cycle_time,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> UnitResult:
        """Inverse of :meth:`to_dict` (null is read back as NaN)."""
        return cls(
            task=int(data["task"]),
            R=float(data["R"]),
            q0=from_json_array(data["q0"]),
            q_m=from_json_array(data["q_m"]),
            status=tuple(data["status"]),
            length_deg=from_json_array(data["length_deg"]),
            scores_q0=from_json_array(data["scores_q0"]),
            scores_qm=from_json_array(data["scores_qm"]),
            scores_band=from_json_array(data["scores_band"]),
            solve_seconds=from_json_array(data["solve_seconds"]),
            timings=ScoreTimings(
                float(data["score_seconds"]), float(data["qm_seconds"]), float(data["band_seconds"])
            ),
            optimized_q0=from_json_array(data["optimized_q0"]),
            optimized_length_deg=from_json_float(data["optimized_length_deg"]),
            optimize_seconds=float(data["optimize_seconds"]),
            cycle_time=None
            if data.get("cycle_time") is None
            else from_json_array(data["cycle_time"]),
        )


def unit_key(task: int, R: float) -> str:
    """File stem of a unit, e.g. ``task3_R0.500``."""
    return f"task{task}_R{R:.3f}"


def study_entries(task: StudyTask, arm: Arm, x0: np.ndarray, options: StudyOptions) -> np.ndarray:
    """Entry configurations of a task: the pendulum grid, or random samples (arm22, others)."""
    if isinstance(task, CustomTask):
        rng = np.random.default_rng([task.seed, int(round(1e6 * float(np.sum(x0[:3]))) % 2**31)])
        return sample_entry_configurations(arm, x0, task.samples, rng).configurations
    if task.arm == "pend3":
        return pendulum_grid(arm, x0, options.pend3_grid_deg)
    if task.arm == "pend5":
        return pendulum_grid(arm, x0, options.pend5_grid_deg)
    rng = np.random.default_rng([options.seed, task.number, int(round(1000 * x0.sum()))])
    return sample_entry_configurations(arm, x0, options.arm22_samples, rng).configurations


def run_unit(
    task: int | StudyTask,
    R: float,
    options: StudyOptions = StudyOptions(),  # noqa: B008 - frozen, immutable
) -> UnitResult:
    """Sample, score and solve one (task, R); picklable, so it runs in any executor.

    ``task`` is a paper task number (1..5, 0 for Table 1) or a :class:`CustomTask`. The
    native calls of a unit run on one thread: the sweep runs one unit per core.
    """
    with use_threads(1):
        return _run_unit(resolve_task(task), R, options)


def _run_unit(task: StudyTask, R: float, options: StudyOptions) -> UnitResult:
    arm = task.spec.build()
    loop = task.loop(R, arm)
    q0 = study_entries(task, arm, loop.start, options)
    # warm-up: one-time costs of a fresh process are not timed
    entry_scores(arm, loop, q0[:2], Variant.BAND, options.band, backend=options.backend)
    scores = entry_scores(arm, loop, q0, Variant.BAND, options.band, backend=options.backend)
    assert scores.q_m is not None and scores.at_qm is not None and scores.at_band is not None
    length = np.full(len(q0), np.nan)
    solve_seconds = np.zeros(len(q0))
    status = []
    cycle_time = None if options.timing is None else np.full(len(q0), np.nan)
    for i, (result, seconds) in enumerate(
        solve_each(Problem(arm, loop, options.band), q0, options.backend)
    ):
        solve_seconds[i] = seconds
        if cycle_time is not None and options.timing is not None and result.converged:
            try:
                timed = time_loop(arm, loop, result, options.timing, options.band, options.backend)
                cycle_time[i] = timed.duration
            except RikError:  # a loop that cannot be timed keeps NaN
                pass
        if result.status is StopReason.REJECTED:
            status.append(f"rejected: {result.message}")
        else:
            status.append(result.status.value)
        if result.converged:
            length[i] = result.length_deg
    ranked = scores.column(options.optimize_score, options.optimize_variant)
    order = np.argsort(np.where(np.isfinite(ranked), ranked, np.inf))
    begin = time.perf_counter()
    optimized = optimize_entry(
        arm, loop, q0[order[: options.optimize_starts]], options.optimize_score,
        options.optimize_variant, options.band, backend=options.backend,
    )  # fmt: skip
    optimized_loop = solve(arm, loop, optimized.q0, options.band, options.backend)
    optimize_seconds = time.perf_counter() - begin
    return UnitResult(
        task=task.number,
        R=float(R),
        q0=q0,
        q_m=scores.q_m,
        status=tuple(status),
        length_deg=length,
        scores_q0=scores.at_q0,
        scores_qm=scores.at_qm,
        scores_band=scores.at_band,
        solve_seconds=solve_seconds,
        timings=scores.timings,
        optimized_q0=optimized.q0,
        optimized_length_deg=(
            optimized_loop.length_deg if optimized_loop.converged else float("nan")
        ),
        optimize_seconds=optimize_seconds,
        cycle_time=cycle_time,
    )


def task_number(task: int | StudyTask) -> int:
    """The number of a task (or of a task number)."""
    return task if isinstance(task, int) else task.number


def study_units(tasks: Iterable[int | StudyTask]) -> list[tuple[int | StudyTask, float]]:
    """Every (task, R) of the given tasks (numbers or task objects), in order."""
    return [(task, R) for task in tasks for R in resolve_task(task).r_values]


def load_unit(path: str | Path) -> UnitResult:
    """Read one unit file."""
    return UnitResult.from_dict(json.loads(Path(path).read_text()))


def run_sweep(
    units: Sequence[tuple[int | StudyTask, float]],
    out_dir: str | Path,
    executor: Executor | None = None,
    jobs: int = 2,
    options: StudyOptions = StudyOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = True,
) -> list[UnitResult]:
    """Run every unit not already in ``<out_dir>/units/``, on ``executor`` or a process pool.

    A unit that raises is recorded in ``<out_dir>/units/<key>.error.txt`` and the sweep goes
    on; re-running the sweep retries it and skips every finished unit.
    """
    unit_dir = Path(out_dir) / "units"
    unit_dir.mkdir(parents=True, exist_ok=True)
    results: dict[str, UnitResult] = {}
    todo = []
    for task, R in units:
        path = unit_dir / f"{unit_key(task_number(task), R)}.json"
        try:
            unit = load_unit(path)
        except (FileNotFoundError, KeyError, ValueError):  # missing, or from an older schema
            todo.append((task, R))
            continue
        if options.timing is not None and unit.cycle_time is None:  # run before timing
            todo.append((task, R))
        else:
            results[path.stem] = unit
    pool = ProcessPoolExecutor(max_workers=jobs) if executor is None and todo else None
    runner = executor or pool
    try:
        futures: dict[Future[UnitResult], tuple[int | StudyTask, float]] = {}
        if runner is not None:
            futures = {runner.submit(run_unit, task, R, options): (task, R) for task, R in todo}
        bar = tqdm(total=len(units), initial=len(results), desc="study units", unit="unit",
                   disable=not progress)  # fmt: skip
        for future in as_completed(futures):
            task, R = futures[future]
            key = unit_key(task_number(task), R)
            try:
                unit = future.result()
            except Exception as exc:  # noqa: BLE001 - any failure of one unit is recorded
                write_text_atomic(unit_dir / f"{key}.error.txt", f"{type(exc).__name__}: {exc}\n")
                bar.update(1)
                continue
            write_json_atomic(unit_dir / f"{key}.json", unit.to_dict())
            (unit_dir / f"{key}.error.txt").unlink(missing_ok=True)
            results[key] = unit
            bar.update(1)
        bar.close()
    finally:
        if pool is not None:
            pool.shutdown()
    keys = [unit_key(task_number(t), R) for t, R in units]
    return [results[key] for key in keys if key in results]
