"""The arm: a Pinocchio model, its tip frame and the task map k(q).

Every solver and score of rik_pin takes one :class:`Arm`. It owns the Pinocchio
``model`` and ``data`` (and the visual geometry, for playback), the tip frame and the task
map, and it is the only place where configurations are subtracted, interpolated or stepped,
always through Pinocchio's configuration-space operations (``pin.difference``,
``pin.interpolate``, ``pin.integrate``) so that joints whose ``nq`` differs from ``nv``
(continuous joints) stay right.

Task maps:

* ``xy``: the tip position's (x, y) [m]; targets are 2-vectors.
* ``xyz``: the tip position [m]; targets are 3-vectors.
* ``pose``: the tip placement. Targets are 12-vectors (position [m], then the rotation
  matrix row by row). The residual is (p* - p, w log3(R* R^T)) and the Jacobian is the
  ``LOCAL_WORLD_ALIGNED`` frame Jacobian with its angular rows scaled by w, where
  w = ``orientation_weight`` [m/rad] says how many metres one radian of orientation error
  counts for (default 0.1 m/rad: a 1 mm tolerance allows 0.01 rad = 0.57 deg).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from .errors import (
    DimensionError,
    RedundancyError,
    UnknownChoiceError,
    UnknownFrameError,
    UnknownTaskMapError,
    UrdfNotFoundError,
)

#: Rows of the 6 x nv frame Jacobian (``LOCAL_WORLD_ALIGNED``) that each task map keeps.
TASK_MAPS: dict[str, tuple[int, ...]] = {
    "pose": (0, 1, 2, 3, 4, 5),
    "xy": (0, 1),
    "xyz": (0, 1, 2),
}

#: Size of a target vector of each task map (pose: position and a row-major rotation).
TARGET_SIZES = {"pose": 12, "xy": 2, "xyz": 3}

#: Default orientation weight of the pose task map [m/rad].
ORIENTATION_WEIGHT = 0.1


def pose_target(placement: pin.SE3) -> np.ndarray:
    """The 12-vector target of a placement: translation [m], then rotation row by row."""
    return np.concatenate([placement.translation, placement.rotation.ravel()])


def pose_from_target(target: np.ndarray) -> pin.SE3:
    """Inverse of :func:`pose_target`."""
    target = np.asarray(target, dtype=float)
    return pin.SE3(target[3:].reshape(3, 3), target[:3].copy())


class Arm:
    """A redundant arm with a tip frame and a task map.

    Args:
        model: Pinocchio model of the arm.
        frame: name of the tip frame; ``None`` takes the last frame of the model.
        task: task map name, one of :data:`TASK_MAPS`.
        source: where the model came from (a URDF path or ``robot:NAME``), for results files.
        visual_model: Pinocchio visual geometry, used by the playback (optional).
        orientation_weight: w of the ``pose`` task map [m/rad].
        check_redundancy: raise :class:`RedundancyError` unless ``nv > m``.
        locked: joints locked out of the model, name -> value [rad or m], for the record.
        package_dirs: folders of ``package://`` paths, for the record.

    Raises:
        UnknownFrameError: the frame name is not in the model (the message lists the frames).
        UnknownTaskMapError: the task map is not one of :data:`TASK_MAPS`.
        RedundancyError: the arm has no redundancy for this task map (n <= m).
    """

    def __init__(
        self,
        model: pin.Model,
        frame: str | None = None,
        task: str = "xy",
        source: str | None = None,
        visual_model: pin.GeometryModel | None = None,
        orientation_weight: float = ORIENTATION_WEIGHT,
        check_redundancy: bool = True,
        locked: Mapping[str, float] | None = None,
        package_dirs: Sequence[str] = (),
    ):
        if task not in TASK_MAPS:
            raise UnknownTaskMapError(task, TASK_MAPS)
        frame_names = [f.name for f in model.frames]
        if frame is None:
            frame = frame_names[-1]
        elif frame not in frame_names:
            raise UnknownFrameError(frame, frame_names)
        if orientation_weight <= 0:
            raise ValueError(f"orientation_weight must be positive, got {orientation_weight}")
        self.model = model
        self.data = model.createData()
        self.visual_model = visual_model
        self.frame_name = frame
        self.frame_id = model.getFrameId(frame)
        self.task = task
        self.rows = np.array(TASK_MAPS[task])
        self.source = source
        self.orientation_weight = float(orientation_weight)
        self.locked = dict(locked or {})
        self.package_dirs = [str(d) for d in package_dirs]
        self.lower = np.array(model.lowerPositionLimit, dtype=float)
        self.upper = np.array(model.upperPositionLimit, dtype=float)
        self.is_vector_space = all(j.nq == j.nv for j in model.joints)
        one_dof = [j for j in model.joints[1:] if j.nq == 1 and j.nv == 1]
        #: tangent and configuration indices of the joints with nq = nv = 1 (limits apply)
        self.bounded_joint_rows = (
            np.array([j.idx_v for j in one_dof], dtype=int),
            np.array([j.idx_q for j in one_dof], dtype=int),
        )
        self._row_scale = np.ones(len(self.rows))
        if task == "pose":
            self._row_scale[3:] = self.orientation_weight
        if check_redundancy and self.redundancy <= 0:
            raise RedundancyError(
                f"the arm has n = {self.nv} joints and the task map {task!r} has m = {self.m} "
                f"coordinates; repeatable IK needs redundancy n - m > 0 (choose a smaller task "
                f"map among {', '.join(sorted(TASK_MAPS))}, or unlock joints)"
            )

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        frame: str | None = None,
        task: str = "xy",
        package_dirs: Sequence[str | Path] = (),
        lock: Sequence[str] | Mapping[str, float] = (),
        orientation_weight: float = ORIENTATION_WEIGHT,
        check_redundancy: bool = True,
        source: str | None = None,
    ) -> Arm:
        """Load an arm from a URDF file through Pinocchio.

        Args:
            path: URDF file.
            frame: tip frame (default: the last frame).
            task: task map.
            package_dirs: folders that ``package://`` mesh paths are relative to.
            lock: joints to lock out of the model (Pinocchio's reduced model), as names
                (locked at their neutral value) or a name -> value mapping.
            orientation_weight: w of the ``pose`` task map [m/rad].
            check_redundancy: raise unless the arm is redundant for the task map.
            source: what to record as the arm's source (default: the path).

        Raises:
            UrdfNotFoundError: the file does not exist or Pinocchio cannot parse it.
            UnknownChoiceError: a joint to lock is not in the model (the message lists them).
        """
        path = Path(path)
        if not path.is_file():
            raise UrdfNotFoundError(f"URDF file not found: {str(path)!r}")
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise UrdfNotFoundError(f"Pinocchio cannot parse URDF {str(path)!r}: {exc}") from exc
        dirs = [str(d) for d in package_dirs] or [str(path.parent)]
        try:
            visual_model = pin.buildGeomFromUrdf(
                model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs
            )
        except (RuntimeError, ValueError):
            visual_model = None  # meshes that cannot be found: the playback draws sticks
        model, visual_model, locked = _lock_joints(model, visual_model, lock)
        return cls(
            model,
            frame=frame,
            task=task,
            source=source or str(path),
            visual_model=visual_model,
            orientation_weight=orientation_weight,
            check_redundancy=check_redundancy,
            locked=locked,
            package_dirs=[str(d) for d in package_dirs],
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
        """Dimension of the task space (rows of the task Jacobian)."""
        return len(self.rows)

    @property
    def target_size(self) -> int:
        """Size of a target vector: m, except 12 for ``pose``."""
        return TARGET_SIZES[self.task]

    @property
    def redundancy(self) -> int:
        """Degree of redundancy r = n - m."""
        return self.nv - self.m

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame of the model."""
        return [f.name for f in self.model.frames]

    @property
    def joint_names(self) -> list[str]:
        """Names of the model's joints (without the universe)."""
        return list(self.model.names)[1:]

    def describe(self) -> dict:
        """JSON-ready description: source, tip frame, task map and sizes."""
        return {
            "urdf": self.source,
            "tip_frame": self.frame_name,
            "task_map": self.task,
            "orientation_weight": self.orientation_weight,
            "locked": self.locked,
            "package_dirs": self.package_dirs,
            "joints": self.joint_names,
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

    def placement(self, q: np.ndarray) -> pin.SE3:
        """World placement of the tip frame."""
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, self.frame_id).copy()

    def _target_of(self, placement: pin.SE3) -> np.ndarray:
        if self.task == "pose":
            return pose_target(placement)
        return placement.translation[self.rows].copy()

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Task map k(q) as a target vector: (x, y), (x, y, z) [m] or the pose 12-vector."""
        pin.forwardKinematics(self.model, self.data, q)
        return self._target_of(pin.updateFramePlacement(self.model, self.data, self.frame_id))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Task Jacobian, shape (m, nv) [m/rad] (pose: angular rows times w)."""
        J6 = pin.computeFrameJacobian(
            self.model, self.data, q, self.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        return J6[self.rows] * self._row_scale[:, None]

    def residual(self, q: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Task residual e(q) of size m [m]: target - k(q); pose: (p* - p, w log3(R* R^T))."""
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return self._residual(placement, target)

    def _residual(self, placement: pin.SE3, target: np.ndarray) -> np.ndarray:
        if self.task != "pose":
            return target - placement.translation[self.rows]
        rotation = np.asarray(target[3:]).reshape(3, 3) @ placement.rotation.T
        return np.concatenate(
            [target[:3] - placement.translation, self.orientation_weight * pin.log3(rotation)]
        )

    def residual_jacobian(self, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual (m,) [m] and task Jacobian (m, nv) from one kinematics pass.

        A Newton step dq = J# e moves k(q) towards the target.
        """
        J6 = pin.computeFrameJacobian(
            self.model, self.data, q, self.frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        placement = self.data.oMf[self.frame_id]
        if self.task != "pose":
            return target - placement.translation[self.rows], J6[self.rows]
        return self._residual(placement, target), J6 * self._row_scale[:, None]

    def fk_batch(self, configurations: np.ndarray) -> np.ndarray:
        """k(q) for stacked configurations (N, nq), shape (N, target_size)."""
        configurations = np.asarray(configurations, dtype=float)
        out = np.empty((len(configurations), self.target_size))
        model, data, fid, rows = self.model, self.data, self.frame_id, self.rows
        position_only = self.task != "pose"
        for i, q in enumerate(configurations):
            pin.forwardKinematics(model, data, q)
            placement = pin.updateFramePlacement(model, data, fid)
            out[i] = placement.translation[rows] if position_only else pose_target(placement)
        return out

    def tracking_errors(self, configurations: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """||residual|| [m] of each configuration (N, nq) against its target (N, target_size)."""
        if self.task != "pose":
            return np.linalg.norm(targets - self.fk_batch(configurations), axis=1)
        return np.array(
            [
                np.linalg.norm(self.residual(q, t))
                for q, t in zip(configurations, targets, strict=True)
            ]
        )

    def jacobian_batch(self, configurations: np.ndarray) -> np.ndarray:
        """Task Jacobians for stacked configurations (N, nq), shape (N, m, nv)."""
        configurations = np.asarray(configurations, dtype=float)
        out = np.empty((len(configurations), self.m, self.nv))
        model, data, fid, rows = self.model, self.data, self.frame_id, self.rows
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i, q in enumerate(configurations):
            out[i] = pin.computeFrameJacobian(model, data, q, fid, lwa)[rows]
        if self.task == "pose":
            out *= self._row_scale[None, :, None]
        return out

    @property
    def reach(self) -> float:
        """Upper bound [m] on the tip's distance from the first joint: the sum of link offsets.

        Prismatic joints count with their largest travel.
        """
        model = self.model
        total = 0.0
        for j in range(2, model.njoints):
            total += float(np.linalg.norm(model.jointPlacements[j].translation))
        for joint in model.joints[1:]:
            if joint.shortname().startswith("JointModelP") and joint.nq == 1:
                i = joint.idx_q
                total += float(max(abs(self.lower[i]), abs(self.upper[i])))
        return total + float(np.linalg.norm(model.frames[self.frame_id].placement.translation))

    @property
    def base_position(self) -> np.ndarray:
        """World position [m] of the first joint's origin (fixed)."""
        return np.array(self.model.jointPlacements[1].translation)

    def fk_jacobian_batch(self, configurations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions (N, m) [m] and task Jacobians (N, m, nv) in one pass (xy and xyz maps)."""
        if self.task == "pose":
            return self.fk_batch(configurations), self.jacobian_batch(configurations)
        configurations = np.asarray(configurations, dtype=float)
        positions = np.empty((len(configurations), self.m))
        jacobians = np.empty((len(configurations), self.m, self.nv))
        model, data, fid, rows = self.model, self.data, self.frame_id, self.rows
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for i, q in enumerate(configurations):
            jacobians[i] = pin.computeFrameJacobian(model, data, q, fid, lwa)[rows]
            positions[i] = data.oMf[fid].translation[rows]
        return positions, jacobians

    def joint_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions [m] of every joint origin and then of the tip frame, (njoints, 3)."""
        pin.forwardKinematics(self.model, self.data, q)
        tip = pin.updateFramePlacement(self.model, self.data, self.frame_id).translation
        joints = [self.data.oMi[j].translation for j in range(1, self.model.njoints)]
        return np.array([*joints, tip])

    # --- configuration space -----------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration."""
        return pin.neutral(self.model)

    def configuration_from_angles(self, angles: np.ndarray) -> np.ndarray:
        """Configuration from one value per joint (nv): angles [rad] or positions [m].

        A continuous joint (nq = 2) gets (cos, sin) of its angle.
        """
        angles = np.asarray(angles, dtype=float)
        if angles.shape != (self.nv,):
            raise DimensionError(f"got {angles.shape} joint values; this arm has nv = {self.nv}")
        return self.integrate(self.neutral(), angles) if not self.is_vector_space else angles.copy()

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

        On a Euclidean configuration space (every joint has nq == nv) this is the closed form
        q1 + t (q2 - q1), which equals ``pin.interpolate`` there; otherwise it calls
        ``pin.interpolate`` for each t.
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

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """The configuration with every bounded joint (nq == 1) clipped into its limits."""
        out = q.copy()
        for joint in self.model.joints[1:]:
            if joint.nq == 1:
                i = joint.idx_q
                out[i] = min(max(out[i], self.lower[i]), self.upper[i])
        return out

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration drawn uniformly inside the joint limits.

        Joints with infinite limits take [-pi, pi]; continuous joints (nq = 2) a uniform angle.
        """
        q = np.empty(self.nq)
        for joint in self.model.joints[1:]:
            i = joint.idx_q
            if joint.nq == 1:
                low = self.lower[i] if np.isfinite(self.lower[i]) else -np.pi
                high = self.upper[i] if np.isfinite(self.upper[i]) else np.pi
                q[i] = rng.uniform(low, high)
            elif joint.nq == 2 and joint.nv == 1:
                angle = rng.uniform(-np.pi, np.pi)
                q[i : i + 2] = np.cos(angle), np.sin(angle)
            else:  # other joint types: Pinocchio's own sampler within the limits
                q[i : i + joint.nq] = pin.randomConfiguration(self.model)[i : i + joint.nq]
        return q

    def wrap(self, q: np.ndarray) -> np.ndarray:
        """Revolute angles shifted by multiples of 2 pi into [-pi, pi) where the limits allow."""
        out = q.copy()
        for joint in self.model.joints[1:]:
            if joint.nq != 1 or not joint.shortname().startswith("JointModelR"):
                continue
            i = joint.idx_q
            wrapped = (out[i] + np.pi) % (2 * np.pi) - np.pi
            if self.lower[i] <= wrapped <= self.upper[i]:
                out[i] = wrapped
        return out

    def __repr__(self) -> str:
        return (
            f"Arm(source={self.source!r}, frame={self.frame_name!r}, task={self.task!r}, "
            f"nq={self.nq}, nv={self.nv}, m={self.m})"
        )


def _lock_joints(
    model: pin.Model,
    visual_model: pin.GeometryModel | None,
    lock: Sequence[str] | Mapping[str, float],
) -> tuple[pin.Model, pin.GeometryModel | None, dict[str, float]]:
    """Pinocchio's reduced model with the ``lock`` joints fixed (neutral or given values)."""
    if not lock:
        return model, visual_model, {}
    values = dict(lock) if isinstance(lock, Mapping) else dict.fromkeys(lock)
    names = list(model.names)[1:]
    reference = pin.neutral(model)
    ids = []
    for name, value in values.items():
        if name not in names:
            raise UnknownChoiceError("joint to lock", name, names)
        joint_id = model.getJointId(name)
        joint = model.joints[joint_id]
        if value is not None:
            if joint.nq != 1:
                raise UnknownChoiceError(
                    "joint to lock at a value (one-dof joints only)", name, names
                )
            reference[joint.idx_q] = float(value)
        values[name] = float(reference[joint.idx_q])
        ids.append(joint_id)
    if visual_model is None:
        return pin.buildReducedModel(model, ids, reference), None, values
    reduced, geometry = pin.buildReducedModel(model, visual_model, ids, reference)
    return reduced, geometry, values
