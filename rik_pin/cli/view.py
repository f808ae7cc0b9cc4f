"""Replay a saved results file in meshcat: live on 127.0.0.1, or as an offline HTML page.

By default the shortest and longest converged loops play side by side, evenly in s;
--candidates picks others by index. --real-time times the loops again with the options
they were solved and timed with (--cycle changes the cycle mode) and plays the fastest and
slowest (or the chosen) cycles at their real speed. Results files of earlier versions (JSON)
play too.

Examples:
    rik-pin solve --robot pend5 --out results.npz
    rik-pin view results.npz
    rik-pin view results.npz --candidates 0 3 7 --html loops.html
    rik-pin view results.npz --real-time --cycle continuous
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import ResultsFileError
from ..job import JobResult, retime
from ..timing import CycleMode, TimedLoop
from ..viz import (
    PlaybackOptions,
    play_live,
    playback_entries,
    timed_playback_entries,
    write_html,
)
from .arguments import Parser, run_guarded
from .checks import Range, check_outputs, number, output_path, refuse_unused
from .codes import stopped_by
from .collisions import collision_playback

#: Largest --frames-per-meter (a 10 m loop then has 100 000 frames).
MAX_FRAMES_PER_METER = 10_000.0


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    parser = Parser(
        prog="rik-pin view",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "results",
        type=Path,
        help="results file of solve --out (.npz, or an earlier version's JSON)",
    )
    parser.add_argument(
        "--candidates",
        type=int,  # checked against the file's candidates, with the valid range named
        nargs="+",
        default=None,
        metavar="I",
        help="candidate indices to play (default: shortest and longest)",
    )
    parser.add_argument(
        "--html",
        type=output_path,
        default=None,
        help="write a self-contained HTML file instead of serving live",
    )
    parser.add_argument(
        "--frames-per-meter",
        type=number(Range(0.0, MAX_FRAMES_PER_METER, low_open=True)),
        default=PlaybackOptions().frames_per_meter,
        help="animation frames per metre of X-loop arc length, in (0, "
        f"{MAX_FRAMES_PER_METER:g}] (default: %(default)s)",
    )
    parser.add_argument(
        "--real-time",
        action="store_true",
        help="time the loops and play them at their real speed (default candidates: the "
        "fastest and slowest cycles)",
    )
    parser.add_argument(
        "--cycle",
        choices=[m.value for m in CycleMode],
        default=None,
        help=f"with --real-time: how cycles join (default: {CycleMode.STOP.value})",
    )
    return parser


def run(args: argparse.Namespace) -> int:
    """The view job: 0 once the page is written, 128 + the signal that ends the live viewer."""
    check_outputs({"--html": args.html}, {"results": args.results})
    if not args.real_time:
        refuse_unused(args, ["cycle"], "without --real-time")
    result = JobResult.read(args.results)
    if args.candidates is None:
        _check_playable(result, args.results)
    arm = result.arm_spec().build()
    _check_sizes(result, arm.nq, args.results)
    options = PlaybackOptions(frames_per_meter=args.frames_per_meter)
    timed: list[TimedLoop] | None = None
    if args.real_time:  # the job's own band and timing options, so T is the solve's
        mode = None if args.cycle is None else CycleMode(args.cycle)
        result = retime(result, arm, mode)
        times = result.candidate_times()
        assert times is not None
        entries, timed = timed_playback_entries(result.candidates, times, args.candidates)
    else:
        entries = playback_entries(result.candidates, args.candidates)
    options = collision_playback(result, entries, options)  # obstacles, first contacts
    if args.html is not None:
        write_html(args.html, arm, result.loop, entries, options, timed)
        print(f"wrote {args.html}")
    else:
        stopped = play_live(arm, result.loop, entries, options, timed=timed)
        if stopped is not None:  # Ctrl-C: 130, as everywhere
            return stopped_by(stopped)
    return 0


def _check_playable(result: JobResult, path: Path) -> None:
    """Refuse a results file with no converged loop to play by default (exit 2, no page).

    Without --candidates, view plays the shortest and longest (or, timed, the fastest and
    slowest) converged loops; a file without one is refused before the arm is loaded.
    """
    count = len(result.candidates)
    if not count:
        raise ResultsFileError(f"{path}: the results file holds no candidates; nothing to play")
    if not result.converged:
        statuses = sorted({c.status.value for c in result.candidates})
        raise ResultsFileError(
            f"{path}: none of its {count} loops converged ({', '.join(statuses)}), so there is "
            "no shortest or longest loop to play; choose loops by index with --candidates "
            f"(0..{count - 1}) to play them anyway"
        )


def _check_sizes(result: JobResult, nq: int, path: Path) -> None:
    """Refuse a results file whose nodes do not fit the arm it names."""
    for index, loop in enumerate(result.candidates):
        if loop.q.ndim != 2 or (loop.q.size and loop.q.shape[1] != nq):
            raise ResultsFileError(
                f"{path}: candidate {index} has configurations of shape {loop.q.shape}; the "
                f"arm {result.robot.get('source', '')!r} has nq = {nq}"
            )


def main(argv: list[str] | None = None) -> int:
    """Replay the file; returns the exit code."""
    args = build_parser().parse_args(argv)
    return run_guarded(lambda: run(args))
