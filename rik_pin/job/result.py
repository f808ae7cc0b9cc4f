"""What a job found: every candidate by entry, the choice, the checks, the cycle times, the order.

A :class:`JobResult` is a typed value (it compares, hashes and pickles) and owns its file:
:meth:`JobResult.write` stores the per-candidate arrays (entries, nodes, lengths, errors,
statuses, cycle times) in one ``.npz`` that numpy opens directly, with a JSON summary inside
(the job, the arm, the loop, the pre-check, the collision checks, the timing record);
:meth:`JobResult.read` gives back an equal value. Results files of earlier rik_pin versions
(JSON, schema 1) still load: :mod:`rik_pin.job.legacy` reads them, nothing writes them.
:func:`rank_result` sets a result's order and marks, once, when it is made.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._io import read_npz, write_npz_atomic
from .._values import ArrayValue
from ..collision import EntryPrecheck, LoopCollisions
from ..errors import ResultsFileError
from ..kinematics import ArmSpec
from ..loops import XLoop, loop_from_record, loop_to_record
from ..scores import EntryScores, OptimizedEntry
from ..solver import QLoop, ReachReport, pack_loops, unpack_loops
from ..timing import CandidateTimes, TimedLoop, TimingLimits
from ..timing.profile import BindingConstraint
from .legacy import LegacyRun, is_legacy_file, read_legacy
from .ranking import order_candidates
from .records import pack_value, unpack_value
from .spec import GivenEntries, SolveJob

#: Version of the results-file layout written by :meth:`JobResult.write` (1 was the JSON layout
#: of earlier versions, read by :mod:`rik_pin.job.legacy`).
SCHEMA_VERSION = 2

#: Index of the optimised entry in :attr:`JobResult.entry_index` (it is not one of the entries).
OPTIMUM = -1


@dataclass(frozen=True)
class StageSeconds:
    """Wall time of each stage of a job [s] (not compared)."""

    prepare: float = 0.0
    precheck: float = 0.0
    choice: float = 0.0
    solve: float = 0.0
    check: float = 0.0
    timing: float = 0.0

    @property
    def total(self) -> float:
        """All stages [s]."""
        return self.prepare + self.precheck + self.choice + self.solve + self.check + self.timing


@dataclass(frozen=True, eq=False)
class JobResult(ArrayValue):
    """Every candidate of one job, in entry order, and how each fared.

    Candidate ``i`` is entry ``entry_index[i]`` (or the optimised entry, index
    :data:`OPTIMUM`, first). Every entry the job considered is a candidate: an entry the
    pre-check rejected keeps its index with status ``collision`` and the reason; an entry the
    choice left out is not a candidate.

    Attributes:
        job: the job.
        robot: the arm's record (:meth:`~rik_pin.kinematics.Arm.describe`).
        loop: the X-loop.
        reach: its reach report.
        entries: every entry configuration (N, nq).
        entry_index: the entry of each candidate (C,), :data:`OPTIMUM` for the optimum.
        candidates: one Q-loop per candidate (C).
        precheck: the collision pre-check at q0 and q_m of every entry (None without checks).
        checks: the collision check along each candidate's loop (None where not checked:
            not converged, or rejected before solving); empty without checks.
        collision_model: the collision model's record (pairs, SRDF, obstacles), if any.
        scores: the scores of every entry (None when nothing was scored).
        ranking: the entries by the choice's score, best first (None without a score).
        optimum: the optimised entry (None unless asked for).
        cycle_times: T of each candidate [s] (C,), NaN where there is none.
        timing_messages: why a converged candidate has no cycle ("" otherwise), per candidate.
        timing_limits: the limits the cycles were timed within (None: not timed).
        bindings: the limit that decides each candidate's T (None where untimed); empty
            when not timed (or a file written before it was recorded).
        order: the converged candidates, ranked by the job's ``rank_by``.
        shortest, longest: candidates with the shortest and longest converged loop.
        fastest, slowest: candidates with the shortest and longest cycle time.
        halvings: how many times the default square was halved.
        interrupted: Ctrl-C stopped the job; the candidates are those finished.
        notes: what the job decided for the user, in sentences.
        seconds: wall time of each stage (not compared).
        loop_seconds: time of solving each candidate [s] (C,), by the job's ``clock``, NaN
            where not measured (measured when the job's ``threads`` is 1; not compared).
        cycles: the timed cycle of each candidate (None where untimed); kept in memory
            only, not written (:func:`~rik_pin.job.retime` rebuilds them from a file).
    """

    job: SolveJob
    robot: dict[str, Any]
    loop: XLoop
    reach: ReachReport | None
    entries: np.ndarray
    entry_index: np.ndarray
    candidates: tuple[QLoop, ...]
    precheck: EntryPrecheck | None = None
    checks: tuple[LoopCollisions | None, ...] = ()
    collision_model: dict[str, Any] | None = None
    scores: EntryScores | None = None
    ranking: np.ndarray | None = None
    optimum: OptimizedEntry | None = None
    cycle_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    timing_messages: tuple[str, ...] = ()
    timing_limits: TimingLimits | None = None
    bindings: tuple[BindingConstraint | None, ...] = ()
    order: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    shortest: int | None = None
    longest: int | None = None
    fastest: int | None = None
    slowest: int | None = None
    halvings: int = 0
    interrupted: bool = False
    notes: tuple[str, ...] = ()
    seconds: StageSeconds = field(default_factory=StageSeconds, compare=False)
    loop_seconds: np.ndarray = field(default_factory=lambda: np.zeros(0), compare=False)
    cycles: tuple[TimedLoop | None, ...] = field(default=(), compare=False)

    # --- views -----------------------------------------------------------------------------
    @property
    def converged(self) -> list[int]:
        """Candidates whose loop converged (collision-free when checked), in candidate order."""
        return [i for i, c in enumerate(self.candidates) if c.converged]

    @property
    def timed(self) -> bool:
        """Whether the loops were timed."""
        return self.timing_limits is not None

    def label(self, index: int) -> str:
        """How a candidate is named to a person: ``entry 43`` or ``the optimum``."""
        entry = int(self.entry_index[index])
        return "the optimum" if entry == OPTIMUM else f"entry {entry}"

    def arm_spec(self) -> ArmSpec:
        """The arm this result was solved with, as found from the current folder.

        The job keeps a URDF path as it was given (relative to the folder the job ran in);
        if that does not resolve from here, the file the arm record names by its absolute
        ``urdf_file`` is taken instead.
        """
        spec = self.job.arm
        recorded = self.robot.get("urdf_file")
        if spec.urdf is not None and not Path(spec.urdf).is_file() and recorded:
            return replace(spec, urdf=str(recorded))
        return spec

    def candidate_times(self) -> CandidateTimes | None:
        """The cycles as the timing layer's :class:`~rik_pin.timing.CandidateTimes`.

        None when the loops were not timed, or the cycles are not in memory (a result read
        from a file: :func:`~rik_pin.job.retime` rebuilds them).
        """
        if self.timing_limits is None or self.job.timing is None:
            return None
        if len(self.cycles) != len(self.candidates):
            return None
        return CandidateTimes(
            self.cycles, self.timing_messages, self.timing_limits, self.job.timing
        )

    def best(self) -> QLoop:
        """The loop first in :attr:`order`.

        Raises:
            ResultsFileError: no loop converged.
        """
        if len(self.order) == 0:
            raise ResultsFileError("no loop of this result converged")
        return self.candidates[int(self.order[0])]

    # --- files -----------------------------------------------------------------------------
    def write(self, path: str | Path) -> Path:
        """Write the result to ``path`` (``.npz``), atomically; :meth:`read` gives it back.

        The arrays a numpy user wants are top-level keys: ``entries``, ``entry_index``,
        ``cycle_times``, ``order``, and the candidates' ``cand/...`` arrays (see
        :func:`~rik_pin.solver.pack_loops`); everything else is the JSON ``summary.json``.
        """
        job_record = self.job.to_dict()
        given = self.job.entries
        if isinstance(given, GivenEntries):  # the given entries as an array, not as text
            job_record["entries"]["configurations"] = {"array": "job/given"}
        arrays: dict[str, np.ndarray] = {
            **({"job/given": given.configurations} if isinstance(given, GivenEntries) else {}),
            "entries": self.entries,
            "entry_index": np.asarray(self.entry_index, np.int64),
            "cycle_times": np.asarray(self.cycle_times, float),
            "order": np.asarray(self.order, np.int64),
            "loop_seconds": np.asarray(self.loop_seconds, float),
            **pack_loops(self.candidates, prefix="cand/"),
        }
        parts: dict[str, Any] = {}
        for name, value in (
            ("reach", self.reach),
            ("precheck", self.precheck),
            ("scores", self.scores),
            ("optimum", self.optimum),
            ("timing_limits", self.timing_limits),
        ):
            if value is None:
                parts[name] = None
                continue
            record, extra = pack_value(value, f"{name}/")
            parts[name] = record
            arrays.update(extra)
        if self.ranking is not None:
            arrays["ranking"] = np.asarray(self.ranking, np.int64)
        summary = {
            "schema_version": SCHEMA_VERSION,
            "job": job_record,
            "robot": self.robot,
            "loop": loop_to_record(self.loop),
            **parts,
            "ranking": self.ranking is not None,
            "checks": [None if c is None else c.to_dict() for c in self.checks],
            "collision_model": self.collision_model,
            "timing_messages": list(self.timing_messages),
            "bindings": [None if b is None else b.to_dict() for b in self.bindings],
            "shortest": self.shortest,
            "longest": self.longest,
            "fastest": self.fastest,
            "slowest": self.slowest,
            "halvings": self.halvings,
            "interrupted": self.interrupted,
            "notes": list(self.notes),
            "seconds": self.seconds.__dict__,
        }
        return write_npz_atomic(path, arrays, summary)

    @classmethod
    def read(cls, path: str | Path) -> JobResult:
        """Read a result written by :meth:`write`, or an earlier version's JSON results file.

        A file that is not (the start of) a zip archive is read as schema-1 JSON
        (:func:`~rik_pin.job.legacy.read_legacy`): candidate i is entry i, given.

        Raises:
            ResultsFileError: the file is missing, truncated, of another schema or lacks a
                key (the message names the file and what is wrong).
        """
        path = Path(path)
        if is_legacy_file(path):  # by its first bytes: a truncated .npz is still an .npz
            return cls._from_legacy(read_legacy(path))
        summary, arrays = read_npz(path)
        version = summary.get("schema_version")
        if version != SCHEMA_VERSION:
            raise ResultsFileError(
                f"{path}: schema version {version!r}; this rik_pin reads {SCHEMA_VERSION} "
                "(.npz) and 1 (JSON)"
            )
        try:
            return cls._from_parts(summary, arrays)
        except KeyError as exc:
            raise ResultsFileError(f"{path}: the results file lacks {exc}") from None
        except ResultsFileError as exc:
            raise ResultsFileError(f"{path}: {exc}") from None
        except (TypeError, ValueError) as exc:
            raise ResultsFileError(f"{path}: malformed results file ({exc})") from None

    @classmethod
    def _from_parts(cls, summary: dict[str, Any], arrays: dict[str, np.ndarray]) -> JobResult:
        kinds = {
            "reach": ReachReport,
            "precheck": EntryPrecheck,
            "scores": EntryScores,
            "optimum": OptimizedEntry,
            "timing_limits": TimingLimits,
        }
        parts: dict[str, Any] = {
            name: None if summary[name] is None else unpack_value(kind, summary[name], arrays, name)
            for name, kind in kinds.items()
        }
        checks = tuple(
            None if c is None else LoopCollisions.from_dict(c) for c in summary["checks"]
        )
        seconds = StageSeconds(**summary.get("seconds", {}))
        candidates = unpack_loops(arrays, prefix="cand/")
        entries = np.asarray(arrays["entries"], float)
        _check_shapes(candidates, entries, np.asarray(arrays["entry_index"]))
        return cls(
            job=SolveJob.from_dict(_given_from(summary["job"], arrays)),
            robot=dict(summary["robot"]),
            loop=loop_from_record(summary["loop"]),
            entries=entries,
            entry_index=np.asarray(arrays["entry_index"], np.int64),
            candidates=candidates,
            checks=checks,
            collision_model=summary["collision_model"],
            ranking=np.asarray(arrays["ranking"], np.int64) if summary["ranking"] else None,
            cycle_times=np.asarray(arrays["cycle_times"], float),
            timing_messages=tuple(str(m) for m in summary["timing_messages"]),
            bindings=tuple(
                None if b is None else BindingConstraint.from_dict(b)
                for b in summary.get("bindings", [])
            ),
            order=np.asarray(arrays["order"], np.int64),
            loop_seconds=np.asarray(arrays["loop_seconds"], float),
            shortest=summary["shortest"],
            longest=summary["longest"],
            fastest=summary["fastest"],
            slowest=summary["slowest"],
            halvings=int(summary["halvings"]),
            interrupted=bool(summary["interrupted"]),
            notes=tuple(str(n) for n in summary["notes"]),
            seconds=seconds,
            **parts,
        )

    @classmethod
    def _from_legacy(cls, run: LegacyRun) -> JobResult:
        """A result of a schema-1 file's parts (:mod:`rik_pin.job.legacy`), ranked."""
        count = len(run.candidates)
        return rank_result(
            cls(
                job=run.job,
                robot=run.robot,
                loop=run.loop,
                reach=None,
                entries=run.entries,
                entry_index=np.arange(count, dtype=np.int64),
                candidates=run.candidates,
                cycle_times=run.cycle_times,
                timing_messages=("",) * count,
                timing_limits=run.timing_limits,
                notes=("read from a schema-1 JSON results file",),
            )
        )


