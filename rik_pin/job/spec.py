"""What a solve job is: a frozen, hashable, picklable value, checked when it is made.

A :class:`SolveJob` names everything the job depends on and nothing live: the arm by its
:class:`~rik_pin.kinematics.ArmSpec` (name or URDF, frame, task map, locks), the loop by its
:class:`~rik_pin.loops.LoopSpec` (or the arm's default loop), where the entries come from,
how they are chosen, and the band, collision and timing options. It can be sent to another
process or machine and run there with :func:`~rik_pin.job.run_job`.
"""

from __future__ import annotations

import math
import typing
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np

from .._enums import parse_choice
from .._values import ArrayValue
from ..collision import CollisionSpec
from ..errors import InvalidOptionError, ResultsFileError, RikError
from ..kinematics import ArmSpec, check_urdf_path
from ..loops import LoopSpec, waypoints_csv
from ..scores import Score, Variant
from ..solver import BandOptions, Clock
from ..timing import TimingOptions
from .records import from_plain, to_plain

#: Most entries a job samples (the work grows with the count).
MAX_SAMPLES = 100_000


class RankBy(str, Enum):
    """What a job's ranked order sorts by."""

    LENGTH = "length"  #: Q-loop length L, shortest first
    TIME = "time"  #: cycle time T, fastest first (untimed converged loops after, by L)


