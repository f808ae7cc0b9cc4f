"""Arms from example-robot-data, by name, with sensible defaults for well-known ones.

``load_robot("panda", task="pose")`` loads the URDF that example-robot-data ships (meshes
found through its package folder), locks the joints that are not part of the arm (panda's
fingers) with Pinocchio's reduced model, and picks the tool frame. :data:`ROBOT_DEFAULTS`
also gives each known arm a *start posture*, away from singularities, from which loops
given relative to the tool (:func:`~rik_pin.loops.relative_loop`) are placed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import UnknownChoiceError
from .loops import XLoop, tool_frame_loop
from .robot import ORIENTATION_WEIGHT, Arm


@dataclass(frozen=True)
class RobotDefaults:
    """Defaults of one example-robot-data arm.

    Attributes:
        frame: tool frame.
        lock: joints that are not part of the arm, locked at their neutral value.
        start: start posture, one value per joint of the arm (after locking) [rad].
    """

    frame: str | None = None
    lock: tuple[str, ...] = ()
    start: tuple[float, ...] = field(default_factory=tuple)


#: Known arms: tool frame, locked joints and a start posture.
ROBOT_DEFAULTS: dict[str, RobotDefaults] = {
    "ur5": RobotDefaults("tool0", (), (0.0, -1.2, 1.6, -1.97, -1.57, 0.0)),
    "ur10": RobotDefaults("tool0", (), (0.0, -1.2, 1.6, -1.97, -1.57, 0.0)),
    "ur3": RobotDefaults("tool0", (), (0.0, -1.2, 1.6, -1.97, -1.57, 0.0)),
    "panda": RobotDefaults(
        "panda_hand_tcp",
        ("panda_finger_joint1", "panda_finger_joint2"),
        (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ),
    "kinova": RobotDefaults("j2s6s200_end_effector", (), (0.0, 3.4, 1.6, 0.5, 1.2, 0.0)),
    "z1": RobotDefaults("gripperMover", ("jointGripper",), (0.0, 1.2, -1.0, -0.3, 0.0, 0.0)),
}


def robot_names() -> list[str]:
    """Names of every robot example-robot-data can load."""
    import example_robot_data

    return sorted(example_robot_data.ROBOTS)


def load_robot(
    name: str,
    task: str = "xyz",
    frame: str | None = None,
    lock: Sequence[str] | Mapping[str, float] | None = None,
    orientation_weight: float = ORIENTATION_WEIGHT,
    check_redundancy: bool = True,
) -> Arm:
    """Load the example-robot-data robot ``name`` as an :class:`~rik_pin.robot.Arm`.

    Args:
        name: robot name (``ur5``, ``panda``, ``kinova``, ``z1``, ...).
        task: task map.
        frame: tool frame (default: the known arm's, else the model's last frame).
        lock: joints to lock; ``None`` takes the known arm's default (panda's fingers).
        orientation_weight: w of the ``pose`` task map [m/rad].
        check_redundancy: raise unless the arm is redundant for the task map.

    Raises:
        UnknownChoiceError: ``name`` is not an example-robot-data robot (lists the names).
    """
    import example_robot_data

    if name not in example_robot_data.ROBOTS:
        raise UnknownChoiceError("robot", name, robot_names())
    loader = example_robot_data.ROBOTS[name]
    defaults = ROBOT_DEFAULTS.get(name, RobotDefaults())
    instance = loader()
    return Arm.from_urdf(
        instance.df_path,
        frame=frame or defaults.frame,
        task=task,
        # meshes are package://example-robot-data/robots/...: the share folder holds that package
        package_dirs=[str(Path(instance.model_path).resolve().parent.parent), instance.model_path],
        lock=defaults.lock if lock is None else lock,
        orientation_weight=orientation_weight,
        check_redundancy=check_redundancy,
        source=f"robot:{name}",
    )


def start_posture(arm: Arm, name: str | None = None) -> np.ndarray:
    """A start configuration: the known arm's posture, else the middle of the joint limits.

    ``name`` defaults to the robot name of an arm loaded by :func:`load_robot`.
    """
    if name is None and arm.source and arm.source.startswith("robot:"):
        name = arm.source[len("robot:") :]
    defaults = ROBOT_DEFAULTS.get(name or "")
    if defaults is not None and len(defaults.start) == arm.nv:
        return arm.clamp(arm.configuration_from_angles(np.array(defaults.start)))
    middle = np.zeros(arm.nv)
    for joint in arm.model.joints[1:]:
        if joint.nq == 1:
            low, high = arm.lower[joint.idx_q], arm.upper[joint.idx_q]
            if np.isfinite(low) and np.isfinite(high):
                middle[joint.idx_v] = 0.5 * (low + high)
    return arm.configuration_from_angles(middle)


@dataclass(frozen=True)
class ArmSpec:
    """Everything needed to build an :class:`~rik_pin.robot.Arm`; picklable and JSON-able.

    Attributes:
        urdf: URDF file (or None with ``robot``).
        robot: example-robot-data name (or None with ``urdf``).
        frame: tool frame (default: the known arm's, else the last frame).
        task: task map.
        package_dirs: folders of ``package://`` mesh paths (URDF files).
        lock: (joint, value or None for neutral) pairs; None takes the robot's defaults.
        orientation_weight: w of the ``pose`` task map [m/rad].
        check_redundancy: raise unless the arm is redundant for the task map.
    """

    urdf: str | None = None
    robot: str | None = None
    frame: str | None = None
    task: str = "xyz"
    package_dirs: tuple[str, ...] = ()
    lock: tuple[tuple[str, float | None], ...] | None = None
    orientation_weight: float = ORIENTATION_WEIGHT
    check_redundancy: bool = True

    def build(self) -> Arm:
        """Load the arm."""
        lock = None if self.lock is None else {name: value for name, value in self.lock}
        if self.robot is not None:
            return load_robot(
                self.robot,
                self.task,
                self.frame,
                lock,
                self.orientation_weight,
                self.check_redundancy,
            )
        if self.urdf is None:
            raise UnknownChoiceError("arm source", None, ["urdf", "robot"])
        return Arm.from_urdf(
            self.urdf,
            frame=self.frame,
            task=self.task,
            package_dirs=self.package_dirs,
            lock=lock or {},
            orientation_weight=self.orientation_weight,
            check_redundancy=self.check_redundancy,
        )

    @classmethod
    def from_description(cls, description: dict) -> ArmSpec:
        """The spec of an arm from its :meth:`~rik_pin.robot.Arm.describe` record."""
        source = description["urdf"]
        robot = source[len("robot:") :] if source.startswith("robot:") else None
        return cls(
            urdf=None if robot else source,
            robot=robot,
            frame=description.get("tip_frame"),
            task=description.get("task_map", "xyz"),
            package_dirs=tuple(description.get("package_dirs", ())),
            lock=tuple(description.get("locked", {}).items()),
            orientation_weight=description.get("orientation_weight", ORIENTATION_WEIGHT),
            check_redundancy=False,
        )


def tool_loop(arm: Arm, kind: str, q_start: np.ndarray | None = None, **parameters) -> XLoop:
    """A loop in the tool frame of ``arm`` at ``q_start`` (default: :func:`start_posture`).

    ``kind`` and ``parameters`` as in :func:`~rik_pin.loops.tool_frame_loop`: e.g.
    ``tool_loop(arm, "rectangle", width=0.1, height=0.1)`` is a 10 cm square in the tool's
    x-y plane, starting at the tool (orientation held for the ``pose`` task map).
    """
    q = start_posture(arm) if q_start is None else q_start
    placement = arm.placement(q)
    return tool_frame_loop(
        kind,
        placement.translation,
        placement.rotation,
        arm.task,
        arm.orientation_weight,
        **parameters,
    )
