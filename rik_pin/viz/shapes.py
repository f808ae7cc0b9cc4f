"""meshcat primitives of the playback: dots, lines, label textures and link cylinders."""

from __future__ import annotations

import io

import meshcat.geometry as mg
import numpy as np

LOOP_COLOR = 0xD62728  # red: the X-loop
TIP_COLOR = 0x2CA02C  # green: the path the tip traces
STICK_COLOR = 0x3373D9
JOINT_COLOR = 0xE6661A


def label_texture(text: str) -> mg.ImageTexture:
    """A PNG texture with ``text`` drawn in black on white (matplotlib, Agg).

    The figure is drawn without pyplot, so the caller's matplotlib backend is left alone; a
    text longer than 24 characters gets a proportionally smaller font, so it fits.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 0.8), dpi=100)
    size = 20.0 * min(1.0, 24.0 / max(len(text), 1))
    fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=size)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", facecolor="white")
    return mg.ImageTexture(image=mg.PngImage(buffer.getvalue()))


def cylinder_between(offset: np.ndarray) -> np.ndarray:
    """Transform (4, 4) placing meshcat's y-axis cylinder from the origin to ``offset`` [m]."""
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


def line(points: np.ndarray, color: int) -> mg.Line:
    """A one-pixel polyline through ``points`` (N, 3) [m] in one colour."""
    return mg.Line(
        mg.PointsGeometry(np.asarray(points, dtype=float).T), mg.LineBasicMaterial(color=color)
    )


def dots(points: np.ndarray, color: int, size: float) -> mg.Points:
    """Points (N, 3) [m] drawn ``size`` [m] wide in one colour (meshcat lines are one pixel)."""
    rgb = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=np.float32) / 255
    positions = np.asarray(points, dtype=np.float32).T
    colors = np.repeat(rgb[:, None], positions.shape[1], axis=1)
    return mg.Points(
        mg.PointsGeometry(positions, colors), mg.PointsMaterial(size=size, color=color)
    )


def as_3d(points: np.ndarray) -> np.ndarray:
    """Positions [m] of task-space points: (x, y) padded with z = 0; pose targets' first 3."""
    points = np.atleast_2d(points)
    if points.shape[1] < 3:
        return np.hstack([points, np.zeros((len(points), 3 - points.shape[1]))])
    return points[:, :3]
