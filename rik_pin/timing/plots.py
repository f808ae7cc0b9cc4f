"""Figure of timed cycles: q(t), qd(t), qdd(t) with the limits, and the tip's path (PNG)."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .._io import write_bytes_atomic  # noqa: E402
from ..kinematics import Arm  # noqa: E402
from ..loops import XLoop  # noqa: E402
from ..solver import QLoop  # noqa: E402
from .cycle import CandidateTimes  # noqa: E402
from .trajectory import TimedTrajectory  # noqa: E402

#: Samples per second of the plotted curves [Hz].
PLOT_RATE = 500.0


def _plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centre and the two principal directions (2, d) of a point set (its best-fit plane)."""
    centre = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centre, full_matrices=False)
    return centre, vt[:2]


def _tip(arm: Arm, trajectory: TimedTrajectory) -> np.ndarray:
    translations, _, _ = arm.placements_batch(trajectory.configurations(arm))
    return translations


def plot_cycles(
    path: str | Path, arm: Arm, loop: XLoop, times: CandidateTimes, candidates: Sequence[QLoop]
) -> Path:
    """Write the figure of the fastest and slowest cycles of ``times`` to ``path`` (PNG).

    ``candidates`` are the loops ``times`` timed, in the same order (their L is in the titles).

    Rows: joint positions q(t) [rad], velocities [rad/s] and accelerations [rad/s²] with
    the limits dashed, one column per cycle; last row the tip's path [m] of both cycles
    against the X-loop, in the X-loop's best-fit plane, and the tracking error
    ||k(q(t)) - x(s(t))|| [mm] along the cycle.
    """
    fast, slow = times.fastest, times.slowest
    if fast is None or slow is None:
        raise ValueError("no timed cycle to plot")
    picks = [(fast, "fastest"), (slow, "slowest")] if fast != slow else [(fast, "fastest")]
    fig = plt.figure(figsize=(6.0 * len(picks), 13.0))
    grid = fig.add_gridspec(4, len(picks), height_ratios=[1, 1, 1, 1.4])
    colors = plt.get_cmap("tab10")(np.arange(10))
    limits = times.limits
    tips: list[tuple[str, np.ndarray]] = []
    errors: list[tuple[str, np.ndarray, np.ndarray]] = []
    for column, (index, name) in enumerate(picks):
        timed = times.loops[index]
        assert timed is not None
        trajectory = timed.sample(PLOT_RATE)
        title = (
            f"{name}: candidate {index}, L = {candidates[index].length_deg:.1f} deg, "
            f"T = {trajectory.duration:.3f} s"
        )
        rows: list[tuple[np.ndarray, str, np.ndarray | None]] = [
            (trajectory.q, "q [rad]", None),
            (trajectory.qd, "qd [rad/s]", limits.velocity),
            (trajectory.qdd, "qdd [rad/s²]", limits.acceleration),
        ]
        for row, (values, label, bound) in enumerate(rows):
            ax = fig.add_subplot(grid[row, column])
            for j, joint in enumerate(trajectory.joint_names):
                color = colors[j % 10]
                ax.plot(trajectory.t, values[:, j], color=color, lw=1.2, label=joint)
                if bound is not None:
                    for sign in (-1.0, 1.0):
                        ax.axhline(sign * bound[j], color=color, ls="--", lw=0.7, alpha=0.7)
            ax.set_ylabel(label)
            ax.grid(alpha=0.3)
            if row == 0:
                ax.set_title(title, fontsize=10)
                ax.legend(fontsize=7, ncol=2, loc="best")
            if row == 2:
                ax.set_xlabel("t [s]")
        label = f"{name} (T = {trajectory.duration:.3f} s)"
        tips.append((label, _tip(arm, trajectory)))
        s, _, _ = timed.timed.path_state(trajectory.t)
        error = arm.tracking_errors(trajectory.configurations(arm), loop.point(s))
        errors.append((label, trajectory.t / trajectory.duration, error))
    ax = fig.add_subplot(grid[3, 0] if len(picks) > 1 else grid[3, :])
    x_loop = loop.point(np.linspace(0.0, loop.s_max, 801))[:, : min(3, arm.target_size)]
    dims = x_loop.shape[1]
    if dims == 2:
        centre, axes = np.zeros(2), np.eye(2)
        labels = ("x [m]", "y [m]")
    else:
        centre, axes = _plane(x_loop)
        labels = ("in-plane u [m]", "in-plane v [m]")
    flat = (x_loop - centre) @ axes.T
    ax.plot(flat[:, 0], flat[:, 1], color="tab:red", lw=3.0, alpha=0.35, label="X-loop")
    for (label, points), style in zip(tips, ("-", "--"), strict=False):
        tip = (points[:, :dims] - centre) @ axes.T
        ax.plot(tip[:, 0], tip[:, 1], ls=style, lw=1.0, label=f"tip, {label}")
    extent = np.ptp(flat, axis=0)
    if extent.min() > 0.05 * extent.max():  # a line keeps the automatic aspect
        ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    ax.set_title(f"tip path against the X-loop ({times.options.mode.value} cycles)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(grid[3, -1]) if len(picks) > 1 else ax.twinx()
    for (label, phase, error), style in zip(errors, ("-", "--"), strict=False):
        ax.plot(phase, 1e3 * error, ls=style, lw=1.0, label=label)
    ax.set_xlabel("t / T")
    ax.set_ylabel("tracking error ||k(q(t)) - x(s(t))|| [mm]")
    ax.set_title("tracking error along the cycle", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, Path(path))


def _save(fig: Any, path: Path) -> Path:
    buffer = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    return write_bytes_atomic(path, buffer.getvalue())
