"""Entry configurations: points of the self-motion manifold {q : k(q) = x(0)}.

Two ways to get them, both reproducible:

* :func:`sample_entry_configurations`: random configurations inside the joint limits,
  drawn from an explicit ``numpy.random.Generator`` and projected onto the manifold by
  Newton's method (minimum-norm steps); near-duplicates are dropped.
* :func:`pendulum_grid`: for planar pendula, a uniform grid on the first n - 2 joints over
  their full range, with the last two joints in closed form (both elbow branches).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._values import ArrayValue
from ..errors import InvalidOptionError, RikError, UnreachableTargetError
from ..kinematics import Arm, TaskMapKind
from .native import newton_batch
from .newton import NewtonOptions, newton_solve

if TYPE_CHECKING:
    from scipy.spatial import cKDTree


@dataclass(frozen=True)
class SamplingOptions:
    """Options of random sampling on the self-motion manifold.

    Attributes:
        max_attempts_factor: give up after ``count * max_attempts_factor`` random starts.
        min_distance: a sample closer than this [rad] to a kept one is a near-duplicate.
        within_limits: reject projected configurations outside the joint limits.
        newton: options of the projection (no null-space term is used).

    """

    max_attempts_factor: int = 20
    min_distance: float = 1e-3
    within_limits: bool = True
    newton: NewtonOptions = field(
        default_factory=lambda: NewtonOptions(tolerance=1e-11, max_iterations=60, max_step=0.5)
    )


@dataclass(frozen=True, eq=False)
class EntrySet(ArrayValue):
    """Entry configurations (N, nq) and how many starts were tried, failed and duplicated."""

    configurations: np.ndarray
    attempts: int
    failed: int
    duplicates: int


def _wrap(angles: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-pi, pi) [rad]."""
    return (np.asarray(angles) + np.pi) % (2 * np.pi) - np.pi


class _Distinct:
    """The configurations kept so far, and whether a new one lies within ``min_distance``.

    The distance is Pinocchio's, ||difference(q1, q2)||. For an arm whose configuration space
    is a vector space that is the Euclidean distance, and the kept configurations live in a
    k-d tree (scipy's ``cKDTree``, rebuilt every ``REBUILD`` insertions; the newest ones are
    scanned directly), so drawing N entries costs O(N log N) instead of O(N^2) distance
    evaluations. Other arms (continuous joints) compare with every kept configuration.
    """

    REBUILD = 256

    def __init__(self, arm: Arm, min_distance: float) -> None:
        self.arm, self.min_distance = arm, min_distance
        self.kept: list[np.ndarray] = []
        self.tree: cKDTree | None = None
        self.in_tree = 0

    def near(self, q: np.ndarray) -> bool:
        """Whether a kept configuration lies closer to ``q`` than ``min_distance``."""
        if not self.arm.is_vector_space:
            return any(self.arm.distance(q, other) < self.min_distance for other in self.kept)
        if self.tree is not None and self.tree.query(q)[0] < self.min_distance:
            return True
        recent = self.kept[self.in_tree :]
        return bool(recent) and bool(
            np.min(np.linalg.norm(np.asarray(recent) - q, axis=1)) < self.min_distance
        )

    def add(self, q: np.ndarray) -> None:
        """Keep ``q``."""
        self.kept.append(q)
        if self.arm.is_vector_space and len(self.kept) - self.in_tree >= self.REBUILD:
            from scipy.spatial import cKDTree  # scipy.spatial only when sampling

            self.tree = cKDTree(np.asarray(self.kept))
            self.in_tree = len(self.kept)


def sample_entry_configurations(
    arm: Arm,
    x0: np.ndarray,
    count: int,
    rng: np.random.Generator,
    options: SamplingOptions = SamplingOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = False,
) -> EntrySet:
    """Draw ``count`` entry configurations with k(q) = x0.

    Random starts are drawn in batches and projected by Newton together (in C++); they are
    then taken in the order drawn, exactly as one at a time, so the batch size does not
    change which configurations a seed gives.

    Args:
        arm: the arm.
        x0: the loop start x(0) [m].
        count: how many distinct configurations to return.
        rng: random generator (the seed makes the run reproducible).
        options: sampling options.
        progress: show a progress bar.

    Returns:
        EntrySet with up to ``count`` configurations (fewer if the attempts ran out).

    Raises:
        UnreachableTargetError: not one start reached x0.

    """
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (arm.target_size,) or not np.all(np.isfinite(x0)):
        raise UnreachableTargetError(
            f"x(0) = {x0.tolist()} is not a finite target of the task map "
            f"{arm.kind.value!r} (size {arm.target_size})"
        )
    if count < 1:
        raise InvalidOptionError(f"the number of entry configurations must be >= 1, got {count}")
    distinct = _Distinct(arm, options.min_distance)
    kept = distinct.kept
    failed = duplicates = attempts = 0
    max_attempts = max(count * options.max_attempts_factor, 50)
    from tqdm.auto import tqdm  # tqdm only when sampling

    bar = tqdm(total=count, desc="sampling entries", unit="entry", disable=not progress)
    while len(kept) < count and attempts < max_attempts:
        size = min(max(count - len(kept), 8), max_attempts - attempts, BATCH)
        starts = np.array([arm.random_configuration(rng) for _ in range(size)])
        projected, converged, _ = newton_batch(arm, starts, x0, options.newton)
        for q, ok in zip(projected, converged, strict=True):
            if len(kept) == count:
                break
            attempts += 1
            q = arm.wrap(q) if ok else q
            if not ok or (options.within_limits and not arm.limits.contains(q)):
                failed += 1
            elif distinct.near(q):
                duplicates += 1
            else:
                distinct.add(q)
                bar.update(1)
    bar.close()
    if not kept:
        raise UnreachableTargetError(
            f"no configuration of the arm reaches x(0) = {np.round(x0, 6).tolist()} "
            f"({attempts} random starts projected by Newton, none converged inside the limits)"
        )
    return EntrySet(np.array(kept), attempts, failed, duplicates)


