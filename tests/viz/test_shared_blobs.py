"""The offline page stores each mesh once (gzipped) and draws the scene a page embedding every
mesh in every copy drew: the same nodes, the same vertices, in a real headless Chromium."""

import re
import struct
from collections import Counter
from pathlib import Path

import meshcat
import numpy as np
import pytest

from rik_pin import load_urdf, solve, start_posture, tool_loop
from rik_pin.kinematics import bundled_urdf
from rik_pin.viz import PlaybackOptions, RecordingWindow, build_scene
from rik_pin.viz.offline import BLOB_REFERENCE, SHARED_BLOB_MIN, TYPED_ARRAYS, blob_key

from .test_browser import open_offline, pixels

#: Every drawn mesh, line and point set by node path, with its vertex count (sorted pairs).
SCENE_VERTICES = """() => {
  const out = [];
  viewer.scene.traverse(o => {
    if (o.type === 'Mesh' || o.type === 'Line' || o.type === 'Points') {
      const names = [];
      for (let x = o; x; x = x.parent) names.unshift(x.name);
      const position = o.geometry && o.geometry.attributes.position;
      out.push([names.slice(1).filter(n => n).join('/'), position ? position.count : -1]);
    }
  });
  return out.sort();
}"""


def tube(sides=24, radius=0.05, length=1.0):
    """Triangles (N, 3, 3) [m] of a closed-side tube along x from 0 to ``length``."""
    angles = np.linspace(0, 2 * np.pi, sides + 1)
    ring = np.column_stack([np.zeros(sides + 1), radius * np.cos(angles), radius * np.sin(angles)])
    far = ring + [length, 0, 0]
    triangles = []
    for i in range(sides):
        triangles += [(ring[i], far[i], far[i + 1]), (ring[i], far[i + 1], ring[i + 1])]
    return np.array(triangles)


def binary_stl(triangles):
    out = bytearray(b"\0" * 80 + struct.pack("<I", len(triangles)))
    for a, b, c in triangles:
        normal = np.cross(b - a, c - a)
        out += struct.pack("<12fH", *normal / np.linalg.norm(normal), *a, *b, *c, 0)
    return bytes(out)


