"""The robots rik_pin knows by name: bundled arms, example-robot-data's, and their defaults.

:data:`ROBOT_DEFAULTS` gives each known arm its tool frame, default task map, locked joints
and a *ready posture* away from singularities (where tool-frame loops are placed).
:func:`robot_files` finds an example-robot-data robot's URDF, package folder and SRDF
without building the robot (its own loader parses every mesh).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import UnknownChoiceError
from .task_maps import TaskMapKind

if TYPE_CHECKING:
    from .arm import Arm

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
    """Names :func:`~.loading.load_robot` takes: the bundled arms and example-robot-data's."""
    import example_robot_data

    return sorted(set(BUNDLED_ARMS) | set(example_robot_data.ROBOTS))


def default_task_map(name: str | None) -> TaskMapKind:
    """The task map of a known arm (``xyz`` for any other)."""
    return ROBOT_DEFAULTS.get(name or "", RobotDefaults()).task_map


def robot_name(arm: Arm) -> str | None:
    """The robot name of an arm: from its source ``robot:NAME``, else a bundled URDF's name.

    None for any other arm.
    """
    source = arm.source or ""
    if source.startswith("robot:"):
        return source[len("robot:") :]
    return bundled_name(source) if source else None


@dataclass(frozen=True)
class RobotFiles:
    """Where an example-robot-data robot's files are.

    Attributes:
        urdf: the URDF file.
        package_dirs: folders its ``package://`` mesh paths are relative to.
        srdf: its SRDF file (disabled collision pairs), or None when it ships none.
    """

    urdf: str
    package_dirs: tuple[str, ...]
    srdf: str | None


def robot_files(name: str) -> RobotFiles:
    """The files of the example-robot-data robot ``name``.

    A loader that only names its files (example-robot-data's ``RobotLoader`` fields) is
    read without being built, which would parse every mesh; one with a constructor of its
    own is built, since that may choose other files.

    Raises:
        UnknownChoiceError: ``name`` is not a known robot (the message lists the names).
    """
    import example_robot_data
    from example_robot_data.utils import RobotLoader, getModelPath

    if name not in example_robot_data.ROBOTS:
        raise UnknownChoiceError("robot", name, robot_names())
    loader = example_robot_data.ROBOTS[name]
    srdf: str | None
    if loader.__init__ is RobotLoader.__init__ and loader.urdf_filename:
        relative = str(Path(loader.path) / loader.urdf_subpath / loader.urdf_filename)
        model_path = loader.model_path or getModelPath(relative)
        urdf = str(Path(model_path) / relative)
        srdf = None
        if loader.srdf_filename:
            srdf = str(Path(model_path) / loader.path / loader.srdf_subpath / loader.srdf_filename)
    else:
        instance = loader()
        urdf, model_path = instance.df_path, instance.model_path
        srdf = getattr(instance, "srdf_path", None)
    # meshes are package://example-robot-data/robots/...: the share folder holds that package
    dirs = (str(Path(model_path).resolve().parent.parent), str(model_path))
    found = srdf is not None and Path(srdf).is_file()
    return RobotFiles(urdf, dirs, str(Path(srdf).resolve()) if found and srdf else None)
