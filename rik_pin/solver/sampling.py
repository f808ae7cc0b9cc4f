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
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._progress import Progress
from .._values import ArrayValue
from ..errors import InvalidOptionError, RikError, UnreachableTargetError
from ..kinematics import Arm, TaskMapKind
from .native import native_arm, native_module, newton_batch
from .newton import NewtonOptions


@dataclass(frozen=True)
class SamplingOptions:
    """Options of random sampling on the self-motion manifold.

    Attributes:
        max_attempts_factor: give up after ``count * max_attempts_factor`` random starts.
        min_distance: a sample closer than this [rad] to a kept one is a near-duplicate.
        within_limits: reject projected configurations outside the joint limits.
        newton: options of the projection (no null-space term is used).
        stall_window: a start still short of the tolerance is given up once its error [m]
            has not fallen below ``stall_ratio`` times its value ``stall_window`` iterations
            earlier (checked every ``stall_window`` iterations from ``2 * stall_window``);
            ``0`` runs every start for ``newton.max_iterations``. With no null-space term a
            Newton step depends on the configuration alone, so a start that is kept ends
            exactly where the uninterrupted run would.
        stall_ratio: the progress a window must make, in (0, 1].

    """

    max_attempts_factor: int = 20
    min_distance: float = 1e-3
    within_limits: bool = True
    newton: NewtonOptions = field(
        default_factory=lambda: NewtonOptions(tolerance=1e-11, max_iterations=60, max_step=0.5)
    )
    stall_window: int = 10
    stall_ratio: float = 0.99

    def __post_init__(self) -> None:
        if self.stall_window < 0:
            raise InvalidOptionError(
                f"stall_window must be >= 0 iterations (0: never give up early), "
                f"got {self.stall_window}"
            )
        if not 0.0 < self.stall_ratio <= 1.0:
            raise InvalidOptionError(f"stall_ratio must be in (0, 1], got {self.stall_ratio}")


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


def project(
    arm: Arm, starts: np.ndarray, x0: np.ndarray, options: SamplingOptions
) -> tuple[np.ndarray, np.ndarray]:
    """Newton from each start to k(q) = x0, giving up on starts that stall.

    The starts run together in windows of ``options.stall_window`` iterations; after each
    window from the second on, a start still above the tolerance whose error did not fall
    below ``stall_ratio`` times its error one window earlier stops there (a failure). The
    others go on from where they are, which is the uninterrupted run (the projection has no
    null-space term, so Newton keeps no state but the configuration).

    Returns:
        The configurations (N, nq) and whether each converged (N,).
    """
    newton, window = options.newton, options.stall_window
    if window == 0 or newton.max_iterations <= 2 * window:
        projected, converged, _ = newton_batch(arm, starts, x0, newton)
        return projected, converged
    projected = np.array(starts, dtype=float)
    converged = np.zeros(len(projected), dtype=bool)
    alive = np.arange(len(projected))
    previous = np.full(len(projected), np.inf)  # error one window earlier [m]
    done = 0
    while len(alive) and done < newton.max_iterations:
        steps = min(window, newton.max_iterations - done)
        q, ok, error = newton_batch(
            arm, projected[alive], x0, replace(newton, max_iterations=steps)
        )
        projected[alive], converged[alive] = q, ok
        done += steps
        going = ~ok & (error < options.stall_ratio * previous[alive])
        previous[alive] = error
        alive = alive[going]
    return projected, converged


class _Distinct:
    """The configurations kept so far, and which new ones lie within ``min_distance``.

    The distance is Pinocchio's, ||difference(q1, q2)||. For an arm whose configuration space
    is a vector space that is the Euclidean distance: a batch of candidates is tested at once
    against the kept configurations and against each other, by every distance while that is
    at most :data:`DIRECT_PAIRS` of them, else by k-d trees (scipy's ``cKDTree``: the kept
    ones in blocks of doubling size, each block's tree built once, and the candidates' pairs
    within the distance), so drawing N entries costs O(N log^2 N) and no per-entry Python.
    Other arms (continuous joints) compare each candidate with every kept configuration.
    """

    def __init__(self, arm: Arm, min_distance: float) -> None:
        self.arm, self.min_distance = arm, min_distance
        self.kept: list[np.ndarray] = []
        # vector spaces: the kept ones in blocks kept[starts[k]:starts[k + 1]] of decreasing
        # size, each with its k-d tree (built when first queried)
        self.starts: list[int] = []
        self.trees: list[Any] = []

    def select(self, candidates: np.ndarray, wanted: int) -> tuple[int, np.ndarray]:
        """Keep candidates in order, each unless it is near a kept one, up to ``wanted``.

        Returns how many candidates were examined (all, or up to the one that made
        ``wanted``) and, per candidate examined, whether it was a near-duplicate; the others
        were kept, exactly as testing and keeping them one at a time.
        """
        if not self.arm.is_vector_space:
            return self._select_one_by_one(candidates, wanted)
        n, r = len(candidates), self.min_distance
        near = np.zeros(n, dtype=bool)
        if n == 0:
            return 0, near
        earlier: dict[int, list[int]] = {}  # candidate -> earlier candidates within r
        if n * (n + len(self.kept)) <= DIRECT_PAIRS:  # small: every distance, no scipy
            if self.kept:
                old = np.asarray(self.kept)
                near = np.min(np.linalg.norm(candidates[:, None] - old[None], axis=2), axis=1) < r
            close = np.linalg.norm(candidates[:, None] - candidates[None], axis=2) < r
            for i, j in zip(*np.nonzero(np.triu(close, 1)), strict=True):
                earlier.setdefault(int(j), []).append(int(i))
        else:
            from scipy.spatial import cKDTree  # scipy.spatial only for many entries

            ends = [*self.starts[1:], len(self.kept)] if self.starts else []
            for k, (start, end) in enumerate(zip(self.starts, ends, strict=True)):
                if self.trees[k] is None:
                    self.trees[k] = cKDTree(np.asarray(self.kept[start:end]))
                near |= self.trees[k].query(candidates, distance_upper_bound=2 * r)[0] < r
            for i, j in cKDTree(candidates).query_pairs(r, output_type="ndarray"):
                i, j = (int(i), int(j)) if i < j else (int(j), int(i))
                if np.linalg.norm(candidates[i] - candidates[j]) < r:
                    earlier.setdefault(j, []).append(i)
        for j in sorted(earlier):  # a candidate is a duplicate only of an earlier kept one
            if not near[j] and any(not near[i] for i in earlier[j]):
                near[j] = True
        kept_at = np.cumsum(~near)
        examined = n if kept_at[-1] < wanted else int(np.searchsorted(kept_at, wanted)) + 1
        near = near[:examined]
        self.starts.append(len(self.kept))
        self.trees.append(None)
        self.kept.extend(candidates[:examined][~near])
        # merge the last two blocks while the newer is no smaller (its tree built anew)
        while len(self.starts) > 1 and (
            len(self.kept) - self.starts[-1] >= self.starts[-1] - self.starts[-2]
        ):
            del self.starts[-1], self.trees[-1]
            self.trees[-1] = None
        return examined, near

    def _select_one_by_one(self, candidates: np.ndarray, wanted: int) -> tuple[int, np.ndarray]:
        near: list[bool] = []
        kept = 0
        for q in candidates:
            if kept == wanted:
                break
            close = any(self.arm.distance(q, other) < self.min_distance for other in self.kept)
            near.append(close)
            if not close:
                self.kept.append(q)
                kept += 1
        return len(near), np.array(near, dtype=bool)


