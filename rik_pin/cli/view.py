"""Replay a saved results file in meshcat: live on 127.0.0.1, or as an offline HTML page.

By default the shortest and longest converged loops play side by side, evenly in s;
--candidates picks others by index. --real-time times the loops again (their periodic
splines, toppra within the URDF's velocity limits and the default acceleration limits) and
plays the fastest and slowest (or the chosen) cycles at their real speed.

Examples:
    rik-pin solve --robot pend5 --out results.json
    rik-pin view results.json
    rik-pin view results.json --candidates 0 3 7 --html loops.html
    rik-pin view results.json --real-time --cycle continuous
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..kinematics import ArmSpec
from ..loops import loop_from_record
from ..solver import BandOptions, SolveRun
from ..timing import CycleMode, TimedLoop, TimingOptions, time_candidates
from ..viz import (
    PlaybackOptions,
    play_live,
    playback_entries,
    timed_playback_entries,
    write_html,
)
from .arguments import run_guarded
from .checks import Range, check_outputs, number, output_path, refuse_unused
from .collisions import collision_playback

#: Largest --frames-per-meter (a 10 m loop then has 100 000 frames).
MAX_FRAMES_PER_METER = 10_000.0


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    parser = argparse.ArgumentParser(
        prog="rik-pin view",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("results", type=Path, help="results file written by solve --out")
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


def band_of(record: dict[str, Any]) -> BandOptions:
    """The solver's tolerance and joint-limit choice from a results file's options."""
    band = BandOptions(tolerance=float(record.get("tolerance", BandOptions().tolerance)))
    keeps_limits = bool(record.get("newton", {}).get("joint_limits", True))
    return band if keeps_limits else band.without_limits()


def run(args: argparse.Namespace) -> int:
    """The view job."""
    check_outputs({"--html": args.html}, {"results": args.results})
    if not args.real_time:
        refuse_unused(args, ["cycle"], "without --real-time")
    results = SolveRun.read(args.results)
    arm = ArmSpec.from_record(results.robot).build()
    loop = loop_from_record(results.loop)
    options = PlaybackOptions(frames_per_meter=args.frames_per_meter)
    timed: list[TimedLoop] | None = None
    if args.real_time:
        timing = TimingOptions(mode=CycleMode(args.cycle or CycleMode.STOP.value))
        times = time_candidates(arm, loop, results.candidates, timing, band_of(results.options))
        entries, timed = timed_playback_entries(results.candidates, times, args.candidates)
    else:
        entries = playback_entries(results.candidates, args.candidates)
    if results.collisions is not None:  # obstacles, and the first contact of colliding loops
        options = collision_playback(results, entries, options)
    if args.html is not None:
        write_html(args.html, arm, loop, entries, options, timed)
        print(f"wrote {args.html}")
    else:
        play_live(arm, loop, entries, options, timed=timed)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Replay the file; returns the exit code."""
    args = build_parser().parse_args(argv)
    return run_guarded(lambda: run(args))
