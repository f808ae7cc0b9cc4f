"""The paper's tasks (Section 5) and the default task of each bundled arm.

A :class:`PaperTask` names the arm, the loop family x_R(s) and the values of R it is
swept over; ``loop(R)`` builds one member of the family.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .errors import UnknownChoiceError
from .loops import XLoop, line, parallelogram, rectangle

#: Folder holding the bundled URDFs (``urdf/`` at the top of the repository).
URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


@dataclass(frozen=True)
class PaperTask:
    """One experiment of Section 5.

    Attributes:
        number: the paper's task number (1..5) or 0 for Table 1.
        title: a short description.
        urdf: file name of the arm in ``urdf/``.
        task_map: task map of the arm (``xy`` or ``xyz``).
        family: loop family, one of ``line``, ``rectangle``, ``parallelogram``, ``table1``.
        r_values: the values of R [m] the family is swept over.
        direction_weights: whether the paper uses weighted e4 over several directions.

    """

    number: int
    title: str
    urdf: str
    task_map: str
    family: str
    r_values: tuple[float, ...]
    direction_weights: bool = False

    @property
    def urdf_path(self) -> Path:
        """Absolute path of the arm's URDF."""
        return URDF_DIR / self.urdf

    def loop(self, R: float) -> XLoop:
        """The X-loop of this task for parameter R [m]."""
        R = float(R)
        if self.number == 1:
            return line([2.0, 0.1], [0.0, R])
        if self.number == 2:
            return rectangle([2.0 - R, 0.1], R, 2 * R)
        if self.number == 3:
            return line([3.5, 0.1], [0.0, R])
        if self.number == 4:
            return line([1.0, 0.0, 0.5], [R, R, R])
        if self.number == 5:
            return parallelogram([1.0, 0.0, 0.5], [R, R, R], [0.0, R, 0.0])
        return line([R, 0.1], [0.0, 2.0])  # Table 1


def _steps(first: float, last: float, step: float) -> tuple[float, ...]:
    count = int(round((last - first) / step)) + 1
    return tuple(round(first + i * step, 10) for i in range(count))


#: The paper's five tasks and Table 1 (number 0), by number.
PAPER_TASKS: dict[int, PaperTask] = {
    1: PaperTask(
        1,
        "pend3, out-and-back line from (2, 0.1) along +y",
        "pend3.urdf",
        "xy",
        "line",
        _steps(0.1, 1.5, 0.1),
    ),
    2: PaperTask(
        2,
        "pend3, rectangle from (2 - R, 0.1), sides R and 2R",
        "pend3.urdf",
        "xy",
        "rectangle",
        _steps(0.1, 0.8, 0.05),
        direction_weights=True,
    ),
    3: PaperTask(
        3,
        "pend5, out-and-back line from (3.5, 0.1) along +y",
        "pend5.urdf",
        "xy",
        "line",
        _steps(0.1, 2.5, 0.1),
    ),
    4: PaperTask(
        4,
        "arm22, line from (1, 0, 0.5) shifted by (R, R, R)",
        "arm22.urdf",
        "xyz",
        "line",
        _steps(0.1, 1.1, 0.1),
    ),
    5: PaperTask(
        5,
        "arm22, parallelogram spanned by (R, R, R) and (0, R, 0)",
        "arm22.urdf",
        "xyz",
        "parallelogram",
        _steps(0.1, 0.9, 0.1),
        direction_weights=True,
    ),
    0: PaperTask(
        0,
        "Table 1: pend5, line of length 2 along +y from (R, 0.1)",
        "pend5.urdf",
        "xy",
        "table1",
        (2.5, 3.0, 3.5, 4.0),
    ),
}

#: The paper's Table 1: R [m] -> (entry configurations, min, max, mean, std of L [deg]).
PAPER_TABLE1: dict[float, tuple[int, float, float, float, float]] = {
    2.5: (2128, 51.0, 190.3, 106.7, 26.8),
    3.0: (1150, 47.2, 198.0, 93.9, 23.6),
    3.5: (614, 44.7, 141.2, 86.8, 20.0),
    4.0: (326, 44.4, 128.6, 88.8, 19.3),
}

#: Default task of each bundled arm (URDF stem -> (task number, R)).
DEFAULT_TASKS: dict[str, tuple[int, float]] = {
    "pend3": (1, 0.5),
    "pend5": (3, 1.0),
    "arm22": (4, 0.5),
}


def paper_task(number: int) -> PaperTask:
    """The paper's task ``number`` (1..5, or 0 for Table 1)."""
    if number not in PAPER_TASKS:
        raise UnknownChoiceError("paper task", number, [str(n) for n in PAPER_TASKS])
    return PAPER_TASKS[number]
