"""The study's sweep: one *unit* per (task, R), run on any executor, resumable.

A unit samples the entry configurations of the task's arm on the self-motion manifold of
x(0), scores every entry (at q0, q_m and the coarse band), solves every loop, optimises the
score over the manifold from the best-scored entries, and records the time of each step.
Units run on any ``concurrent.futures.Executor`` (a process pool by default, a Dask cluster
through ``distributed.Client(...).get_executor()``); each finished unit is written to
``<out>/units/`` atomically, so an interrupted sweep resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import json
import signal
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .._io import from_json_array, from_json_float, write_json_atomic, write_text_atomic
from .._values import ArrayValue
from .._version import __version__
from ..collision import CollisionSpec
from ..errors import InvalidOptionError, OutputPathError, StudyFolderError
from ..job import OPTIMUM, Choice, GivenEntries, SolveJob, prepare_job, run_job
from ..kinematics import Arm
from ..scores import Score, ScoreTimings, Variant, combine, entry_scores
from ..solver import (
    MAX_GRID_HEADS,
    BandOptions,
    Clock,
    StopReason,
    pendulum_grid,
    sample_entry_configurations,
    use_threads,
)
from ..timing import TimingOptions
from .tasks import CustomTask, StudyTask, resolve_task

#: How the status of an entry the collision pre-check rejected begins (the job's reason,
#: :meth:`~rik_pin.collision.EntryPrecheck.reason`): its loop was never solved.
PRECHECK_STATUS = f"{StopReason.COLLISION.value}: pre-check:"

#: How a unit measures its cost side (written in its file and in the report). Both sides
#: are CPU time of the core on one thread, each measured once (a pause of the machine does
#: not count), and neither includes Python's per-call overhead.
COST_METHOD = (
    "CPU time on one thread, each measured once after a warm-up; scoring: the one native "
    "call that scores every entry with every variant, shared out by phase; solving: each "
    "loop's thread CPU time in the native core"
)

#: The method of a unit file written before the method was recorded.
LEGACY_COST_METHOD = "wall time on one thread, each step timed once"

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
        collisions: check every converged loop (and pre-check every entry at q0 and q_m)
            for collisions; colliding ones get the status ``collision: why`` and no length,
            so correlations, Table 1 and the regret count collision-free loops only.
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
    collisions: CollisionSpec | None = None
    timing: TimingOptions | None = None

    def __post_init__(self) -> None:
        for name, value in (("pend3_grid_deg", self.pend3_grid_deg),
                            ("pend5_grid_deg", self.pend5_grid_deg)):  # fmt: skip
            if not (np.isfinite(value) and 0 < value <= 360):
                raise InvalidOptionError(f"{name} must be in (0, 360] degrees, got {value}")
        heads = np.ceil(360.0 / self.pend5_grid_deg) ** 3  # pend5 grids its first 3 joints
        if heads > MAX_GRID_HEADS:
            raise InvalidOptionError(
                f"pend5_grid_deg = {self.pend5_grid_deg:g} gives {heads:.3g} grid points, more "
                f"than {MAX_GRID_HEADS:,}; choose at least {360 / MAX_GRID_HEADS ** (1 / 3):.3g}"
            )
        counts = {"arm22_samples": self.arm22_samples, "optimize_starts": self.optimize_starts}
        for name, count in counts.items():
            if count < 1:
                raise InvalidOptionError(f"{name} must be at least 1, got {count}")
        if self.seed < 0:
            raise InvalidOptionError(f"seed must be >= 0, got {self.seed}")
        if not self.top_k or min(self.top_k) < 1:
            raise InvalidOptionError(f"top_k must be positive integers, got {self.top_k}")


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
        solve_seconds: time to solve each loop [s] (by :attr:`cost_method`).
        timings: time of the batched scoring phases [s] (by :attr:`cost_method`).
        optimized_q0: entry found by minimising the study's score over the manifold.
        optimized_length_deg: L of its loop [deg] (NaN unless converged).
        optimize_seconds: time of the optimisation and of solving its loop [s].
        cycle_time: time-optimal cycle time T of each loop [s] (NaN unless converged and
            timed); None if the unit was run without timing.
        timing_messages: why a converged loop has no cycle time ("" where it has one or
            did not converge); None without timing.
        cost_method: how ``solve_seconds`` and ``timings`` were measured, in words.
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
    timing_messages: tuple[str, ...] | None = None
    cost_method: str = COST_METHOD

    @property
    def key(self) -> str:
        """File stem of this unit."""
        return unit_key(self.task, self.R)

    @property
    def converged(self) -> np.ndarray:
        """Mask of converged loops (collision-free ones, when collisions were checked).

        Read-only, computed once (the study's statistics ask for it thousands of times).
        """
        mask: np.ndarray | None = self.__dict__.get("_cached_converged")
        if mask is None:
            mask = np.array([s == StopReason.CONVERGED.value for s in self.status], dtype=bool)
            mask.flags.writeable = False
            self.__dict__["_cached_converged"] = mask
        return mask

    @property
    def prechecked(self) -> np.ndarray:
        """Mask of the entries the collision pre-check rejected at q0 or q_m: never solved."""
        return np.array([s.startswith(PRECHECK_STATUS) for s in self.status], dtype=bool)

    @property
    def solved(self) -> np.ndarray:
        """Mask of the entries whose loop was solved (not rejected before solving).

        Rejected before solving: by the collision pre-check (:attr:`prechecked`), or as an
        entry off the loop (status ``rejected: why``).
        """
        prefix = StopReason.REJECTED.value + ":"
        return ~self.prechecked & np.array([not s.startswith(prefix) for s in self.status], bool)

    @property
    def collided(self) -> np.ndarray:
        """Mask of the candidates a collision check set aside (along the loop or before)."""
        prefix = StopReason.COLLISION.value + ":"
        return np.array([s.startswith(prefix) for s in self.status], dtype=bool)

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
            "timing_messages": None if self.timing_messages is None else list(self.timing_messages),
            "cost_method": self.cost_method,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> UnitResult:
        """Inverse of :meth:`to_dict` (null is read back as NaN).

        A file without ``cost_method`` holds the old phase times (scores at one set of
        nodes; q_m's and the band's Newton runs without their scores): they are read as the
        phases of :class:`~rik_pin.scores.ScoreTimings`, with the same totals per variant.
        """
        scores, first, band = (
            float(data[k]) for k in ("score_seconds", "qm_seconds", "band_seconds")
        )
        method = data.get("cost_method")
        if method is None:
            method = LEGACY_COST_METHOD
            first, band = first + scores, band + 2 * scores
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
            timings=ScoreTimings(scores, first, band),
            optimized_q0=from_json_array(data["optimized_q0"]),
            optimized_length_deg=from_json_float(data["optimized_length_deg"]),
            optimize_seconds=float(data["optimize_seconds"]),
            cycle_time=None
            if data.get("cycle_time") is None
            else from_json_array(data["cycle_time"]),
            timing_messages=None
            if data.get("timing_messages") is None
            else tuple(str(m) for m in data["timing_messages"]),
            cost_method=str(method),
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


def unit_job(task: StudyTask, R: float, options: StudyOptions, entries: np.ndarray) -> SolveJob:
    """The job of one unit of the study.

    Every entry is scored (band variant) and solved one at a time (each loop's process CPU
    time kept: a pause of the machine does not count), the optimum of the study's score is
    solved too, collisions and timing as the options say; the loop is solved even where part
    of it is out of reach.
    """
    return SolveJob(
        arm=task.spec,
        loop=task.loop_spec(R),
        q_start=task.q_start if isinstance(task, CustomTask) else None,
        allow_unreachable=True,
        entries=GivenEntries(entries),
        choice=Choice(
            optimize=options.optimize_score,
            top=None,
            variant=options.optimize_variant,
            optimize_starts=options.optimize_starts,
        ),
        band=options.band,
        collisions=options.collisions,
        timing=options.timing,
        score_all=Variant.BAND,
        threads=1,
        clock=Clock.CPU,
    )


def _run_unit(task: StudyTask, R: float, options: StudyOptions) -> UnitResult:
    arm = task.spec.build()
    q0 = study_entries(task, arm, task.loop(R, arm).start, options)
    job = unit_job(task, R, options, q0)
    setup = prepare_job(job)
    # warm-up: one-time costs of a fresh process are not timed
    entry_scores(setup.arm, setup.loop, q0[:2], Variant.BAND, options.band)
    result = run_job(setup)
    scores = result.scores
    assert scores is not None and scores.q_m is not None
    assert scores.at_qm is not None and scores.at_band is not None
    timings = scores.timings  # the cost side, by the job's CPU clock
    count = len(q0)
    length = np.full(count, np.nan)
    solve_seconds = np.zeros(count)
    status = [""] * count
    cycle_time = None if options.timing is None else np.full(count, np.nan)
    timing_message = [""] * count
    optimized_length, optimize_seconds = float("nan"), 0.0
    for i, (entry, loop) in enumerate(zip(result.entry_index, result.candidates, strict=True)):
        if entry == OPTIMUM:
            assert result.optimum is not None
            optimized_length = loop.length_deg if loop.converged else float("nan")
            optimize_seconds = result.optimum.seconds + float(np.nan_to_num(result.loop_seconds[i]))
            continue
        if np.isfinite(result.loop_seconds[i]):
            solve_seconds[entry] = result.loop_seconds[i]
        if loop.status in (StopReason.REJECTED, StopReason.COLLISION):
            status[entry] = f"{loop.status.value}: {loop.message}"
        else:
            status[entry] = loop.status.value
        if loop.converged:
            length[entry] = loop.length_deg
        if cycle_time is not None:
            cycle_time[entry] = result.cycle_times[i]
            timing_message[entry] = result.timing_messages[i]
    assert result.optimum is not None
    return UnitResult(
        task=task.number,
        R=float(R),
        q0=result.entries,
        q_m=scores.q_m,
        status=tuple(status),
        length_deg=length,
        scores_q0=scores.at_q0,
        scores_qm=scores.at_qm,
        scores_band=scores.at_band,
        solve_seconds=solve_seconds,
        timings=timings,
        optimized_q0=result.optimum.q0,
        optimized_length_deg=optimized_length,
        optimize_seconds=optimize_seconds,
        cycle_time=cycle_time,
        timing_messages=None if cycle_time is None else tuple(timing_message),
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


def unit_parameters(task: int | StudyTask, R: float, options: StudyOptions) -> dict[str, Any]:
    """Everything a unit's result depends on: the task, R, the options and the code version.

    A paper task is its number (its definition is the code's); a custom task records its arm,
    loop and sampling. JSON-ready, with enums as their values.
    """
    definition: Any = task if isinstance(task, int) else _plain(asdict(task))
    return {
        "task": definition,
        "R": round(float(R), 9),
        "options": _plain(asdict(options)),
        "version": __version__,
    }


def _plain(value: Any) -> Any:
    """``value`` with enums as their values and tuples as lists (for JSON and comparison)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Enum):
        return value.value
    return value


def fingerprint(parameters: dict[str, Any]) -> str:
    """SHA-256 of the parameters' canonical JSON (sorted keys)."""
    text = json.dumps(parameters, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted names of the parameters that differ between two parameter records."""
    if isinstance(old, dict) and isinstance(new, dict):
        found: list[str] = []
        for key in sorted(set(old) | set(new)):
            found += _differences(old.get(key), new.get(key), f"{prefix}{key}.")
        return found
    return [] if old == new else [prefix.rstrip(".")]


def _stored_unit(
    path: Path, expected: dict[str, Any]
) -> tuple[UnitResult | None, list[str] | None]:
    """The unit in ``path`` if it holds these parameters; else None and what differs.

    A missing or unreadable file gives (None, None): the unit is simply run.
    """
    try:
        data = json.loads(path.read_text())
        unit = UnitResult.from_dict(data)
    except (FileNotFoundError, KeyError, ValueError, TypeError):
        return None, None
    stored = data.get("parameters")
    if stored is None:
        return None, ["(no parameters recorded)"]
    if data.get("fingerprint") != fingerprint(expected):
        differs = _differences(stored, expected)
        if differs == ["options.backend"] and stored["options"]["backend"] == "native":
            return unit, None  # recorded when the study could also run Python: the same run
        if all(name.startswith("options.timing") for name in differs):
            return None, None  # timing adds T to the same loops: run it again, no conflict
        return None, differs
    return unit, None


def failed_units(
    units: Sequence[tuple[int | StudyTask, float]], out_dir: str | Path
) -> dict[str, str]:
    """The units of ``units`` whose last run failed: unit key -> the recorded error."""
    unit_dir = Path(out_dir) / "units"
    failed = {}
    for task, R in units:
        key = unit_key(task_number(task), R)
        error = unit_dir / f"{key}.error.txt"
        if error.is_file() and not (unit_dir / f"{key}.json").is_file():
            failed[key] = error.read_text().strip()
    return failed


def _ignore_interrupts() -> None:
    """Worker initialiser: Ctrl-C is the parent's to handle (it cancels the pending units)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def worker_pool(processes: int) -> ProcessPoolExecutor:
    """A pool of ``processes`` worker processes that leave Ctrl-C to the parent.

    One pool can run a sweep's units and then draw its figures (its workers are warm:
    their imports are done). Shut it down with ``cancel_futures=True``.
    """
    return ProcessPoolExecutor(max_workers=processes, initializer=_ignore_interrupts)


def run_sweep(
    units: Sequence[tuple[int | StudyTask, float]],
    out_dir: str | Path,
    executor: Executor | None = None,
    jobs: int = 2,
    options: StudyOptions = StudyOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = True,
    force: bool = False,
) -> list[UnitResult]:
    """Run every unit not already in ``<out_dir>/units/``, on ``executor`` or a process pool.

    Each unit file records its parameters (:func:`unit_parameters`) and their fingerprint; a
    stored unit is reused only if they match (one that differs only in its timing options is
    run again without a conflict: timing adds T to the same loops). A unit that raises is
    recorded in ``<out_dir>/units/<key>.error.txt`` with its real cause and the sweep goes
    on; re-running the sweep retries it and skips every finished unit.

    Raises:
        StudyFolderError: the folder holds one of these units computed with other
            parameters (unless ``force``: then it is run again and replaced).
        InvalidOptionError: ``jobs`` < 1.
        OutputPathError: ``<out_dir>/units`` cannot be created (a read-only folder, ...).
    """
    if jobs < 1:
        raise InvalidOptionError(f"jobs must be at least 1, got {jobs}")
    unit_dir = Path(out_dir) / "units"
    try:
        unit_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # /proc, a read-only or immutable folder, a file on the way
        raise OutputPathError(
            f"{out_dir}: cannot create the study's folder {unit_dir} ({exc.strerror or exc})"
        ) from None
    results: dict[str, UnitResult] = {}
    todo = []
    conflicts: dict[str, list[str]] = {}
    for task, R in units:
        path = unit_dir / f"{unit_key(task_number(task), R)}.json"
        unit, differs = _stored_unit(path, unit_parameters(task, R, options))
        if unit is not None:  # its parameters, timing included, are these
            results[path.stem] = unit
            continue
        if differs is not None:
            conflicts[path.stem] = differs
        todo.append((task, R))
    if conflicts and not force:
        first, differs = next(iter(conflicts.items()))
        raise StudyFolderError(
            f"{out_dir} holds {len(conflicts)} units computed with other parameters "
            f"(e.g. {first}: {', '.join(differs[:4])} differ); write to another folder, or "
            "pass --force (force=True) to run them again and replace them"
        )
    pool = worker_pool(jobs) if executor is None and todo else None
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
            parameters = unit_parameters(task, R, options)
            record = unit.to_dict() | {
                "parameters": parameters,
                "fingerprint": fingerprint(parameters),
            }
            write_json_atomic(unit_dir / f"{key}.json", record, indent=None)  # large, compact
            (unit_dir / f"{key}.error.txt").unlink(missing_ok=True)
            results[key] = unit
            bar.update(1)
        bar.close()
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)  # on Ctrl-C: the running units end, no others
    keys = [unit_key(task_number(t), R) for t, R in units]
    return [results[key] for key in keys if key in results]
