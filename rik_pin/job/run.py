"""The one place a whole job runs: prepare, pre-check, choose, solve, check, time, rank.

Each stage is a function of its own that returns a small frozen record (:class:`Prechecked`,
:class:`Chosen`, :class:`Solved`, :class:`Checked` and :class:`Candidates`, :class:`Timed`,
and at last the ranked :class:`~rik_pin.job.JobResult`); :func:`run_job` chains them and
keeps each one's wall time in the result's :class:`~rik_pin.job.StageSeconds`.

Policies (each once, for the command line, the study and any Python or Dask caller):

* **q_m once.** The first band step q_m of every entry is computed once, when the
  pre-check or a score variant needs it, and shared by both (by the one native scoring
  call when the variant needs q_m, so the scoring's time includes it).
* **The pre-check tests q0 and q_m**, whatever the score variant (q_m is computed for it
  when the variant has none).
* **Entries keep their index.** Candidate i names its entry (``entry_index``); an entry the
  pre-check rejects stays a candidate with status ``collision`` and the reason, in entry
  order among the others; the optimised entry comes first, with index ``OPTIMUM``.
* **Only entries that pass the pre-check are chosen**: the ``top`` of a selection, and the
  optimiser's starts, are the best-scored entries that passed; the optimum itself is
  pre-checked too (colliding, it stays candidate 0 with status ``collision``, not solved).
* **Every entry is scored** when anything is scored, so the scores' rows are the entries.
* **A loop that cannot be timed** keeps T = NaN and the reason in ``timing_messages``;
  nothing is printed and nothing is swallowed.
* **One ranking**, computed once: converged (and collision-free) first, then by L or T,
  stable, NaN last (:func:`~rik_pin.job.rank_result`).
* **Ctrl-C** returns what is finished, marked ``interrupted``: the candidates solved and
  checked so far, and timed, and the entries the pre-check rejected (a rejected optimum is
  then left out); one pressed while timing keeps every candidate, the ones not yet timed
  with T = NaN and the reason (timing runs in chunks of :data:`TIMING_CHUNK`
  candidates, one native call each; the chunk a Ctrl-C lands in is not kept).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from .._ranking import rank_order
from ..collision import (
    CollisionModel,
    CollisionOptions,
    EntryPrecheck,
    LoopCollisions,
    check_loops,
    precheck_entries,
)
from ..kinematics import Arm
from ..scores import (
    EntryScores,
    OptimizedEntry,
    Variant,
    entry_scores,
    first_band_steps,
    optimize_entry,
)
from ..solver import Problem, QLoop, SweepInterrupted, solve_all, solve_each
from ..timing import CycleMode, TimedLoop, TimingOptions, time_candidates
from .result import OPTIMUM, JobResult, StageSeconds, rank_result
from .setup import JobSetup, prepare_job
from .spec import SolveJob

_VARIANTS = (Variant.Q0, Variant.ZERO_M, Variant.BAND)

#: Candidates timed per native call (:func:`~rik_pin.timing.time_candidates`, across
#: threads); a Ctrl-C keeps the cycles of the chunks finished before it.
TIMING_CHUNK = 64


def run_job(job: SolveJob | JobSetup, progress: bool = False) -> JobResult:
    """Run a whole job (or a prepared one) and return every candidate, checked, timed, ranked.

    The stages, each a function of this module: prepare (:func:`prepare_job`), pre-check,
    choose, solve, check, time, rank; the wall time of each is the result's ``seconds``.

    Args:
        job: the job, or its :class:`~rik_pin.job.JobSetup` from
            :func:`~rik_pin.job.prepare_job`.
        progress: progress bars on sampling (1000 entries or more) and solving.

    Raises:
        RikError: bad input, before any loop is solved (see :func:`prepare_job`).
    """
    laps = _Laps()
    setup = job if isinstance(job, JobSetup) else prepare_job(job, progress)
    prepare_s = laps.lap()
    pre = _precheck(setup)
    precheck_s = laps.lap()
    chosen = _choose(setup, pre)
    choice_s = laps.lap()
    chosen = _precheck_optimum(setup, pre, chosen)  # its time counts as solving, as it did
    solved = _solve(setup, chosen, progress)
    solve_s = laps.lap()
    checked = _check(pre, solved)
    candidates = _candidates(setup, pre, chosen, solved, checked)
    check_s = laps.lap()
    timed = _time(setup, candidates)
    seconds = StageSeconds(
        prepare=prepare_s,
        precheck=precheck_s - pre.scoring_s,  # the scoring is the choice's
        choice=choice_s + pre.scoring_s,
        solve=solve_s if solved.seconds is None else float(np.sum(list(solved.seconds.values()))),
        check=check_s,
        timing=laps.lap(),
    )
    return _rank(setup, pre, chosen, candidates, timed, seconds)


class _Laps:
    """Wall time between successive laps [s] (``time.perf_counter``)."""

    def __init__(self) -> None:
        self._last = time.perf_counter()

    def lap(self) -> float:
        """Seconds since the previous lap (or since this was made)."""
        now = time.perf_counter()
        took, self._last = now - self._last, now
        return took


# --- the records of the stages ---------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Checker:
    """A job's collision model and the options of its checks."""

    model: CollisionModel
    options: CollisionOptions


