"""Playback tests; the browser ones run in a real headless Chromium (Debian's package)."""

import os
import re
import shutil
import time

import meshcat
import numpy as np
import pytest
import umsgpack

from conftest import ROOT, URDF
from rik_pin import Arm, line, sample_entry_configurations, solve_all
from rik_pin.playback import (
    CHROMIUM_ARGS,
    LiveViewer,
    PlaybackOptions,
    RecordingWindow,
    band_configurations,
    build_scene,
    playback_entries,
    write_html,
)

CHROMIUM = os.environ.get("RIK_PIN_CHROMIUM", "/usr/bin/chromium")

SCENE_NODES = """() => {
  const out = [];
  viewer.scene.traverse(o => {
    if (o.type === 'Mesh' || o.type === 'Line' || o.type === 'Points') {
      const names = [];
      for (let x = o; x; x = x.parent) names.unshift(x.name);
      out.push(names.slice(1).filter(n => n).join('/'));
    }
  });
  return out;
}"""

TIP_POSITION = """(path) => {
  let node = viewer.scene;
  for (const name of path.split('/')) node = node.children.find(c => c.name === name);
  const p = new MeshCat.THREE.Vector3();
  node.getWorldPosition(p);
  return [p.x, p.y, p.z];
}"""


@pytest.fixture(scope="module")
def pend3_loops(pend3):
    loop = line([2.0, 0.1], [0.0, 0.5])
    entries = sample_entry_configurations(pend3, loop.start, 12, np.random.default_rng(0))
    return pend3, loop, solve_all(pend3, loop, entries.configurations)


