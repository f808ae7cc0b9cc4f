"""The bridge to the native core: the band, Newton, FK and scores in C++ (``rik_pin._native``).

The extension (``native/``, C++ on Pinocchio's C++ library, built by ``pip install``) runs
every band, batched Newton run and score of the library. :mod:`rik_pin.reference` holds the
same algorithms in Python, step for step, and the tests compare the two within rounding
(same stop reasons; where the node sets agree, configurations within 1e-8 rad and lengths
within 1e-9 relative). The arm crosses the boundary as Pinocchio's own text archive of its
model (``model.saveToString()``), so both sides use the identical, possibly reduced, model.

The native twins of an arm and of a loop are caches kept in their ``__dict__`` under a
``_native`` key (:data:`rik_pin._values.CACHE_PREFIXES`): the values leave them out of their
pickled and deep-copied state, and the first native call on the copy builds them again.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import os
from collections.abc import Iterator, Sequence
from enum import Enum
from types import ModuleType
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..errors import RikError
from ..kinematics import Arm
from ..loops import CircleLoop, PolygonLoop, PoseLoop, XLoop
from .newton import NewtonOptions
from .options import BandOptions
from .qloop import QLoop, StopReason

if TYPE_CHECKING:
    from .._native import Arm as NativeArm
    from .._native import BandOptions as NativeBandOptions
    from .._native import BandResult, EntryScores, NewtonBatch, Placements
    from .._native import Loop as NativeLoop
    from .._native import NewtonOptions as NativeNewtonOptions


class NativeUnavailableError(RikError, ImportError):
    """The compiled extension cannot be imported (not built, or built for another pin)."""


def native_module() -> ModuleType:
    """The compiled extension ``rik_pin._native``.

    Raises:
        NativeUnavailableError: it cannot be imported; the message says why and how to
            build it.
    """
    try:
        import rik_pin._native as _native
    except ImportError as exc:
        raise NativeUnavailableError(
            f"the native core of rik_pin is not available ({exc}); reinstall rik_pin with "
            "'pip install .' to build it (a C++17 compiler and CMake are needed)"
        ) from exc
    return _native


def native_available() -> bool:
    """Whether the compiled extension imports."""
    try:
        native_module()
    except NativeUnavailableError:
        return False
    return True


_THREADS: list[int | None] = [None]


def default_threads(count: int) -> int:
    """Threads for ``count`` items: one per core or as :func:`use_threads` says, <= count."""
    limit = _THREADS[-1] or os.cpu_count() or 1
    return max(1, min(count, limit))


@contextlib.contextmanager
def use_threads(count: int | None) -> Iterator[None]:
    """Run the native calls inside with at most ``count`` threads (None: one per core).

    A sweep that already runs one process per core uses ``use_threads(1)`` in each.
    """
    _THREADS.append(count)
    try:
        yield
    finally:
        _THREADS.pop()


def native_arm(arm: Arm) -> NativeArm:
    """The native twin of ``arm`` (built on first use and cached on it, never pickled)."""
    cached = arm.__dict__.get("_native_arm")
    if cached is None:
        module = native_module()
        cached = module.Arm(
            arm.model.saveToString(),
            arm.frame_id,
            module.TaskKind[arm.kind.name],
            arm.orientation_weight,
        )
        arm.__dict__["_native_arm"] = cached
    return cached


def native_loop(loop: XLoop) -> NativeLoop:
    """The native twin of a polygon, circle or pose loop (cached on it, never pickled).

    Raises:
        NativeUnavailableError: the loop type has no native form.
    """
    cached = loop.__dict__.get("_native_loop")
    if cached is None:
        cached = loop.__dict__["_native_loop"] = _build_native_loop(loop)
    return cached


def _build_native_loop(loop: XLoop) -> NativeLoop:
    native = native_module()
    if isinstance(loop, PoseLoop):
        rotations = np.array(loop.keyframe_rotations, dtype=float).reshape(-1, 9)
        keys = np.array(loop.keyframe_s, dtype=float)
        return native.Loop.pose(native_loop(loop.position), keys, rotations)
    if isinstance(loop, PolygonLoop):
        return native.Loop.polygon(loop.vertex_array)
    if isinstance(loop, CircleLoop):
        center, u, v = np.array(loop.center), np.array(loop.u), np.array(loop.v)
        return native.Loop.circle(center, loop.radius, u, v)
    raise NativeUnavailableError(
        f"no native form of a {type(loop).__name__}: the native band solves polygon, circle "
        "and pose loops (rik_pin.reference.solve is the Python form, for any XLoop)"
    )


def to_native(options: Any, target: Any) -> Any:
    """``target`` (a native options struct) with every field of the dataclass ``options``.

    Fields are matched by name, so a new option needs its C++ field, its binding line and
    its Python field, nothing here; an enum crosses by member name, a nested dataclass
    recursively. A field the native struct lacks is an error naming it.
    """
    for item in dataclasses.fields(options):
        value = getattr(options, item.name)
        if not hasattr(target, item.name):
            raise RikError(
                f"{type(options).__name__}.{item.name} has no field in the native "
                f"{type(target).__name__}; bind it in native/src/python/"
            )
        current = getattr(target, item.name)
        if isinstance(value, Enum):
            value = type(current)[value.name]
        elif dataclasses.is_dataclass(value):
            value = to_native(value, current)
        setattr(target, item.name, value)
    return target


@functools.lru_cache(maxsize=64)
def native_newton_options(options: NewtonOptions) -> NativeNewtonOptions:
    """The Newton options as the extension's struct (one per options value, not edited)."""
    return to_native(options, native_module().NewtonOptions())