@dataclass(frozen=True, eq=False)
class Prechecked:
    """The pre-check stage: the collision model, the entries' scores, which entries pass.

    Attributes:
        checker: the collision model and options (None: collisions are not checked).
        scores: every entry's scores (None when nothing is scored).
        precheck: the pre-check at q0 and q_m of every entry (None without collisions).
        free: (N,) bool, the entries that passed (all of them without collisions).
        notes: what the collision model decided (e.g. a sampled collision matrix).
        scoring_s: wall time of the scoring [s] (the choice's, not the pre-check's).
    """

    checker: Checker | None
    scores: EntryScores | None
    precheck: EntryPrecheck | None
    free: np.ndarray
    notes: tuple[str, ...]
    scoring_s: float


@dataclass(frozen=True, eq=False)
class Chosen:
    """The choice stage: what is solved.

    Attributes:
        kept: the entries to solve, in entry order.
        ranking: the entries that passed, by the choice's score (None without a score).
        optimum: the optimised entry (None unless asked for).
        optimum_rejected: the optimum's loop when its pre-check rejects it (then not solved).
        notes: what the choice decided for the user.
    """

    kept: np.ndarray
    ranking: np.ndarray | None
    optimum: OptimizedEntry | None
    optimum_rejected: QLoop | None = None
    notes: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Solved:
    """The solve stage.

    Attributes:
        loops: the loops finished, by entry (:data:`OPTIMUM` first), in the order solved.
        seconds: each one's time by the job's clock [s], with ``threads`` 1 (else None).
        interrupted: Ctrl-C stopped the solving.
    """

    loops: Mapping[int, QLoop]
    seconds: Mapping[int, float] | None
    interrupted: bool


@dataclass(frozen=True, eq=False)
class Checked:
    """The check stage: the solved loops checked along their paths (colliding ones marked).

    Attributes:
        loops: the loops checked (all solved ones without collisions), by entry.
        checks: each loop's check by entry (None: not converged, not checked); empty
            without collisions.
        interrupted: Ctrl-C stopped the solving or the checks (a loop not checked is not
            finished, so not a candidate).
    """

    loops: Mapping[int, QLoop]
    checks: Mapping[int, LoopCollisions | None]
    interrupted: bool


