"""What ``rik-pin solve`` prints around its table: the setup, the choice, the job's notes.

The arm, the loop and the reach check come from the :class:`~rik_pin.job.JobSetup` before
the long work; the choice, the notes the job added and an interruption from the
:class:`~rik_pin.job.JobResult` after it.
"""

from __future__ import annotations

import sys

from ..job import JobResult, JobSetup


def print_setup(setup: JobSetup) -> None:
    """The arm, the loop, the reach check and the entries, before the long work."""
    arm, loop, reach, options = setup.arm, setup.loop, setup.reach, setup.job.band
    for note in setup.notes:
        print(f"note: {note}")
    print(f"arm: {arm.summary()}\nloop: {loop.summary()}")
    print(
        f"reach check: {'within reach' if reach.reachable else 'out of reach'} at "
        f"{len(reach.s)} samples (largest IK residual {reach.worst:.2g} m) in "
        f"{reach.seconds:.3f} s"
    )
    print(f"{len(setup.entries)} entry configurations; tolerance {options.tolerance:g} m")


def print_choice(result: JobResult) -> None:
    """What --select / --optimize chose."""
    choice, scores, ranking = result.job.choice, result.scores, result.ranking
    if ranking is None or scores is None or choice.score is None:
        return
    values = scores.column(choice.score, choice.variant)
    print(
        f"scored {len(ranking)} entries by {choice.score.value} ({choice.variant.value}) in "
        f"{result.seconds.choice:.3f} s"
    )
    if choice.select is not None:
        candidate_of = {int(e): i for i, e in enumerate(result.entry_index)}
        for rank, index in enumerate(ranking[: choice.top]):
            where = candidate_of.get(int(index))  # None: Ctrl-C came before its loop
            solved = "not solved: interrupted" if where is None else f"candidate {where}"
            print(
                f"  #{rank + 1}: entry {index} ({solved}), {choice.score.value} = "
                f"{values[index]:.6g}"
            )
    if result.optimum is not None:
        print(f"optimised over the self-motion manifold: {result.optimum.message}")
        print("candidate 0 is the optimised entry")


def print_notes(result: JobResult, setup: JobSetup) -> None:
    """The notes the job added while running (``note:`` lines), and an interruption.

    The setup's own notes were printed before the solve. On Ctrl-C, how many loops were
    solved of those the job was to solve (the entries that passed the pre-check, or the
    chosen ones) goes to stderr.
    """
    for note in result.notes[len(setup.notes) :]:
        print(f"note: {note}")
    if not result.interrupted:
        return
    choice = result.job.choice
    rejected = 0 if result.precheck is None else result.precheck.rejected
    planned = len(result.entries) - rejected
    if choice.scores:
        top = planned if choice.top is None else min(choice.top, planned)
        planned = top + (result.optimum is not None)
    solved = len(result.candidates) - rejected
    print(f"\ninterrupted: {solved} of {planned} loops were solved", file=sys.stderr)
