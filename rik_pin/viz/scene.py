"""The playback scene: arm copies side by side, each tracking the X-loop, and the animation.

Each Q-loop gets its own copy of the arm, offset along y so the copies do not overlap, with
the X-loop drawn as red dots, the path its tip actually traces (k of the band's
interpolation) as a green line, and a label (e.g. "shortest: L = 21.3 deg"). The animation
advances evenly in s (``frames_per_meter`` frames per metre of arc length), so every loop of
the same X-loop takes the same time and their joint motions can be compared frame by frame.

Given timed cycles (:class:`~rik_pin.timing.TimedLoop`, one per entry), the animation runs
in real time instead: ``fps`` frames per second of the cycles' own clocks, each copy
following its time-optimal trajectory (and tracing its periodic spline); a faster cycle
ends first and its arm waits at the entry until the slowest one is done, then all start
again together.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import meshcat
import meshcat.geometry as mg
import numpy as np
from meshcat.animation import Animation

from ..collision import CollisionModel, LoopCollisions, Obstacle, Scene
from ..errors import DimensionError, InvalidOptionError
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import QLoop
from ..timing import TimedLoop, configurations_of
from .arm_drawing import animate_arm, draw_arm, drawn_visual_model
from .collisions import contact_model, draw_contact, draw_obstacles
from .shapes import LOOP_COLOR, TIP_COLOR, as_3d, dots, label_texture, line

#: meshcat node under which the whole playback is drawn.
ROOT_NODE = "rik"


@dataclass(frozen=True)
class PlaybackOptions:
    """Options of the playback.

    Attributes:
        frames_per_meter: animation frames per metre of the X-loop's arc length s.
        fps: frames per second of the animation.
        spacing: distance [m] between neighbouring arm copies along y; ``None`` (or 0) takes
            the y extent of the arm's motion plus the label's height plus 0.6 m.
        path_samples: points of the traced tip path and of the drawn X-loop.
        repetitions: how many times the animation plays; ``inf`` loops forever.
        obstacles: obstacles drawn (translucent grey) in every copy.
        contacts: per entry, its collision check; the colliding pair of a loop that
            collides is drawn in red at the first contact.

    """

    frames_per_meter: float = 60.0
    fps: int = 30
    spacing: float | None = None
    path_samples: int = 400
    repetitions: float = float("inf")
    obstacles: tuple[Obstacle, ...] = ()
    contacts: tuple[LoopCollisions | None, ...] = ()

    def __post_init__(self) -> None:
        if not (np.isfinite(self.frames_per_meter) and self.frames_per_meter > 0):
            raise InvalidOptionError(
                f"frames_per_meter must be a finite number > 0, got {self.frames_per_meter}"
            )
        if self.fps < 1 or self.path_samples < 2:
            raise InvalidOptionError(
                f"fps must be >= 1 and path_samples >= 2, got {self.fps} and {self.path_samples}"
            )
        if self.spacing is not None and not (np.isfinite(self.spacing) and self.spacing > 0):
            raise InvalidOptionError(f"spacing must be a finite number > 0, got {self.spacing}")
        if not self.repetitions > 0:
            raise InvalidOptionError(f"repetitions must be > 0, got {self.repetitions}")


class SceneInfo(NamedTuple):
    """What was drawn: node paths per copy, the offsets [m] and the frame count."""

    groups: tuple[str, ...]
    robot_nodes: tuple[tuple[str, ...], ...]
    offsets: np.ndarray
    frames: int


def band_configurations(arm: Arm, qloop: QLoop, s: np.ndarray | Sequence[float]) -> np.ndarray:
    """Configurations L_cont(s) of the band's linear interpolation at parameters ``s`` [m]."""
    s = np.clip(np.asarray(s, dtype=float), qloop.s[0], qloop.s[-1])
    segment = np.clip(np.searchsorted(qloop.s, s, side="right") - 1, 0, len(qloop.s) - 2)
    out = np.empty((len(s), arm.nq))
    for i, (k, value) in enumerate(zip(segment, s, strict=True)):
        t = (value - qloop.s[k]) / (qloop.s[k + 1] - qloop.s[k])
        out[i] = arm.interpolate(qloop.q[k], qloop.q[k + 1], t)
    return out


def timed_configurations(arm: Arm, timed: TimedLoop, t: np.ndarray) -> np.ndarray:
    """Configurations of a timed cycle at times ``t`` [s], held at the entry after T."""
    positions, _, _ = timed.timed.state(np.minimum(np.asarray(t, dtype=float), timed.duration))
    return configurations_of(arm, positions)


