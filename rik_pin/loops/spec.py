"""One factory of X-loops: :class:`LoopSpec` names a shape and its sizes; ``build`` makes it.

The sizes are in the world frame or in the tool frame of an arm.

The command line, the study and :func:`tool_loop` all build their loops through it.

In the tool frame the loop starts at the tool's position at a start posture and its
vectors are along the tool's axes: ``delta`` (line), ``width`` x ``height`` (rectangle in
the tool's x-y plane), ``side1``, ``side2`` (parallelogram), ``radius`` (circle in the
tool's x-y plane, centre at -radius along tool x). For the ``xy`` task map the tool axes are
those of its heading in the plane. For the ``pose`` task map every loop holds the tool's
orientation at the start posture.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from .._enums import parse_choice
from ..errors import InvalidLoopError, UnknownLoopKindError
from ..kinematics import TaskMapKind, start_posture
from .base import LoopKind, XLoop, as_tuple
from .circle import CircleLoop, circle
from .polygon import PolygonLoop, line, parallelogram, rectangle, vector, waypoints_csv
from .pose import pose_loop

if TYPE_CHECKING:
    from ..kinematics import Arm


class LoopFrame(str, Enum):
    """The frame a loop's vectors are given in."""

    TOOL = "tool"
    WORLD = "world"


#: Parameters each kind needs (besides ``start`` in the world frame).
REQUIRED: dict[LoopKind, tuple[str, ...]] = {
    LoopKind.CIRCLE: ("radius",),
    LoopKind.CSV: ("csv",),
    LoopKind.LINE: ("delta",),
    LoopKind.PARALLELOGRAM: ("side1", "side2"),
    LoopKind.RECTANGLE: ("width", "height"),
}

#: Kinds that can be given in the tool frame.
TOOL_KINDS = (LoopKind.CIRCLE, LoopKind.LINE, LoopKind.PARALLELOGRAM, LoopKind.RECTANGLE)