@dataclass(frozen=True, eq=False)
class Candidates:
    """The candidates: the optimum, then the checked and the rejected entries in entry order.

    Attributes:
        index: each candidate's entry (:data:`OPTIMUM` for the optimum).
        loops: each candidate's loop.
        checks: each candidate's check along its loop; empty without collisions.
        loop_seconds: each candidate's solve time [s], NaN where not measured.
        interrupted: Ctrl-C stopped the solving or the checks.
    """

    index: tuple[int, ...]
    loops: tuple[QLoop, ...]
    checks: tuple[LoopCollisions | None, ...]
    loop_seconds: np.ndarray
    interrupted: bool


@dataclass(frozen=True, eq=False)
class Timed:
    """The timing stage: each candidate's cycle, or why it has none.

    Attributes:
        times: T of each candidate [s], NaN where none.
        messages: why a converged candidate has no cycle ("" otherwise); one per candidate.
        cycles: each candidate's cycle (None where untimed); empty when not timed.
        interrupted: Ctrl-C stopped the timing (the candidates not timed keep T = NaN).
    """

    times: np.ndarray
    messages: tuple[str, ...]
    cycles: tuple[TimedLoop | None, ...]
    interrupted: bool


# --- the stages ------------------------------------------------------------------------------
def _precheck(setup: JobSetup) -> Prechecked:
    """Build the collision model, score every entry if anything is scored, check q0 and q_m.

    q_m comes from the scores when the variant computes it, else from one batched call.
    """
    job, arm, loop, entries = setup.job, setup.arm, setup.loop, setup.entries
    spec = job.collisions
    checker = None if spec is None else Checker(spec.build(arm), spec.options)
    variant = _widest(job.choice.variant if job.choice.scores else None, job.score_all)
    scores, scoring_s = None, 0.0
    if variant is not None:  # every variant of every entry, q_m included, in one call
        started = time.perf_counter()
        scores = entry_scores(arm, loop, entries, variant, job.band, clock=job.clock)
        scoring_s = time.perf_counter() - started
    if checker is None:
        return Prechecked(None, scores, None, np.ones(len(entries), bool), (), scoring_s)
    q_m = None if scores is None else scores.q_m
    if q_m is None:
        q_m = first_band_steps(arm, loop, entries, job.band)
    precheck = precheck_entries(checker.model, entries, q_m, checker.options)
    free = ~precheck.colliding  # the rejections are in the result's precheck, not a note
    return Prechecked(checker, scores, precheck, free, tuple(checker.model.notes), scoring_s)


def _widest(*variants: Variant | None) -> Variant | None:
    """The variant that computes all the given ones (q0 < 0m < band), or None."""
    given = [v for v in variants if v is not None]
    return max(given, key=_VARIANTS.index) if given else None


def _choose(setup: JobSetup, pre: Prechecked) -> Chosen:
    """The entries to solve (those that passed, or the ``top`` by the score) and the optimum."""
    job, choice = setup.job, setup.job.choice
    kept = np.flatnonzero(pre.free)
    if not choice.scores:
        return Chosen(kept, None, None)
    assert pre.scores is not None and choice.score is not None
    values = pre.scores.column(choice.score, choice.variant)
    ranking = rank_order(values, pre.free)[: int(np.count_nonzero(pre.free))]
    notes: list[str] = []
    if choice.select is not None:
        top = len(ranking) if choice.top is None else choice.top
        if top > len(ranking):
            notes.append(
                f"top {top} asked for, {len(ranking)} entries "
                f"{'passed the pre-check' if pre.precheck is not None else 'drawn'}: all solved"
            )
        kept = np.sort(ranking[:top])
    elif choice.top is not None:
        kept = np.sort(ranking[: choice.top])
    optimum = None
    if choice.optimize is not None:
        starts = setup.entries[ranking[: choice.optimize_starts]]
        if len(starts):
            optimum = optimize_entry(
                setup.arm, setup.loop, starts, choice.optimize, choice.variant, job.band,
                clock=job.clock,
            )  # fmt: skip
        else:
            notes.append("no entry passed the pre-check: nothing to optimise from")
    return Chosen(kept, ranking, optimum, notes=tuple(notes))


