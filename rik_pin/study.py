"""The paper's correlation study (Section 5), its Table 1, and the regret of choosing by score.

The sweep is a list of *units*, one per (task, R). A unit samples the entry configurations
of the task's arm on the self-motion manifold of x(0), solves every loop, scores every entry
at q0 and q_m, and records the time of each step. Units run on any
``concurrent.futures.Executor`` (a process pool by default, a Dask cluster through
``distributed.Client(...).get_executor()``); each finished unit is written to
``<out>/units/`` atomically, so an interrupted sweep resumes where it stopped.

Pearson and Spearman coefficients (``scipy.stats``) between L and each score are computed
over the converged loops of a unit.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy import stats
from tqdm.auto import tqdm

from .elastic_band import BandOptions, coarse_band_steps, first_band_steps, solve
from .errors import RikError
from .loops import XLoop
from .metrics import SCORES, VARIANTS, scores_at, variant_scores
from .results import write_json_atomic
from .robot import Arm
from .robots import ArmSpec, tool_loop
from .sampling import pendulum_grid, sample_entry_configurations
from .select import optimize_entry
from .tasks import PaperTask, paper_task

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

    """

    band: BandOptions = field(default_factory=lambda: BandOptions().without_limits())
    pend3_grid_deg: float = 2.0
    pend5_grid_deg: float = 22.5
    arm22_samples: int = 300
    seed: int = 0
    top_k: tuple[int, ...] = (1, 5)
    optimize_score: str = "lhat"
    optimize_variant: str = "band"
    optimize_starts: int = 3


