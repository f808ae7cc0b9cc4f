"""A sampled timed trajectory, its CSV and JSON files (ROS ``JointTrajectory``-shaped), and back.

Times are whole nanoseconds (t = n / 1e9 [s]), so the JSON ``time_from_start``
{``sec``, ``nanosec``} and the CSV's ``t`` both re-read into the identical array. Positions
are joint coordinates, one per joint (a continuous joint's angle, unwrapped), velocities
[rad/s] and accelerations [rad/s²] likewise; a configuration is
``integrate(neutral, positions)`` (:meth:`TimedTrajectory.configurations`).

CSV: ``#`` comment lines with the cycle mode, the cycle time and the limits, then the header
``t``, the joint names, ``<joint>.velocity`` and ``<joint>.acceleration`` for each joint,
one row per sample (``numpy.loadtxt(path, delimiter=",", skiprows=...)`` or
``pandas.read_csv(path, comment="#")`` read it). JSON: ``joint_names`` and ``points`` with
``positions``, ``velocities``, ``accelerations``, ``effort`` (empty) and ``time_from_start``
as in ``trajectory_msgs/JointTrajectory``, plus ``rik_pin`` with the mode, cycle time and limits.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json_atomic, write_text_atomic
from .._values import ArrayValue
from ..errors import InvalidOptionError, TrajectoryFileError
from ..kinematics import Arm
from .limits import CycleMode, TimingLimits
from .parametrize import TimedPath
from .spline import configurations_of

#: Default sampling rate of an exported trajectory [Hz].
DEFAULT_RATE = 100.0

#: File suffixes a trajectory can be written to.
TRAJECTORY_SUFFIXES = (".csv", ".json")

_NS = 1_000_000_000


@dataclass(frozen=True, eq=False)
class TimedTrajectory(ArrayValue):
    """A timed cycle sampled at a fixed rate, from t = 0 to t = T (both ends included).

    Attributes:
        joint_names: one name per joint coordinate.
        t: sample times [s] (N,), whole nanoseconds, t[0] = 0, t[-1] = T.
        q: joint positions [rad or m] (N, nv).
        qd: joint velocities [rad/s] (N, nv).
        qdd: joint accelerations [rad/s²] (N, nv).
        duration: the cycle time T [s].
        mode: how cycles join (``stop``: qd = 0 at both ends; ``continuous``: qd[-1] = qd[0]).
        limits: the limits the cycle was timed within.
    """

    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    duration: float
    mode: CycleMode
    limits: TimingLimits

    @property
    def rate(self) -> float:
        """Samples per second [Hz] (from the first step)."""
        return float(1.0 / (self.t[1] - self.t[0])) if len(self.t) > 1 else float("nan")

    def configurations(self, arm: Arm) -> np.ndarray:
        """Pinocchio configurations (N, nq) of the positions: integrate(neutral, q)."""
        return configurations_of(arm, self.q)

    def limit_ratios(self) -> tuple[float, float]:
        """Largest |qd| / v_max and |qdd| / a_max over the samples (both <= 1 inside)."""
        velocity = float(np.max(np.abs(self.qd) / self.limits.velocity))
        acceleration = float(np.max(np.abs(self.qdd) / self.limits.acceleration))
        return velocity, acceleration

    def metadata(self) -> dict[str, Any]:
        """Mode, cycle time [s] and limits, as in the files."""
        return {
            "mode": self.mode.value,
            "cycle_time": self.duration,
            "limits": self.limits.to_dict(),
        }

    def to_joint_trajectory(self) -> dict[str, Any]:
        """A dict shaped like ROS ``trajectory_msgs/JointTrajectory``, plus ``rik_pin``."""
        points = []
        for k, ns in enumerate(np.rint(self.t * _NS).astype(np.int64)):
            points.append(
                {
                    "positions": self.q[k].tolist(),
                    "velocities": self.qd[k].tolist(),
                    "accelerations": self.qdd[k].tolist(),
                    "effort": [],
                    "time_from_start": {"sec": int(ns // _NS), "nanosec": int(ns % _NS)},
                }
            )
        return {
            "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""},
            "joint_names": list(self.joint_names),
            "points": points,
            "rik_pin": self.metadata(),
        }

    def write(self, path: str | Path) -> Path:
        """Write to ``path`` (.csv or .json, see the module docstring) atomically.

        Raises:
            InvalidOptionError: the suffix is neither .csv nor .json.
        """
        path = Path(path)
        suffix = check_trajectory_suffix(path)
        if suffix == ".json":
            return write_json_atomic(path, self.to_joint_trajectory())
        return write_text_atomic(path, self.csv_text())

    def csv_text(self) -> str:
        """The CSV file's text."""
        buffer = io.StringIO()
        meta = self.metadata()
        buffer.write("# rik_pin timed trajectory\n")
        buffer.write(f"# mode: {meta['mode']}\n# cycle_time: {self.duration!r}\n")
        buffer.write(f"# limits: {json.dumps(meta['limits'])}\n")
        writer = csv.writer(buffer, lineterminator="\n")
        names = list(self.joint_names)
        writer.writerow(
            ["t", *names, *(f"{n}.velocity" for n in names), *(f"{n}.acceleration" for n in names)]
        )
        for k in range(len(self.t)):
            row = [self.t[k], *self.q[k], *self.qd[k], *self.qdd[k]]
            writer.writerow([repr(float(v)) for v in row])
        return buffer.getvalue()