def build_scene(
    vis: meshcat.Visualizer,
    arm: Arm,
    loop: XLoop,
    entries: Sequence[tuple[str, QLoop]],
    options: PlaybackOptions = PlaybackOptions(),  # noqa: B008 - frozen, immutable
    timed: Sequence[TimedLoop] | None = None,
) -> SceneInfo:
    """Draw one arm copy per ``(label, loop)`` entry and set the animation.

    Args:
        vis: a meshcat visualizer (live, or over a :class:`~.offline.RecordingWindow`).
        arm: the arm; its visual geometry (``arm.visual_model``) is drawn if it has any.
        loop: the X-loop every entry tracks.
        entries: labels (e.g. "shortest: L = 21.3 deg") and their Q-loops.
        options: playback options.
        timed: one timed cycle per entry, to play in real time (``options.fps`` frames per
            second of the cycles' clocks) along the periodic splines; None plays the bands
            evenly in s.

    Returns:
        SceneInfo with the node paths, offsets and frame count.

    Raises:
        DimensionError: ``timed`` has not one cycle per entry.
    """
    if timed is not None and len(timed) != len(entries):
        raise DimensionError(f"{len(timed)} timed cycles for {len(entries)} playback entries")
    s_path = np.linspace(0.0, loop.s_max, options.path_samples)
    if timed is None:
        frames = max(2, int(round(options.frames_per_meter * loop.s_max)))
        s_frames = np.linspace(0.0, loop.s_max, frames + 1)
        motions = [band_configurations(arm, qloop, s_frames) for _, qloop in entries]
        paths = [band_configurations(arm, qloop, s_path) for _, qloop in entries]
    else:
        frames = max(2, int(np.ceil(max(c.duration for c in timed) * options.fps)))
        t_frames = np.arange(frames + 1) / options.fps
        motions = [timed_configurations(arm, cycle, t_frames) for cycle in timed]
        paths = [cycle.smooth.spline.configurations(arm, s_path) for cycle in timed]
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
    visual_model = drawn_visual_model(arm)
    animation = Animation(default_framerate=options.fps)
    loop_points = as_3d(loop.point(s_path))
    # the label's text runs along +x, below the copy's lowest y (the camera has +y up on screen)
    label_placement = np.eye(4)
    label_placement[:3, 3] = [
        0.5 * (low[0] + high[0]),
        low[1] - 0.5 * label_height - 0.2,
        high[2] + 0.05,
    ]
    groups: list[str] = []
    robot_nodes: list[tuple[str, ...]] = []
    vis[ROOT_NODE].delete()
    model: CollisionModel | None = None  # built once, for the first contact to draw
    for (label, _), offset, configurations, path in zip(
        entries, offsets, motions, paths, strict=True
    ):
        name = label.split(":")[0].strip().replace(" ", "_") or "loop"
        group = f"{ROOT_NODE}/{name}"
        groups.append(group)
        base = vis[group]
        transform = np.eye(4)
        transform[:3, 3] = offset
        base.set_transform(transform)
        base["x_loop"].set_object(dots(loop_points, LOOP_COLOR, 0.04 * max(1.0, spacing / 4)))
        tip_path = arm.fk_batch(path)
        base["tip_path"].set_object(line(as_3d(tip_path), TIP_COLOR))
        label_node = base["label"]
        label_node.set_object(
            mg.Box([label_width, label_height, 0.001]),
            mg.MeshBasicMaterial(map=label_texture(label), transparent=False),
        )
        label_node.set_transform(label_placement)
        robot_nodes.append(tuple(draw_arm(base, arm, visual_model, group)))
        draw_obstacles(base, options.obstacles)
        index = len(groups) - 1
        contact = options.contacts[index] if index < len(options.contacts) else None
        if contact is not None and contact.collides:
            model = model or contact_model(arm, Scene(options.obstacles))
            if model is not None:
                draw_contact(base, model, contact)
        animate_arm(animation, vis, arm, visual_model, group, configurations)
    _place_camera(vis, arm, 0.5 * (low + high), offsets, spacing)
    vis.set_animation(animation, play=True, repetitions=options.repetitions)
    return SceneInfo(tuple(groups), tuple(robot_nodes), offsets, frames)


def _place_camera(
    vis: meshcat.Visualizer, arm: Arm, middle: np.ndarray, offsets: np.ndarray, spacing: float
) -> None:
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
