"""The offline playback page in a real headless Chromium (Debian's package, via Playwright)."""

import re

import numpy as np

from rik_pin import load_urdf
from rik_pin.kinematics import bundled_urdf
from rik_pin.viz import playback_entries, write_html
from rik_pin.viz.screenshot import PAGE_READY

#: Every drawn mesh, line and point set of the page's scene, by its node path.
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


def open_offline(browser, path):
    """Open the page with every non-file request blocked; returns (page, errors, blocked)."""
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
    page.wait_for_function(PAGE_READY, timeout=120_000)  # the whole scene is loaded
    return page, errors, blocked


def pixels(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def orange_and_blue(image):
    blue = (image[..., 2] > image[..., 0] + 80) & (image[..., 2] > 150) & (image[..., 1] > 70)
    orange = (
        (image[..., 0] > 180) & (image[..., 1] > 60) & (image[..., 1] < 150) & (image[..., 2] < 90)
    )
    return orange.sum(), blue.sum()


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
        assert f"meshcat/rik/{group}/label" in nodes
    tip = "meshcat/rik/longest/robot/visuals/link3_0"
    first = np.array(page.evaluate(TIP_POSITION, tip))
    page.wait_for_timeout(700)
    second = np.array(page.evaluate(TIP_POSITION, tip))
    assert np.linalg.norm(second - first) > 1e-3, "the animation does not advance"
    shot = tmp_path / "shot.png"
    page.screenshot(path=str(shot))
    orange, blue = orange_and_blue(pixels(shot))
    assert orange > 100, "no joint spheres visible"
    assert blue > 300 or orange > 300
    page.close()


def test_arm_without_visual_geometry_is_drawn_as_sticks(browser, pend3_loops, tmp_path):
    _, loop, loops = pend3_loops
    bare = tmp_path / "bare.urdf"
    text = bundled_urdf("pend3").read_text()
    bare.write_text(re.sub(r"<visual.*?</visual>", "", text, flags=re.S))
    arm = load_urdf(bare, frame="tip", task_map="xy")
    assert arm.visual_model is None or arm.visual_model.ngeoms == 0
    path = write_html(tmp_path / "sticks.html", arm, loop, playback_entries(loops))
    page, errors, blocked = open_offline(browser, path)
    nodes = page.evaluate(SCENE_NODES)
    assert errors == [] and blocked == []
    sticks = [n for n in nodes if "/robot/stick/" in n and n.endswith("/body")]
    joints = [n for n in nodes if "/robot/stick/" in n and n.endswith("/joint")]
    assert len(sticks) == len(joints) == 2 * 3  # three links, two copies
    assert not [n for n in nodes if "/robot/visuals/" in n]
    page.close()
