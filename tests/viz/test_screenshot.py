"""screenshot_html and scripts/screenshot.py: a playback page to PNG in headless Chromium.

Kept apart from test_browser.py: screenshot_html starts its own Playwright, which cannot run
while another module's Playwright browser is open in this process.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np

from rik_pin.viz import playback_entries, screenshot_html, write_html

ROOT = Path(__file__).resolve().parents[2]


def colours(path):
    from PIL import Image

    image = np.asarray(Image.open(path).convert("RGB")).astype(int)
    orange = (
        (image[..., 0] > 180) & (image[..., 1] > 60) & (image[..., 1] < 150) & (image[..., 2] < 90)
    )
    return image, int(orange.sum())


def test_screenshot_html_renders_the_page_offline(chromium, pend3_loops, tmp_path):
    arm, loop, loops = pend3_loops
    page = write_html(tmp_path / "playback.html", arm, loop, playback_entries(loops))
    png = screenshot_html(page, tmp_path / "shots" / "p.png", chromium, size=(640, 400))
    assert png == tmp_path / "shots" / "p.png"
    image, orange = colours(png)
    assert image.shape == (400, 640, 3)
    assert orange > 50, "the arms' joint spheres are not in the picture"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # not a blank page


def test_screenshot_script(chromium, pend3_loops, tmp_path):
    arm, loop, loops = pend3_loops
    page = write_html(tmp_path / "playback.html", arm, loop, playback_entries(loops))
    script = [sys.executable, str(ROOT / "scripts" / "screenshot.py")]
    done = subprocess.run(
        [*script, str(page), str(tmp_path / "s.png"), "--chromium", chromium, "--wait", "0.5"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert f"wrote {tmp_path / 's.png'}" in done.stdout
    assert colours(tmp_path / "s.png")[0].shape == (640, 1000, 3)
    missing = subprocess.run(
        [*script, str(tmp_path / "none.html"), str(tmp_path / "n.png")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert missing.returncode == 2 and "page not found" in missing.stderr
    assert "Traceback" not in missing.stderr
