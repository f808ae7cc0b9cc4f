"""Kinematics layer: task maps, joint limits, the arm, and loading arms.

Modules: ``task_maps``, ``limits``, ``chain`` (tool frames of a model), ``arm``, ``registry``
(robot names and their defaults), ``locking``, ``loading`` (URDF files and robots by name),
``posture`` (start postures) and ``paper_arms`` (the paper's URDFs).
"""

from .arm import Arm, Chart
from .limits import JointLimits
from .loading import ArmSpec, check_urdf_path, load_robot, load_urdf
from .posture import start_posture
from .registry import (
    BUNDLED_ARMS,
    ROBOT_DEFAULTS,
    RobotDefaults,
    bundled_urdf,
    default_task_map,
    robot_name,
    robot_names,
)
from .task_maps import (
    ORIENTATION_WEIGHT,
    PoseMap,
    PositionMap,
    TaskMap,
    TaskMapKind,
    pose_target,
    task_map,
)

__all__ = [
    "Arm",
    "ArmSpec",
    "BUNDLED_ARMS",
    "Chart",
    "JointLimits",
    "ORIENTATION_WEIGHT",
    "PoseMap",
    "PositionMap",
    "ROBOT_DEFAULTS",
    "RobotDefaults",
    "TaskMap",
    "TaskMapKind",
    "bundled_urdf",
    "check_urdf_path",
    "default_task_map",
    "load_robot",
    "load_urdf",
    "pose_target",
    "robot_name",
    "robot_names",
    "start_posture",
    "task_map",
]