def planar_pendulum_lengths(arm: Arm) -> np.ndarray:
    """Link lengths a_1..a_n [m] of a planar pendulum (joints about z, links along x)."""
    model = arm.model
    kinds = [j.shortname() for j in model.joints[1:]]
    if arm.kind is not TaskMapKind.XY or any(k != "JointModelRZ" for k in kinds):
        raise RikError(
            "pendulum_grid needs a planar pendulum (every joint revolute about z, task map "
            f"'xy'); this arm has joints {kinds} and task map {arm.kind.value!r}"
        )
    offsets = [model.jointPlacements[j] for j in range(2, model.njoints)]
    offsets.append(model.frames[arm.frame_id].placement)
    if model.frames[arm.frame_id].parentJoint != model.njoints - 1:
        raise RikError("pendulum_grid needs the tip frame on the last joint")
    lengths = []
    for placement in offsets:
        t = placement.translation
        if abs(t[1]) > 1e-12 or abs(t[2]) > 1e-12 or not np.allclose(placement.rotation, np.eye(3)):
            raise RikError("pendulum_grid needs links along x with no twist")
        lengths.append(t[0])
    return np.array(lengths)


#: Random starts projected by Newton together, at most.
BATCH = 4096

#: Largest number of grid points over the first n - 2 joints that :func:`pendulum_grid` builds.
MAX_GRID_HEADS = 1_000_000


def pendulum_grid(
    arm: Arm,
    x0: np.ndarray,
    step_deg: float = 22.5,
    newton: NewtonOptions = NewtonOptions(tolerance=1e-11),  # noqa: B008 - frozen
) -> np.ndarray:
    """Entry configurations of a planar pendulum on a grid.

    The first n - 2 joints take every value of a uniform grid of ``step_deg`` [deg] over
    [-180, 180); for each, the position p and heading phi of joint n-1 come from Pinocchio and
    the last two joints solve the two-link problem |x0 - p| in closed form,
    q_n = +-acos((d^2 - a^2 - b^2) / (2 a b)),
    q_n-1 = atan2(d_y, d_x) - atan2(b sin q_n, a + b cos q_n) - phi,
    both elbow branches. Each result is checked with Pinocchio's k(q) and polished by Newton.

    Returns:
        Configurations (N, n), wrapped into [-pi, pi), near-duplicates dropped.

    """
    lengths = planar_pendulum_lengths(arm)
    n = len(lengths)
    if n < 3:
        raise RikError(f"pendulum_grid needs at least 3 joints, this pendulum has {n}")
    a, b = lengths[-2], lengths[-1]
    x0 = np.asarray(x0, dtype=float)
    if not (np.isfinite(step_deg) and 0 < step_deg <= 360):
        raise InvalidOptionError(f"grid step must be in (0, 360] degrees, got {step_deg}")
    per_joint = int(np.ceil(360.0 / step_deg))
    if float(per_joint) ** (n - 2) > MAX_GRID_HEADS:
        smallest = 360.0 / MAX_GRID_HEADS ** (1.0 / (n - 2))
        raise InvalidOptionError(
            f"grid step {step_deg:g} deg gives {per_joint}^{n - 2} grid points for this "
            f"{n}-link pendulum, more than {MAX_GRID_HEADS:,}; choose a step of at least "
            f"{smallest:.3g} deg"
        )
    grid = np.radians(np.arange(-180.0, 180.0, step_deg))
    elbow_joint = arm.model.njoints - 2  # Pinocchio index of joint n-1
    out: list[np.ndarray] = []
    for head in itertools.product(grid, repeat=n - 2):
        q = np.concatenate([head, [0.0, 0.0]])
        placement = arm.joint_placements(q)[elbow_joint]
        p = placement.translation[:2]
        phi = np.arctan2(placement.rotation[1, 0], placement.rotation[0, 0])
        d = x0 - p
        r2 = float(d @ d)
        cos_elbow = (r2 - a * a - b * b) / (2 * a * b)
        if abs(cos_elbow) > 1.0:
            continue
        for sign in (1.0, -1.0):
            qn = sign * np.arccos(cos_elbow)
            qn1 = np.arctan2(d[1], d[0]) - np.arctan2(b * np.sin(qn), a + b * np.cos(qn)) - phi
            candidate = _wrap(np.concatenate([head, [qn1, qn]]))
            polished = newton_solve(arm, candidate, x0, newton)
            if not polished.converged or np.linalg.norm(polished.q - candidate) > 1e-6:
                continue
            candidate = _wrap(polished.q)
            if sign < 0 and out and arm.distance(candidate, out[-1]) < 1e-9:
                continue  # the two branches coincide at a stretched elbow
            out.append(candidate)
    if not out:
        raise UnreachableTargetError(
            f"no grid configuration of the pendulum reaches x(0) = {np.round(x0, 6).tolist()} "
            f"(reach {lengths.sum():g} m)"
        )
    return np.array(out)