def check_trajectory_suffix(
    path: str | Path, suffixes: tuple[str, ...] = TRAJECTORY_SUFFIXES
) -> str:
    """The lower-case suffix of ``path`` if it is one of ``suffixes``.

    Raises:
        InvalidOptionError: it is not (the message lists the valid ones).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in suffixes:
        raise InvalidOptionError(
            f"{str(path)!r}: unknown file type {suffix or '(none)'!r}; valid: {', '.join(suffixes)}"
        )
    return suffix


def sample_trajectory(timed: TimedPath, rate: float = DEFAULT_RATE) -> TimedTrajectory:
    """Sample a timed cycle at ``rate`` [Hz]: t = k / rate for t < T, then t = T.

    Raises:
        InvalidOptionError: ``rate`` is not a positive finite number.
    """
    check_rate(rate)
    end = int(np.rint(timed.duration * _NS))
    ticks = np.rint(np.arange(0, int(np.ceil(timed.duration * rate)) + 1) * (_NS / rate))
    ticks = ticks[ticks < end].astype(np.int64)
    t = np.append(ticks, end) / _NS
    exact = t.copy()
    exact[-1] = timed.duration  # the seam itself, not its nanosecond rounding
    q, qd, qdd = timed.state(exact)
    if timed.mode is CycleMode.STOP:  # rest at both ends, exactly
        qd[[0, -1]] = 0.0
    return TimedTrajectory(
        joint_names=timed.spline.joint_names, t=t, q=q, qd=qd, qdd=qdd,
        duration=end / _NS, mode=timed.mode, limits=timed.limits,
    )  # fmt: skip


def check_rate(rate: float) -> float:
    """``rate`` [Hz] if it is a positive finite number, else :class:`InvalidOptionError`."""
    if not (isinstance(rate, (int, float)) and np.isfinite(rate) and rate > 0):
        raise InvalidOptionError(f"rate must be a positive number [Hz], got {rate!r}")
    return float(rate)


def read_trajectory(path: str | Path) -> TimedTrajectory:
    """Read a trajectory written by :meth:`TimedTrajectory.write` (.csv or .json).

    Raises:
        TrajectoryFileError: the file is missing, of another suffix, or malformed.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TRAJECTORY_SUFFIXES:
        raise TrajectoryFileError(
            f"{str(path)!r}: unknown trajectory file type {suffix!r}; valid: "
            f"{', '.join(TRAJECTORY_SUFFIXES)}"
        )
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise TrajectoryFileError(f"trajectory file not found: {str(path)!r}") from None
    try:
        return _from_json(json.loads(text)) if suffix == ".json" else _from_csv(text)
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        raise TrajectoryFileError(f"{path}: not a rik_pin trajectory file ({exc!r})") from None


def _from_json(data: dict[str, Any]) -> TimedTrajectory:
    points = data["points"]
    stamps = [p["time_from_start"] for p in points]
    t = np.array([int(s["sec"]) * _NS + int(s["nanosec"]) for s in stamps], dtype=np.int64) / _NS
    meta = data["rik_pin"]
    return TimedTrajectory(
        joint_names=tuple(str(n) for n in data["joint_names"]),
        t=t,
        q=np.array([p["positions"] for p in points], dtype=float),
        qd=np.array([p["velocities"] for p in points], dtype=float),
        qdd=np.array([p["accelerations"] for p in points], dtype=float),
        duration=float(meta["cycle_time"]),
        mode=CycleMode(meta["mode"]),
        limits=TimingLimits.from_dict(meta["limits"]),
    )


def _from_csv(text: str) -> TimedTrajectory:
    lines = text.splitlines()
    meta: dict[str, str] = {}
    for line in lines:
        if not line.startswith("#"):
            break
        key, _, value = line[1:].partition(":")
        meta[key.strip()] = value.strip()
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    header, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    n = (len(header) - 1) // 3
    if header[0] != "t" or len(header) != 1 + 3 * n:
        raise ValueError(f"unexpected header {header[:4]}...")
    ticks = np.rint(body[:, 0] * _NS).astype(np.int64)
    return TimedTrajectory(
        joint_names=tuple(header[1 : 1 + n]),
        t=ticks / _NS,
        q=body[:, 1 : 1 + n].copy(),
        qd=body[:, 1 + n : 1 + 2 * n].copy(),
        qdd=body[:, 1 + 2 * n :].copy(),
        duration=float(meta["cycle_time"]),
        mode=CycleMode(meta["mode"]),
        limits=TimingLimits.from_dict(json.loads(meta["limits"])),
    )