def _precheck_optimum(setup: JobSetup, pre: Prechecked, chosen: Chosen) -> Chosen:
    """``chosen`` with its optimum pre-checked as the entries are (rejected: not solved)."""
    optimum, checker = chosen.optimum, pre.checker
    if optimum is None or checker is None:
        return chosen
    at = optimum.q0[None]
    at_qm = first_band_steps(setup.arm, setup.loop, at, setup.job.band)
    check = precheck_entries(checker.model, at, at_qm, checker.options)
    if not check.rejected:
        return chosen
    return replace(
        chosen,
        optimum_rejected=check.rejected_loop(setup.loop, optimum.q0, 0),
        notes=(*chosen.notes, f"the optimised entry collides ({check.reason(0)})"),
    )


def _solve(setup: JobSetup, chosen: Chosen, progress: bool) -> Solved:
    """The loops of the optimum (unless rejected) and the kept entries; Ctrl-C keeps those done.

    With ``threads`` 1 the loops are solved one at a time and each one's seconds are kept,
    by the job's clock (the study's cost side); else the native core solves them in parallel
    chunks.
    """
    job, arm, loop, band = setup.job, setup.arm, setup.loop, setup.job.band
    optimum = chosen.optimum if chosen.optimum_rejected is None else None
    index = [OPTIMUM] * (optimum is not None) + chosen.kept.tolist()
    starts = [optimum.q0] if optimum is not None else []
    starts += [setup.entries[i] for i in chosen.kept]
    if not starts:
        return Solved({}, None, False)
    configurations = np.array(starts)
    if job.threads != 1:
        try:
            loops = solve_all(
                arm, loop, configurations, band, progress=progress, threads=job.threads
            )
        except SweepInterrupted as stop:
            return Solved(dict(zip(index, stop.finished, strict=False)), None, True)
        return Solved(dict(zip(index, loops, strict=False)), None, False)
    found: list[QLoop] = []
    seconds: list[float] = []
    interrupted = False
    try:
        for result, took in solve_each(Problem(arm, loop, band), configurations, job.clock):
            found.append(result)
            seconds.append(took)
    except KeyboardInterrupt:
        interrupted = True
    return Solved(
        dict(zip(index, found, strict=False)), dict(zip(index, seconds, strict=False)), interrupted
    )


def _check(pre: Prechecked, solved: Solved) -> Checked:
    """Each solved loop checked along its path, one at a time (Ctrl-C keeps those checked)."""
    if pre.checker is None:
        return Checked(solved.loops, {}, solved.interrupted)
    marked: dict[int, QLoop] = {}
    checks: dict[int, LoopCollisions | None] = {}
    for i, loop in solved.loops.items():
        try:
            one, check = check_loops(pre.checker.model, [loop], pre.checker.options)
        except KeyboardInterrupt:
            return Checked(marked, checks, True)
        marked[i], checks[i] = one[0], check[0]
    return Checked(marked, checks, solved.interrupted)


def _candidates(
    setup: JobSetup, pre: Prechecked, chosen: Chosen, solved: Solved, checked: Checked
) -> Candidates:
    """Every candidate: the optimum first, then the checked and the rejected entries by index.

    After a Ctrl-C, the candidates are the loops finished and the entries the pre-check
    rejected (the entries never reached, and a rejected optimum, are not candidates).
    """
    loops, rejected = checked.loops, np.flatnonzero(~pre.free).tolist()
    index = [OPTIMUM] if OPTIMUM in loops or chosen.optimum_rejected is not None else []
    index += sorted([i for i in loops if i != OPTIMUM] + rejected)
    if checked.interrupted:
        index = [i for i in index if i in loops or i in set(rejected)]
    candidates: list[QLoop] = []
    for i in index:
        if i in loops:
            candidates.append(loops[i])
        elif i == OPTIMUM:
            assert chosen.optimum_rejected is not None
            candidates.append(chosen.optimum_rejected)
        else:
            assert pre.precheck is not None
            candidates.append(pre.precheck.rejected_loop(setup.loop, setup.entries[i], int(i)))
    checks = tuple(checked.checks.get(i) for i in index) if pre.checker is not None else ()
    took = solved.seconds or {}
    loop_seconds = np.array([took.get(i, np.nan) for i in index], float)
    return Candidates(tuple(index), tuple(candidates), checks, loop_seconds, checked.interrupted)


