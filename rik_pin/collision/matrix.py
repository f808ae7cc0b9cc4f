"""A sampled collision matrix for an arm without an SRDF, as MoveIt's setup assistant builds.

An SRDF lists the link pairs that need no test: pairs that never touch anywhere in the
joint limits, and pairs that always touch (neighbours through a fixed part, links whose
geometry overlaps at every configuration). Without one, :func:`sample_matrix` draws
``samples`` configurations uniformly inside the limits (a seeded ``numpy`` Generator) and
sorts each self pair:

* **never**: no contact (signed distance at most the check's margin) in any sample;
* **always**: a contact in every sample;
* the others are kept and tested.

Both kinds are set aside. "Never in N samples" is a heuristic, as in MoveIt: a pair whose
contacts fill a fraction p of the joint box is missed by all N draws with probability
(1 - p)^N, so, by the rule of three, a pair set aside as *never* has p < 3 / N with 95 %
confidence, not p = 0. The run's note says so (:meth:`SampledMatrix.note`).

Contacts are found the way the checks find them: the convex hulls as the broad phase (a
pair whose hulls are apart by more than the margin is apart on the meshes too, since the
hull contains the mesh), the meshes as the verdict. A pair stops being tested on the meshes
once it has been seen both in contact and apart, so the meshes cost little.

Matrices are cached in the process per (URDF, locked joints, pairs, geometry, samples,
seed, margin), so the units of a study build theirs once.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import InvalidOptionError


@dataclass(frozen=True)
class MatrixOptions:
    """How the sampled collision matrix of an arm without an SRDF is built.

    Attributes:
        samples: random configurations inside the joint limits (0 switches the matrix off:
            every pair is tested). Default 2000.
        seed: seed of the ``numpy`` Generator that draws them.
    """

    samples: int = 2000
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 0:
            raise InvalidOptionError(
                f"collision matrix samples must be an integer >= 0, got {self.samples!r}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InvalidOptionError(
                f"collision matrix seed must be an integer >= 0, got {self.seed!r}"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready copy."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class SampledMatrix:
    """The pairs a sampled collision matrix set aside.

    Attributes:
        samples: configurations drawn.
        seed: the Generator's seed.
        margin: a signed distance at most this was a contact [m].
        pairs: self pairs sorted (geometry-object pairs).
        never: (body, body) of the object pairs never in contact, set aside.
        always: (body, body) of the object pairs in contact in every sample, set aside.
        mesh_queries: distance queries made on the meshes (the hulls decided the rest).
        seconds: wall time of the sampling [s] (0 when read from the cache).
    """

    samples: int
    seed: int
    margin: float
    pairs: int
    never: tuple[tuple[str, str], ...]
    always: tuple[tuple[str, str], ...]
    mesh_queries: int = 0
    seconds: float = field(default=0.0, compare=False)

    @property
    def set_aside(self) -> int:
        """Object pairs set aside (never and always)."""
        return len(self.never) + len(self.always)

    def note(self) -> str:
        """One sentence for the run's notes: what was set aside and how far to trust it."""
        return (
            f"no SRDF: a sampled collision matrix set aside {self.set_aside} of {self.pairs} "
            f"self pairs ({len(self.never)} never in contact in {self.samples} random "
            f"configurations, seed {self.seed}; {len(self.always)} always in contact); "
            f"'never in {self.samples} samples' is a heuristic (a pair may still touch in "
            f"under 3/{self.samples} of the joint box): give an SRDF to be sure"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return {
            "samples": self.samples,
            "seed": self.seed,
            "margin": self.margin,
            "pairs": self.pairs,
            "never": [list(p) for p in self.never],
            "always": [list(p) for p in self.always],
            "mesh_queries": self.mesh_queries,
            "seconds": self.seconds,
            "note": self.note(),
        }


#: Process-wide cache of :func:`sample_matrix` results: key -> (never, always, matrix).
_CACHE: dict[tuple[Any, ...], tuple[tuple[int, ...], tuple[int, ...], SampledMatrix]] = {}


def sample_matrix(
    model: pin.Model,
    sample: Any,
    broad: pin.GeometryModel,
    exact: pin.GeometryModel | None,
    names: tuple[tuple[str, str], ...],
    options: MatrixOptions,
    margin: float,
    key: tuple[Any, ...],
) -> tuple[tuple[int, ...], tuple[int, ...], SampledMatrix]:
    """Sort the collision pairs of ``broad`` into never, always and kept.

    Args:
        model: the arm's (reduced) Pinocchio model.
        sample: ``sample(rng)`` -> a configuration inside the limits.
        broad: geometry whose pairs are sorted (hulls, or meshes when ``exact`` is None).
        exact: the same objects and pairs on the exact meshes, the verdict (None: ``broad``
            is the verdict).
        names: (body, body) of each pair, for the record.
        options: samples and seed.
        margin: a signed distance at most this is a contact [m].
        key: what identifies the model for the cache.

    Returns:
        The indices (into ``broad.collisionPairs``) of the never and the always pairs, and
        the record.
    """
    full_key = (*key, options.samples, options.seed, float(margin), exact is not None)
    if full_key in _CACHE:
        never, always, matrix = _CACHE[full_key]
        return never, always, dataclasses.replace(matrix, seconds=0.0)
    begin = time.perf_counter()
    count = len(broad.collisionPairs)
    data = model.createData()
    broad_data = pin.GeometryData(broad)
    exact_data = pin.GeometryData(exact) if exact is not None else None
    seen_contact = np.zeros(count, dtype=bool)
    seen_free = np.zeros(count, dtype=bool)
    rng = np.random.default_rng(options.seed)
    queries = 0
    for _ in range(options.samples):
        q = sample(rng)
        index = int(pin.computeDistances(model, data, broad, broad_data, q))
        if broad_data.distanceResults[index].min_distance > margin:
            seen_free[:] = True  # every pair is apart on the hulls, so on the meshes
            continue
        placed = False
        for k in range(count):
            if broad_data.distanceResults[k].min_distance > margin:
                seen_free[k] = True
                continue
            if exact is None or exact_data is None:
                seen_contact[k] = True
                continue
            if seen_contact[k] and seen_free[k]:
                continue  # decided: kept
            if not placed:
                pin.updateGeometryPlacements(model, data, exact, exact_data)
                placed = True
            queries += 1
            if pin.computeDistance(exact, exact_data, k).min_distance <= margin:
                seen_contact[k] = True
            else:
                seen_free[k] = True
    if options.samples == 0:
        never_idx: tuple[int, ...] = ()
        always_idx: tuple[int, ...] = ()
    else:
        never_idx = tuple(int(k) for k in np.flatnonzero(~seen_contact))
        always_idx = tuple(int(k) for k in np.flatnonzero(~seen_free))
    matrix = SampledMatrix(
        samples=options.samples,
        seed=options.seed,
        margin=float(margin),
        pairs=count,
        never=tuple(names[k] for k in never_idx),
        always=tuple(names[k] for k in always_idx),
        mesh_queries=queries,
        seconds=time.perf_counter() - begin,
    )
    _CACHE[full_key] = (never_idx, always_idx, matrix)
    return never_idx, always_idx, matrix
