"""Where a score is evaluated: at q0, averaged with q_m (the paper's "0+m"), or over a band.

* ``q0``: the score at the entry configuration alone.
* ``0m``: the mean of its values at q0 and q_m, the configuration of the first band step
  (Newton from q0 to the loop point farthest from x(0), as the band's first step runs it).
* ``band``: the mean over q0, q_1, q_m, q_2, the nodes of a coarse three-step band
  (q_1 and q_2 are the Newton points at s_m / 2 and (s_m + s_max) / 2 started from the
  midpoints of (q0, q_m) and (q_m, q0)); an extension of the paper's idea.

This is the only module of the scores layer that calls the solver, for q_m and the band.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import NamedTuple

import numpy as np

from .._enums import parse_choice
from .._values import ArrayValue
from ..errors import DimensionError, RikError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import BandOptions, Clock, newton_batch, scores_native
from ..solver.native import entry_scores_native
from .jacobian import Score


class Variant(str, Enum):
    """Where the scores are evaluated; each needs more band steps than the one before."""

    Q0 = "q0"
    ZERO_M = "0m"
    BAND = "band"

    @classmethod
    def parse(cls, value: Variant | str) -> Variant:
        """The member named by ``value``, or an error listing them."""
        return parse_choice(cls, value, "score variant")

    @property
    def label(self) -> str:
        """Short name in tables: ``q0``, ``0+m`` (the paper's), ``band``."""
        return {"q0": "q0", "0m": "0+m", "band": "band"}[self.value]

    @property
    def description(self) -> str:
        """Where the scores are evaluated, in words."""
        return {
            "q0": "at q0",
            "0m": "weighted at q0 and q_m (0+m)",
            "band": "over the coarse band q0, q1, q_m, q2",
        }[self.value]


class CoarseBand(NamedTuple):
    """The three inner nodes of a coarse band from each entry, and their s (s_1, s_m, s_2) [m].

    N rows each; NaN where Newton fails.
    """

    q_m: np.ndarray
    q_first: np.ndarray
    q_second: np.ndarray
    s: tuple[float, float, float]


def band_s(loop: XLoop) -> tuple[float, float, float]:
    """The arc lengths [m] of the coarse band's nodes: s_m, s_1 = s_m / 2, s_2 = (s_m + s_max) / 2.

    s_m is that of the loop point farthest from x(0).
    """
    s_m = loop.farthest_s
    return s_m, 0.5 * s_m, 0.5 * (s_m + loop.s_max)


def first_band_steps(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
) -> np.ndarray:
    """q_m of each entry (N, nq), batched: Newton from q0 to x(s_m) with anchors (q0, q0).

    Rows where Newton fails are NaN.
    """
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    target = loop.point(np.array([loop.farthest_s]))[0]
    Q, converged, _ = newton_batch(
        arm, configurations, target, options.newton, (configurations, configurations)
    )
    Q[~converged] = np.nan
    return Q


def coarse_band_steps(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    q_m: np.ndarray | None = None,
) -> CoarseBand:
    """q_m (unless given) and the two half-way nodes of a three-step band, batched."""
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    if q_m is None:
        q_m = first_band_steps(arm, loop, configurations, options)
    s_m, s_first, s_second = band_s(loop)
    ok = np.all(np.isfinite(q_m), axis=1)
    halves = []
    for s_value, (a, b) in ((s_first, (configurations, q_m)), (s_second, (q_m, configurations))):
        out = np.full_like(configurations, np.nan)
        if np.any(ok):
            starts = np.array(
                [arm.interpolate(x, y, 0.5) for x, y in zip(a[ok], b[ok], strict=True)]
            )
            target = loop.point(np.array([s_value]))[0]
            Q, converged, _ = newton_batch(arm, starts, target, options.newton, (a[ok], b[ok]))
            Q[~converged] = np.nan
            out[ok] = Q
        halves.append(out)
    return CoarseBand(q_m, halves[0], halves[1], (s_first, s_m, s_second))


def scores_at(arm: Arm, loop: XLoop, configurations: np.ndarray) -> np.ndarray:
    """Every :class:`~.jacobian.Score` at stacked configurations (N, nq), shape (N, 5).

    Rows of non-finite configurations are NaN. The Jacobians and the scores are computed in
    C++; :func:`rik_pin.reference.scores_at` is the Python form (Pinocchio's Python
    bindings, then the formulas of :mod:`.jacobian`).
    """
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    out = np.full((len(configurations), len(Score)), np.nan)
    finite = np.all(np.isfinite(configurations), axis=1)
    if not np.any(finite):
        return out
    out[finite] = scores_native(arm, loop, configurations[finite])
    return out


def combine(
    variant: Variant | str,
    at_q0: np.ndarray,
    at_qm: np.ndarray | None,
    at_band: np.ndarray | None,
) -> np.ndarray:
    """Scores (N, 5) of one variant from those at q0, q_m and the band's nodes (2, N, 5).

    ``q0``: at q0; ``0m``: (at q0 + at q_m) / 2; ``band``: (q0 + q_1 + q_m + q_2) / 4.

    Raises:
        RikError: the values the variant needs were not computed.
    """
    variant = Variant.parse(variant)
    if variant is Variant.Q0:
        return at_q0
    if at_qm is None or (variant is Variant.BAND and at_band is None):
        raise RikError(f"scores of variant {variant.value!r} need band steps that were not run")
    if variant is Variant.ZERO_M:
        return 0.5 * (at_q0 + at_qm)
    assert at_band is not None
    return 0.25 * (at_q0 + at_band[0] + at_qm + at_band[1])


class ScoreTimings(NamedTuple):
    """Times [s] of one scoring run, by phase; each phase includes its nodes' scores.

    ``scores``: the SVD scores at q0 (Jacobians included); ``first_steps``: the Newton run
    to q_m and the scores there; ``band_steps``: the coarse band's two further Newton runs
    and their scores. In the single native call the phases of each entry are clocked and
    the call's time (by the run's :class:`~rik_pin.solver.Clock`, wall by default) is
    shared out in proportion.
    """

    scores: float = 0.0
    first_steps: float = 0.0
    band_steps: float = 0.0

    def total(self, variant: Variant | str) -> float:
        """Time to score every entry with ``variant`` [s]: the phases it needs, summed.

        ``q0``: ``scores``; ``0m``: ``scores + first_steps``; ``band``: all three.
        """
        variant = Variant.parse(variant)
        if variant is Variant.Q0:
            return self.scores
        if variant is Variant.ZERO_M:
            return self.scores + self.first_steps
        return self.scores + self.first_steps + self.band_steps

    def best(self, other: ScoreTimings) -> ScoreTimings:
        """The smaller time of each phase, of this run and ``other`` (best of repeats)."""
        return ScoreTimings(*(min(a, b) for a, b in zip(self, other, strict=True)))


@dataclass(frozen=True, eq=False)
class EntryScores(ArrayValue):
    """Scores of N entry configurations for one loop.

    Attributes:
        q0: entry configurations (N, nq).
        at_q0: scores at q0, (N, 5), columns in :class:`~.jacobian.Score` order.
        q_m: first band steps (N, nq), NaN rows where that step failed; None for ``q0``.
        at_qm: scores at q_m, (N, 5); None for ``q0``.
        at_band: scores at the coarse band's two half-way nodes, (2, N, 5); None unless the
            ``band`` variant was computed.
        timings: wall times of the scoring [s].
    """

    q0: np.ndarray
    at_q0: np.ndarray
    q_m: np.ndarray | None = None
    at_qm: np.ndarray | None = None
    at_band: np.ndarray | None = None
    timings: ScoreTimings = field(default_factory=ScoreTimings, compare=False)

    def table(self, variant: Variant | str) -> np.ndarray:
        """Every score of every entry for ``variant``, (N, 5)."""
        return combine(variant, self.at_q0, self.at_qm, self.at_band)

    def column(self, score: Score | str, variant: Variant | str = Variant.Q0) -> np.ndarray:
        """One score of every entry, (N,)."""
        return self.table(variant)[:, Score.parse(score).column]


_LEVEL = {Variant.Q0: 0, Variant.ZERO_M: 1, Variant.BAND: 2}


def _band_targets(arm: Arm, loop: XLoop, level: int) -> np.ndarray:
    """x(s_m) (level 1), then x(s_m / 2), x((s_m + s_max) / 2) (level 2); kept on the loop."""
    if not level:
        return np.zeros((1, arm.target_size))
    key = f"_native_band_targets_{level}"
    cached: np.ndarray | None = loop.__dict__.get(key)
    if cached is None:
        s_values = band_s(loop)[:1] if level == 1 else band_s(loop)
        cached = np.ascontiguousarray(loop.point(np.array(s_values)), dtype=float)
        cached.flags.writeable = False
        loop.__dict__[key] = cached
    return cached


def entry_scores(
    arm: Arm,
    loop: XLoop,
    configurations: np.ndarray,
    variant: Variant | str = Variant.BAND,
    options: BandOptions = BandOptions(),  # noqa: B008 - frozen, immutable
    q_m: np.ndarray | None = None,
    clock: Clock | str = Clock.WALL,
) -> EntryScores:
    """Scores of entry configurations for ``variant`` and every variant below it.

    One native call (GIL released, the entries over the threads of
    :func:`~rik_pin.solver.native.default_threads`) computes, per entry:

    * the Jacobian J(q0) = U D V^T and the five scores from U and d (``q0``);
    * q_m, Newton from q0 to x(s_m) with anchors (q0, q0), and the scores from the
      Jacobian of Newton's last iteration, J(q_m) (``0m``);
    * q_1, Newton from interpolate(q0, q_m, 1/2) to x(s_m / 2) with anchors (q0, q_m),
      and q_2, Newton from interpolate(q_m, q0, 1/2) to x((s_m + s_max) / 2) with anchors
      (q_m, q0), with their scores (``band``).

    The same values as :func:`first_band_steps`, :func:`coarse_band_steps` and
    :func:`scores_at` one after the other (:func:`rik_pin.reference.entry_scores`).

    Args:
        arm: the arm.
        loop: the X-loop (its directions and tangents enter e4 and L_hat).
        configurations: entry configurations (N, nq).
        variant: ``q0`` scores at q0 only; ``0m`` adds q_m; ``band`` the coarse band too.
        options: :class:`~rik_pin.solver.BandOptions` of the band steps (its Newton options).
        q_m: first band steps (N, nq) already known (e.g. from solved loops), else computed.
        clock: how the :class:`ScoreTimings` are measured (wall or process CPU time).

    Raises:
        DimensionError: the configurations are not (N, nq), or ``q_m`` not of their shape.
    """
    variant = Variant.parse(variant)
    now = Clock.parse(clock).now
    configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
    if configurations.ndim != 2 or configurations.shape[1] != arm.nq:
        raise DimensionError(
            f"entry configurations must be (N, nq) with nq = {arm.nq}, got {configurations.shape}"
        )
    if q_m is not None and np.shape(q_m) != configurations.shape:
        raise DimensionError(
            f"q_m must have the entries' shape {configurations.shape}, got {np.shape(q_m)}"
        )
    level = _LEVEL[variant]
    targets = _band_targets(arm, loop, level)
    begin = now()
    given = None if q_m is None or not level else np.asarray(q_m, dtype=float)
    out = entry_scores_native(arm, loop, configurations, level, targets, options.newton, given)
    seconds = now() - begin
    phases = np.asarray(out.phase_seconds, dtype=float)
    shares = phases / phases.sum() if level and phases.sum() > 0 else np.array([1.0, 0.0, 0.0])
    timings = ScoreTimings(*(float(seconds * share) for share in shares))
    at_band = None
    if out.at_band is not None:
        at_band = np.asarray(out.at_band)
    return EntryScores(configurations, out.at_q0, out.q_m, out.at_qm, at_band, timings)