def sample_entry_configurations(
    arm: Arm,
    x0: np.ndarray,
    count: int,
    rng: np.random.Generator,
    options: SamplingOptions = SamplingOptions(),  # noqa: B008 - frozen, immutable
    progress: bool = False,
) -> EntrySet:
    """Draw ``count`` entry configurations with k(q) = x0.

    Random starts are drawn in batches, projected by Newton together (in C++), filtered by
    the limits and the minimum distance together; they are taken in the order drawn, exactly
    as one at a time, so the batch size does not change which configurations a seed gives.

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
    bar = Progress(count, "sampling entries", "entry", enabled=progress)
    while len(kept) < count and attempts < max_attempts:
        size = min(max(count - len(kept), 8), max_attempts - attempts, BATCH)
        starts = arm.random_configurations(rng, size)
        projected, converged = project(arm, starts, x0, options)
        projected = np.where(converged[:, None], arm.wrap(projected), projected)
        good = converged.copy()
        if options.within_limits:
            good &= arm.limits.contain(projected)
        # failures count as attempts up to the candidate that completes the count
        order = np.flatnonzero(good)
        before = len(kept)
        examined, near = distinct.select(projected[order], count - before)
        new = len(kept) - before
        last = int(order[examined - 1]) + 1 if new == count - before and examined else size
        attempts += last
        failed += int(np.count_nonzero(~good[:last]))
        duplicates += int(np.count_nonzero(near))
        bar.update(new)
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


#: Distances a batch of candidates may be tested by directly (numpy) rather than by k-d trees.
DIRECT_PAIRS = 250_000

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
    heads = np.array(list(itertools.product(grid, repeat=n - 2))).reshape(-1, n - 2)
    # joint n-1's position p and heading phi: with the last two joints at 0 the tip lies
    # a + b beyond it along the heading (one native FK batch for every grid point)
    straight = np.hstack([heads, np.zeros((len(heads), 2))])
    placements = native_module().fk_batch(native_arm(arm), straight, 0)
    translations, rotations = np.array(placements.translations), placements.rotations
    phi = np.arctan2(np.asarray(rotations)[:, 1, 0], np.asarray(rotations)[:, 0, 0])
    heading = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    d = x0 - (np.asarray(translations)[:, :2] - (a + b) * heading)
    cos_elbow = (np.einsum("ij,ij->i", d, d) - a * a - b * b) / (2 * a * b)
    reached = np.abs(cos_elbow) <= 1.0
    heads, d, phi, cos_elbow = heads[reached], d[reached], phi[reached], cos_elbow[reached]
    branches = []
    for sign in (1.0, -1.0):  # both elbows of every head, plus first
        qn = sign * np.arccos(cos_elbow)
        qn1 = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(b * np.sin(qn), a + b * np.cos(qn)) - phi
        branches.append(_wrap(np.hstack([heads, qn1[:, None], qn[:, None]])))
    candidates = np.stack(branches, axis=1).reshape(-1, n)  # head 0 +, head 0 -, head 1 +, ...
    polished, converged, _ = newton_batch(arm, candidates, x0, newton)
    keep = converged & (np.linalg.norm(polished - candidates, axis=1) <= 1e-6)
    found = _wrap(polished).reshape(-1, 2, n)
    keep = keep.reshape(-1, 2)
    # the two branches coincide at a stretched elbow: keep the first
    same = np.linalg.norm(found[:, 1] - found[:, 0], axis=1) < 1e-9
    keep[:, 1] &= ~(keep[:, 0] & same)
    out = list(found[keep])
    if not out:
        raise UnreachableTargetError(
            f"no grid configuration of the pendulum reaches x(0) = {np.round(x0, 6).tolist()} "
            f"(reach {lengths.sum():g} m)"
        )
    return np.array(out)
