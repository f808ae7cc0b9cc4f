"""Render a playback HTML page to PNG in headless Chromium (Playwright; the test extra).

Examples:
    python scripts/solve.py --urdf urdf/pend5.urdf --html playback.html
    python scripts/screenshot.py playback.html docs/playback.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]


def main(argv: list[str] | None = None) -> int:
    """Open the page with network access blocked, wait, and save a screenshot."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("html", type=Path, help="playback page written by --html")
    parser.add_argument("png", type=Path, help="output image")
    parser.add_argument("--chromium", default="/usr/bin/chromium", help="browser executable")
    parser.add_argument("--size", type=int, nargs=2, default=(1000, 640), metavar=("W", "H"))
    parser.add_argument(
        "--wait", type=float, default=1.5, help="seconds of animation before the shot"
    )
    args = parser.parse_args(argv)
    if not args.html.is_file():
        print(f"error: page not found: {str(args.html)!r}", file=sys.stderr)
        return 2
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": args.size[0], "height": args.size[1]})
        page.route(
            "**/*", lambda r: r.continue_() if r.request.url.startswith("file://") else r.abort()
        )
        page.goto(args.html.resolve().as_uri())
        page.wait_for_timeout(int(args.wait * 1000))
        args.png.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(args.png))
        browser.close()
    print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
