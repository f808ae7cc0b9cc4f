"""Collision layer: the arm's collision model, obstacles, checks along Q-loops and of entries."""

from .along_loop import (
    CollisionOptions,
    LoopCollisions,
    check_loop,
    check_loops,
    check_path,
    loop_samples,
    mark_collision,
)
from .matrix import MatrixOptions, SampledMatrix, sample_matrix
from .model import (
    OBSTACLE_PREFIX,
    CollisionModel,
    Verdict,
    collision_model,
    default_srdf,
    validate_srdf,
)
from .precheck import EntryPrecheck, precheck_entries
from .scene import SHAPE_KEYS, Obstacle, Scene, ShapeKind, load_scene
from .spec import CollisionSpec

__all__ = [
    "CollisionModel",
    "CollisionOptions",
    "CollisionSpec",
    "EntryPrecheck",
    "LoopCollisions",
    "MatrixOptions",
    "OBSTACLE_PREFIX",
    "Obstacle",
    "SHAPE_KEYS",
    "SampledMatrix",
    "Scene",
    "ShapeKind",
    "Verdict",
    "check_loop",
    "check_loops",
    "check_path",
    "collision_model",
    "default_srdf",
    "load_scene",
    "loop_samples",
    "mark_collision",
    "precheck_entries",
    "sample_matrix",
    "validate_srdf",
]
