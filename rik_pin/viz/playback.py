"""Meshcat playback of Q-loops side by side: live in a browser, or as one offline HTML file.

Each loop gets its own copy of the arm, offset so the copies do not overlap, with the X-loop
drawn as red dots, the path its tip actually traces (k of the band's interpolation) as a
green line, and a label (e.g. "shortest: L = 21.3 deg"). The animation advances evenly in s
(``frames_per_meter`` frames per metre of arc length), so every loop of the same X-loop takes
the same time and their joint motions can be compared frame by frame; it repeats forever.

The arm is drawn from its URDF visual geometry through Pinocchio's ``MeshcatVisualizer``;
an arm without visual geometry is drawn as a stick figure (a cylinder per link between joint
origins, a sphere per joint).

The live viewer (:class:`LiveViewer`) runs meshcat's server on 127.0.0.1 only (its HTTP and
ZMQ sockets) and ends it on ``close()``, Ctrl-C or SIGTERM. :func:`write_html` needs no
server: a :class:`RecordingWindow` records the scene commands and writes them with meshcat's
viewer script into one self-contained page.
"""

from __future__ import annotations

import atexit
import base64
import contextlib
import io
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import NamedTuple

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from .elastic_band import QLoop
from .loops import XLoop
from .results import _atomic_write_text
from .robot import Arm

ROOT_NODE = "rik"
LOOP_COLOR = 0xD62728  # red: the X-loop
TIP_COLOR = 0x2CA02C  # green: the path the tip traces
STICK_COLOR = 0x3373D9
JOINT_COLOR = 0xE6661A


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


@dataclass(frozen=True)
class PlaybackOptions:
    """Options of the playback.

    Attributes:
        frames_per_meter: animation frames per metre of the X-loop's arc length s.
        fps: frames per second of the animation.
        spacing: distance [m] between neighbouring arm copies along y; ``None`` takes
            2.2 times the arm's reach.
        path_samples: points of the traced tip path.
        repetitions: how many times the animation plays; ``inf`` loops forever.

    """

    frames_per_meter: float = 60.0
    fps: int = 30
    spacing: float | None = None
    path_samples: int = 400
    repetitions: float = float("inf")


class SceneInfo(NamedTuple):
    """What was drawn: node paths per copy, the offsets [m] and the frame count."""

    groups: tuple[str, ...]
    robot_nodes: tuple[tuple[str, ...], ...]
    offsets: np.ndarray
    frames: int


def band_configurations(arm: Arm, qloop: QLoop, s: np.ndarray) -> np.ndarray:
    """Configurations L_cont(s) of the band's linear interpolation at parameters ``s`` [m]."""
    s = np.clip(np.asarray(s, dtype=float), qloop.s[0], qloop.s[-1])
    segment = np.clip(np.searchsorted(qloop.s, s, side="right") - 1, 0, len(qloop.s) - 2)
    out = np.empty((len(s), arm.nq))
    for i, (k, value) in enumerate(zip(segment, s, strict=True)):
        t = (value - qloop.s[k]) / (qloop.s[k + 1] - qloop.s[k])
        out[i] = arm.interpolate(qloop.q[k], qloop.q[k + 1], t)
    return out


class RecordingWindow:
    """A meshcat window that records scene commands instead of sending them to a server."""

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        """Record one meshcat command (packed as the server would receive it)."""
        self.commands.append(umsgpack.packb(command.lower()))

    def static_html(self, title: str = "rik_pin playback") -> str:
        """One self-contained HTML page: meshcat's viewer script and the recorded commands."""
        script = resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text()
        replay = "\n".join(
            f'viewer.handle_command_bytearray(decode("{base64.b64encode(c).decode()}"));'
            for c in self.commands
        )
        return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{script}</script>
<script>
function decode(text) {{ return Uint8Array.from(atob(text), c => c.charCodeAt(0)); }}
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{replay}
</script>
</body>
</html>
"""


def _label_texture(text: str) -> mg.ImageTexture:
    """A PNG texture with ``text`` drawn in black on white (matplotlib)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(4, 0.8), dpi=100)
    fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=20)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", facecolor="white")
    plt.close(fig)
    return mg.ImageTexture(image=mg.PngImage(buffer.getvalue()))


