"""Obstacle scenes: boxes, spheres and cylinders fixed in the arm's base (world) frame.

A scene file is YAML or JSON (``.json`` is read as JSON, anything else as YAML)::

    obstacles:
      - name: table              # unique; names the obstacle in collision messages
        shape: box
        size: [1.2, 0.8, 0.04]   # full side lengths along the box's x, y, z [m]
        position: [0.3, 0.0, -0.021]   # centre in the base frame [m]
        rpy: [0.0, 0.0, 0.0]     # roll, pitch, yaw [rad] (optional, default zeros)
      - name: post
        shape: cylinder          # axis along the cylinder's own z
        radius: 0.04             # [m]
        length: 0.9              # full length along its axis [m]
        position: [0.45, 0.35, 0.45]
      - name: lamp
        shape: sphere
        radius: 0.08
        position: [0.0, 0.5, 0.9]

Every entry is checked; a bad one raises :class:`~rik_pin.errors.SceneFileError` naming
the file, the entry (its index and name) and what is wrong or what is valid.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import SceneFileError


class ShapeKind(str, Enum):
    """The obstacle shapes a scene file may use."""

    BOX = "box"
    CYLINDER = "cylinder"
    SPHERE = "sphere"


#: The size keys of each shape (all lengths in metres).
SHAPE_KEYS: dict[ShapeKind, tuple[str, ...]] = {
    ShapeKind.BOX: ("size",),
    ShapeKind.CYLINDER: ("radius", "length"),
    ShapeKind.SPHERE: ("radius",),
}
_COMMON_KEYS = ("name", "shape", "position", "rpy")


@dataclass(frozen=True)
class Obstacle:
    """One fixed obstacle.

    Attributes:
        name: unique name, used in collision messages.
        shape: box, cylinder (axis along its z) or sphere.
        dimensions: box (size_x, size_y, size_z) full sides; cylinder (radius, length);
            sphere (radius,) [m].
        position: centre in the base frame [m].
        rpy: roll, pitch, yaw of the shape's frame in the base frame [rad].
    """

    name: str
    shape: ShapeKind
    dimensions: tuple[float, ...]
    position: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def placement(self) -> pin.SE3:
        """The shape's frame in the base frame."""
        rotation = pin.rpy.rpyToMatrix(*self.rpy)
        return pin.SE3(rotation, np.array(self.position, dtype=float))

    def geometry(self) -> Any:
        """The coal shape (``coal.Box``, ``coal.Cylinder`` or ``coal.Sphere``)."""
        import coal

        if self.shape is ShapeKind.BOX:
            return coal.Box(*self.dimensions)
        if self.shape is ShapeKind.CYLINDER:
            return coal.Cylinder(*self.dimensions)
        return coal.Sphere(self.dimensions[0])

    def to_dict(self) -> dict[str, Any]:
        """The entry as a scene file holds it."""
        keys = SHAPE_KEYS[self.shape]
        sizes: dict[str, Any] = (
            {"size": list(self.dimensions)}
            if self.shape is ShapeKind.BOX
            else dict(zip(keys, self.dimensions, strict=True))
        )
        return {
            "name": self.name,
            "shape": self.shape.value,
            **sizes,
            "position": list(self.position),
            "rpy": list(self.rpy),
        }