def _time(setup: JobSetup, candidates: Candidates) -> Timed:
    """Each candidate's cycle, in chunks of :data:`TIMING_CHUNK` (Ctrl-C keeps finished chunks)."""
    job, loops = setup.job, candidates.loops
    if setup.timing_limits is None or job.timing is None:
        return Timed(np.full(len(loops), np.nan), ("",) * len(loops), (), False)
    cycles: list[TimedLoop | None] = []
    messages: list[str] = []
    interrupted = False
    for first in range(0, len(loops), TIMING_CHUNK):
        try:
            chunk = loops[first : first + TIMING_CHUNK]
            timed = time_candidates(setup.arm, setup.loop, chunk, job.timing, job.band)
        except KeyboardInterrupt:
            interrupted = True
            break
        cycles += timed.loops
        messages += timed.messages
    for candidate in loops[len(cycles) :]:  # solved and checked, not timed
        cycles.append(None)
        messages.append("not timed: interrupted (Ctrl-C)" if candidate.converged else "")
    times = np.array([np.nan if c is None else c.duration for c in cycles], float)
    return Timed(times, tuple(messages), tuple(cycles), interrupted)


def _rank(
    setup: JobSetup,
    pre: Prechecked,
    chosen: Chosen,
    candidates: Candidates,
    timed: Timed,
    seconds: StageSeconds,
) -> JobResult:
    """The result of every stage, ranked once (:func:`~rik_pin.job.rank_result`)."""
    checker = pre.checker
    result = JobResult(
        job=setup.job,
        robot=setup.arm.describe(),
        loop=setup.loop,
        reach=setup.reach,
        entries=setup.entries,
        entry_index=np.array(candidates.index, np.int64),
        candidates=candidates.loops,
        precheck=pre.precheck,
        checks=candidates.checks,
        collision_model=None if checker is None else checker.model.describe(),
        scores=pre.scores,
        ranking=chosen.ranking,
        optimum=chosen.optimum,
        cycle_times=timed.times,
        timing_messages=timed.messages,
        timing_limits=setup.timing_limits,
        bindings=tuple(None if c is None else c.binding for c in timed.cycles),
        halvings=setup.halvings,
        interrupted=candidates.interrupted or timed.interrupted,
        notes=(*setup.notes, *pre.notes, *chosen.notes),
        loop_seconds=candidates.loop_seconds,
        cycles=timed.cycles,
        seconds=seconds,
    )
    return rank_result(result)


def retime(result: JobResult, arm: Arm, mode: CycleMode | None = None) -> JobResult:
    """``result`` with every converged candidate timed again, with the job's exact options.

    A result read from a file has its cycle times but not the cycles themselves; this
    rebuilds them with the job's band and timing options (``mode`` overrides the cycle mode),
    so T is the one the job found.

    Raises:
        MissingLimitError: a joint has no velocity limit (the job's options give none).
    """
    options = result.job.timing or TimingOptions()
    if mode is not None:
        options = replace(options, mode=mode)
    timed = time_candidates(arm, result.loop, result.candidates, options, result.job.band)
    job = replace(result.job, timing=options)
    return rank_result(
        replace(
            result,
            job=job,
            cycle_times=timed.durations,
            timing_messages=timed.messages,
            timing_limits=timed.limits,
            bindings=timed.bindings,
            cycles=timed.loops,
        )
    )