@pytest.fixture(scope="module")
def browser():
    if not shutil.which(CHROMIUM) and not os.path.exists(CHROMIUM):
        if os.environ.get("CI"):
            pytest.fail(f"Chromium not found at {CHROMIUM}: CI must install Debian's chromium")
        pytest.skip(f"Chromium not found at {CHROMIUM} (apt-get install chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=CHROMIUM, args=list(CHROMIUM_ARGS))
        yield instance
        instance.close()


def open_offline(browser, path):
    page = browser.new_page(viewport={"width": 900, "height": 600})
    errors, blocked = [], []
    page.on("pageerror", lambda error: errors.append(str(error)))

    def only_files(route):
        if route.request.url.startswith("file://"):
            route.continue_()
        else:
            blocked.append(route.request.url)
            route.abort()

    page.route("**/*", only_files)
    page.goto(path.as_uri())
    page.wait_for_function(
        "() => typeof viewer !== 'undefined' && viewer.scene.children.length > 0"
    )
    return page, errors, blocked


def test_offline_page_shows_both_arms_and_plays(browser, pend3_loops, tmp_path):
    arm, loop, loops = pend3_loops
    path = write_html(tmp_path / "playback.html", arm, loop, playback_entries(loops))
    page, errors, blocked = open_offline(browser, path)
    page.wait_for_timeout(500)
    nodes = page.evaluate(SCENE_NODES)
    assert errors == [] and blocked == []
    for group in ("shortest", "longest"):
        links = [
            n for n in nodes if re.fullmatch(rf"meshcat/rik/{group}/robot/visuals/link\d_0", n)
        ]
        assert len(links) == 3, nodes
        assert f"meshcat/rik/{group}/x_loop" in nodes
        assert f"meshcat/rik/{group}/tip_path" in nodes
    tip = "meshcat/rik/longest/robot/visuals/link3_0"
    first = np.array(page.evaluate(TIP_POSITION, tip))
    page.wait_for_timeout(700)
    second = np.array(page.evaluate(TIP_POSITION, tip))
    assert np.linalg.norm(second - first) > 1e-3, "the animation does not advance"
    shot = tmp_path / "shot.png"
    page.screenshot(path=str(shot))
    pixels = _pixels(shot)
    blue = (pixels[..., 2] > pixels[..., 0] + 80) & (pixels[..., 2] > 150) & (pixels[..., 1] > 70)
    orange = (
        (pixels[..., 0] > 180)
        & (pixels[..., 1] > 60)
        & (pixels[..., 1] < 150)
        & (pixels[..., 2] < 90)
    )
    assert orange.sum() > 100, "no joint spheres visible"
    assert blue.sum() > 300 or orange.sum() > 300
    page.close()


def _pixels(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def test_arm_without_visual_geometry_is_drawn_as_sticks(browser, pend3_loops, tmp_path):
    _, loop, loops = pend3_loops
    bare = tmp_path / "bare.urdf"
    text = (URDF / "pend3.urdf").read_text()
    bare.write_text(re.sub(r"<visual.*?</visual>", "", text, flags=re.S))
    arm = Arm.from_urdf(bare)
    path = write_html(tmp_path / "sticks.html", arm, loop, playback_entries(loops))
    page, errors, _ = open_offline(browser, path)
    nodes = page.evaluate(SCENE_NODES)
    assert errors == []
    sticks = [n for n in nodes if "/robot/stick/" in n and n.endswith("/body")]
    assert len(sticks) == 2 * 3  # three links, two copies
    page.close()


def test_live_viewer_serves_the_scene_on_localhost_and_shuts_down(browser, pend3_loops):
    arm, loop, loops = pend3_loops
    viewer = LiveViewer()
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        import psutil

        sockets = psutil.Process(viewer.process.pid).net_connections(kind="inet")
        listening = [c.laddr.ip for c in sockets if c.status == psutil.CONN_LISTEN]
        assert listening and set(listening) == {"127.0.0.1"}, listening
        build_scene(viewer.visualizer, arm, loop, playback_entries(loops))
        page = browser.new_page()
        page.goto(viewer.url)
        page.wait_for_function(
            "() => { let n = 0; viewer.scene.traverse(o => { if (o.name === 'link1_0') n++; });"
            " return n === 2; }",
            timeout=15000,
        )
        nodes = page.evaluate(SCENE_NODES)
        assert any(n.startswith("meshcat/rik/shortest/robot") for n in nodes)
        assert any(n.startswith("meshcat/rik/longest/robot") for n in nodes)
        page.close()
    finally:
        viewer.close()
    deadline = time.time() + 5
    while viewer.process.poll() is None and time.time() < deadline:
        time.sleep(0.05)
    assert viewer.process.poll() is not None, "the meshcat server is still running"


def test_play_speed_is_even_in_s_and_equal_for_both_loops(pend3_loops):
    arm, loop, loops = pend3_loops
    window = RecordingWindow()
    options = PlaybackOptions(frames_per_meter=40)
    info = build_scene(
        meshcat.Visualizer(window=window), arm, loop, playback_entries(loops), options
    )
    assert info.frames == round(40 * loop.s_max)
    assert abs(info.offsets[0, 1] - info.offsets[1, 1]) > 0  # side by side
    animation = [umsgpack.unpackb(c) for c in window.commands]
    animation = [c for c in animation if c["type"] == "set_animation"]
    assert len(animation) == 1 and animation[0]["options"]["repetitions"] == float("inf")
    key_times = {len(a["clip"]["tracks"][0]["keys"]) for a in animation[0]["animations"]}
    assert key_times == {info.frames + 1}


def test_band_configurations_interpolate_the_nodes(pend3_loops):
    arm, loop, loops = pend3_loops
    result = loops[0]
    np.testing.assert_allclose(band_configurations(arm, result, result.s), result.q, atol=1e-12)
    mid = 0.5 * (result.s[0] + result.s[1])
    np.testing.assert_allclose(
        band_configurations(arm, result, [mid])[0], 0.5 * (result.q[0] + result.q[1])
    )


def test_solve_and_view_scripts_write_html(tmp_path, monkeypatch):
    from test_solve_script import load_script

    monkeypatch.chdir(ROOT)
    out, html = tmp_path / "r.json", tmp_path / "solve.html"
    argv = [
        "--urdf",
        "urdf/pend3.urdf",
        "--samples",
        "5",
        "--out",
        str(out),
        "--html",
        str(html),
        "--quiet",
    ]
    assert load_script("solve").main(argv) == 0
    assert "MeshCat.Viewer" in html.read_text()
    replay = tmp_path / "view.html"
    assert (
        load_script("view").main([str(out), "--candidates", "0", "1", "--html", str(replay)]) == 0
    )
    assert "handle_command_bytearray" in replay.read_text()
    assert load_script("view").main([str(out), "--candidates", "9", "--html", str(replay)]) == 2


def test_view_option_serves_until_terminated(tmp_path):
    import signal
    import subprocess
    import sys

    command = [
        sys.executable,
        "scripts/solve.py",
        "--urdf",
        "urdf/pend3.urdf",
        "--samples",
        "3",
        "--quiet",
        "--view",
    ]
    process = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        url = None
        deadline = time.time() + 60
        while url is None and time.time() < deadline:
            line = process.stdout.readline()
            match = re.search(r"meshcat viewer: (http://127\.0\.0\.1:\d+/static/)", line)
            url = match.group(1) if match else None
        assert url is not None
        import urllib.request

        assert b"MeshCat" in urllib.request.urlopen(url, timeout=10).read()
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=20) == 0
        assert "stopping the viewer" in process.stdout.read()
        import psutil

        assert not [
            p
            for p in psutil.process_iter(["cmdline"])
            if "rik_pin.meshcat_server" in " ".join(p.info["cmdline"] or [])
        ]
    finally:
        if process.poll() is None:
            process.kill()