@dataclass(frozen=True)
class Scene:
    """Obstacles fixed in the base frame, and the file they came from.

    Attributes:
        obstacles: the obstacles, in file order (unique names).
        source: the scene file, if read from one.
    """

    obstacles: tuple[Obstacle, ...] = ()
    source: str | None = None

    @property
    def names(self) -> tuple[str, ...]:
        """Obstacle names in order."""
        return tuple(o.name for o in self.obstacles)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record in the scene file's layout (it reads back with :meth:`from_dict`)."""
        return {"obstacles": [o.to_dict() for o in self.obstacles]}

    @classmethod
    def from_dict(cls, data: object, source: str | None = None) -> Scene:
        """Validate a parsed scene file (``{"obstacles": [...]}`` or a bare list).

        Raises:
            SceneFileError: the layout or an entry is wrong (the message names it).
        """
        where = source or "scene"
        if isinstance(data, Mapping):
            unknown = sorted(set(map(str, data)) - {"obstacles"})
            if unknown:
                raise SceneFileError(
                    f"{where}: unknown top-level key(s) {', '.join(unknown)}; valid: obstacles"
                )
            data = data.get("obstacles", [])
        if data is None:
            data = []
        if not isinstance(data, list):
            raise SceneFileError(f"{where}: 'obstacles' must be a list of entries")
        obstacles: list[Obstacle] = []
        seen: set[str] = set()
        for index, entry in enumerate(data):
            obstacle = _parse_entry(entry, index, where)
            if obstacle.name in seen:
                raise SceneFileError(
                    f"{where}: obstacle {index} ({obstacle.name!r}): the name is used twice"
                )
            seen.add(obstacle.name)
            obstacles.append(obstacle)
        return cls(tuple(obstacles), source)


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file (JSON if it ends in ``.json``, else YAML).

    Raises:
        SceneFileError: the file is missing, does not parse, or has a bad entry.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneFileError(f"obstacle scene file not found: {str(path)!r}")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneFileError(f"{path}: cannot read the scene file ({exc})") from None
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            import yaml

            data = yaml.safe_load(text)
    except Exception as exc:  # json.JSONDecodeError or yaml.YAMLError
        raise SceneFileError(f"{path}: not valid {_format(path)} ({exc})") from None
    return Scene.from_dict(data, str(path))


def _format(path: Path) -> str:
    return "JSON" if path.suffix.lower() == ".json" else "YAML"


def _parse_entry(entry: object, index: int, where: str) -> Obstacle:
    """One validated obstacle from a scene entry."""
    label = f"{where}: obstacle {index}"
    if not isinstance(entry, Mapping):
        raise SceneFileError(f"{label}: an entry must be a mapping with name, shape, ...")
    name = entry.get("name", f"obstacle_{index}")
    if not isinstance(name, str) or not name:
        raise SceneFileError(f"{label}: 'name' must be a non-empty string")
    label = f"{label} ({name!r})"
    shape_text = entry.get("shape")
    try:
        shape = ShapeKind(shape_text)
    except ValueError:
        valid = ", ".join(k.value for k in ShapeKind)
        raise SceneFileError(f"{label}: unknown shape {shape_text!r}; valid: {valid}") from None
    keys = SHAPE_KEYS[shape]
    unknown = sorted(set(map(str, entry)) - set(_COMMON_KEYS) - set(keys))
    if unknown:
        valid = ", ".join((*_COMMON_KEYS, *keys))
        raise SceneFileError(
            f"{label}: unknown key(s) {', '.join(unknown)} for a {shape.value}; valid: {valid}"
        )
    if shape is ShapeKind.BOX:
        dimensions = _vector(entry, "size", 3, label, positive=True)
    else:
        dimensions = tuple(_number(entry, key, label, positive=True) for key in keys)
    position = _vector(entry, "position", 3, label)
    rpy = _vector(entry, "rpy", 3, label) if "rpy" in entry else (0.0, 0.0, 0.0)
    return Obstacle(name, shape, dimensions, position, rpy)  # type: ignore[arg-type]


def _number(entry: Mapping[str, Any], key: str, label: str, positive: bool = False) -> float:
    if key not in entry:
        raise SceneFileError(f"{label}: missing {key!r}")
    value = entry[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneFileError(f"{label}: {key!r} must be a number [m], got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0):
        need = "a finite positive" if positive else "a finite"
        raise SceneFileError(f"{label}: {key!r} must be {need} number [m], got {value!r}")
    return value


def _vector(
    entry: Mapping[str, Any], key: str, size: int, label: str, positive: bool = False
) -> tuple[float, ...]:
    if key not in entry:
        raise SceneFileError(f"{label}: missing {key!r} ({size} numbers)")
    value = entry[key]
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != size:
        raise SceneFileError(f"{label}: {key!r} must be a list of {size} numbers, got {value!r}")
    return tuple(_number({key: v}, key, label, positive) for v in value)
