"""X-loops layer: closed task-space paths by arc length, their factory and their records."""

from .base import LoopKind, XLoop
from .circle import CircleLoop, circle
from .polygon import PolygonLoop, line, parallelogram, rectangle, waypoints_csv
from .pose import PoseLoop, pose_loop
from .records import loop_from_record, loop_to_record
from .spec import TOOL_KINDS, LoopFrame, LoopSpec, tool_loop

__all__ = [
    "CircleLoop",
    "LoopFrame",
    "LoopKind",
    "LoopSpec",
    "PolygonLoop",
    "PoseLoop",
    "TOOL_KINDS",
    "XLoop",
    "circle",
    "line",
    "loop_from_record",
    "loop_to_record",
    "parallelogram",
    "pose_loop",
    "rectangle",
    "tool_loop",
    "waypoints_csv",
]