@functools.lru_cache(maxsize=64)
def native_options(options: BandOptions) -> NativeBandOptions:
    """The band options as the extension's struct (the one object that crosses)."""
    return to_native(options, native_module().BandOptions())


def _qloop(record: BandResult) -> QLoop:
    return QLoop(
        s=record.s, q=record.q, x=np.array(record.x), length_rad=record.length_rad,
        max_error=record.max_error, integral_error=record.integral_error,
        newton_iterations=record.newton_iterations, band_steps=record.band_steps,
        status=StopReason[record.status.name], message=record.message,
        q_m=np.array(record.q_m), recovered_steps=record.recovered_steps,
    )  # fmt: skip


def solve_native(
    arm: Arm,
    loop: XLoop,
    entries: np.ndarray,
    options: BandOptions,
    threads: int | None = None,
    fk_calls: list[int] | None = None,
    seconds: list[tuple[float, float]] | None = None,
) -> list[QLoop]:
    """The band from every entry in C++ (the problem already checked), ``threads`` at once.

    A rejected entry comes back as a ``rejected`` loop with the reason, as in Python.
    ``fk_calls``, if given, receives per loop the tip placements its tracking check
    evaluated (Newton's not counted; for benchmarks); ``seconds`` per loop the CPU time of
    its thread and the wall time of solving it, measured in the core [s].
    """
    Q0 = np.atleast_2d(np.asarray(entries, dtype=float))
    count = default_threads(len(Q0)) if threads is None else threads
    records: list[BandResult] = native_module().solve_band(
        native_arm(arm), native_loop(loop), Q0, native_options(options), count
    )
    if fk_calls is not None:
        fk_calls.extend(r.fk_calls for r in records)
    if seconds is not None:
        seconds.extend((r.cpu_seconds, r.wall_seconds) for r in records)
    return [_qloop(r) for r in records]


