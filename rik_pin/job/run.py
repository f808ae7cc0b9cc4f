"""The one place a whole job runs: pre-check, choose, solve, check, time, rank.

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
  checked so far, and timed; one pressed while timing keeps every candidate, the ones not
  yet timed with T = NaN and the reason (timing runs in chunks of :data:`TIMING_CHUNK`
  candidates, one native call each; the chunk a Ctrl-C lands in is not kept).
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .._ranking import rank_order
from ..collision import LoopCollisions, check_loops, precheck_entries
from ..kinematics import Arm
from ..scores import Variant, entry_scores, first_band_steps, optimize_entry
from ..solver import Problem, QLoop, SweepInterrupted, solve_all, solve_each
from ..timing import CycleMode, TimedLoop, TimingOptions, time_candidates
from .ranking import rank_result
from .result import OPTIMUM, JobResult, StageSeconds
from .setup import JobSetup, prepare_job
from .spec import SolveJob

_VARIANTS = (Variant.Q0, Variant.ZERO_M, Variant.BAND)

#: Candidates timed per native call (:func:`~rik_pin.timing.time_candidates`, across
#: threads); a Ctrl-C keeps the cycles of the chunks finished before it.
TIMING_CHUNK = 64


def run_job(job: SolveJob | JobSetup, progress: bool = False) -> JobResult:
    """Run a whole job (or a prepared one) and return every candidate, checked, timed, ranked.

    Args:
        job: the job, or its :class:`~rik_pin.job.JobSetup` from
            :func:`~rik_pin.job.prepare_job`.
        progress: progress bars on sampling (1000 entries or more) and solving.

    Raises:
        RikError: bad input, before any loop is solved (see :func:`prepare_job`).
    """
    begin = time.perf_counter()
    setup = job if isinstance(job, JobSetup) else prepare_job(job, progress)
    job = setup.job
    arm, loop, entries, band = setup.arm, setup.loop, setup.entries, job.band
    prepared = time.perf_counter()
    notes = list(setup.notes)
    choice = job.choice
    count = len(entries)

    # --- q_m, pre-check ------------------------------------------------------------------
    spec = job.collisions
    model = spec.build(arm) if spec is not None else None
    if model is not None:
        notes.extend(model.notes)  # e.g. the sampled collision matrix, without an SRDF
    variant = _widest(choice.variant if choice.scores else None, job.score_all)
    scores = ranking = optimum = None
    scoring = 0.0
    if variant is not None:  # every variant of every entry, q_m included, in one call
        scored = time.perf_counter()
        scores = entry_scores(arm, loop, entries, variant, band, clock=job.clock)
        scoring = time.perf_counter() - scored
    q_m = None if scores is None else scores.q_m
    if model is not None and q_m is None:
        q_m = first_band_steps(arm, loop, entries, band)
    precheck = None
    free = np.ones(count, bool)
    if model is not None and spec is not None:
        precheck = precheck_entries(model, entries, q_m, spec.options)
        free = ~precheck.colliding  # the rejections are in the result's precheck, not a note
    checked = time.perf_counter()

    # --- choice ----------------------------------------------------------------------------
    kept = np.flatnonzero(free)
    if choice.scores:
        assert scores is not None and choice.score is not None
        values = scores.column(choice.score, choice.variant)
        ranking = rank_order(values, free)[: int(np.count_nonzero(free))]
        if choice.select is not None:
            top = len(ranking) if choice.top is None else choice.top
            if top > len(ranking):
                notes.append(
                    f"top {top} asked for, {len(ranking)} entries "
                    f"{'passed the pre-check' if precheck is not None else 'drawn'}: all solved"
                )
            kept = np.sort(ranking[:top])
        elif choice.top is not None:
            kept = np.sort(ranking[: choice.top])
        if choice.optimize is not None:
            starts = entries[ranking[: choice.optimize_starts]]
            if len(starts):
                optimum = optimize_entry(
                    arm, loop, starts, choice.optimize, choice.variant, band, clock=job.clock
                )
            else:
                notes.append("no entry passed the pre-check: nothing to optimise from")
    chosen = time.perf_counter()

    optimum_rejected = None  # the optimum is pre-checked as the entries are
    if optimum is not None and model is not None and spec is not None:
        at = optimum.q0[None]
        at_qm = first_band_steps(arm, loop, at, band)
        optimum_check = precheck_entries(model, at, at_qm, spec.options)
        if optimum_check.rejected:
            optimum_rejected = optimum_check.rejected_loop(loop, optimum.q0, 0)
            notes.append(f"the optimised entry collides ({optimum_check.reason(0)})")

    # --- candidates: the optimum, then the kept and the rejected entries in entry order -----
    rejected = np.flatnonzero(~free)
    solve_optimum = optimum is not None and optimum_rejected is None
    solved_index = [OPTIMUM] * solve_optimum + kept.tolist()
    starts = [optimum.q0] if optimum is not None and solve_optimum else []
    starts += [entries[i] for i in kept]
    loops, interrupted, solve_seconds = _solve(job, setup, starts, progress)
    solved = dict(zip(solved_index, loops, strict=False))
    solved_at = time.perf_counter()

    # --- collision checks along the solved loops --------------------------------------------
    checks_of: dict[int, LoopCollisions | None] = {}
    if model is not None and spec is not None:
        order = list(solved)
        marked: list[QLoop] = []
        found: list[LoopCollisions | None] = []
        for i in order:  # one at a time, so that Ctrl-C keeps the loops already checked
            try:
                one, check = check_loops(model, [solved[i]], spec.options)
            except KeyboardInterrupt:
                interrupted = True  # a loop not checked is not finished: not a candidate
                break
            marked += one
            found += check
        order = order[: len(marked)]
        solved = dict(zip(order, marked, strict=True))
        checks_of = dict(zip(order, found, strict=True))
    index = [OPTIMUM] if OPTIMUM in solved or optimum_rejected is not None else []
    index += sorted([i for i in solved if i != OPTIMUM] + rejected.tolist())
    if interrupted:  # the entries never reached are not candidates
        index = [i for i in index if i in solved or i in set(rejected.tolist())]
    candidates: list[QLoop] = []
    for i in index:
        if i in solved:
            candidates.append(solved[i])
        elif i == OPTIMUM:
            assert optimum_rejected is not None
            candidates.append(optimum_rejected)
        else:
            assert precheck is not None
            candidates.append(precheck.rejected_loop(loop, entries[i], int(i)))
    checks = tuple(checks_of.get(i) for i in index) if model is not None else ()
    took = dict(zip(solved_index, solve_seconds, strict=False)) if solve_seconds is not None else {}
    loop_seconds = np.array([took.get(i, np.nan) for i in index], float)
    check_done = time.perf_counter()

    # --- timing -----------------------------------------------------------------------------
    times = np.full(len(candidates), np.nan)
    messages: tuple[str, ...] = ("",) * len(candidates)
    cycles: tuple[TimedLoop | None, ...] = ()
    if setup.timing_limits is not None and job.timing is not None:
        timed_loops: list[TimedLoop | None] = []
        timed_messages: list[str] = []
        for first in range(0, len(candidates), TIMING_CHUNK):  # Ctrl-C keeps finished chunks
            try:
                chunk = candidates[first : first + TIMING_CHUNK]
                timed = time_candidates(arm, loop, chunk, job.timing, band)
            except KeyboardInterrupt:
                interrupted = True
                break
            timed_loops += timed.loops
            timed_messages += timed.messages
        for candidate in candidates[len(timed_loops) :]:  # solved and checked, not timed
            timed_loops.append(None)
            timed_messages.append("not timed: interrupted (Ctrl-C)" if candidate.converged else "")
        cycles, messages = tuple(timed_loops), tuple(timed_messages)
        times = np.array([np.nan if c is None else c.duration for c in cycles], float)
    done = time.perf_counter()

    result = JobResult(
        job=job,
        robot=arm.describe(),
        loop=loop,
        reach=setup.reach,
        entries=entries,
        entry_index=np.array(index, np.int64),
        candidates=tuple(candidates),
        precheck=precheck,
        checks=checks,
        collision_model=None if model is None else model.describe(),
        scores=scores,
        ranking=ranking,
        optimum=optimum,
        cycle_times=times,
        timing_messages=tuple(messages),
        timing_limits=setup.timing_limits,
        bindings=tuple(None if c is None else c.binding for c in cycles),
        halvings=setup.halvings,
        interrupted=interrupted,
        notes=tuple(notes),
        loop_seconds=loop_seconds,
        cycles=cycles,
        seconds=StageSeconds(
            prepare=prepared - begin,
            precheck=checked - prepared - scoring,
            choice=chosen - checked + scoring,
            solve=solved_at - chosen if solve_seconds is None else float(solve_seconds.sum()),
            check=check_done - solved_at,
            timing=done - check_done,
        ),
    )
    return rank_result(result)


def _widest(*variants: Variant | None) -> Variant | None:
    """The variant that computes all the given ones (q0 < 0m < band), or None."""
    given = [v for v in variants if v is not None]
    return max(given, key=_VARIANTS.index) if given else None


def _solve(
    job: SolveJob, setup: JobSetup, starts: list[np.ndarray], progress: bool
) -> tuple[list[QLoop], bool, np.ndarray | None]:
    """The loops of ``starts``, whether Ctrl-C cut them short, and each one's seconds.

    With ``threads`` 1 the loops are solved one at a time and each one's seconds are kept,
    by the job's clock (the study's cost side); else the native core solves them in parallel chunks.
    """
    arm, loop, band = setup.arm, setup.loop, job.band
    if not starts:
        return [], False, None
    configurations = np.array(starts)
    if job.threads == 1:
        loops: list[QLoop] = []
        seconds: list[float] = []
        try:
            for result, took in solve_each(Problem(arm, loop, band), configurations, job.clock):
                loops.append(result)
                seconds.append(took)
        except KeyboardInterrupt:
            return loops, True, np.array(seconds)
        return loops, False, np.array(seconds)
    try:
        return (
            solve_all(arm, loop, configurations, band, progress=progress, threads=job.threads),
            False,
            None,
        )
    except SweepInterrupted as stop:
        return list(stop.finished), True, None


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