@dataclass(frozen=True)
class UnitResult:
    """Everything measured for one (task, R).

    Attributes:
        task: paper task number (0 = Table 1).
        R: the task's parameter [m].
        q0: entry configurations (N, nq).
        q_m: first band steps (N, nq).
        status: stop reason of each loop.
        length_deg: L of each loop [deg] (NaN unless converged).
        scores_q0: scores at q0 (N, 5), columns :data:`~rik_pin.metrics.SCORES`.
        scores_qm: scores at q_m (N, 5).
        scores_band: scores at the coarse band's two half-way nodes (2, N, 5).
        solve_seconds: time to solve each loop [s].
        qm_seconds: time of the first band steps of all N entries, batched [s].
        band_seconds: time of the coarse band's two further steps, batched [s].
        score_seconds: time to score all N entries at q0, batched [s].
        optimized_q0: entry found by minimising ``optimize_score`` (0+m) over the manifold
            from the 3 best-scored entries.
        optimized_length_deg: L of its loop [deg] (NaN unless converged).
        optimize_seconds: time of the optimisation and of solving its loop [s].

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
    qm_seconds: float
    band_seconds: float
    score_seconds: float
    optimized_q0: np.ndarray
    optimized_length_deg: float
    optimize_seconds: float

    @property
    def key(self) -> str:
        """File stem of this unit."""
        return unit_key(self.task, self.R)

    @property
    def converged(self) -> np.ndarray:
        """Mask of converged loops."""
        return np.array([s == "converged" for s in self.status], dtype=bool)

    def scores(self, variant: str) -> np.ndarray:
        """Scores (N, 5) at q0 (``'q0'``), or the 0+m (``'0m'``) or band (``'band'``) means."""
        return variant_scores(self.scores_q0, self.scores_qm, self.scores_band, variant)

    def scoring_seconds(self, variant: str) -> float:
        """Time to score all N entries with ``variant`` [s] (band steps and SVDs included)."""
        if variant == "q0":
            return self.score_seconds
        if variant == "0m":
            return 2 * self.score_seconds + self.qm_seconds
        return 4 * self.score_seconds + self.qm_seconds + self.band_seconds

    def to_dict(self) -> dict:
        """JSON-ready copy."""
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
            "qm_seconds": self.qm_seconds,
            "band_seconds": self.band_seconds,
            "score_seconds": self.score_seconds,
            "optimized_q0": self.optimized_q0,
            "optimized_length_deg": self.optimized_length_deg,
            "optimize_seconds": self.optimize_seconds,
        }

    @classmethod
    def from_dict(cls, data: dict) -> UnitResult:
        """Inverse of :meth:`to_dict` (null is read back as NaN)."""

        def array(name: str) -> np.ndarray:
            return np.array(data[name], dtype=float)

        return cls(
            task=int(data["task"]),
            R=float(data["R"]),
            q0=array("q0"),
            q_m=array("q_m"),
            status=tuple(data["status"]),
            length_deg=array("length_deg"),
            scores_q0=array("scores_q0"),
            scores_qm=array("scores_qm"),
            scores_band=array("scores_band"),
            solve_seconds=array("solve_seconds"),
            qm_seconds=float(data["qm_seconds"]),
            band_seconds=float(data["band_seconds"]),
            score_seconds=float(data["score_seconds"]),
            optimized_q0=array("optimized_q0"),
            optimized_length_deg=_float(data["optimized_length_deg"]),
            optimize_seconds=float(data["optimize_seconds"]),
        )


def _float(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def unit_key(task: int, R: float) -> str:
    """File stem of a unit, e.g. ``task3_R0.500``."""
    return f"task{task}_R{R:.3f}"


_local = threading.local()


@dataclass(frozen=True)
class CustomTask:
    """A study of any arm: a loop in the tool frame at the start posture, scaled by R.

    ``R`` is the loop's size [m]: the line's length along ``direction`` (tool axes), the
    rectangle's width (height ``aspect`` R), the circle's radius, or the scale of the
    parallelogram's sides ``side1``, ``side2`` (tool axes).

    Attributes:
        spec: the arm.
        kind: loop kind, one of :data:`~rik_pin.loops.RELATIVE_KINDS`.
        r_values: the sizes R [m] swept over.
        samples: random entry configurations per R.
        seed: seed of the sampling.
        direction: line direction in tool axes (unit after normalising).
        aspect: rectangle height over width.
        side1, side2: parallelogram sides at R = 1, in tool axes.
        q_start: start posture [rad per joint] (default: the robot's ready posture).
        number: the task's number in the outputs (from 100 on, after the paper's).
    """

    spec: ArmSpec
    kind: str = "rectangle"
    r_values: tuple[float, ...] = (0.05, 0.1, 0.2)
    samples: int = 200
    seed: int = 0
    direction: tuple[float, ...] = (1.0, 0.0, 0.0)
    aspect: float = 1.0
    side1: tuple[float, ...] = (1.0, 0.0, 0.0)
    side2: tuple[float, ...] = (0.0, 1.0, 0.0)
    q_start: tuple[float, ...] | None = None
    number: int = 100

    @property
    def title(self) -> str:
        """A short description."""
        arm = self.spec.robot or Path(self.spec.urdf or "arm").stem
        return f"{arm} ({self.spec.task}), {self.kind} of size R in the tool frame"

    @property
    def direction_weights(self) -> bool:
        """Whether e4 weights several run directions."""
        return self.kind in ("rectangle", "parallelogram")

    def loop(self, R: float) -> XLoop:
        """The loop of size R [m], placed at the tool of the start posture."""
        arm = _arm(self)
        q = None if self.q_start is None else arm.configuration_from_angles(np.array(self.q_start))
        R = float(R)
        if self.kind == "line":
            direction = np.asarray(self.direction, dtype=float)
            parameters = {"delta": R * direction / np.linalg.norm(direction)}
        elif self.kind == "rectangle":
            parameters = {"width": R, "height": self.aspect * R}
        elif self.kind == "circle":
            parameters = {"radius": R}
        else:
            parameters = {"side1": R * np.asarray(self.side1), "side2": R * np.asarray(self.side2)}
        return tool_loop(arm, self.kind, q, **parameters)


StudyTask = PaperTask | CustomTask


def resolve_task(task: int | StudyTask) -> StudyTask:
    """The task object of a paper task number, or the task itself."""
    return paper_task(task) if isinstance(task, int) else task


def _number(task: int | StudyTask) -> int:
    return task if isinstance(task, int) else task.number


def _arm(task: StudyTask) -> Arm:
    """The task's arm, loaded once per worker thread (Pinocchio data is not shared)."""
    cache = getattr(_local, "arms", None)
    if cache is None:
        cache = _local.arms = {}
    spec = (
        task.spec
        if isinstance(task, CustomTask)
        else ArmSpec(urdf=str(task.urdf_path), task=task.task_map)
    )
    if spec not in cache:
        cache[spec] = spec.build()
    return cache[spec]


