"""A sampled timed trajectory, its CSV and JSON files (ROS ``JointTrajectory``-shaped), and back.

Times are whole nanoseconds (t = n / 1e9 [s]), so the JSON ``time_from_start``
{``sec``, ``nanosec``} and the CSV's ``t`` both re-read into the identical array. Positions
are joint coordinates, one per joint (a continuous joint's angle, unwrapped), velocities
[rad/s] and accelerations [rad/s²] likewise; a configuration is
``integrate(neutral, positions)`` (:meth:`TimedTrajectory.configurations`).

CSV: the header line first, ``t``, the joint names, ``<joint>_vel`` and ``<joint>_acc`` for
each joint, then ``<joint>_effort`` [N m] when the cycle was timed within torque limits, one
row per sample (``numpy.loadtxt(path, delimiter=",", skiprows=1)`` or ``pandas.read_csv``
read it as it is). Its metadata (cycle mode, cycle time, limits, payload, the binding limit)
is the sidecar ``<name>.meta.json`` next to it (:func:`meta_path`); older CSVs carried it in
four ``#`` lines before the header (still read, with ``.velocity``/``.acceleration``
columns). JSON: ``joint_names`` and ``points`` with ``positions``, ``velocities``,
``accelerations``, ``effort`` (empty without torque limits) and ``time_from_start`` as in
``trajectory_msgs/JointTrajectory``, plus ``rik_pin`` with the same metadata.

The effort is Pinocchio's RNEA on the model the cycle was timed with (the payload added) at
each sample's positions, velocities and accelerations.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json_atomic, write_text_atomic
from .._values import ArrayValue
from ..errors import InvalidOptionError, TrajectoryFileError
from ..kinematics import Arm
from .dynamics import Dynamics
from .limits import CycleMode, TimingLimits
from .profile import BindingConstraint, TimedPath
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
        effort: joint torques [N m] (N, nv) under torque limits (RNEA on the payload
            model), else None.
        binding: the limit that decides T, if known.
    """

    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    duration: float
    mode: CycleMode
    limits: TimingLimits
    effort: np.ndarray | None = None
    binding: BindingConstraint | None = None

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

    def torque_ratio(self) -> float | None:
        """Largest |effort| / tau_max over the samples, against the full effort limits.

        At most 1 - ``limits.torque_margin`` for a cycle timed with a margin; None without
        torque limits.
        """
        if self.effort is None or self.limits.torque is None:
            return None
        return float(np.max(np.abs(self.effort) / self.limits.torque))

    def metadata(self) -> dict[str, Any]:
        """Mode, cycle time [s], limits (with torque and payload) and binding limit."""
        return {
            "mode": self.mode.value,
            "cycle_time": self.duration,
            "limits": self.limits.to_dict(),
            "binding": None if self.binding is None else self.binding.to_dict(),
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
                    "effort": [] if self.effort is None else self.effort[k].tolist(),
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

        A CSV gets its sidecar :func:`meta_path` (the metadata) written first.

        Raises:
            InvalidOptionError: the suffix is neither .csv nor .json.
        """
        path = Path(path)
        suffix = check_trajectory_suffix(path)
        if suffix == ".json":
            return write_json_atomic(path, self.to_joint_trajectory())
        columns = self.csv_columns()
        write_json_atomic(meta_path(path), {**self.metadata(), "columns": columns})
        return write_text_atomic(path, self.csv_text())

    def csv_columns(self) -> list[str]:
        """The CSV header: t, the joint names, then _vel, _acc (and _effort) per joint."""
        names = list(self.joint_names)
        columns = ["t", *names, *(f"{n}_vel" for n in names), *(f"{n}_acc" for n in names)]
        return columns + ([] if self.effort is None else [f"{n}_effort" for n in names])

    def csv_text(self) -> str:
        """The CSV file's text: the header line, then one row per sample."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.csv_columns())
        parts = [self.t[:, None], self.q, self.qd, self.qdd]
        table = np.hstack(parts + ([] if self.effort is None else [self.effort]))
        for row in table:
            writer.writerow([repr(float(v)) for v in row])
        return buffer.getvalue()


def meta_path(path: str | Path) -> Path:
    """The metadata sidecar of a trajectory CSV: ``traj.csv`` -> ``traj.meta.json``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.meta.json")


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


def sample_trajectory(
    timed: TimedPath,
    rate: float = DEFAULT_RATE,
    dynamics: Dynamics | None = None,
    binding: BindingConstraint | None = None,
) -> TimedTrajectory:
    """Sample a timed cycle at ``rate`` [Hz]: t = k / rate for t < T, then t = T.

    With ``dynamics`` (torque limits), the effort of every sample is its RNEA torque.

    Raises:
        InvalidOptionError: ``rate`` is not a positive finite number.
    """
    check_rate(rate)
    if timed.law is not None:
        timed = on_the_clock(timed, rate)
    end = int(np.rint(timed.duration * _NS))
    ticks = np.rint(np.arange(0, int(np.ceil(timed.duration * rate)) + 1) * (_NS / rate))
    ticks = ticks[ticks < end].astype(np.int64)
    t = np.append(ticks, end) / _NS
    exact = t.copy()
    exact[-1] = timed.duration  # the seam itself, not its nanosecond rounding
    q, qd, qdd = timed.state(exact)
    if timed.mode is CycleMode.STOP:  # rest at both ends, exactly
        qd[[0, -1]] = 0.0
    effort = None if dynamics is None else dynamics.effort(q, qd, qdd)
    return TimedTrajectory(
        joint_names=timed.spline.joint_names, t=t, q=q, qd=qd, qdd=qdd,
        duration=end / _NS, mode=timed.mode, limits=timed.limits, effort=effort,
        binding=binding,
    )  # fmt: skip


def on_the_clock(timed: TimedPath, rate: float) -> TimedPath:
    """A jerk-limited cycle slowed so that T is a whole number of samples.

    Cycles that follow each other then keep every sample on the controller's clock, and the
    file's last sample (t = T) is the next cycle's first (continuous) or the arm at rest on
    the clock (stop): finite differences across the seam see the same step as anywhere.
    The slow-down is below one sample period over T
    (at 1 kHz and T = 0.9 s, 0.1 %) and only lowers speeds, accelerations and jerks.
    """
    assert timed.law is not None
    steps = np.ceil(timed.duration * rate - 1e-9)
    factor = steps / (timed.duration * rate)
    law = timed.law.stretched(float(factor))
    return replace(timed, law=law, duration=law.duration, seam_speed=float(law.sd[0]))


def check_rate(rate: float) -> float:
    """``rate`` [Hz] if it is a positive finite number, else :class:`InvalidOptionError`."""
    if not (isinstance(rate, (int, float)) and np.isfinite(rate) and rate > 0):
        raise InvalidOptionError(f"rate must be a positive number [Hz], got {rate!r}")
    return float(rate)


def read_trajectory(path: str | Path) -> TimedTrajectory:
    """Read a trajectory written by :meth:`TimedTrajectory.write` (.csv or .json).

    A CSV's metadata is its sidecar :func:`meta_path`, or (an older file) its ``#`` lines.

    Raises:
        TrajectoryFileError: the file (or a CSV's sidecar) is missing, of another suffix,
            or malformed.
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
    meta: dict[str, Any] | None = None
    if suffix == ".csv" and not text.startswith("#"):
        sidecar = meta_path(path)
        try:
            meta = json.loads(sidecar.read_text())
        except FileNotFoundError:
            raise TrajectoryFileError(
                f"{path}: its metadata file {str(sidecar)!r} is missing"
            ) from None
        except ValueError as exc:
            raise TrajectoryFileError(f"{sidecar}: not a metadata file ({exc!r})") from None
    try:
        return _from_json(json.loads(text)) if suffix == ".json" else _from_csv(text, meta)
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        raise TrajectoryFileError(f"{path}: not a rik_pin trajectory file ({exc!r})") from None


def _from_json(data: dict[str, Any]) -> TimedTrajectory:
    points = data["points"]
    stamps = [p["time_from_start"] for p in points]
    t = np.array([int(s["sec"]) * _NS + int(s["nanosec"]) for s in stamps], dtype=np.int64) / _NS
    meta = data["rik_pin"]
    efforts = [p.get("effort", []) for p in points]
    effort = np.array(efforts, dtype=float) if efforts and all(efforts) else None
    return TimedTrajectory(
        joint_names=tuple(str(n) for n in data["joint_names"]),
        t=t,
        q=np.array([p["positions"] for p in points], dtype=float),
        qd=np.array([p["velocities"] for p in points], dtype=float),
        qdd=np.array([p["accelerations"] for p in points], dtype=float),
        duration=float(meta["cycle_time"]),
        mode=CycleMode(meta["mode"]),
        limits=TimingLimits.from_dict(meta["limits"]),
        effort=effort,
        binding=_binding(meta.get("binding")),
    )


def _binding(record: dict[str, Any] | None) -> BindingConstraint | None:
    return None if record is None else BindingConstraint.from_dict(record)


def _joint_count(header: list[str]) -> tuple[int, bool]:
    """The number of joints of a CSV header and whether it has effort columns.

    Raises:
        ValueError: the header is not ``t``, names, then their velocity and acceleration
            columns (``_vel``/``_acc``, or the older ``.velocity``/``.acceleration``) and
            optionally ``_effort``.
    """
    if header and header[0] == "t":
        for n, effort in (((len(header) - 1) // 3, False), ((len(header) - 1) // 4, True)):
            names = header[1 : 1 + n]
            for vel, acc in (("_vel", "_acc"), (".velocity", ".acceleration")):
                expected = [*names, *(f"{j}{vel}" for j in names), *(f"{j}{acc}" for j in names)]
                expected += [f"{j}_effort" for j in names] if effort else []
                if n > 0 and header[1:] == expected:
                    return n, effort
    raise ValueError(f"unexpected header {header[:4]}...")


def _from_csv(text: str, sidecar: dict[str, Any] | None) -> TimedTrajectory:
    lines = text.splitlines()
    meta: dict[str, Any] = {} if sidecar is None else dict(sidecar)
    if sidecar is None:  # an older file: the metadata in '#' lines
        for line in lines:
            if not line.startswith("#"):
                break
            key, _, value = line[1:].partition(":")
            meta[key.strip()] = value.strip()
        meta["limits"] = json.loads(meta["limits"])
    rows = list(csv.reader(line for line in lines if not line.startswith("#")))
    header, body = rows[0], np.array(rows[1:], dtype=float).reshape(-1, len(rows[0]))
    n, has_effort = _joint_count(header)
    ticks = np.rint(body[:, 0] * _NS).astype(np.int64)
    return TimedTrajectory(
        joint_names=tuple(header[1 : 1 + n]),
        t=ticks / _NS,
        q=body[:, 1 : 1 + n].copy(),
        qd=body[:, 1 + n : 1 + 2 * n].copy(),
        qdd=body[:, 1 + 2 * n : 1 + 3 * n].copy(),
        duration=float(meta["cycle_time"]),
        mode=CycleMode(meta["mode"]),
        limits=TimingLimits.from_dict(meta["limits"]),
        effort=body[:, 1 + 3 * n :].copy() if has_effort else None,
        binding=_binding(meta.get("binding")),
    )
