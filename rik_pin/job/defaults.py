"""The loop an arm runs when a job gives none.

A bundled arm with its own task map runs a member of one of the paper's task families
(pend3: the Task 1 line from (2, 0.1) to (2, 0.6); pend5: the Task 3 line from (3.5, 0.1)
to (3.5, 1.1); arm22: the Task 4 line from (1, 0, 0.5) shifted by (0.5, 0.5, 0.5)); any
other arm a 10 cm square in the tool's x-y plane at its start posture, halved until it is
within reach.
"""

from __future__ import annotations

import numpy as np

from ..kinematics import Arm, TaskMapKind, robot_name
from ..loops import LoopFrame, LoopKind, LoopSpec, XLoop
from ..solver import ReachReport, check_loop_reach, shrink_until_reachable

#: The loop of an arm with no paper task: a 10 cm square in the tool's x-y plane.
DEFAULT_TOOL_LOOP = LoopSpec(LoopKind.RECTANGLE, LoopFrame.TOOL, width=0.1, height=0.1)

#: The bundled arms' default loops (and the task map they are for): the paper's Task 1 at
#: R = 0.5 (pend3), Task 3 at R = 1 (pend5) and Task 4 at R = 0.5 (arm22) [m].
DEFAULT_LOOPS: dict[str, tuple[TaskMapKind, LoopSpec]] = {
    "pend3": (TaskMapKind.XY, LoopSpec(LoopKind.LINE, start=(2.0, 0.1), delta=(0.0, 0.5))),
    "pend5": (TaskMapKind.XY, LoopSpec(LoopKind.LINE, start=(3.5, 0.1), delta=(0.0, 1.0))),
    "arm22": (
        TaskMapKind.XYZ,
        LoopSpec(LoopKind.LINE, start=(1.0, 0.0, 0.5), delta=(0.5, 0.5, 0.5)),
    ),
}


def default_loop(arm: Arm, q_start: np.ndarray | None = None) -> XLoop:
    """The loop ``arm`` runs when none is given (see :func:`default_loop_checked`)."""
    return default_loop_checked(arm, q_start)[0]


def default_loop_checked(
    arm: Arm,
    q_start: np.ndarray | None = None,
    max_halvings: int = 4,
    joint_limits: bool = True,
) -> tuple[XLoop, ReachReport, int]:
    """The default loop of ``arm``, its reach report and how many times it was halved.

    A bundled arm's paper loop is checked but never shrunk (halvings 0). The tool-frame
    square :data:`DEFAULT_TOOL_LOOP` is halved (10 cm, 5 cm, 2.5 cm, ...) up to
    ``max_halvings`` times until :func:`~rik_pin.solver.check_loop_reach` passes; if it never
    does, the last (smallest) square is returned with its failing report. ``joint_limits``
    False checks the reach with the joint limits ignored (as the band's ``without_limits``).
    """
    name = robot_name(arm)
    if name in DEFAULT_LOOPS and q_start is None:
        kind, spec = DEFAULT_LOOPS[name]
        if arm.kind is kind:
            loop = spec.build()
            return loop, check_loop_reach(arm, loop, joint_limits=joint_limits), 0
    loop, _, report, halvings = shrink_until_reachable(
        arm, DEFAULT_TOOL_LOOP, q_start, max_halvings=max_halvings, joint_limits=joint_limits
    )
    return loop, report, halvings