def _stick_parts(arm: Arm) -> list[tuple[int, np.ndarray]]:
    """(joint index, offset of the next joint or the tip in that joint's frame) per link."""
    model = arm.model
    children: dict[int, list[np.ndarray]] = {j: [] for j in range(1, model.njoints)}
    for j in range(2, model.njoints):
        children[model.parents[j]].append(model.jointPlacements[j].translation)
    frame = model.frames[arm.frame_id]
    if frame.parentJoint > 0:
        children[frame.parentJoint].append(frame.placement.translation)
    return [(j, offset) for j, offsets in children.items() for offset in offsets]


def _cylinder_between(offset: np.ndarray) -> np.ndarray:
    """Transform placing meshcat's y-axis cylinder from the origin to ``offset``."""
    length = np.linalg.norm(offset)
    transform = np.eye(4)
    if length < 1e-9:
        return transform
    y = offset / length
    helper = np.array([1.0, 0, 0]) if abs(y[0]) < 0.9 else np.array([0, 0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    transform[:3, :3] = np.column_stack([x, y, z])
    transform[:3, 3] = offset / 2
    return transform


def _line(points: np.ndarray, color: int) -> mg.Line:
    return mg.Line(
        mg.PointsGeometry(np.asarray(points, dtype=float).T), mg.LineBasicMaterial(color=color)
    )


def _dots(points: np.ndarray, color: int, size: float) -> mg.Points:
    """Points of ``size`` [m] in one colour (meshcat lines are one pixel wide)."""
    rgb = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=np.float32) / 255
    positions = np.asarray(points, dtype=np.float32).T
    colors = np.repeat(rgb[:, None], positions.shape[1], axis=1)
    return mg.Points(
        mg.PointsGeometry(positions, colors), mg.PointsMaterial(size=size, color=color)
    )


def _as_3d(points: np.ndarray) -> np.ndarray:
    """Positions [m] of task-space points: (x, y) padded with z = 0; pose targets' first 3."""
    points = np.atleast_2d(points)
    return (
        np.hstack([points, np.zeros((len(points), 3 - points.shape[1]))])
        if points.shape[1] < 3
        else points[:, :3]
    )


def build_scene(
    vis: meshcat.Visualizer,
    arm: Arm,
    loop: XLoop,
    entries: Sequence[tuple[str, QLoop]],
    options: PlaybackOptions = PlaybackOptions(),  # noqa: B008 - frozen, immutable
) -> SceneInfo:
    """Draw one arm copy per ``(label, loop)`` entry and set the animation.

    Args:
        vis: a meshcat visualizer (live, or over a :class:`RecordingWindow`).
        arm: the arm; its URDF (``arm.source``) gives the visual geometry.
        loop: the X-loop every entry tracks.
        entries: labels (e.g. "shortest: L = 21.3 deg") and their Q-loops.
        options: playback options.

    Returns:
        SceneInfo with the node paths, offsets and frame count.

    """
    frames = max(2, int(round(options.frames_per_meter * loop.s_max)))
    s_frames = np.linspace(0.0, loop.s_max, frames + 1)
    motions = [band_configurations(arm, qloop, s_frames) for _, qloop in entries]
    extents = np.vstack(
        [arm.joint_positions(q) for motion in motions for q in motion[:: max(1, frames // 40)]]
    )
    low = np.minimum(extents.min(axis=0), 0.0)
    high = np.maximum(extents.max(axis=0), 0.0)
    label_width = 0.6 * max(float(high[0] - low[0]), float(high[1] - low[1]), 0.3)
    label_height = label_width / 5
    spacing = options.spacing or float(high[1] - low[1]) + label_height + 0.6
    count = len(entries)
    offsets = np.zeros((count, 3))
    offsets[:, 1] = (np.arange(count) - (count - 1) / 2) * spacing
    visual_model = (
        arm.visual_model if arm.visual_model is not None and arm.visual_model.ngeoms else None
    )
    animation = Animation(default_framerate=options.fps)
    loop_points = _as_3d(loop.point(np.linspace(0.0, loop.s_max, options.path_samples)))
    groups, robot_nodes = [], []
    vis[ROOT_NODE].delete()
    for (label, qloop), offset, configurations in zip(entries, offsets, motions, strict=True):
        name = label.split(":")[0].strip().replace(" ", "_") or "loop"
        group = f"{ROOT_NODE}/{name}"
        groups.append(group)
        base = vis[group]
        transform = np.eye(4)
        transform[:3, 3] = offset
        base.set_transform(transform)
        base["x_loop"].set_object(_dots(loop_points, LOOP_COLOR, 0.04 * max(1.0, spacing / 4)))
        s_path = np.linspace(0.0, loop.s_max, options.path_samples)
        tip_path = arm.fk_batch(band_configurations(arm, qloop, s_path))
        base["tip_path"].set_object(_line(_as_3d(tip_path), TIP_COLOR))
        label_node = base["label"]
        label_node.set_object(
            mg.Box([label_width, label_height, 0.001]),
            mg.MeshBasicMaterial(map=_label_texture(label), transparent=False),
        )
        # text along +x, below the copy's lowest y (the camera has +y up on screen)
        placement = np.eye(4)
        placement[:3, 3] = [
            0.5 * (low[0] + high[0]),
            low[1] - 0.5 * label_height - 0.2,
            high[2] + 0.05,
        ]
        label_node.set_transform(placement)
        nodes = _draw_arm(base, arm, visual_model, group)
        robot_nodes.append(tuple(nodes))
        _animate(animation, vis, arm, visual_model, group, configurations)
    _place_camera(vis, arm, 0.5 * (low + high), offsets, spacing)
    vis.set_animation(animation, play=True, repetitions=options.repetitions)
    return SceneInfo(tuple(groups), tuple(robot_nodes), offsets, frames)


def _place_camera(vis, arm: Arm, middle: np.ndarray, offsets, spacing: float) -> None:
    """Aim meshcat's default camera at the middle of the copies, far enough to see them all."""
    # meshcat's orbit controls look at the world origin: move the scene's middle there
    shift = np.eye(4)
    shift[:3, 3] = -(offsets.mean(axis=0) + middle * np.array([1.0, 0.0, 1.0]))
    vis[ROOT_NODE].set_transform(shift)
    distance = 0.8 * spacing * len(offsets) + 0.5
    # the camera node is y-up (three.js): planar arms are seen from above, spatial ones obliquely
    # (a slight tilt towards -y fixes which way is up on screen: +y)
    position = (
        [0.0, distance, 0.15 * distance]
        if arm.m == 2
        else [0.3 * distance, 0.6 * distance, 0.8 * distance]
    )
    vis["/Cameras/default/rotated/<object>"].set_property("position", position)


def _draw_arm(base, arm: Arm, visual_model, group: str) -> list[str]:
    """Add the arm's geometry under ``base``; returns the node paths that the animation moves."""
    if visual_model is not None:
        viz = MeshcatVisualizer(arm.model, None, visual_model)
        viz.initViewer(viewer=base)
        viz.loadViewerModel(rootNodeName="robot")
        return [f"{group}/robot/visuals/{g.name}" for g in visual_model.geometryObjects]
    nodes = []
    for index, (_, offset) in enumerate(_stick_parts(arm)):
        node = base[f"robot/stick/link{index}"]
        node["body"].set_object(
            mg.Cylinder(max(np.linalg.norm(offset), 1e-3), 0.02),
            mg.MeshPhongMaterial(color=STICK_COLOR),
        )
        node["body"].set_transform(_cylinder_between(offset))
        node["joint"].set_object(mg.Sphere(0.05), mg.MeshPhongMaterial(color=JOINT_COLOR))
        nodes.append(f"{group}/robot/stick/link{index}")
    return nodes


def _animate(animation: Animation, vis, arm: Arm, visual_model, group: str, configurations) -> None:
    """Key every robot node's transform at every frame."""
    model, data = arm.model, arm.data
    parts = _stick_parts(arm) if visual_model is None else None
    visual_data = visual_model.createData() if visual_model is not None else None
    for frame, q in enumerate(configurations):
        with animation.at_frame(vis, frame) as keyed:
            pin.forwardKinematics(model, data, q)
            if visual_model is not None:
                pin.updateGeometryPlacements(model, data, visual_model, visual_data)
                for index, geometry in enumerate(visual_model.geometryObjects):
                    placement = applyScalingOnHomegeneousTransform(
                        visual_data.oMg[index].homogeneous, geometry.meshScale
                    )
                    keyed[f"{group}/robot/visuals/{geometry.name}"].set_transform(placement)
            else:
                for index, (joint, _) in enumerate(parts):
                    keyed[f"{group}/robot/stick/link{index}"].set_transform(
                        data.oMi[joint].homogeneous
                    )


def playback_entries(
    loops: Sequence[QLoop], indices: Sequence[int] | None = None
) -> list[tuple[str, QLoop]]:
    """Labelled entries: the shortest and longest converged loops, or the chosen indices."""
    if indices is None:
        done = [i for i, r in enumerate(loops) if r.converged]
        if not done:
            raise ValueError("no converged loop to play back")
        shortest = min(done, key=lambda i: loops[i].length_rad)
        longest = max(done, key=lambda i: loops[i].length_rad)
        chosen = [("shortest", shortest)] + ([("longest", longest)] if longest != shortest else [])
    else:
        for i in indices:
            if not 0 <= i < len(loops):
                raise IndexError(
                    f"candidate {i} does not exist; valid indices: 0..{len(loops) - 1}"
                )
        chosen = [(f"candidate {i}", i) for i in indices]
    return [(f"{name}: L = {loops[i].length_deg:.1f} deg", loops[i]) for name, i in chosen]


def write_html(
    path: str | Path,
    arm: Arm,
    loop: XLoop,
    entries: Sequence[tuple[str, QLoop]],
    options: PlaybackOptions = PlaybackOptions(),  # noqa: B008
) -> Path:
    """Write the playback as one self-contained HTML file (no server, no network), atomically."""
    window = RecordingWindow()
    build_scene(meshcat.Visualizer(window=window), arm, loop, entries, options)
    return _atomic_write_text(path, window.static_html())


class LiveViewer:
    """meshcat's server on 127.0.0.1 only, with a visualizer; ``close()`` ends the server.

    The server runs as a child process (:mod:`rik_pin.meshcat_server`, meshcat's bridge with
    its file server bound to the loopback address). Use as a context manager so the server
    ends however the program stops; an exit hook ends it too.
    """

    def __init__(self, timeout: float = 20.0):
        command = [sys.executable, "-u", "-m", "rik_pin.meshcat_server"]
        self.process = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, start_new_session=True
        )
        atexit.register(self.close)
        urls = {}
        deadline = time.monotonic() + timeout
        while len(urls) < 2:
            line = self.process.stdout.readline().decode().strip()
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError("the meshcat server did not start")
            key, _, value = line.partition("=")
            if key in ("zmq_url", "web_url"):
                urls[key] = value
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            self.visualizer = meshcat.Visualizer(zmq_url=self.zmq_url)

    @property
    def url(self) -> str:
        """The viewer's address (http://127.0.0.1:PORT/static/)."""
        return self.web_url

    def close(self) -> None:
        """End the server process and wait for it."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def play_live(
    arm: Arm,
    loop: XLoop,
    entries: Sequence[tuple[str, QLoop]],
    options: PlaybackOptions = PlaybackOptions(),  # noqa: B008
    until=None,
) -> None:
    """Serve the playback on 127.0.0.1 until Ctrl-C or SIGTERM (or until ``until()`` is True).

    Both signals end the viewer's server before returning.
    """
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    interrupt = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with LiveViewer() as viewer:
            build_scene(viewer.visualizer, arm, loop, entries, options)
            print(f"meshcat viewer: {viewer.url}  (Ctrl-C to stop)", flush=True)
            try:
                while until is None or not until():
                    time.sleep(0.2)
            except KeyboardInterrupt:
                print("\nstopping the viewer", flush=True)
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, interrupt)


def _raise_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def screenshot_html(
    html: str | Path,
    png: str | Path,
    chromium: str = "/usr/bin/chromium",
    size: tuple[int, int] = (1000, 640),
    wait_seconds: float = 1.5,
) -> Path:
    """Render a playback page to PNG in headless Chromium, every network request blocked.

    Needs Playwright (the ``test`` extra) and a Chromium executable.
    """
    from playwright.sync_api import sync_playwright

    html, png = Path(html), Path(png)
    png.parent.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=list(CHROMIUM_ARGS))
        try:
            page = browser.new_page(viewport={"width": size[0], "height": size[1]})
            page.route(
                "**/*",
                lambda r: r.continue_() if r.request.url.startswith("file://") else r.abort(),
            )
            page.goto(html.resolve().as_uri())
            page.wait_for_timeout(int(wait_seconds * 1000))
            page.screenshot(path=str(png))
        finally:
            browser.close()
    return png
