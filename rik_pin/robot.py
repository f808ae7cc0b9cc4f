"""The arm: a Pinocchio model, its tip frame and the task map k(q).

Every solver and score of rik_pin takes one :class:`Arm`. It owns the Pinocchio
``model`` and ``data``, the tip frame and the task map, and it is the only place where
configurations are subtracted, interpolated or stepped, always through Pinocchio's
configuration-space operations (``pin.difference``, ``pin.interpolate``, ``pin.integrate``)
so that joints whose ``nq`` differs from ``nv`` stay right.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import (
    DimensionError,
    RedundancyError,
    UnknownFrameError,
    UnknownTaskMapError,
    UrdfNotFoundError,
)

#: Rows of the 6 x nv frame Jacobian (``LOCAL_WORLD_ALIGNED``) that each task map keeps.
TASK_MAPS: dict[str, tuple[int, ...]] = {
    "xy": (0, 1),
    "xyz": (0, 1, 2),
}


class Arm:
    """A redundant arm with a tip frame and a task map.

    The task map k(q) is the chosen rows of the tip frame's position in the world frame:
    ``xy`` gives (x, y) [m] and ``xyz`` gives (x, y, z) [m]. The task Jacobian is the matching
    rows of the frame Jacobian expressed in ``LOCAL_WORLD_ALIGNED``, so dk = J(q) dq with dq
    in the tangent space (size ``nv``) [rad].

    Args:
        model: Pinocchio model of the arm.
        frame: name of the tip frame; ``None`` takes the last frame of the model.
        task: task map name, one of :data:`TASK_MAPS`.
        source: where the model came from (a URDF path), recorded in results files.
        check_redundancy: raise :class:`RedundancyError` unless ``nv > m``.

    Raises:
        UnknownFrameError: the frame name is not in the model (the message lists the frames).
        UnknownTaskMapError: the task map is not one of :data:`TASK_MAPS`.
        RedundancyError: the arm has no redundancy for this task map.

    """

    def __init__(
        self,
        model: pin.Model,
        frame: str | None = None,
        task: str = "xy",
        source: str | None = None,
        check_redundancy: bool = True,
    ):
        if task not in TASK_MAPS:
            raise UnknownTaskMapError(task, TASK_MAPS)
        frame_names = [f.name for f in model.frames]
        if frame is None:
            frame = frame_names[-1]
        elif frame not in frame_names:
            raise UnknownFrameError(frame, frame_names)
        self.model = model
        self.data = model.createData()
        self.frame_name = frame
        self.frame_id = model.getFrameId(frame)
        self.task = task
        self.rows = np.array(TASK_MAPS[task])
        self.source = source
        self.lower = np.array(model.lowerPositionLimit, dtype=float)
        self.upper = np.array(model.upperPositionLimit, dtype=float)
        self.is_vector_space = all(j.nq == j.nv for j in model.joints) and not any(
            "Unbounded" in j.shortname() for j in model.joints
        )
        if check_redundancy and self.redundancy <= 0:
            raise RedundancyError(
                f"the arm has n = {self.nv} joints and the task map {task!r} has m = {self.m} "
                f"coordinates; repeatable IK needs redundancy n - m > 0"
            )

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        frame: str | None = None,
        task: str = "xy",
        check_redundancy: bool = True,
    ) -> Arm:
        """Load an arm from a URDF file through Pinocchio.

        Raises:
            UrdfNotFoundError: the file does not exist or Pinocchio cannot parse it.

        """
        path = Path(path)
        if not path.is_file():
            raise UrdfNotFoundError(f"URDF file not found: {str(path)!r}")
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise UrdfNotFoundError(f"Pinocchio cannot parse URDF {str(path)!r}: {exc}") from exc
        return cls(
            model, frame=frame, task=task, source=str(path), check_redundancy=check_redundancy
        )

    # --- sizes -----------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Size of a configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Size of a tangent (velocity) vector, the n of the paper."""
        return self.model.nv

    @property
    def m(self) -> int:
        """Dimension of the task space."""
        return len(self.rows)

    @property
    def redundancy(self) -> int:
        """Degree of redundancy r = n - m."""
        return self.nv - self.m

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame of the model."""
        return [f.name for f in self.model.frames]

    def describe(self) -> dict:
        """JSON-ready description: source, tip frame, task map and sizes."""
        return {
            "urdf": self.source,
            "tip_frame": self.frame_name,
            "task_map": self.task,
            "nq": self.nq,
            "nv": self.nv,
            "m": self.m,
        }

    # --- kinematics --------------------------------------------------------------------------
    def check_configuration(self, q: np.ndarray) -> np.ndarray:
        """Return ``q`` as a float array of size ``nq`` or raise :class:`DimensionError`."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise DimensionError(f"configuration has shape {q.shape}; this arm needs ({self.nq},)")
        return q

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Task map k(q) [m], shape (m,)."""
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return placement.translation[self.rows].copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Task Jacobian dk/dq, shape (m, nv) [m/rad]."""
        return self.fk_jacobian(q)[1]

    def fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """k(q) [m] and J(q) [m/rad] from one kinematics pass."""
        J6 = pin.computeFrameJacobian(
            self.model, self.data, q, self.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        x = self.data.oMf[self.frame_id].translation[self.rows].copy()
        return x, J6[self.rows]

    def fk_batch(self, configurations: np.ndarray) -> np.ndarray:
        """k(q) for stacked configurations (N, nq), shape (N, m) [m]."""
        configurations = np.asarray(configurations, dtype=float)
        out = np.empty((len(configurations), self.m))
        model, data, fid, rows = self.model, self.data, self.frame_id, self.rows
        for i, q in enumerate(configurations):
            pin.forwardKinematics(model, data, q)
            out[i] = pin.updateFramePlacement(model, data, fid).translation[rows]
        return out

    def jacobian_batch(self, configurations: np.ndarray) -> np.ndarray:
        """Task Jacobians for stacked configurations (N, nq), shape (N, m, nv)."""
        configurations = np.asarray(configurations, dtype=float)
        out = np.empty((len(configurations), self.m, self.nv))
        model, data, fid, rows = self.model, self.data, self.frame_id, self.rows
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i, q in enumerate(configurations):
            out[i] = pin.computeFrameJacobian(model, data, q, fid, lwa)[rows]
        return out

    def joint_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions [m] of every joint origin and then of the tip frame, (njoints, 3)."""
        pin.forwardKinematics(self.model, self.data, q)
        tip = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation
        joints = [self.data.oMi[j].translation for j in range(1, self.model.njoints)]
        return np.array([*joints, tip])

    def task_error(self, q: np.ndarray, x_target: np.ndarray) -> np.ndarray:
        """Task-space error x_target - k(q) [m], shape (m,)."""
        return np.asarray(x_target) - self.fk(q)

    # --- configuration space -----------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration."""
        return pin.neutral(self.model)

    def difference(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        """Tangent vector v with q2 = integrate(q1, v), shape (nv,) [rad]."""
        return pin.difference(self.model, q1, q2)

    def distance(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """Configuration distance ||difference(q1, q2)|| [rad]."""
        return float(np.linalg.norm(pin.difference(self.model, q1, q2)))

    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Configuration reached from q by the tangent step v [rad]."""
        return pin.integrate(self.model, q, v)

    def interpolate(self, q1: np.ndarray, q2: np.ndarray, t: float) -> np.ndarray:
        """Configuration at fraction t in [0, 1] of the way from q1 to q2."""
        return pin.interpolate(self.model, q1, q2, float(t))

    def interpolate_batch(self, q1: np.ndarray, q2: np.ndarray, ts: np.ndarray) -> np.ndarray:
        """Configurations at fractions ``ts`` from q1 to q2, shape (len(ts), nq).

        On a Euclidean configuration space (every joint has nq == nv and is bounded) this is
        the closed form q1 + t (q2 - q1), which equals ``pin.interpolate`` there; otherwise it
        calls ``pin.interpolate`` for each t.
        """
        ts = np.asarray(ts, dtype=float)
        if self.is_vector_space:
            return q1[None, :] + ts[:, None] * (q2 - q1)[None, :]
        return np.array([pin.interpolate(self.model, q1, q2, float(t)) for t in ts])

    def path_length(self, configurations: np.ndarray) -> float:
        """Sum of ||difference(q_k, q_k+1)|| over consecutive configurations [rad]."""
        return float(
            sum(
                self.distance(configurations[k], configurations[k + 1])
                for k in range(len(configurations) - 1)
            )
        )

    def within_limits(self, q: np.ndarray, margin: float = 0.0) -> bool:
        """Whether q lies inside the joint position limits (shrunk by ``margin`` [rad])."""
        return bool(np.all(q >= self.lower + margin) and np.all(q <= self.upper - margin))

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration drawn uniformly inside the joint limits (finite ones; else [-pi, pi])."""
        lower = np.where(np.isfinite(self.lower), self.lower, -np.pi)
        upper = np.where(np.isfinite(self.upper), self.upper, np.pi)
        return rng.uniform(lower, upper)

    def __repr__(self) -> str:
        return (
            f"Arm(source={self.source!r}, frame={self.frame_name!r}, task={self.task!r}, "
            f"nq={self.nq}, nv={self.nv}, m={self.m})"
        )
