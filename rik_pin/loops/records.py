"""Loops to and from their JSON records (the ``loop`` entry of a results file)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._enums import parse_choice
from ..errors import InvalidLoopError, UnknownLoopKindError
from .base import LoopKind, XLoop, as_tuple
from .circle import CircleLoop, circle
from .polygon import PolygonLoop, line, parallelogram, rectangle, waypoints_csv
from .pose import PoseLoop


def loop_to_record(loop: XLoop, count: int = 400) -> dict[str, Any]:
    """The record of a loop: kind, parameters, arc length and a sampling, JSON-ready."""
    return loop.describe(count)


def loop_from_record(record: Mapping[str, Any]) -> XLoop:
    """Rebuild a loop from its record (``kind`` and ``parameters``), old files included.

    Polygons come back from their vertices whatever shape built them, circles from centre,
    radius and axes, pose loops from their position loop and keyframes.

    Raises:
        UnknownLoopKindError: the kind is not one rik_pin writes.
        InvalidLoopError: the parameters are missing or do not describe a loop.
    """
    try:
        return _from_parameters(str(record["kind"]), dict(record["parameters"]))
    except KeyError as exc:
        raise InvalidLoopError(f"loop record lacks {exc}") from None
    except (TypeError, ValueError) as exc:
        if isinstance(exc, (InvalidLoopError, UnknownLoopKindError)):
            raise
        raise InvalidLoopError(f"loop record is malformed: {exc}") from None


def _from_parameters(kind: str, parameters: dict[str, Any]) -> XLoop:
    if kind.startswith("pose-"):
        position = _from_parameters(str(parameters["position_kind"]), parameters["position"])
        return PoseLoop(
            position,
            as_tuple(parameters["keyframe_s"]),
            tuple(as_tuple(r) for r in parameters["keyframe_rotations"]),
            float(parameters["orientation_weight"]),
        )
    shape = parse_choice(LoopKind, kind, error=UnknownLoopKindError)
    if shape is LoopKind.CIRCLE:
        if "u" in parameters:
            return CircleLoop(
                as_tuple(parameters["center"]),
                float(parameters["radius"]),
                as_tuple(parameters["u"]),
                as_tuple(parameters["v"]),
            )
        return circle(parameters["start"], float(parameters["radius"]), parameters.get("center"))
    if "vertices" in parameters:
        vertices = np.asarray(parameters["vertices"], dtype=float)
        return PolygonLoop(
            tuple(as_tuple(v) for v in vertices), shape, str(parameters.get("path", ""))
        )
    if shape is LoopKind.LINE:
        return line(parameters["start"], parameters["delta"])
    if shape is LoopKind.RECTANGLE:
        return rectangle(parameters["corner"], parameters["width"], parameters["height"])
    if shape is LoopKind.PARALLELOGRAM:
        return parallelogram(parameters["start"], parameters["side1"], parameters["side2"])
    if shape is LoopKind.CSV:
        return waypoints_csv(parameters["path"], close=True)  # as older releases read it
    raise InvalidLoopError(f"a {kind} loop record needs its vertices")