def obj_text(triangles):
    vertices = "".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in triangles.reshape(-1, 3))
    faces = "".join(f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n" for i in range(len(triangles)))
    return vertices + faces


@pytest.fixture(scope="module")
def mesh_pend3(tmp_path_factory):
    """pend3 with mesh bodies: links 1 and 2 share one binary STL, link 3 an OBJ (text)."""
    folder = tmp_path_factory.mktemp("mesh_pend3")
    stl, obj = binary_stl(tube()), obj_text(tube(sides=20, radius=0.06))
    assert len(stl) >= SHARED_BLOB_MIN and len(obj) >= SHARED_BLOB_MIN
    (folder / "body.stl").write_bytes(stl)
    (folder / "body.obj").write_text(obj)
    text = bundled_urdf("pend3").read_text()
    for link, mesh in (("link1", "body.stl"), ("link2", "body.stl"), ("link3", "body.obj")):
        text = re.sub(
            rf'(<visual name="{link}_body">\s*<geometry>\s*)<cylinder[^>]*/>(\s*</geometry>\s*)'
            r"<origin[^>]*/>",
            rf'\g<1><mesh filename="{folder / mesh}"/>\g<2><origin xyz="0 0 0" rpy="0 0 0"/>',
            text,
        )
    assert text.count("<mesh ") == 3
    (folder / "mesh_pend3.urdf").write_text(text)
    arm = load_urdf(folder / "mesh_pend3.urdf", frame="tip", task_map="xy")
    return arm, {"stl": stl, "obj": obj}


def kind(blob):
    if isinstance(blob, str):
        return "texture" if blob.startswith("data:image/png") else "text"
    return TYPED_ARRAYS[blob.type]


def record(arm, loop, entries):
    window = RecordingWindow()
    build_scene(meshcat.Visualizer(window=window), arm, loop, entries, PlaybackOptions())
    return window


def open_page(browser, path):
    """Open the page offline and wait for its scene; returns (page, errors)."""
    page, errors, blocked = open_offline(browser, path)
    assert blocked == []
    assert page.evaluate("() => [window.rikPlaybackReady, window.rikPlaybackError]") == [True, None]
    return page, errors


def test_each_mesh_once_and_the_same_scene_as_the_unshared_page(
    browser, mesh_pend3, pend3_loops, tmp_path
):
    arm, meshes = mesh_pend3
    _, loop, loops = pend3_loops
    converged = [q for q in loops if q.converged][:3]
    window = record(arm, loop, [(f"candidate {i}: test", q) for i, q in enumerate(converged)])
    shared, unshared = tmp_path / "shared.html", tmp_path / "unshared.html"
    shared.write_text(window.static_html())
    unshared.write_text(window.static_html(share_blobs=False))
    html = shared.read_text()
    for content in meshes.values():
        key = blob_key(content)
        assert key in window.blobs and html.count(key) == 1  # one table entry
    assert meshes["obj"][:200] not in html  # gzipped, not inline
    # one STL for two links of three copies, one OBJ for three copies, a texture per label,
    # the X-loop's dots (positions, colours) for all copies, a traced path per copy
    kinds = Counter(kind(blob) for blob in window.blobs.values())
    n = len(converged)
    assert kinds == {"Uint8Array": 1, "text": 1, "texture": n, "Float32Array": 2 + n}, kinds
    assert len(html) < len(unshared.read_text())  # (meshcat's script is most of both)

    scenes = {}
    for name, path in (("shared", shared), ("unshared", unshared)):
        page, errors = open_page(browser, path)
        page.wait_for_timeout(300)
        scenes[name] = page.evaluate(SCENE_VERTICES)
        assert errors == [], (name, errors)
        if name == "shared":
            shot = tmp_path / "shared.png"
            page.screenshot(path=str(shot))
        page.close()
    assert scenes["shared"] == scenes["unshared"]
    bodies = [(node, n) for node, n in scenes["shared"] if re.search(r"/visuals/link\d_0", node)]
    assert len(bodies) == 3 * len(converged), scenes["shared"]
    assert all(n == 3 * len(tube()) for node, n in bodies if "link1" in node or "link2" in node)
    assert all(n == 3 * len(tube(sides=20)) for node, n in bodies if "link3" in node)
    image = pixels(shot)
    blue = (image[..., 2] > image[..., 0] + 80) & (image[..., 2] > 150) & (image[..., 1] > 70)
    assert blue.sum() > 300, "no mesh bodies in the picture"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # not a blank page


def test_panda_page_draws_the_same_dae_meshes_as_the_unshared_page(browser, panda, tmp_path):
    loop = tool_loop(panda, "line", start_posture(panda), delta=[0.05, 0.0, 0.0])
    result = solve(panda, loop, start_posture(panda))
    assert result.converged, result.message
    window = record(panda, loop, [("shortest: a", result), ("longest: b", result)])
    scenes = {}
    for share in (True, False):
        path = tmp_path / f"panda_{share}.html"
        path.write_text(window.static_html(share_blobs=share))
        page, errors = open_page(browser, path)
        scenes[share] = page.evaluate(SCENE_VERTICES)
        assert errors == [], (share, errors)
        page.close()
    assert scenes[True] == scenes[False]
    meshes = [n for node, n in scenes[True] if "/robot/visuals/" in node]
    assert len(meshes) >= 2 * panda.visual_model.ngeoms and min(meshes) > 0


def mesh_files(arm):
    """Contents of the arm's distinct visual mesh files (text for DAE and OBJ, bytes for STL)."""
    contents = {}
    for geometry in arm.visual_model.geometryObjects:
        path = Path(geometry.meshPath)
        if path.suffix.lower() == ".stl":
            contents[path] = path.read_bytes()
        elif path.suffix.lower() in (".dae", ".obj"):
            contents[path] = path.read_text()
    return contents


@pytest.mark.parametrize("robot", ["panda", "kinova"])
def test_five_copies_embed_each_mesh_once_in_under_half_the_size(robot, request):
    arm = request.getfixturevalue(robot)
    loop = tool_loop(arm, "line", start_posture(arm), delta=[0.05, 0.0, 0.0])
    result = solve(arm, loop, start_posture(arm))
    assert result.converged, result.message
    window = record(arm, loop, [(f"candidate {i}: c", result) for i in range(5)])
    html = window.static_html()
    meshes = mesh_files(arm)
    assert meshes, f"{robot} has no mesh files"
    for content in meshes.values():
        key = blob_key(content)
        assert html.count(key) == 1, key  # the table entry; the commands carry references
    # every mesh of every copy refers to a blob: none is left inline in a command
    referenced = sum(c.count(BLOB_REFERENCE.encode()) for c in window.page_commands)
    assert referenced >= 5 * arm.visual_model.ngeoms
    inline = sum(len(c) for c in window.commands)
    assert inline > 5 * sum(len(c) for c in meshes.values())  # each copy its own meshes
    assert len(html) <= 0.5 * len(window.static_html(share_blobs=False))
