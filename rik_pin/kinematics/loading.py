"""Loading arms: any URDF file, the bundled paper arms, and example-robot-data's robots.

``load_robot("pend5")`` finds the bundled pendulum in the installed package
(``rik_pin/data/urdf``); ``load_robot("panda", task_map="pose")`` loads the URDF that
example-robot-data ships (meshes through its package folder), locks the joints that are not
part of the arm (panda's fingers) with Pinocchio's reduced model and picks the tool frame.
:data:`ROBOT_DEFAULTS` gives each known arm its tool frame, default task map, locked joints
and a *start posture* away from singularities, where tool-frame loops are placed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import (
    JointValueError,
    ToolFrameError,
    UnknownChoiceError,
    UnknownFrameError,
    UrdfNotFoundError,
)
from .arm import Arm
from .chain import frame_index, frame_moves, off_chain_joints, tool_frame_candidates
from .task_maps import ORIENTATION_WEIGHT, TaskMap, TaskMapKind

#: The arms shipped inside the package (``rik_pin/data/urdf/<name>.urdf``).
BUNDLED_ARMS = ("arm22", "pend3", "pend5")


@dataclass(frozen=True)
class RobotDefaults:
    """Defaults of one known arm.

    Attributes:
        frame: tool frame (None: the model's last frame).
        task_map: task map used when none is asked for.
        lock: joints that are not part of the arm, locked at their neutral value.
        start: start posture, one value per joint of the arm (after locking) [rad].
    """

    frame: str | None = None
    task_map: TaskMapKind = TaskMapKind.XYZ
    lock: tuple[str, ...] = ()
    start: tuple[float, ...] = field(default_factory=tuple)


_UR_START = (0.0, -1.2, 1.6, -1.97, -1.57, 0.0)

#: Known arms: tool frame, task map, locked joints and a start posture.
ROBOT_DEFAULTS: dict[str, RobotDefaults] = {
    "arm22": RobotDefaults("tip", TaskMapKind.XYZ, (), (0.0, 0.5, 0.5, 0.5)),
    "pend3": RobotDefaults("tip", TaskMapKind.XY, (), (0.0, 0.6, 0.6)),
    "pend5": RobotDefaults("tip", TaskMapKind.XY, (), (0.0, 0.4, 0.4, 0.4, 0.4)),
    "ur5": RobotDefaults("tool0", TaskMapKind.XYZ, (), _UR_START),
    "ur10": RobotDefaults("tool0", TaskMapKind.XYZ, (), _UR_START),
    "ur3": RobotDefaults("tool0", TaskMapKind.XYZ, (), _UR_START),
    **{
        f"ur{size}_{variant}": RobotDefaults("tool0", TaskMapKind.XYZ, (), _UR_START)
        for size in (3, 5, 10)
        for variant in ("gripper", "limited")
    },
    "panda": RobotDefaults(
        "panda_hand_tcp",
        TaskMapKind.XYZ,
        ("panda_finger_joint1", "panda_finger_joint2"),
        (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ),
    "kinova": RobotDefaults(
        "j2s6s200_end_effector", TaskMapKind.XYZ, (), (0.0, 3.4, 1.6, 0.5, 1.2, 0.0)
    ),
    "z1": RobotDefaults(
        "gripperMover", TaskMapKind.XYZ, ("jointGripper",), (0.0, 1.2, -1.0, -0.3, 0.0, 0.0)
    ),
}

Lock = Sequence[str] | Mapping[str, float | None]

#: Without a known tool frame, a model whose longest chain leaves more joints than this
#: (a gripper's fingers) off is not guessed at: the user names the tool frame.
MAX_GUESSED_OFF_CHAIN = 3


def bundled_urdf(name: str) -> Path:
    """Path of a bundled arm's URDF inside the installed package.

    Raises:
        UnknownChoiceError: ``name`` is not one of :data:`BUNDLED_ARMS`.
    """
    if name not in BUNDLED_ARMS:
        raise UnknownChoiceError("bundled arm", name, BUNDLED_ARMS)
    return Path(str(resources.files("rik_pin") / "data" / "urdf" / f"{name}.urdf"))


def bundled_name(path: str | Path) -> str | None:
    """The bundled arm a URDF path names (by its file name ``<name>.urdf``), or None."""
    path = Path(path)
    return path.stem if path.suffix == ".urdf" and path.stem in BUNDLED_ARMS else None


def robot_names() -> list[str]:
    """Names :func:`load_robot` takes: the bundled arms and example-robot-data's robots."""
    import example_robot_data

    return sorted(set(BUNDLED_ARMS) | set(example_robot_data.ROBOTS))


def default_task_map(name: str | None) -> TaskMapKind:
    """The task map of a known arm (``xyz`` for any other)."""
    return ROBOT_DEFAULTS.get(name or "", RobotDefaults()).task_map


def load_urdf(
    path: str | Path,
    frame: str | None = None,
    task_map: TaskMap | TaskMapKind | str | None = None,
    package_dirs: Sequence[str | Path] = (),
    lock: Lock = (),
    orientation_weight: float = ORIENTATION_WEIGHT,
    check_redundancy: bool = True,
    source: str | None = None,
) -> Arm:
    """Load an arm from a URDF file through Pinocchio.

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

    Raises:
        UrdfNotFoundError: the file does not exist or Pinocchio cannot parse it.
        UnknownChoiceError: a joint to lock is not in the model (the message lists them).
    """
    path = Path(path)
    if not path.is_file():
        what = "is a directory, not a URDF file" if path.is_dir() else "not found"
        raise UrdfNotFoundError(f"URDF file {what}: {str(path)!r}")
    try:
        model = pin.buildModelFromUrdf(str(path))
    except (RuntimeError, ValueError) as exc:
        raise UrdfNotFoundError(f"Pinocchio cannot parse URDF {str(path)!r}: {exc}") from exc
    dirs = [str(d) for d in package_dirs] or [str(path.parent)]
    try:
        visual_model = pin.buildGeomFromUrdf(
            model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs
        )
    except (RuntimeError, ValueError):
        visual_model = None  # meshes that cannot be found: the playback draws sticks
    frame, lock, notes = _tool_chain(model, frame, lock)
    model, visual_model, locked = _lock_joints(model, visual_model, lock)
    name = bundled_name(path)
    arm = Arm(
        model,
        frame=frame,
        task_map=task_map if task_map is not None else default_task_map(name),
        orientation_weight=orientation_weight,
        source=source or str(path),
        visual_model=visual_model,
        check_redundancy=check_redundancy,
        locked=locked,
        package_dirs=[str(d) for d in package_dirs],
    )
    arm.urdf_file = str(path.resolve())
    arm.notes = tuple(notes)
    return arm


def _lock_values(lock: Lock) -> dict[str, float | None]:
    """Joints to lock as name -> value (None: neutral), from names or a mapping."""
    return dict(lock) if isinstance(lock, Mapping) else dict.fromkeys(lock)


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
    given = _lock_values(lock)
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
    import example_robot_data

    if name not in example_robot_data.ROBOTS:
        raise UnknownChoiceError("robot", name, robot_names())
    instance = example_robot_data.ROBOTS[name]()
    arm = load_urdf(
        instance.df_path,
        frame=frame or defaults.frame,
        task_map=kind,
        # meshes are package://example-robot-data/robots/...: the share folder holds that package
        package_dirs=[str(Path(instance.model_path).resolve().parent.parent), instance.model_path],
        lock=locks,
        orientation_weight=orientation_weight,
        check_redundancy=check_redundancy,
        source=f"robot:{name}",
    )
    srdf = getattr(instance, "srdf_path", None)
    arm.srdf_file = str(Path(srdf).resolve()) if srdf and Path(srdf).is_file() else None
    return arm


def robot_name(arm: Arm) -> str | None:
    """The robot name of an arm: from its source ``robot:NAME``, else a bundled URDF's name.

    None for any other arm.
    """
    source = arm.source or ""
    if source.startswith("robot:"):
        return source[len("robot:") :]
    return bundled_name(source) if source else None


def start_posture(arm: Arm, name: str | None = None, samples: int = 256) -> np.ndarray:
    """A start configuration with room to move.

    A known arm's ready posture (clamped into the limits); for any other arm, among
    ``samples`` configurations drawn inside the limits (seed 0, so the choice is
    reproducible) the one whose task Jacobian has the largest smallest singular value d_min
    [m/rad]: the posture that moves the tool most easily along its weakest task direction.
    ``name`` defaults to the robot name of an arm loaded by :func:`load_robot`.
    """
    defaults = ROBOT_DEFAULTS.get(name or robot_name(arm) or "")
    if defaults is not None and len(defaults.start) == arm.nv:
        return arm.limits.clamp(arm.configuration_from_angles(np.array(defaults.start)))
    rng = np.random.default_rng(0)
    candidates = np.array([arm.random_configuration(rng) for _ in range(samples)])
    d_min = np.linalg.svd(arm.jacobian_batch(candidates), compute_uv=False)[:, -1]
    return np.asarray(candidates[int(np.argmax(d_min))])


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


def _lock_joints(
    model: pin.Model, visual_model: pin.GeometryModel | None, lock: Lock
) -> tuple[pin.Model, pin.GeometryModel | None, dict[str, float]]:
    """Pinocchio's reduced model with the ``lock`` joints fixed (neutral or given values)."""
    if not lock:
        return model, visual_model, {}
    values = _lock_values(lock)
    names = list(model.names)[1:]
    reference = pin.neutral(model)
    ids = []
    locked: dict[str, float] = {}
    for name, value in values.items():
        if name not in names:
            raise UnknownChoiceError("joint to lock", name, names)
        joint_id = model.getJointId(name)
        joint = model.joints[joint_id]
        i = joint.idx_q
        continuous = joint.nq == 2 and joint.nv == 1  # (cos, sin) of its angle
        if value is not None:
            if not np.isfinite(value):
                raise JointValueError(f"joint {name!r} cannot be locked at {value}: not finite")
            if continuous:
                reference[i : i + 2] = np.cos(float(value)), np.sin(float(value))
            elif joint.nq == 1:
                low, high = model.lowerPositionLimit[i], model.upperPositionLimit[i]
                if not low <= value <= high:
                    raise JointValueError(
                        f"joint {name!r} cannot be locked at {value:g}: outside its limits "
                        f"[{low:g}, {high:g}]"
                    )
                reference[i] = float(value)
            else:
                raise UnknownChoiceError(
                    "joint to lock at a value (one-dof or continuous joints only)", name, names
                )
        # continuous joints are recorded by their angle, so that the record locks them again
        locked[name] = (
            float(np.arctan2(reference[i + 1], reference[i])) if continuous else float(reference[i])
        )
        ids.append(joint_id)
    if visual_model is None:
        return pin.buildReducedModel(model, ids, reference), None, locked
    reduced, geometry = pin.buildReducedModel(model, visual_model, ids, reference)
    return reduced, geometry, locked
