"""The study's tasks: the paper's five and Table 1, custom ones on any arm, default loops.

A task names the arm, the loop family x_R(s) and the values of R it is swept over;
``loop(R)`` builds one member of the family.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._enums import parse_choice
from ..errors import InvalidOptionError, UnknownChoiceError
from ..kinematics import Arm, ArmSpec, TaskMapKind
from ..loops import (
    TOOL_KINDS,
    LoopFrame,
    LoopKind,
    LoopSpec,
    XLoop,
)


@dataclass(frozen=True)
class PaperTask:
    """One experiment of Section 5 of the paper.

    Attributes:
        number: the paper's task number (1..5) or 0 for Table 1.
        title: a short description.
        arm: the bundled arm (``pend3``, ``pend5``, ``arm22``).
        task_map: task map of the arm.
        r_values: the values of R [m] the family is swept over.
        direction_weights: whether the paper weights e4 over several directions.
    """

    number: int
    title: str
    arm: str
    task_map: TaskMapKind
    r_values: tuple[float, ...]
    direction_weights: bool = False

    @property
    def spec(self) -> ArmSpec:
        """The arm to build."""
        return ArmSpec(robot=self.arm, task_map=self.task_map)

    @property
    def heading(self) -> str:
        """The title of the task's section and figures, e.g. ``Task 1: pend3, ...``."""
        return f"Task {self.number}: {self.title}" if self.number else f"Table 1: {self.title}"

    @property
    def label(self) -> str:
        """A short name for table cells: ``task 1`` (``Table 1`` for number 0)."""
        return f"task {self.number}" if self.number else "Table 1"

    @property
    def paper(self) -> bool:
        """Whether the paper's claims are checked against it (always, for a paper task)."""
        return True

    def loop_spec(self, R: float) -> LoopSpec:
        """The X-loop of this task for parameter R [m], as a spec in the world frame."""
        R = float(R)
        line_, poly = LoopKind.LINE, LoopKind.PARALLELOGRAM
        if self.number == 1:
            return LoopSpec(line_, start=(2.0, 0.1), delta=(0.0, R))
        if self.number == 2:
            return LoopSpec(LoopKind.RECTANGLE, start=(2.0 - R, 0.1), width=R, height=2 * R)
        if self.number == 3:
            return LoopSpec(line_, start=(3.5, 0.1), delta=(0.0, R))
        if self.number == 4:
            return LoopSpec(line_, start=(1.0, 0.0, 0.5), delta=(R, R, R))
        if self.number == 5:
            return LoopSpec(poly, start=(1.0, 0.0, 0.5), side1=(R, R, R), side2=(0.0, R, 0.0))
        return LoopSpec(line_, start=(R, 0.1), delta=(0.0, 2.0))  # Table 1

    def loop(self, R: float, arm: Arm | None = None) -> XLoop:
        """The X-loop of this task for parameter R [m] (``arm`` is not needed)."""
        return self.loop_spec(R).build()


def _steps(first: float, last: float, step: float) -> tuple[float, ...]:
    count = int(round((last - first) / step)) + 1
    return tuple(round(first + i * step, 10) for i in range(count))


_XY, _XYZ = TaskMapKind.XY, TaskMapKind.XYZ

#: The paper's five tasks and Table 1 (number 0), by number.
PAPER_TASKS: dict[int, PaperTask] = {
    1: PaperTask(1, "pend3, out-and-back line from (2, 0.1) along +y", "pend3", _XY,
                 _steps(0.1, 1.5, 0.1)),
    2: PaperTask(2, "pend3, rectangle from (2 - R, 0.1), sides R and 2R", "pend3", _XY,
                 _steps(0.1, 0.8, 0.05), direction_weights=True),
    3: PaperTask(3, "pend5, out-and-back line from (3.5, 0.1) along +y", "pend5", _XY,
                 _steps(0.1, 2.5, 0.1)),
    4: PaperTask(4, "arm22, line from (1, 0, 0.5) shifted by (R, R, R)", "arm22", _XYZ,
                 _steps(0.1, 1.1, 0.1)),
    5: PaperTask(5, "arm22, parallelogram spanned by (R, R, R) and (0, R, 0)", "arm22", _XYZ,
                 _steps(0.1, 0.9, 0.1), direction_weights=True),
    0: PaperTask(0, "Table 1: pend5, line of length 2 along +y from (R, 0.1)", "pend5", _XY,
                 (2.5, 3.0, 3.5, 4.0)),
}  # fmt: skip

#: The paper's Table 1: R [m] -> (entry configurations, min, max, mean, std of L [deg]).
PAPER_TABLE1: dict[float, tuple[int, float, float, float, float]] = {
    2.5: (2128, 51.0, 190.3, 106.7, 26.8),
    3.0: (1150, 47.2, 198.0, 93.9, 23.6),
    3.5: (614, 44.7, 141.2, 86.8, 20.0),
    4.0: (326, 44.4, 128.6, 88.8, 19.3),
}

#: Default task of each bundled arm: (paper task number, R).
DEFAULT_TASKS: dict[str, tuple[int, float]] = {
    "arm22": (4, 0.5),
    "pend3": (1, 0.5),
    "pend5": (3, 1.0),
}