def newton_batch(
    arm: Arm,
    starts: np.ndarray,
    targets: np.ndarray,
    options: NewtonOptions,
    anchors: Sequence[np.ndarray] = (),
    threads: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """N Newton runs in C++: final configurations (N, nq), convergence (N,), errors (N,) [m].

    ``targets`` is one target for all or one per start; ``anchors`` the configurations of
    f(q) = sum ||q - a||, each (N, nq). Each run is :func:`~rik_pin.solver.newton_solve`'s.
    """
    Q = np.atleast_2d(np.asarray(starts, dtype=float))
    count = default_threads(len(Q)) if threads is None else threads
    out: NewtonBatch = native_module().newton_batch(
        native_arm(arm),
        Q,
        np.broadcast_to(np.asarray(targets, dtype=float), (len(Q), arm.target_size)).copy(),
        [np.atleast_2d(np.asarray(a, dtype=float)) for a in anchors],
        native_newton_options(options),
        count,
    )
    return np.array(out.q), np.array(out.converged), np.array(out.errors)


def fk_native(arm: Arm, configurations: np.ndarray, threads: int = 1) -> np.ndarray:
    """k(q) of stacked configurations in C++, (N, target_size)."""
    placements: Placements = native_module().fk_batch(
        native_arm(arm), np.atleast_2d(np.asarray(configurations, dtype=float)), threads
    )
    return arm.task_map.targets(np.array(placements.translations), placements.rotations)


def _score_inputs(arm: Arm, loop: XLoop) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The loop's run directions (K, m) and weights (K,), quadrature tangents and weights."""
    cached = loop.__dict__.get("_native_score_inputs")
    if cached is None or cached[0].shape[1] != arm.m:
        tangents, weights = loop.quadrature()
        cached = (
            np.ascontiguousarray(np.asarray(loop.directions, dtype=float).reshape(-1, arm.m)),
            np.ascontiguousarray(loop.weights, dtype=float),
            np.ascontiguousarray(tangents, dtype=float),
            np.ascontiguousarray(weights, dtype=float),
        )
        loop.__dict__["_native_score_inputs"] = cached
    return cached


def scores_native(arm: Arm, loop: XLoop, configurations: np.ndarray) -> np.ndarray:
    """e1, e2, e3, e4, L_hat at stacked finite configurations in C++, (N, 5)."""
    Q = np.atleast_2d(np.asarray(configurations, dtype=float))
    return np.array(
        native_module().scores(
            native_arm(arm),
            Q,
            *_score_inputs(arm, loop),
            float(loop.s_max),
            default_threads(len(Q)),
        )
    )


class NativeEntryScores(NamedTuple):
    """What :func:`entry_scores_native` returns; None where the level computes nothing.

    ``at_q0``, ``at_qm`` (N, 5); ``q_m``, ``q_first``, ``q_second`` (N, nq), NaN rows where
    Newton failed; ``at_band`` (2, N, 5); ``phase_seconds`` (3,): the time of the scores at
    q0, of q_m and its scores, of the two band nodes and theirs, summed over the threads [s]
    (zeros for level 0, which has one phase).
    """

    at_q0: np.ndarray
    q_m: np.ndarray | None
    at_qm: np.ndarray | None
    q_first: np.ndarray | None
    q_second: np.ndarray | None
    at_band: np.ndarray | None
    phase_seconds: np.ndarray

    @classmethod
    def of(cls, out: EntryScores) -> NativeEntryScores:
        """Arrays of their own (not views of the native struct) from its fields."""

        def own(value: np.ndarray | None) -> np.ndarray | None:
            return None if value is None else np.array(value)

        return cls(
            np.array(out.at_q0), own(out.q_m), own(out.at_qm), own(out.q_first),
            own(out.q_second), out.at_band, np.array(out.phase_seconds),
        )  # fmt: skip


_LEVELS = ("Q0", "ZERO_M", "BAND")


def entry_scores_native(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    level: int,
    targets: np.ndarray,
    options: NewtonOptions,
    q_m: np.ndarray | None = None,
    threads: int | None = None,
) -> NativeEntryScores:
    """Every score of N entries up to ``level`` (0 q0, 1 0m, 2 band) in one native call.

    ``targets`` (1 or 3, target_size): x(s_m), then x(s_1), x(s_2) for the band; ``q_m``
    (N, nq), if given, replaces the Newton run to x(s_m). See
    :func:`rik_pin.scores.entry_scores` for what is computed.
    """
    Q = np.ascontiguousarray(np.atleast_2d(np.asarray(configurations, dtype=float)))
    count = default_threads(len(Q)) if threads is None else threads
    given = None if q_m is None else np.ascontiguousarray(np.atleast_2d(q_m), dtype=float)
    module = native_module()
    out: EntryScores = module.entry_scores(
        native_arm(arm),
        Q,
        *_score_inputs(arm, loop),
        float(loop.s_max),
        module.ScoreLevel[_LEVELS[level]],
        np.ascontiguousarray(np.atleast_2d(targets), dtype=float),
        native_newton_options(options),
        given,
        count,
    )
    return NativeEntryScores.of(out)