def study_entries(task: StudyTask, arm: Arm, x0: np.ndarray, options: StudyOptions) -> np.ndarray:
    """Entry configurations of a task: the pendulum grid, or random samples (arm22, others)."""
    if isinstance(task, CustomTask):
        rng = np.random.default_rng([task.seed, int(round(1e6 * float(np.sum(x0[:3]))) % 2**31)])
        return sample_entry_configurations(arm, x0, task.samples, rng).configurations
    if task.urdf == "pend3.urdf":
        return pendulum_grid(arm, x0, options.pend3_grid_deg)
    if task.urdf == "pend5.urdf":
        return pendulum_grid(arm, x0, options.pend5_grid_deg)
    rng = np.random.default_rng([options.seed, task.number, int(round(1000 * x0.sum()))])
    return sample_entry_configurations(arm, x0, options.arm22_samples, rng).configurations


def run_unit(
    task: int | StudyTask,
    R: float,
    options: StudyOptions = StudyOptions(),  # noqa: B008
) -> UnitResult:
    """Sample, solve and score one (task, R); picklable, so it runs in any executor.

    ``task`` is a paper task number (1..5, 0 for Table 1) or a :class:`CustomTask`.
    """
    task = resolve_task(task)
    arm = _arm(task)
    loop = task.loop(R)
    q0 = study_entries(task, arm, loop.start, options)
    n = len(q0)
    scores_at(arm, loop, q0[:1])  # warm-up: one-time costs of a fresh process are not timed
    start = time.perf_counter()
    scores_q0 = scores_at(arm, loop, q0)
    score_seconds = time.perf_counter() - start
    start = time.perf_counter()
    q_m = first_band_steps(arm, loop, q0, options.band)
    qm_seconds = time.perf_counter() - start
    start = time.perf_counter()
    coarse = coarse_band_steps(arm, loop, q0, options.band, q_m=q_m)
    band_seconds = time.perf_counter() - start
    scores_band = np.array(
        [scores_at(arm, loop, coarse.q_first), scores_at(arm, loop, coarse.q_second)]
    )
    solve_seconds = np.zeros(n)
    length = np.full(n, np.nan)
    status = []
    for i, q in enumerate(q0):
        start = time.perf_counter()
        try:
            result = solve(arm, loop, q, options.band)
            status.append(result.status.value)
            if result.converged:
                length[i] = result.length_deg
        except RikError as exc:  # recorded, the sweep goes on
            status.append(f"rejected: {exc}")
        except (ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
            status.append(f"rejected: {type(exc).__name__}: {exc}")
        solve_seconds[i] = time.perf_counter() - start
    scores_qm = scores_at(arm, loop, q_m)
    start = time.perf_counter()
    column = SCORES.index(options.optimize_score)
    ranked = variant_scores(scores_q0, scores_qm, scores_band, options.optimize_variant)[:, column]
    starts = q0[
        np.argsort(np.where(np.isfinite(ranked), ranked, np.inf))[: options.optimize_starts]
    ]
    optimized = optimize_entry(
        arm, loop, starts, options.optimize_score, options.optimize_variant, options.band
    )
    optimized_loop = solve(arm, loop, optimized.q0, options.band)
    optimize_seconds = time.perf_counter() - start
    return UnitResult(
        task=task.number,
        R=float(R),
        q0=q0,
        q_m=q_m,
        status=tuple(status),
        length_deg=length,
        scores_q0=scores_q0,
        scores_qm=scores_qm,
        scores_band=scores_band,
        solve_seconds=solve_seconds,
        qm_seconds=qm_seconds,
        band_seconds=band_seconds,
        score_seconds=score_seconds,
        optimized_q0=optimized.q0,
        optimized_length_deg=optimized_loop.length_deg
        if optimized_loop.converged
        else float("nan"),
        optimize_seconds=optimize_seconds,
    )


def study_units(tasks: Iterable[int | StudyTask]) -> list[tuple[int | StudyTask, float]]:
    """Every (task, R) of the given tasks (numbers or task objects), in order."""
    return [(task, R) for task in tasks for R in resolve_task(task).r_values]


def load_unit(path: Path) -> UnitResult:
    """Read one unit file."""
    return UnitResult.from_dict(json.loads(Path(path).read_text()))


def run_sweep(
    units: Sequence[tuple[int, float]],
    out_dir: str | Path,
    executor: Executor | None = None,
    jobs: int = 2,
    options: StudyOptions = StudyOptions(),  # noqa: B008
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
        path = unit_dir / f"{unit_key(_number(task), R)}.json"
        try:
            results[path.stem] = load_unit(path)
        except (FileNotFoundError, KeyError, ValueError):  # missing, or from an older schema
            todo.append((task, R))
    own = executor is None and todo
    if own:
        executor = ProcessPoolExecutor(max_workers=jobs)
    try:
        futures = {executor.submit(run_unit, task, R, options): (task, R) for task, R in todo}
        bar = tqdm(
            total=len(units),
            initial=len(results),
            desc="study units",
            unit="unit",
            disable=not progress,
        )
        for future in as_completed(futures):
            task, R = futures[future]
            key = unit_key(_number(task), R)
            try:
                unit = future.result()
            except Exception as exc:  # noqa: BLE001 - any failure of one unit is recorded
                (unit_dir / f"{key}.error.txt").write_text(f"{type(exc).__name__}: {exc}\n")
                bar.update(1)
                continue
            write_json_atomic(unit_dir / f"{key}.json", unit.to_dict())
            (unit_dir / f"{key}.error.txt").unlink(missing_ok=True)
            results[key] = unit
            bar.update(1)
        bar.close()
    finally:
        if own:
            executor.shutdown()
    keys = [unit_key(_number(t), R) for t, R in units]
    return [results[key] for key in keys if key in results]


class Correlation(NamedTuple):
    """Pearson and Spearman coefficients between L and one score over the converged loops."""

    task: int
    R: float
    score: str
    variant: str
    pearson: float
    spearman: float
    count: int


def correlations(unit: UnitResult) -> list[Correlation]:
    """Correlation of L with every score and variant for one unit."""
    rows = []
    for variant in VARIANTS:
        table = unit.scores(variant)
        for k, score in enumerate(SCORES):
            values = table[:, k]
            mask = unit.converged & np.isfinite(values) & np.isfinite(unit.length_deg)
            L, e = unit.length_deg[mask], values[mask]
            if mask.sum() >= 3 and np.ptp(L) > 0 and np.ptp(e) > 0:
                pearson = float(stats.pearsonr(L, e).statistic)
                spearman = float(stats.spearmanr(L, e).statistic)
            else:
                pearson = spearman = float("nan")
            rows.append(
                Correlation(unit.task, unit.R, score, variant, pearson, spearman, int(mask.sum()))
            )
    return rows


class Regret(NamedTuple):
    """Outcome of "score every candidate, solve the best k" for one unit.

    ``regret`` = L(shortest of the k solved) / L(shortest of all); ``time_ratio`` = time of
    scoring and solving the k over the time of solving every candidate.
    """

    task: int
    R: float
    score: str
    variant: str
    k: int
    regret: float
    time_ratio: float


def regrets(unit: UnitResult, top_k: Sequence[int] = (1, 5)) -> list[Regret]:
    """Regret and time ratio of every score, variant and k for one unit."""
    rows = []
    finite_lengths = np.where(unit.converged, unit.length_deg, np.inf)
    best = float(np.min(finite_lengths))
    solve_all = float(np.sum(unit.solve_seconds))
    for variant in VARIANTS:
        table = unit.scores(variant)
        scoring = unit.scoring_seconds(variant)
        for k_index, score in enumerate(SCORES):
            values = np.where(np.isfinite(table[:, k_index]), table[:, k_index], np.inf)
            order = np.argsort(values, kind="stable")
            for k in top_k:
                chosen = order[:k]
                length = float(np.min(finite_lengths[chosen]))
                seconds = scoring + float(np.sum(unit.solve_seconds[chosen]))
                rows.append(
                    Regret(unit.task, unit.R, score, variant, k, length / best, seconds / solve_all)
                )
    return rows


class Table1Row(NamedTuple):
    """One row of Table 1: R [m], entries, min / max / mean / std of L [deg], converged."""

    R: float
    entries: int
    min: float
    max: float
    mean: float
    std: float
    converged: int


def table1_row(unit: UnitResult) -> Table1Row:
    """Statistics of L over the converged loops of a Table 1 unit."""
    L = unit.length_deg[unit.converged]
    return Table1Row(
        unit.R,
        len(unit.length_deg),
        float(L.min()),
        float(L.max()),
        float(L.mean()),
        float(L.std(ddof=1)),
        int(unit.converged.sum()),
    )


def all_tasks() -> list[int]:
    """The five tasks and Table 1 (number 0)."""
    return [1, 2, 3, 4, 5, 0]
