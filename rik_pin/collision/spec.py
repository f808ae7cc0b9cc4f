"""What to collision-check, as one picklable value (for the command line and study units)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..kinematics import Arm
from .along_loop import CollisionOptions
from .matrix import MatrixOptions
from .model import CollisionModel, Verdict, collision_model, validate_srdf
from .scene import Scene, load_scene


@dataclass(frozen=True)
class CollisionSpec:
    """Everything needed to build a :class:`~.model.CollisionModel` for an arm and check it.

    Attributes:
        obstacles: scene file of obstacles (YAML or JSON) in the base frame, or None.
        srdf: SRDF file of disabled pairs (default None: the robot's own, if any).
        use_srdf: False ignores the SRDF (the sampled matrix, if on, stands in for it).
        convex_hulls: test meshes by their convex hulls first (the broad phase); False
            tests the triangle meshes alone (exact, 60 to 500 times slower).
        verdict: with ``convex_hulls``, what decides a contact: ``Verdict.MESH`` (the
            default) confirms every hull contact on the exact meshes, so no configuration
            is called colliding whose meshes are apart, and the distance reported is the
            meshes'; ``Verdict.HULL`` lets the hulls decide (the old check: a little faster,
            with false alarms on non-convex links; for speed comparisons).
        matrix: samples and seed of the sampled collision matrix that, without an SRDF,
            sets aside the pairs never or always in contact (``MatrixOptions(samples=0)``
            keeps every pair).
        options: step [m] and margin [m] of the check along loops.
    """

    obstacles: str | None = None
    srdf: str | None = None
    use_srdf: bool = True
    convex_hulls: bool = True
    verdict: Verdict = Verdict.MESH
    matrix: MatrixOptions = field(default_factory=MatrixOptions)
    options: CollisionOptions = field(default_factory=CollisionOptions)

    def scene(self) -> Scene:
        """The obstacles (an empty scene without a file).

        Raises:
            SceneFileError: the scene file is missing or has a bad entry.
        """
        return load_scene(self.obstacles) if self.obstacles is not None else Scene()

    def validate(self) -> None:
        """Read the scene file and the SRDF once, so bad files fail before any solving.

        Raises:
            SceneFileError: a bad scene file.
            CollisionModelError: a missing or malformed SRDF.
        """
        self.scene()
        if self.srdf is not None:
            validate_srdf(self.srdf)

    def build(self, arm: Arm) -> CollisionModel:
        """The collision model of ``arm`` with this spec's obstacles, SRDF and verdict."""
        return collision_model(
            arm,
            self.scene(),
            self.srdf,
            self.use_srdf,
            self.convex_hulls,
            self.verdict,
            self.matrix,
            self.options.margin,
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "obstacles": self.obstacles,
            "srdf": self.srdf,
            "use_srdf": self.use_srdf,
            "convex_hulls": self.convex_hulls,
            "verdict": self.verdict.value,
            "matrix_samples": self.matrix.samples,
            "matrix_seed": self.matrix.seed,
            **self.options.to_dict(),
        }
