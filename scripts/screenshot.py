"""Render a playback HTML page to PNG in headless Chromium (Playwright; the test extra).

Examples:
    python scripts/solve.py --urdf urdf/pend5.urdf --html playback.html
    python scripts/screenshot.py playback.html docs/playback.png

"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rik_pin.viz import screenshot_html


def main(argv: list[str] | None = None) -> int:
    """Open the page with network access blocked, wait, and save a screenshot."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("html", type=Path, help="playback page written by --html")
    parser.add_argument("png", type=Path, help="output image")
    parser.add_argument("--chromium", default="/usr/bin/chromium", help="browser executable")
    parser.add_argument("--size", type=int, nargs=2, default=(1000, 640), metavar=("W", "H"))
    parser.add_argument("--wait", type=float, default=1.5, help="seconds of animation first")
    args = parser.parse_args(argv)
    if not args.html.is_file():
        print(f"error: page not found: {str(args.html)!r}", file=sys.stderr)
        return 2
    print(
        f"wrote {screenshot_html(args.html, args.png, args.chromium, tuple(args.size), args.wait)}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
