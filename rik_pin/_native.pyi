"""Type stub of the compiled extension (native/src/module.cpp)."""

from collections.abc import Sequence
from typing import Any

import numpy as np

PINOCCHIO_VERSION: str
EIGEN_VERSION: str
BOOST_VERSION: str
STATUS_NAMES: tuple[str, ...]
TASK_KINDS: tuple[str, ...]

class Arm:
    nq: int
    nv: int
    m: int
    target_size: int
    frame_id: int
    task_kind: int
    orientation_weight: float
    is_vector_space: bool
    bounded_joints: list[str]
    error_weights: np.ndarray
    has_acceleration_bound: bool
    def __init__(
        self, serialized_model: str, frame_id: int, task_kind: int, orientation_weight: float = ...
    ) -> None: ...
    def acceleration_bound(self, q_a: np.ndarray, q_b: np.ndarray) -> float: ...
    def rotation_bound(self, q_a: np.ndarray, q_b: np.ndarray) -> float: ...

class Loop:
    s_max: float
    dim: int
    is_pose: bool
    curvature_bound: float
    angular_rate_bound: float
    @staticmethod
    def polygon(vertices: np.ndarray) -> Loop: ...
    @staticmethod
    def circle(center: np.ndarray, radius: float, u: np.ndarray, v: np.ndarray) -> Loop: ...
    @staticmethod
    def pose(position: Loop, keyframe_s: np.ndarray, keyframe_rotations: np.ndarray) -> Loop: ...
    def point(self, s: np.ndarray) -> np.ndarray: ...

class NewtonOptions:
    tolerance: float
    max_iterations: int
    xi: float
    eta: float
    eta_decay: float
    max_step: float | None
    damping: float
    joint_limits: bool
    def validate(self) -> None: ...

class BandOptions:
    tolerance: float
    criterion: int
    newton: NewtonOptions
    max_nodes: int
    points_per_segment: int
    resolution: int
    min_segment: float
    entry_tolerance: float
    continuation: int
    continuation_max: int
    tracking: int
    bound_points: int
    bound_samples: int
    def validate(self) -> None: ...

def fk_batch(arm: Arm, Q: np.ndarray, threads: int = ...) -> tuple[np.ndarray, np.ndarray]: ...
def solve_band(
    arm: Arm, loop: Loop, Q0: np.ndarray, options: BandOptions, threads: int = ...
) -> list[tuple[Any, ...]]: ...
def newton_batch(
    arm: Arm,
    starts: np.ndarray,
    targets: np.ndarray,
    anchors: list[np.ndarray],
    options: NewtonOptions,
    threads: int = ...,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...
def smooth_loop_batch(
    arm: Arm,
    loop: Loop,
    s: list[np.ndarray],
    q: list[np.ndarray],
    tolerance: float,
    options: NewtonOptions,
    points: int = ...,
    max_inserted: int = ...,
    threads: int = ...,
) -> list[
    tuple[
        int,
        np.ndarray,
        np.ndarray,
        np.ndarray,
        np.ndarray,
        float,
        float,
        int,
        float,
        float,
        int,
        float,
        float,
        int,
    ]
]: ...
def scores(
    arm: Arm,
    Q: np.ndarray,
    directions: np.ndarray,
    dweights: np.ndarray,
    tangents: np.ndarray,
    qweights: np.ndarray,
    s_max: float,
    threads: int = ...,
) -> np.ndarray: ...
def entry_scores(
    arm: Arm,
    Q0: np.ndarray,
    directions: np.ndarray,
    dweights: np.ndarray,
    tangents: np.ndarray,
    qweights: np.ndarray,
    s_max: float,
    level: int,
    targets: np.ndarray,
    options: NewtonOptions,
    q_m: np.ndarray | None,
    threads: int = ...,
) -> tuple[
    np.ndarray,
    np.ndarray | None,
    np.ndarray | None,
    np.ndarray | None,
    np.ndarray | None,
    np.ndarray | None,
    np.ndarray,
]: ...

class ToppOptions:
    continuous: bool
    seam_tolerance: float
    check_points: int
    margin: float
    margin_check: float
    max_splits: int
    max_tightenings: int
    active_tolerance: float
    def __init__(self) -> None: ...

def topp_batch(
    arm: Arm | None,
    breaks: Sequence[np.ndarray],
    coefs: Sequence[np.ndarray],
    grids: Sequence[np.ndarray],
    v_max: np.ndarray,
    a_max: np.ndarray,
    tau: np.ndarray | None,
    options: ToppOptions,
    threads: int = ...,
    grid_parts: Sequence[int] | None = ...,
) -> list[tuple[Any, ...]]: ...