def rank_result(result: JobResult) -> JobResult:
    """``result`` with :attr:`~JobResult.order` and the four marks set from its candidates.

    The order and the marks are :func:`~rik_pin.job.ranking.order_candidates` of the
    candidates, their cycle times and the job's ``rank_by``.
    """
    ranked = order_candidates(result.candidates, result.cycle_times, result.job.rank_by)
    return replace(
        result,
        order=ranked.order,
        shortest=ranked.shortest,
        longest=ranked.longest,
        fastest=ranked.fastest,
        slowest=ranked.slowest,
    )


def _check_shapes(candidates: tuple[QLoop, ...], entries: np.ndarray, index: np.ndarray) -> None:
    """Refuse arrays that do not fit together: node widths, entry indices.

    Raises:
        ResultsFileError: naming the candidate or array that does not fit.
    """
    if entries.ndim != 2:
        raise ResultsFileError(f"entries have shape {entries.shape}; expected (N, nq)")
    if index.shape != (len(candidates),):
        raise ResultsFileError(
            f"{len(candidates)} candidates but entry_index has shape {index.shape}"
        )
    if len(index) and (index.max() >= len(entries) or index.min() < OPTIMUM):
        raise ResultsFileError(f"entry_index outside -1..{len(entries) - 1}")
    for i, loop in enumerate(candidates):
        if loop.q.ndim != 2 or (
            loop.q.size and entries.size and loop.q.shape[1] != entries.shape[1]
        ):
            raise ResultsFileError(
                f"candidate {i} has configurations of shape {loop.q.shape}; the entries have "
                f"{entries.shape[1]} coordinates"
            )


def _given_from(record: dict[str, Any], arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    """The job record with its given entries read from the file's array."""
    entries = record.get("entries")
    if isinstance(entries, dict) and isinstance(entries.get("configurations"), dict):
        key = entries["configurations"].get("array")
        if key not in arrays:
            raise ResultsFileError(f"the array {key!r} of the given entries is missing")
        return {**record, "entries": {**entries, "configurations": arrays[key]}}
    return record


__all__ = ["OPTIMUM", "SCHEMA_VERSION", "JobResult", "StageSeconds", "rank_result"]