@dataclass(frozen=True)
class SampledEntries:
    """``count`` random entries on the self-motion manifold {q : k(q) = x(0)}.

    Attributes:
        count: number of entries, 1 to :data:`MAX_SAMPLES` (default 100).
        seed: seed of ``numpy.random.default_rng`` (default 0).
    """

    count: int = 100
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.count, bool) or not isinstance(self.count, int | np.integer):
            raise InvalidOptionError(f"entry count must be an integer, got {self.count!r}")
        if not 1 <= self.count <= MAX_SAMPLES:
            raise InvalidOptionError(f"entry count must be in [1, {MAX_SAMPLES}], got {self.count}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise InvalidOptionError(f"seed must be an integer >= 0, got {self.seed!r}")
        if self.seed < 0:
            raise InvalidOptionError(f"seed must be an integer >= 0, got {self.seed}")
        object.__setattr__(self, "count", int(self.count))
        object.__setattr__(self, "seed", int(self.seed))


@dataclass(frozen=True, eq=False)
class GivenEntries(ArrayValue):
    """Entries given by the user, (N, nq) [rad or m per coordinate].

    Each must satisfy k(q0) = x(0) within the band's ``entry_tolerance``; the job checks the
    count of coordinates and the joint limits against the arm before any solving.
    """

    configurations: np.ndarray

    def __post_init__(self) -> None:
        q = np.atleast_2d(np.asarray(self.configurations, dtype=float))
        if q.ndim != 2 or q.shape[0] == 0 or q.shape[1] == 0:
            raise InvalidOptionError(
                f"given entries must be an (N, nq) array with N >= 1, got shape {q.shape}"
            )
        if not np.all(np.isfinite(q)):
            rows = np.flatnonzero(~np.all(np.isfinite(q), axis=1))
            raise InvalidOptionError(f"given entries: rows {rows.tolist()} are not finite")
        q = q.copy()
        q.setflags(write=False)
        object.__setattr__(self, "configurations", q)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Unpickled or deep-copied: the array comes back writeable, so freeze it again."""
        self.__dict__.update(state)
        self.configurations.setflags(write=False)


@dataclass(frozen=True)
class GridEntries:
    """A planar pendulum's grid of entries (:func:`~rik_pin.solver.pendulum_grid`).

    Attributes:
        step_deg: grid step of the first n - 2 joints [deg], in (0, 360].
    """

    step_deg: float = 22.5

    def __post_init__(self) -> None:
        step = float(self.step_deg)
        if not (math.isfinite(step) and 0 < step <= 360):
            raise InvalidOptionError(f"grid step must be in (0, 360] deg, got {self.step_deg}")
        object.__setattr__(self, "step_deg", step)


def _is_integer(value: Any) -> bool:
    """Whether ``value`` is a whole number (an int, numpy integer or integral float), not a bool."""
    if isinstance(value, bool | np.bool_):
        return False
    if isinstance(value, int | np.integer):
        return True
    return isinstance(value, float | np.floating) and math.isfinite(value) and value == int(value)


#: Where a job's entry configurations come from.
EntrySource = SampledEntries | GivenEntries | GridEntries


@dataclass(frozen=True)
class Choice:
    """How the entries to solve are chosen before any loop is solved.

    The default solves every entry. ``select`` ranks the entries by a score and keeps the
    best ``top``; ``optimize`` minimises a score over the self-motion manifold from the
    ``optimize_starts`` best-ranked entries and solves the optimum too.

    Attributes:
        select: score to rank by (None: no ranking).
        top: entries kept with ``select`` (default 5); with ``optimize`` alone, the entries
            solved besides the optimum: 0 (default then) or None for every entry.
        optimize: score to minimise over the manifold (None: no optimisation).
        variant: where the score is taken (default ``band``, see
            :class:`~rik_pin.scores.Variant`).
        optimize_starts: starts of the optimiser, the best-ranked entries (default 3).
    """

    select: Score | None = None
    top: int | None = 5
    optimize: Score | None = None
    variant: Variant = Variant.BAND
    optimize_starts: int = 3

    def __post_init__(self) -> None:
        if self.select is not None:
            object.__setattr__(self, "select", Score.parse(self.select))
        if self.optimize is not None:
            object.__setattr__(self, "optimize", Score.parse(self.optimize))
        object.__setattr__(self, "variant", Variant.parse(self.variant))
        if self.top is not None:
            if not _is_integer(self.top):
                raise InvalidOptionError(f"top must be an integer or None, got {self.top!r}")
            object.__setattr__(self, "top", int(self.top))
        least = 1 if self.select is not None else 0
        if self.top is not None and self.top < least:
            raise InvalidOptionError(
                f"top must be at least {least}{' with select' if least else ''}, got {self.top}"
            )
        if not _is_integer(self.optimize_starts) or self.optimize_starts < 1:
            raise InvalidOptionError(
                f"optimize_starts must be an integer, at least 1, got {self.optimize_starts!r}"
            )
        object.__setattr__(self, "optimize_starts", int(self.optimize_starts))

    @classmethod
    def selecting(cls, score: Score | str, top: int = 5, variant: Variant | str = "band") -> Choice:
        """Solve the ``top`` entries best by ``score``."""
        return cls(select=Score.parse(score), top=top, variant=Variant.parse(variant))

    @classmethod
    def optimizing(
        cls, score: Score | str, variant: Variant | str = "band", also: int | None = 0
    ) -> Choice:
        """Solve the optimum of ``score``, and ``also`` entries besides (None: all of them)."""
        return cls(optimize=Score.parse(score), top=also, variant=Variant.parse(variant))

    @property
    def scores(self) -> bool:
        """Whether the entries are scored (select or optimise)."""
        return self.select is not None or self.optimize is not None

    @property
    def score(self) -> Score | None:
        """The score the entries are ranked by (``select``, else ``optimize``)."""
        return self.select or self.optimize

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "select": None if self.select is None else self.select.value,
            "top": self.top,
            "optimize": None if self.optimize is None else self.optimize.value,
            "variant": self.variant.value,
            "optimize_starts": self.optimize_starts,
        }


@dataclass(frozen=True)
class SolveJob:
    """One whole solve: entries, pre-check, choice, loops, collision checks, timing, ranking.

    Attributes:
        arm: the arm to load (:class:`~rik_pin.kinematics.ArmSpec`).
        loop: the X-loop (:class:`~rik_pin.loops.LoopSpec`); None runs the arm's default
            loop (:func:`~rik_pin.job.default_loop_checked`), shrunk until reachable.
        q_start: start posture of a tool-frame loop [rad per joint] (None: the robot's
            ready posture, else its start posture).
        allow_unreachable: solve a given loop that the reach check finds partly out of reach
            (else :class:`~rik_pin.errors.UnreachableLoopError` before any solving).
        entries: where the entry configurations come from (default 100 sampled, seed 0).
        choice: how entries are chosen by score (default: solve them all).
        band: the band's options.
        collisions: what to check for collisions (None: no checks).
        timing: options of the time-optimal cycles (None: the loops are not timed).
        require_timing: a joint without a velocity limit is an error
            (:class:`~rik_pin.errors.MissingLimitError`); else the loops go untimed with a
            note.
        rank_by: what the ranked order sorts by (default L).
        score_all: also score every entry with this variant (the study's tables), whether
            or not the choice needs scores.
        threads: native threads solving loops at once (None: one per core; 1: one at a
            time, each loop's seconds recorded).
        clock: how each loop's seconds (``threads`` 1) and the scoring's are measured:
            wall time, or the process's CPU time (a pause of the machine does not count).
    """

    arm: ArmSpec
    loop: LoopSpec | None = None
    q_start: tuple[float, ...] | None = None
    allow_unreachable: bool = False
    entries: EntrySource = field(default_factory=SampledEntries)
    choice: Choice = field(default_factory=Choice)
    band: BandOptions = field(default_factory=BandOptions)
    collisions: CollisionSpec | None = None
    timing: TimingOptions | None = field(default_factory=TimingOptions)
    require_timing: bool = False
    rank_by: RankBy = RankBy.LENGTH
    score_all: Variant | None = None
    threads: int | None = None
    clock: Clock = Clock.WALL

    def __post_init__(self) -> None:
        if not isinstance(self.arm, ArmSpec):
            raise InvalidOptionError(f"arm must be an ArmSpec, got {type(self.arm).__name__}")
        if self.arm.urdf is None and self.arm.robot is None:
            raise InvalidOptionError("the arm needs a URDF file or a robot name (ArmSpec)")
        if self.arm.robot is not None and not self.arm.robot.strip():
            raise InvalidOptionError("the robot name is empty; give a name or a URDF file")
        if self.loop is not None and not isinstance(self.loop, LoopSpec):
            raise InvalidOptionError(f"loop must be a LoopSpec or None, got {self.loop!r}")
        if not isinstance(self.entries, SampledEntries | GivenEntries | GridEntries):
            raise InvalidOptionError(
                "entries must be SampledEntries, GivenEntries or GridEntries, got "
                f"{type(self.entries).__name__}"
            )
        if self.q_start is not None:
            q = tuple(float(v) for v in self.q_start)
            if not all(math.isfinite(v) for v in q):
                raise InvalidOptionError(f"q_start must be finite, got {self.q_start}")
            object.__setattr__(self, "q_start", q)
        object.__setattr__(self, "rank_by", parse_choice(RankBy, self.rank_by, "rank by"))
        object.__setattr__(self, "clock", Clock.parse(self.clock))
        if self.score_all is not None:
            object.__setattr__(self, "score_all", Variant.parse(self.score_all))
        if self.rank_by is RankBy.TIME and self.timing is None:
            raise InvalidOptionError("rank_by time needs timing options (timing is None)")
        if self.threads is not None:
            if not _is_integer(self.threads) or self.threads < 1:
                raise InvalidOptionError(
                    f"threads must be an integer >= 1 or None, got {self.threads!r}"
                )
            object.__setattr__(self, "threads", int(self.threads))

    def check_files(self) -> None:
        """Check the files the job reads (URDF, waypoint CSV, obstacle scene, SRDF) exist.

        Construction checks only values, so a job can be rebuilt where its files are not;
        :func:`~rik_pin.job.run_job` calls this before any work.

        Raises:
            UrdfNotFoundError: the URDF file is missing.
            InvalidLoopError: the waypoint file is missing or not a closed path.
            SceneFileError: the obstacle scene is missing or has a bad entry.
            CollisionModelError: the SRDF file is missing or not an SRDF.
        """
        if self.arm.urdf is not None:
            check_urdf_path(self.arm.urdf)
        if self.loop is not None and self.loop.csv is not None:
            waypoints_csv(self.loop.csv, close=self.loop.close)
        if self.collisions is not None:
            self.collisions.validate()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record of the job (:meth:`from_dict` rebuilds an equal job)."""
        record = to_plain(self)
        entries = self.entries
        kind = {SampledEntries: "sampled", GivenEntries: "given", GridEntries: "grid"}
        record["entries"] = {"kind": kind[type(entries)], **to_plain(entries)}
        return record

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> SolveJob:
        """The job of a :meth:`to_dict` record.

        Raises:
            ResultsFileError: the record does not describe a job (the message names the key).
        """
        if not isinstance(record, dict) or not isinstance(record.get("entries"), dict):
            raise ResultsFileError(f"not a job record: {str(record)[:200]}")
        entries = dict(record["entries"])
        kinds: dict[str, type] = {
            "sampled": SampledEntries, "given": GivenEntries, "grid": GridEntries
        }  # fmt: skip
        kind = kinds.get(str(entries.pop("kind", None)))
        if kind is None:
            raise ResultsFileError(f"job.entries: unknown kind; valid: {', '.join(kinds)}")
        if kind is GivenEntries:
            try:
                rows = np.asarray(entries["configurations"], float)
                source: EntrySource = GivenEntries(rows)
            except KeyError:
                raise ResultsFileError("job.entries: lacks 'configurations'") from None
            except (RikError, TypeError, ValueError) as exc:
                raise ResultsFileError(f"job.entries: {exc}") from None
        else:
            source = from_plain(kind, entries, "job.entries")
        rest = {k: v for k, v in record.items() if k != "entries"}
        hints = typing.get_type_hints(cls)
        values: dict[str, Any] = {"entries": source}
        for name, value in rest.items():
            if name not in hints:
                raise ResultsFileError(f"job: unknown key {name!r}")
            values[name] = from_plain(hints[name], value, f"job.{name}")
        try:
            return cls(**values)
        except RikError as exc:
            raise ResultsFileError(f"job: {exc}") from None
