"""Figures of the study, in the manner of the paper's Figs. 1 to 7 (matplotlib, PNG)."""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .._io import write_bytes_atomic  # noqa: E402
from .._ranking import rank_order  # noqa: E402
from ..kinematics import Arm  # noqa: E402
from ..scores import Score, Variant  # noqa: E402
from .runner import UnitResult  # noqa: E402
from .statistics import Correlation, Table1Row  # noqa: E402

SCORES = tuple(score.value for score in Score)

#: Margins of each figure kind (figure fractions), with room for their tick labels.
COEFFICIENT_MARGINS = {"left": 0.07, "right": 0.98, "bottom": 0.06, "top": 0.93,
                       "wspace": 0.06, "hspace": 0.17}  # fmt: skip
SCATTER_MARGINS = {"left": 0.05, "right": 0.98, "bottom": 0.18, "top": 0.85, "wspace": 0.08}
POSTURE_MARGINS = {"left": 0.07, "right": 0.98, "bottom": 0.08, "top": 0.87, "wspace": 0.06}
TABLE1_MARGINS = {"left": 0.11, "right": 0.98, "bottom": 0.13, "top": 0.92}

SCORE_STYLES = {
    "e1": ("tab:blue", "-"),
    "e2": ("tab:orange", "-"),
    "e3": ("tab:green", "-"),
    "e4": ("tab:red", "-"),
    "lhat": ("k", ":"),
}


def _save(fig: Any, path: Path, margins: Mapping[str, float]) -> Path:
    """PNG of ``fig`` at fixed ``margins`` (figure fractions, as ``subplots_adjust`` takes).

    Fixed margins, set per figure kind with room for its labels, rather than a layout
    engine: ``tight_layout`` measures every text first, a third of a figure's time.
    """
    buffer = io.BytesIO()
    fig.subplots_adjust(**margins)
    # zlib level 3 instead of Pillow's 6: about a sixth less time per figure, files ~10 % larger
    fig.savefig(buffer, format="png", dpi=110, pil_kwargs={"compress_level": 3})
    plt.close(fig)
    return write_bytes_atomic(path, buffer.getvalue())


def plot_coefficients(
    rows: Sequence[Correlation],
    task: int,
    path: Path,
    scores: Sequence[str] = SCORES,
    title: str | None = None,
) -> Path:
    """Pearson and Spearman coefficients against R for each score and variant (3 x 2)."""
    fig, axes = plt.subplots(3, 2, figsize=(10, 10), sharex=True, sharey=True)
    for row_index, variant in enumerate(v.value for v in Variant):
        for col_index, kind in enumerate(("pearson", "spearman")):
            ax = axes[row_index, col_index]
            for score in scores:
                points = sorted(
                    (r.R, getattr(r, kind))
                    for r in rows
                    if r.task == task and r.score == score and r.variant == variant
                )
                if not points:
                    continue
                R, value = np.array(points).T
                color, style = SCORE_STYLES[score]
                ax.plot(R, value, style, marker="o", ms=3, color=color, label=Score(score).label)
            ax.axhline(0, color="0.7", lw=0.8)
            ax.set_ylim(-1.05, 1.05)
            ax.set_title(f"{'PCC' if kind == 'pearson' else 'SRCC'} {Variant(variant).description}")
            ax.grid(alpha=0.3)
            if row_index == 2:
                ax.set_xlabel("R [m]")
    axes[0, 0].legend(fontsize=8, loc="lower left")
    fig.suptitle(title or f"Task {task}")
    return _save(fig, path, COEFFICIENT_MARGINS)


def plot_scatter(unit: UnitResult, path: Path) -> Path:
    """L against each score for one R, at q0, 0+m and band (the paper's Fig. 2 and ours)."""
    fig, axes = plt.subplots(1, len(SCORES), figsize=(3.2 * len(SCORES), 3.2), sharey=True)
    L = unit.length_deg
    for k, (ax, score) in enumerate(zip(axes, SCORES, strict=True)):
        for variant, marker in zip(Variant, ("o", "x", "+"), strict=True):
            values = unit.scores(variant)[:, k]
            mask = unit.converged & np.isfinite(values)
            ax.scatter(values[mask], L[mask], s=8, marker=marker, alpha=0.6, label=variant.label)
        ax.set_xlabel(Score(score).label)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("L [deg]")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Task {unit.task}, R = {unit.R:g} m: loop length against each score")
    return _save(fig, path, SCATTER_MARGINS)


def plot_postures(
    arm: Arm, unit: UnitResult, loop_points: np.ndarray, path: Path, count: int = 5
) -> Path:
    """Stick figures of the ``count`` shortest and longest entry postures (the paper's Fig. 3).

    Spatial arms are drawn in their (x, y) projection.
    """
    order = rank_order(unit.length_deg, unit.converged)
    converged = int(unit.converged.sum())
    groups = (("shortest", order[:count]), ("longest", order[:converged][-count:]))
    fig, axes = plt.subplots(1, 2, figsize=(10, 5), sharex=True, sharey=True)
    for ax, (label, indices) in zip(axes, groups, strict=True):
        colors = plt.cm.viridis(np.linspace(0, 0.9, len(indices)))
        for color, index in zip(colors, indices, strict=True):
            chain = np.vstack([np.zeros(3), arm.joint_positions(unit.q0[index])])
            ax.plot(
                chain[:, 0],
                chain[:, 1],
                "-o",
                color=color,
                ms=3,
                lw=1.5,
                label=f"L = {unit.length_deg[index]:.1f} deg",
            )
        ax.plot(loop_points[:, 0], loop_points[:, 1], "r-", lw=2, label="X-loop")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.set_title(f"{label} Q-loops")
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"Task {unit.task}, R = {unit.R:g} m: entry postures q0")
    return _save(fig, path, POSTURE_MARGINS)


def plot_table1(
    rows: Sequence[Table1Row], paper: Mapping[float, Sequence[float]], path: Path
) -> Path:
    """Min, mean and max of L against R, ours beside the paper's Table 1."""
    fig, ax = plt.subplots(figsize=(6, 4))
    R = np.array([r.R for r in rows])
    for name, style in (("min", "v"), ("mean", "o"), ("max", "^")):
        ax.plot(
            R, [getattr(r, name) for r in rows], "-" + style, color="tab:blue", label=f"ours {name}"
        )
        index = {"min": 1, "max": 2, "mean": 3}[name]
        ax.plot(
            sorted(paper),
            [paper[k][index] for k in sorted(paper)],
            "--" + style,
            color="tab:gray",
            label=f"paper {name}",
        )
    ax.set_xlabel("R [m] (x(0) = (R, 0.1))")
    ax.set_ylabel("L [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("Table 1: pend5, line of length 2")
    return _save(fig, path, TABLE1_MARGINS)


def draw(name: str, args: tuple[Any, ...], kwargs: dict[str, Any]) -> Path:
    """Draw the figure of the plot function ``name`` of this module with its arguments.

    Raises:
        ValueError: ``name`` is not a plot function of this module.
    """
    function = globals().get(name)
    if name.startswith("_") or name == "draw" or not callable(function):
        raise ValueError(f"no plot function {name!r} in rik_pin.study.plots")
    path: Path = function(*args, **kwargs)
    return path
