"""Loading arms: any URDF file, the bundled paper arms, and example-robot-data's robots.

``load_robot("pend5")`` finds the bundled pendulum in the installed package
(``rik_pin/data/urdf``); ``load_robot("panda", task_map="pose")`` loads the URDF that
example-robot-data ships, locks the joints that are not part of the arm (panda's fingers)
with Pinocchio's reduced model and picks the tool frame (the names and their defaults are
in :mod:`.registry`, locking in :mod:`.locking`). Only the kinematics is read: the arm
parses its meshes when something first draws it (:attr:`~.arm.Arm.visual_model`), and the
collision layer reads the collision geometry when it builds a collision model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pinocchio as pin

from ..errors import (
    InvalidOptionError,
    RedundancyError,
    ToolFrameError,
    UnknownChoiceError,
    UnknownFrameError,
    UrdfNotFoundError,
)
from .arm import Arm
from .chain import frame_index, frame_moves, off_chain_joints, tool_frame_candidates
from .locking import Lock, lock_joints, lock_values
from .registry import (
    BUNDLED_ARMS,
    ROBOT_DEFAULTS,
    RobotDefaults,
    bundled_name,
    bundled_urdf,
    default_task_map,
    robot_files,
)
from .task_maps import ORIENTATION_WEIGHT, TaskMap, TaskMapKind

#: Without a known tool frame, a model whose longest chain leaves more joints than this
#: (a gripper's fingers) off is not guessed at: the user names the tool frame.
MAX_GUESSED_OFF_CHAIN = 3


def load_urdf(
    path: str | Path,
    frame: str | None = None,
    task_map: TaskMap | TaskMapKind | str | None = None,
    package_dirs: Sequence[str | Path] = (),
    lock: Lock = (),
    orientation_weight: float = ORIENTATION_WEIGHT,
    check_redundancy: bool = True,
    source: str | None = None,
    srdf_file: str | None = None,
) -> Arm:
    """Load an arm from a URDF file through Pinocchio (its kinematics; meshes when drawn).

    Args:
        path: URDF file.
        frame: tip frame (default: a bundled arm's ``tip``, else the model's last frame).
        task_map: task map (default: the bundled arm's, else ``xyz``).
        package_dirs: folders that ``package://`` mesh paths are relative to.
        lock: joints to lock out of the model (Pinocchio's reduced model), as names
            (locked at their neutral value) or a name -> value mapping (a continuous
            joint's value is its angle).
        orientation_weight: w of the ``pose`` task map [m/rad].
        check_redundancy: raise unless the arm is redundant for the task map.
        source: what to record as the arm's source (default: the path).
        srdf_file: the robot's SRDF (its disabled collision pairs), if it has one.

    Raises:
        UrdfNotFoundError: the file does not exist or Pinocchio cannot parse it.
        UnknownChoiceError: a joint to lock is not in the model (the message lists them).
    """
    path = check_urdf_path(path)
    for folder in package_dirs:
        if not Path(folder).is_dir():
            raise UrdfNotFoundError(
                f"package folder {str(folder)!r} (--package-dir) does not exist or is not a folder"
            )
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        raise UrdfNotFoundError(f"Pinocchio cannot parse URDF {str(path)!r}: {exc}") from exc
    if model.nv == 0:
        raise RedundancyError(
            f"the URDF {str(path)!r} has no movable joints (only fixed ones, or a single link); "
            "repeatable IK needs an arm with joints"
        )
    frame, lock, notes = _tool_chain(model, frame, lock)
    model, locked = lock_joints(model, lock)
    return Arm(
        model,
        frame=frame,
        task_map=task_map if task_map is not None else default_task_map(bundled_name(path)),
        orientation_weight=orientation_weight,
        source=source or str(path),
        check_redundancy=check_redundancy,
        locked=locked,
        package_dirs=[str(d) for d in package_dirs],
        urdf_file=str(path.resolve()),
        srdf_file=srdf_file,
        notes=notes,
    )


def check_urdf_path(path: str | Path) -> Path:
    """``path`` as a Path, if it names a non-empty regular file.

    Raises:
        UrdfNotFoundError: it does not exist, is a folder, a device or a pipe, or is empty
            (the message says which).
    """
    path = Path(path)
    if not path.is_file():
        if path.is_dir():
            what = "is a directory, not a URDF file"
        elif path.exists():
            what = "is a device or a pipe, not a URDF file"
        else:
            what = "not found"
        raise UrdfNotFoundError(f"URDF file {what}: {str(path)!r}")
    if path.stat().st_size == 0:
        raise UrdfNotFoundError(f"URDF file {str(path)!r} is empty")
    return path


def _tool_chain(model: pin.Model, frame: str | None, lock: Lock) -> tuple[str, Lock, list[str]]:
    """The tool frame (given, or the one candidate) and the locks that keep only its chain.

    Raises:
        UnknownFrameError: the frame is not in the model.
        ToolFrameError: no frame was given and the model has several candidates, or the
            frame's Jacobian is zero (a fixed sensor frame).
    """
    names = [f.name for f in model.frames]
    candidates = tool_frame_candidates(model) if frame is None else []
    if len(candidates) > 1:
        raise ToolFrameError(
            f"the model has {len(candidates)} arms of equal length and no known tool frame",
            candidates,
        )
    if frame is None:
        frame = candidates[0] if candidates else names[-1]
    if frame not in names:
        raise UnknownFrameError(frame, names)
    frame_id = frame_index(model, frame)
    off, bases = off_chain_joints(model, frame_id)
    if candidates and len(off) > MAX_GUESSED_OFF_CHAIN:  # a head, a base, ...: do not guess
        raise ToolFrameError(
            f"the model has {model.njoints - 1} joints, {len(off)} of them off the "
            f"chain to its longest arm's tip, and no known tool frame",
            candidates,
        )
    if not frame_moves(model, frame_id):
        raise ToolFrameError(
            f"no joint moves the frame {frame!r} (its Jacobian is zero)",
            tool_frame_candidates(model),
        )
    given = lock_values(lock)
    notes = []
    if bases:
        notes.append(f"the base joint {', '.join(bases)} is locked: the base is fixed here")
    extra = [j for j in off + bases if j not in given]
    if extra:
        shown = ", ".join(extra[:6]) + (", ..." if len(extra) > 6 else "")
        notes.append(f"{len(extra)} joints not on the chain to {frame!r} are locked: {shown}")
    return frame, {**given, **dict.fromkeys(extra)}, notes


def load_robot(
    name: str,
    task_map: TaskMap | TaskMapKind | str | None = None,
    frame: str | None = None,
    lock: Lock | None = None,
    orientation_weight: float = ORIENTATION_WEIGHT,
    check_redundancy: bool = True,
) -> Arm:
    """Load a bundled arm (``pend3``, ``pend5``, ``arm22``) or an example-robot-data robot.

    Args:
        name: robot name (``pend5``, ``ur5``, ``panda``, ``kinova``, ``z1``, ...).
        task_map: task map (default: the known arm's, else ``xyz``).
        frame: tool frame (default: the known arm's, else the model's last frame).
        lock: joints to lock; ``None`` takes the known arm's default (panda's fingers).
        orientation_weight: w of the ``pose`` task map [m/rad].
        check_redundancy: raise unless the arm is redundant for the task map.

    Raises:
        UnknownChoiceError: ``name`` is not a known robot (the message lists the names).
    """
    defaults = ROBOT_DEFAULTS.get(name, RobotDefaults())
    kind = task_map if task_map is not None else defaults.task_map
    locks: Lock = defaults.lock if lock is None else lock
    if name in BUNDLED_ARMS:
        return load_urdf(
            bundled_urdf(name),
            frame=frame or defaults.frame,
            task_map=kind,
            lock=locks,
            orientation_weight=orientation_weight,
            check_redundancy=check_redundancy,
            source=f"robot:{name}",
        )
    files = robot_files(name)
    return load_urdf(
        files.urdf,
        frame=frame or defaults.frame,
        task_map=kind,
        package_dirs=files.package_dirs,
        lock=locks,
        orientation_weight=orientation_weight,
        check_redundancy=check_redundancy,
        source=f"robot:{name}",
        srdf_file=files.srdf,
    )


@dataclass(frozen=True)
class ArmSpec:
    """Everything needed to build an :class:`~.arm.Arm`; picklable, hashable and JSON-able.

    Attributes:
        urdf: URDF file (or None with ``robot``).
        robot: bundled or example-robot-data name (or None with ``urdf``).
        frame: tool frame (default: the known arm's, else the last frame).
        task_map: task map (default: the known arm's, else ``xyz``).
        package_dirs: folders of ``package://`` mesh paths (URDF files).
        lock: (joint, value or None for neutral) pairs; None takes the robot's defaults.
        orientation_weight: w of the ``pose`` task map [m/rad].
        check_redundancy: raise unless the arm is redundant for the task map.
    """

    urdf: str | None = None
    robot: str | None = None
    frame: str | None = None
    task_map: TaskMapKind | None = None
    package_dirs: tuple[str, ...] = ()
    lock: tuple[tuple[str, float | None], ...] | None = None
    orientation_weight: float = ORIENTATION_WEIGHT
    check_redundancy: bool = True

    def __post_init__(self) -> None:
        for what, value in (("robot name", self.robot), ("URDF path", self.urdf)):
            if value is not None and not str(value).strip():
                raise InvalidOptionError(f"the {what} is empty; give a name or a URDF file")
        if self.lock is not None:
            names = [name for name, _ in self.lock]
            twice = sorted({n for n in names if names.count(n) > 1})
            if twice:
                raise InvalidOptionError(
                    f"joint {', '.join(twice)} is locked more than once (--lock); lock each "
                    "joint once"
                )

    @property
    def name(self) -> str:
        """The robot name, or the URDF file's stem."""
        return self.robot or Path(self.urdf or "arm").stem

    def build(self) -> Arm:
        """Load the arm.

        Raises:
            UnknownChoiceError: neither ``urdf`` nor ``robot`` is given.
        """
        lock = None if self.lock is None else dict(self.lock)
        if self.robot is not None:
            return load_robot(
                self.robot,
                self.task_map,
                self.frame,
                lock,
                self.orientation_weight,
                self.check_redundancy,
            )
        if self.urdf is None:
            raise UnknownChoiceError("arm source", None, ["urdf", "robot"])
        return load_urdf(
            self.urdf,
            frame=self.frame,
            task_map=self.task_map,
            package_dirs=self.package_dirs,
            lock=lock or {},
            orientation_weight=self.orientation_weight,
            check_redundancy=self.check_redundancy,
        )

    @classmethod
    def from_record(cls, record: Mapping[str, Any]) -> ArmSpec:
        """The spec of an arm from its :meth:`~.arm.Arm.describe` record.

        A URDF recorded by a relative path that does not resolve from here is read from the
        record's absolute ``urdf_file``.
        """
        source = str(record["urdf"])
        robot = source[len("robot:") :] if source.startswith("robot:") else None
        if robot is None and not Path(source).is_file() and record.get("urdf_file"):
            source = str(record["urdf_file"])  # a relative path, read from another folder
        return cls(
            urdf=None if robot else source,
            robot=robot,
            frame=record.get("tip_frame"),
            task_map=TaskMapKind(record.get("task_map", "xyz")),
            package_dirs=tuple(record.get("package_dirs", ())),
            lock=tuple(record.get("locked", {}).items()),
            orientation_weight=float(record.get("orientation_weight", ORIENTATION_WEIGHT)),
            check_redundancy=False,
        )
