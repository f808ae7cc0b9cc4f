"""Render a playback page to PNG in headless Chromium (Playwright), offline."""

from __future__ import annotations

from pathlib import Path

#: Flags that make Debian's Chromium render WebGL headless (software) with no outside traffic.
CHROMIUM_ARGS = (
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
)


def screenshot_html(
    html: str | Path,
    png: str | Path,
    chromium: str = "/usr/bin/chromium",
    size: tuple[int, int] = (1000, 640),
    wait_seconds: float = 1.5,
) -> Path:
    """Render a playback page to PNG in headless Chromium, every network request blocked.

    Needs Playwright (the ``test`` extra) and a Chromium executable.

    Args:
        html: the page (e.g. written by :func:`~.offline.write_html`).
        png: the image to write; its folder is created.
        chromium: path of the Chromium executable.
        size: viewport width and height [px].
        wait_seconds: how long the page renders before the shot [s].

    Returns:
        The path of the PNG.
    """
    from playwright.sync_api import Route, sync_playwright

    def only_files(route: Route) -> None:
        if route.request.url.startswith("file://"):
            route.continue_()
        else:
            route.abort()

    html_path, png_path = Path(html), Path(png)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            page.route("**/*", only_files)
            page.goto(html_path.resolve().as_uri())
            page.wait_for_timeout(int(wait_seconds * 1000))
            page.screenshot(path=str(png_path))
        finally:
            browser.close()
    return png_path
