"""Kinematics layer: task maps, joint limits, the arm, and loading arms."""

from .arm import Arm, Chart
from .limits import JointLimits
from .loading import (
    BUNDLED_ARMS,
    ROBOT_DEFAULTS,
    ArmSpec,
    RobotDefaults,
    bundled_urdf,
    default_task_map,
    load_robot,
    load_urdf,
    robot_name,
    robot_names,
    start_posture,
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
    "default_task_map",
    "load_robot",
    "load_urdf",
    "pose_target",
    "robot_name",
    "robot_names",
    "start_posture",
    "task_map",
]
