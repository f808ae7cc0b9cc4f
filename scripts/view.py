"""Replay a saved results file in meshcat: live on 127.0.0.1, or as an offline HTML page.

By default the shortest and longest converged loops play side by side; --candidates picks
others by index.

Examples:
    python scripts/solve.py --urdf urdf/pend5.urdf --out results.json
    python scripts/view.py results.json
    python scripts/view.py results.json --candidates 0 3 7 --html loops.html

"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import rik_pin as rk
from rik_pin.playback import PlaybackOptions, play_live, playback_entries, write_html


def build_parser() -> argparse.ArgumentParser:
    """Command-line options."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("results", type=Path, help="results file written by solve.py --out")
    parser.add_argument(
        "--candidates",
        type=int,
        nargs="+",
        default=None,
        metavar="I",
        help="candidate indices to play (default: shortest and longest)",
    )
    parser.add_argument(
        "--html",
        type=Path,
        default=None,
        help="write a self-contained HTML file instead of serving live",
    )
    parser.add_argument(
        "--frames-per-meter",
        type=float,
        default=PlaybackOptions().frames_per_meter,
        help="animation frames per metre of X-loop arc length (default: %(default)s)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Replay the file; returns the exit code."""
    args = build_parser().parse_args(argv)
    if not args.results.is_file():
        print(f"error: results file not found: {str(args.results)!r}", file=sys.stderr)
        return 2
    run = rk.SolveRun.read(args.results)
    try:
        arm = rk.ArmSpec.from_description(run.robot).build()
        loop = rk.make_loop(run.loop["kind"], **run.loop["parameters"])
        entries = playback_entries(run.candidates, args.candidates)
    except (rk.RikError, IndexError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    options = PlaybackOptions(frames_per_meter=args.frames_per_meter)
    if args.html is not None:
        write_html(args.html, arm, loop, entries, options)
        print(f"wrote {args.html}")
    else:
        play_live(arm, loop, entries, options)
    return 0


if __name__ == "__main__":
    sys.exit(main())