@dataclass(frozen=True)
class LoopSpec:
    """What loop to build.

    Attributes:
        kind: the shape (``line``, ``rectangle``, ``parallelogram``, ``circle``, ``csv``).
        frame: ``world`` (``start`` is x(0)) or ``tool`` (the loop starts at the tool).
        start: x(0) [m] in the world frame: line start, rectangle lower-left corner,
            parallelogram corner, point of the circle.
        delta: line displacement to the far end [m].
        width, height: rectangle sides [m].
        side1, side2: parallelogram sides [m].
        radius: circle radius [m].
        csv: waypoint file, one point [m] per row.
        close: close an open waypoint path back to its first point (else it is an error).
    """

    kind: LoopKind
    frame: LoopFrame = LoopFrame.WORLD
    start: tuple[float, ...] | None = None
    delta: tuple[float, ...] | None = None
    width: float | None = None
    height: float | None = None
    side1: tuple[float, ...] | None = None
    side2: tuple[float, ...] | None = None
    radius: float | None = None
    csv: str | None = None
    close: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", _spec_kind(self.kind))
        object.__setattr__(self, "frame", parse_choice(LoopFrame, self.frame, "loop frame"))
        for name in ("start", "delta", "side1", "side2"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, as_tuple(value))
        if self.frame is LoopFrame.TOOL and self.kind not in TOOL_KINDS:
            raise InvalidLoopError(
                f"a {self.kind.value} loop cannot be given in the tool frame; tool-frame "
                f"kinds: {', '.join(k.value for k in TOOL_KINDS)}"
            )
        needed = list(REQUIRED[self.kind])
        if self.frame is LoopFrame.WORLD and self.kind is not LoopKind.CSV:
            needed.insert(0, "start")
        missing = [name for name in needed if getattr(self, name) is None]
        if missing:
            raise InvalidLoopError(
                f"a {self.kind.value} loop in the {self.frame.value} frame needs "
                f"{', '.join(missing)}"
            )

    def scaled(self, factor: float) -> LoopSpec:
        """The same shape with every size multiplied by ``factor`` (the start stays)."""
        values: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in ("delta", "side1", "side2"):
            if values[name] is not None:
                values[name] = tuple(factor * v for v in values[name])
        for name in ("width", "height", "radius"):
            if values[name] is not None:
                values[name] = factor * values[name]
        return LoopSpec(**values)

    def build(self, arm: Arm | None = None, q_start: np.ndarray | None = None) -> XLoop:
        """Make the loop.

        Args:
            arm: the arm; needed in the tool frame, and for a pose arm (the orientation).
            q_start: the start posture (default: :func:`~rik_pin.kinematics.start_posture`).

        Raises:
            InvalidLoopError: the parameters do not describe a closed path, or a tool-frame
                loop has no arm.
        """
        if self.frame is LoopFrame.TOOL:
            if arm is None:
                raise InvalidLoopError("a loop in the tool frame needs the arm")
            return self._tool_loop(arm, start_posture(arm) if q_start is None else q_start)
        loop = self._world_loop()
        if arm is not None and arm.kind is TaskMapKind.POSE and loop.dim == 3:
            q = start_posture(arm) if q_start is None else q_start
            return pose_loop(loop, arm.placement(q).rotation, arm.orientation_weight)
        return loop

    def _world_loop(self) -> XLoop:
        kind, start = self.kind, self.start
        if kind is LoopKind.LINE:
            return line(start, self.delta)
        if kind is LoopKind.RECTANGLE:
            assert self.width is not None and self.height is not None
            return rectangle(start, self.width, self.height)
        if kind is LoopKind.PARALLELOGRAM:
            return parallelogram(start, self.side1, self.side2)
        if kind is LoopKind.CIRCLE:
            assert self.radius is not None
            return circle(start, self.radius)
        assert self.csv is not None
        return waypoints_csv(self.csv, close=self.close)

    def _tool_loop(self, arm: Arm, q_start: np.ndarray) -> XLoop:
        placement = arm.placement(arm.check_configuration(q_start))
        rotation = np.array(placement.rotation)
        if arm.kind is TaskMapKind.XY:
            heading = np.arctan2(rotation[1, 0], rotation[0, 0])
            c, s = np.cos(heading), np.sin(heading)
            axes, origin = np.array([[c, -s], [s, c]]), placement.translation[:2].copy()
        else:
            axes, origin = rotation, placement.translation.copy()
        dim = len(origin)

        def world(local: Any, name: str) -> np.ndarray:
            values = vector(np.atleast_1d(np.asarray(local, dtype=float)), name)[:dim]
            return axes @ np.concatenate([values, np.zeros(dim - len(values))])

        base: XLoop
        if self.kind is LoopKind.LINE:
            base = line(origin, world(self.delta, "delta"))
        elif self.kind is LoopKind.RECTANGLE:
            a, b = float(self.width or 0.0), float(self.height or 0.0)
            if not (a > 0 and b > 0):
                raise InvalidLoopError(f"rectangle sides must be positive, got {a} and {b}")
            shape = parallelogram(origin, world([a, 0.0], "width"), world([0.0, b], "height"))
            base = PolygonLoop(shape.vertices, LoopKind.RECTANGLE)
        elif self.kind is LoopKind.PARALLELOGRAM:
            base = parallelogram(origin, world(self.side1, "side1"), world(self.side2, "side2"))
        else:
            radius = float(self.radius or 0.0)
            if not (np.isfinite(radius) and radius > 0):
                raise InvalidLoopError(f"circle radius must be positive, got {radius}")
            u, v = world([1.0, 0.0], "u"), world([0.0, 1.0], "v")
            base = CircleLoop(as_tuple(origin - radius * u), radius, as_tuple(u), as_tuple(v))
        if arm.kind is not TaskMapKind.POSE:
            return base
        return pose_loop(base, rotation, arm.orientation_weight)


def tool_loop(
    arm: Arm, kind: LoopKind | str, q_start: np.ndarray | None = None, **sizes: Any
) -> XLoop:
    """A loop in the tool frame of ``arm`` at ``q_start`` (default: its start posture).

    ``tool_loop(arm, "rectangle", width=0.1, height=0.1)`` is a 10 cm square in the tool's
    x-y plane, starting at the tool (orientation held for the ``pose`` task map).
    """
    return LoopSpec(_spec_kind(kind), LoopFrame.TOOL, **sizes).build(arm, q_start)


def _spec_kind(kind: LoopKind | str) -> LoopKind:
    """The kind of a spec, or :class:`UnknownLoopKindError` listing the kinds a spec builds."""
    valid = [k.value for k in REQUIRED]
    parsed = parse_choice(LoopKind, kind, error=lambda value, _: UnknownLoopKindError(value, valid))
    if parsed not in REQUIRED:
        raise UnknownLoopKindError(parsed.value, valid)
    return parsed
