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

#: True once a playback page has handed its whole scene to meshcat's viewer (or failed to:
#: ``window.rikPlaybackError``), and at once for a page without rik_pin's loader.
PAGE_READY = "() => window.rikPlaybackReady !== false || window.rikPlaybackError !== undefined"


def screenshot_html(
    html: str | Path,
    png: str | Path,
    chromium: str = "/usr/bin/chromium",
    size: tuple[int, int] = (1000, 640),
    wait_seconds: float = 1.5,
    ready_seconds: float = 120.0,
) -> Path:
    """Render a playback page to PNG in headless Chromium, every network request blocked.

    Needs Playwright (the ``test`` extra) and a Chromium executable.

    Args:
        html: the page (e.g. written by :func:`~.offline.write_html`).
        png: the image to write; its folder is created.
        chromium: path of the Chromium executable.
        size: viewport width and height [px].
        wait_seconds: how long the page renders before the shot [s], once its scene is
            loaded (:data:`PAGE_READY`).
        ready_seconds: how long the page may take to load its scene [s].

    Returns:
        The path of the PNG.

    Raises:
        RuntimeError: the page could not play its scene (the shot is written all the same).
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
            page.wait_for_function(PAGE_READY, timeout=ready_seconds * 1000)
            page.wait_for_timeout(int(wait_seconds * 1000))
            page.screenshot(path=str(png_path))
            error = page.evaluate("() => window.rikPlaybackError")
        finally:
            browser.close()
    if error is not None:
        raise RuntimeError(f"{html_path} could not play its scene: {error}")
    return png_path