def paper_task(number: int) -> PaperTask:
    """The paper's task ``number`` (1..5, or 0 for Table 1).

    Raises:
        UnknownChoiceError: no such task (the message lists them).
    """
    if number not in PAPER_TASKS:
        raise UnknownChoiceError("paper task", number, [str(n) for n in PAPER_TASKS])
    return PAPER_TASKS[number]


def all_tasks() -> list[int]:
    """The five tasks and Table 1 (number 0)."""
    return [1, 2, 3, 4, 5, 0]


@dataclass(frozen=True)
class CustomTask:
    """A study of any arm: a loop in the tool frame at the start posture, scaled by R.

    ``R`` is the loop's size [m]: the line's length along ``direction`` (tool axes), the
    rectangle's width (height ``aspect`` R), the circle's radius, or the scale of the
    parallelogram's sides ``side1``, ``side2`` (tool axes).

    Attributes:
        spec: the arm.
        kind: loop kind, one of :data:`~rik_pin.loops.TOOL_KINDS`.
        r_values: the sizes R [m] swept over.
        samples: random entry configurations per R.
        seed: seed of the sampling.
        direction: line direction in tool axes (normalised).
        aspect: rectangle height over width.
        side1, side2: parallelogram sides at R = 1, in tool axes.
        q_start: start posture [rad per joint] (default: the robot's ready posture).
        number: the task's number in the outputs (from 100 on, after the paper's).
    """

    spec: ArmSpec
    kind: LoopKind = LoopKind.RECTANGLE
    r_values: tuple[float, ...] = (0.05, 0.1, 0.2)
    samples: int = 200
    seed: int = 0
    direction: tuple[float, ...] = (1.0, 0.0, 0.0)
    aspect: float = 1.0
    side1: tuple[float, ...] = (1.0, 0.0, 0.0)
    side2: tuple[float, ...] = (0.0, 1.0, 0.0)
    q_start: tuple[float, ...] | None = None
    number: int = 100

    def __post_init__(self) -> None:
        kind = parse_choice(LoopKind, self.kind, "loop kind")
        if kind not in TOOL_KINDS:
            valid = ", ".join(k.value for k in TOOL_KINDS)
            raise InvalidOptionError(
                f"a custom task's loop kind must be one of {valid}, got {kind.value}"
            )
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "r_values", tuple(float(r) for r in self.r_values))
        if not self.r_values or not all(np.isfinite(r) and r > 0 for r in self.r_values):
            raise InvalidOptionError(f"R values must be finite and > 0, got {self.r_values}")
        if self.samples < 1 or self.seed < 0:
            raise InvalidOptionError(
                f"samples must be >= 1 and seed >= 0, got {self.samples} and {self.seed}"
            )

    @property
    def title(self) -> str:
        """A short description."""
        kind = self.spec.task_map.value if self.spec.task_map else "default task map"
        return f"{self.spec.name} ({kind}), {self.kind.value} of size R in the tool frame"

    @property
    def heading(self) -> str:
        """The title of the task's section and figures: the robot and the loop.

        No number (the paper's tasks have those), e.g. ``ur5 (xyz), rectangle of size R in
        the tool frame``.
        """
        return self.title

    @property
    def label(self) -> str:
        """A short name for table cells, e.g. ``ur5 rectangle``."""
        return f"{self.spec.name} {self.kind.value}"

    @property
    def paper(self) -> bool:
        """Whether the paper's claims are checked against it: never (not the paper's arm)."""
        return False

    @property
    def direction_weights(self) -> bool:
        """Whether e4 weights several run directions."""
        return self.kind in (LoopKind.RECTANGLE, LoopKind.PARALLELOGRAM)

    def loop_spec(self, R: float) -> LoopSpec:
        """The loop of size R [m], as a spec in the tool frame."""
        R = float(R)
        if self.kind is LoopKind.LINE:
            direction = np.asarray(self.direction, dtype=float)
            unit = direction / np.linalg.norm(direction)
            return LoopSpec(self.kind, LoopFrame.TOOL, delta=tuple(R * unit))
        if self.kind is LoopKind.RECTANGLE:
            return LoopSpec(self.kind, LoopFrame.TOOL, width=R, height=self.aspect * R)
        if self.kind is LoopKind.CIRCLE:
            return LoopSpec(self.kind, LoopFrame.TOOL, radius=R)
        return LoopSpec(self.kind, LoopFrame.TOOL, side1=self.side1, side2=self.side2).scaled(R)

    def loop(self, R: float, arm: Arm | None = None) -> XLoop:
        """The loop of size R [m], placed at the tool of the start posture."""
        arm = arm or self.spec.build()
        q = None if self.q_start is None else arm.configuration_from_angles(self.q_start)
        return self.loop_spec(R).build(arm, q)


StudyTask = PaperTask | CustomTask


def resolve_task(task: int | StudyTask) -> StudyTask:
    """The task object of a paper task number, or the task itself."""
    return paper_task(task) if isinstance(task, int) else task
