"""The arm: a Pinocchio model, its tip frame and a task map k(q).

Every solver and score of rik_pin takes one :class:`Arm`. It holds the Pinocchio ``model``
(and the visual geometry for playback, read from its URDF when first drawn), the tip frame,
the :class:`~.task_maps.TaskMap` and the :class:`~.limits.JointLimits`, and it owns one
``pin.Data`` that nothing outside it writes into (use :meth:`Arm.copy` for another thread).
An arm is a value, complete when constructed: it compares and hashes by what defines it,
and it pickles and deep-copies at any time (its ``pin.Data`` is rebuilt from the model, the
native twin the solver caches on it and the geometry read from the URDF are left out). It
is the only place where configurations are subtracted, interpolated or stepped, always
through Pinocchio's configuration-space operations (``pin.difference``,
``pin.interpolate``, ``pin.integrate``) so that joints whose nq differs from nv
(continuous joints) stay right.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from .._values import without_caches
from ..errors import DimensionError, RedundancyError, UnknownFrameError
from .chain import frame_index
from .limits import JointLimits, scipy_bounds
from .locking import reduced_geometry
from .task_maps import ORIENTATION_WEIGHT, TaskMap, TaskMapKind
from .task_maps import task_map as make_task_map

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Chart(NamedTuple):
    """Coordinates x of configurations near q_ref for an optimiser, with box bounds.

    On a Euclidean configuration space x is q itself, bounded by the joint limits; else x
    is the tangent v of q = integrate(q_ref, v) (size nv), every iterate a valid
    configuration, with the bounded one-dof joints' limits shifted by q_ref. The task
    Jacobian is d k / d x in both.

    Attributes:
        x0: the coordinates of q_ref.
        lower, upper: bounds of x, -inf / inf where unbounded.
        to_q: the configuration of coordinates x.
    """

    x0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    to_q: Callable[[np.ndarray], np.ndarray]

    def bounds(self) -> list[tuple[float | None, float | None]]:
        """The bounds as scipy.optimize.minimize takes them (None where infinite)."""
        return scipy_bounds(self.lower, self.upper)


def _same(x: np.ndarray) -> np.ndarray:
    """The coordinates of a Euclidean chart are the configuration (a picklable identity)."""
    return x


class Arm:
    """A redundant arm with a tip frame and a task map.

    Two arms are equal when what defines them is: the Pinocchio model (structure, placements,
    limits, inertias: ``pin.Model ==``), the tip frame, the task map, the locked joints and
    their values, the source, the URDF and SRDF files and the package folders. The notes
    and the visual geometry follow from those and are not compared.

    Args:
        model: Pinocchio model of the arm.
        frame: name of the tip frame; ``None`` takes the last frame of the model.
        task_map: a :class:`TaskMap`, or its kind (``xy``, ``xyz``, ``pose``).
        orientation_weight: w of the ``pose`` task map [m/rad] when ``task_map`` is a kind.
        source: where the model came from (a URDF path or ``robot:NAME``), for results files.
        visual_model: Pinocchio visual geometry, used by the playback; None reads it from
            ``urdf_file`` on first access to :attr:`visual_model`.
        check_redundancy: raise :class:`RedundancyError` unless ``nv > m``.
        locked: joints locked out of the model, name -> value [rad or m] (a continuous
            joint's angle), for the record and for reducing the geometry alike.
        package_dirs: folders of ``package://`` paths (meshes), for the record.
        urdf_file: absolute path of the URDF file the model was read from, if any.
        srdf_file: the robot's SRDF file (its disabled collision pairs), if known.
        notes: what the loader decided for the user (joints locked off the chain, ...).

    Raises:
        UnknownFrameError: the frame name is not in the model (the message lists the frames).
        UnknownTaskMapError: the task map is not one of :class:`TaskMapKind`.
        RedundancyError: the arm has no redundancy for this task map (n <= m).
    """

    def __init__(
        self,
        model: pin.Model,
        frame: str | None = None,
        task_map: TaskMap | TaskMapKind | str = TaskMapKind.XY,
        orientation_weight: float = ORIENTATION_WEIGHT,
        source: str | None = None,
        visual_model: pin.GeometryModel | None = None,
        check_redundancy: bool = True,
        locked: Mapping[str, float] | None = None,
        package_dirs: Sequence[str] = (),
        urdf_file: str | None = None,
        srdf_file: str | None = None,
        notes: Sequence[str] = (),
    ):
        self.task_map: TaskMap = make_task_map(task_map, orientation_weight)
        frame_names = [f.name for f in model.frames]
        if frame is None:
            frame = frame_names[-1]
        elif frame not in frame_names:
            raise UnknownFrameError(frame, frame_names)
        self.model = model
        self._data = model.createData()
        self._visual_model = visual_model
        self.frame_name = frame
        self.frame_id = frame_index(model, frame)
        self.source = source
        self.locked = dict(locked or {})
        self.package_dirs = [str(d) for d in package_dirs]
        self.urdf_file = urdf_file
        self.srdf_file = srdf_file
        self.notes = tuple(notes)
        self.limits = JointLimits.from_model(model)
        self.is_vector_space = all(j.nq == j.nv for j in model.joints)
        if check_redundancy and self.redundancy <= 0:
            raise RedundancyError(
                f"the arm has n = {self.nv} joints and the task map "
                f"{self.task_map.kind.value!r} has m = {self.m} coordinates; repeatable IK "
                "needs redundancy n - m > 0 (choose a smaller task map among "
                f"{', '.join(k.value for k in TaskMapKind)}, or unlock joints)"
            )

    def _key(self) -> tuple[Any, ...]:
        """What defines the arm besides its model (compared and hashed)."""
        return (
            self.source,
            self.urdf_file,
            self.srdf_file,
            tuple(self.package_dirs),
            self.frame_name,
            self.task_map,
            tuple(self.locked.items()),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Arm):
            return NotImplemented
        return self._key() == other._key() and bool(self.model == other.model)

    def __hash__(self) -> int:
        return hash((self._key(), self.nq, self.nv, tuple(self.model.names)))

    def __getstate__(self) -> dict[str, Any]:
        """The pickled state: no ``pin.Data``, native twin or geometry read from the URDF.

        A visual model given to the constructor is kept; one read from the URDF is read
        again on first access.
        """
        state = without_caches(self.__dict__)
        del state["_data"]
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._data = self.model.createData()

    def copy(self) -> Arm:
        """The same arm with its own ``pin.Data`` (for use in another thread)."""
        other = object.__new__(Arm)
        other.__dict__.update(self.__dict__)
        other._data = self.model.createData()
        return other

    @property
    def visual_model(self) -> pin.GeometryModel | None:
        """Visual geometry for the playback: the one given, else read from ``urdf_file``.

        Read on first access (the meshes are parsed then, not at load) with the arm's
        package folders and locks, and kept; None when the arm has no URDF file or its
        meshes cannot be read (the playback draws sticks).
        """
        if self._visual_model is not None:
            return self._visual_model
        if "_cached_visual" not in self.__dict__:
            self.__dict__["_cached_visual"] = (
                None
                if self.urdf_file is None
                else reduced_geometry(
                    self.urdf_file, self.package_dirs, self.locked, pin.GeometryType.VISUAL
                )
            )
        cached: pin.GeometryModel | None = self.__dict__["_cached_visual"]
        return cached

    # --- sizes -----------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Size of a configuration vector."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Size of a tangent (velocity) vector, the n of the paper."""
        return int(self.model.nv)

    @property
    def m(self) -> int:
        """Dimension of the task space (rows of the task Jacobian)."""
        return self.task_map.m

    @property
    def target_size(self) -> int:
        """Size of a target vector: m, except 12 for ``pose``."""
        return self.task_map.target_size

    @property
    def redundancy(self) -> int:
        """Degree of redundancy r = n - m."""
        return self.nv - self.m

    @property
    def kind(self) -> TaskMapKind:
        """The task map's kind."""
        return self.task_map.kind

    @property
    def orientation_weight(self) -> float:
        """W of the pose task map [m/rad]."""
        return self.task_map.orientation_weight

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame of the model."""
        return [f.name for f in self.model.frames]

    @property
    def joint_names(self) -> list[str]:
        """Names of the model's joints (without the universe)."""
        return list(self.model.names)[1:]

    def describe(self) -> dict[str, Any]:
        """JSON-ready description: source, tip frame, task map and sizes."""
        return {
            "urdf": self.source,
            "urdf_file": self.urdf_file,
            "tip_frame": self.frame_name,
            "task_map": self.kind.value,
            "orientation_weight": self.orientation_weight,
            "locked": self.locked,
            "package_dirs": self.package_dirs,
            "joints": self.joint_names,
            "nq": self.nq,
            "nv": self.nv,
            "m": self.m,
        }

    def summary(self) -> str:
        """The arm as a person reads it: name (URDF as given), tool frame, joints, task map.

        e.g. ``pend5 (urdf/pend5.urdf), tool frame tip, 5 joints (joint1..joint5), task xy
        [m], redundancy 3``; the locked joints with their values [rad or m], nq and nv where
        they differ (continuous joints), and the pose task map's weight [m/rad].
        """
        source = self.source or ""
        if source.startswith("robot:"):
            name, where = source.removeprefix("robot:"), ""
        else:
            name = self.model.name or (source.rsplit("/", 1)[-1] if source else "arm")
            where = f" ({source})" if source else ""
        joints = self.joint_names
        listed = ", ".join(joints) if len(joints) <= 3 else f"{joints[0]}..{joints[-1]}"
        if self.nq != self.nv:
            listed += f"; nq = {self.nq}, nv = {self.nv}"
        text = (
            f"{name}{where}, tool frame {self.frame_name}, "
            f"{len(joints)} joint{'' if len(joints) == 1 else 's'} ({listed})"
        )
        if self.locked:
            values = ", ".join(f"{j} = {v:g}" for j, v in self.locked.items())
            text += f", {len(self.locked)} locked"
            if len(self.locked) <= 3:
                text += f" ({values})"
        units = "[m]"
        if self.kind is TaskMapKind.POSE:
            units = f"[m; rad counted as {self.orientation_weight:g} m/rad]"
        return f"{text}, task {self.kind.value} {units}, redundancy {self.redundancy}"

    # --- kinematics --------------------------------------------------------------------------
    def check_configuration(self, q: np.ndarray) -> np.ndarray:
        """Return ``q`` as a float array of size ``nq`` or raise :class:`DimensionError`."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise DimensionError(f"configuration has shape {q.shape}; this arm needs ({self.nq},)")
        return q

    def placement(self, q: np.ndarray) -> pin.SE3:
        """World placement of the tip frame."""
        pin.forwardKinematics(self.model, self._data, q)
        return pin.updateFramePlacement(self.model, self._data, self.frame_id).copy()

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Task map k(q) as a target vector: (x, y), (x, y, z) [m] or the pose 12-vector."""
        return self.task_map.target(self.placement(q))

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Task Jacobian, shape (m, nv) [m/rad] (pose: angular rows times w)."""
        J6 = pin.computeFrameJacobian(self.model, self._data, q, self.frame_id, _LWA)
        return self.task_map.jacobian(J6)

    def residual(self, q: np.ndarray, target: np.ndarray) -> np.ndarray:
        """Task residual e(q) = target - k(q) of size m [m] (pose: (p* - p, w log3(R* R^T)))."""
        return self.task_map.residual(self.placement(q), np.asarray(target, dtype=float))

    def residual_jacobian(self, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residual (m,) [m] and task Jacobian (m, nv) from one kinematics pass."""
        J6 = pin.computeFrameJacobian(self.model, self._data, q, self.frame_id, _LWA)
        placement = self._data.oMf[self.frame_id]
        return self.task_map.residual(placement, target), self.task_map.jacobian(J6)

    def placements_batch(
        self, configurations: np.ndarray, jacobians: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Tip translations (N, 3), rotations (N, 3, 3) or None, frame Jacobians (N, 6, nv) or None.

        Rotations are kept only when the task map needs them; Jacobians when asked for.
        This is the one loop over configurations that every batched kinematics call uses.
        """
        configurations = np.atleast_2d(np.asarray(configurations, dtype=float))
        n = len(configurations)
        model, data, fid = self.model, self._data, self.frame_id
        translations = np.empty((n, 3))
        rotations = np.empty((n, 3, 3)) if self.task_map.needs_rotation else None
        J6 = np.empty((n, 6, self.nv)) if jacobians else None
        for i, q in enumerate(configurations):
            if J6 is not None:
                J6[i] = pin.computeFrameJacobian(model, data, q, fid, _LWA)
                placement = data.oMf[fid]
            else:
                pin.forwardKinematics(model, data, q)
                placement = pin.updateFramePlacement(model, data, fid)
            translations[i] = placement.translation
            if rotations is not None:
                rotations[i] = placement.rotation
        return translations, rotations, J6

    def fk_batch(self, configurations: np.ndarray) -> np.ndarray:
        """k(q) for stacked configurations (N, nq), shape (N, target_size)."""
        translations, rotations, _ = self.placements_batch(configurations)
        return self.task_map.targets(translations, rotations)

    def jacobian_batch(self, configurations: np.ndarray) -> np.ndarray:
        """Task Jacobians for stacked configurations (N, nq), shape (N, m, nv)."""
        _, _, J6 = self.placements_batch(configurations, jacobians=True)
        assert J6 is not None
        return self.task_map.jacobian(J6)

    def residuals_jacobians_batch(
        self, configurations: np.ndarray, targets: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Residuals (N, m) [m] and task Jacobians (N, m, nv) in one pass."""
        translations, rotations, J6 = self.placements_batch(configurations, jacobians=True)
        assert J6 is not None
        residuals = self.task_map.residuals(translations, rotations, targets)
        return residuals, self.task_map.jacobian(J6)

    def tracking_errors(self, configurations: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """||residual|| [m] of each configuration (N, nq) against its target (N, target_size)."""
        translations, rotations, _ = self.placements_batch(configurations)
        residuals = self.task_map.residuals(translations, rotations, np.asarray(targets))
        return np.sqrt(np.einsum("ni,ni->n", residuals, residuals))

    def joint_placements(self, q: np.ndarray) -> list[pin.SE3]:
        """World placements of every joint (index 0 is the universe), copies."""
        pin.forwardKinematics(self.model, self._data, q)
        return [placement.copy() for placement in self._data.oMi]

    def joint_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions [m] of every joint origin and then of the tip frame, (njoints, 3)."""
        pin.forwardKinematics(self.model, self._data, q)
        tip = pin.updateFramePlacement(self.model, self._data, self.frame_id).translation
        joints = [self._data.oMi[j].translation for j in range(1, self.model.njoints)]
        return np.array([*joints, tip])

    @functools.cached_property
    def reach(self) -> float:
        """Upper bound [m] on the tip's distance from the first joint: the sum of link offsets.

        Prismatic joints count with their largest travel. Computed once (the model is fixed).
        """
        model = self.model
        total = sum(
            float(np.linalg.norm(model.jointPlacements[j].translation))
            for j in range(2, model.njoints)
        )
        for joint in model.joints[1:]:
            if joint.shortname().startswith("JointModelP") and joint.nq == 1:
                i = joint.idx_q
                total += float(max(abs(self.limits.lower[i]), abs(self.limits.upper[i])))
        return total + float(np.linalg.norm(model.frames[self.frame_id].placement.translation))

    @property
    def base_position(self) -> np.ndarray:
        """World position [m] of the first joint's origin (fixed)."""
        return np.array(self.model.jointPlacements[1].translation)

    # --- configuration space -----------------------------------------------------------------
    def neutral(self) -> np.ndarray:
        """Pinocchio's neutral configuration."""
        return np.asarray(pin.neutral(self.model))

    def configuration_from_angles(self, angles: np.ndarray | Sequence[float]) -> np.ndarray:
        """Configuration from one value per joint (nv): angles [rad] or positions [m].

        A continuous joint (nq = 2) gets (cos, sin) of its angle.
        """
        values = np.asarray(angles, dtype=float)
        if values.shape != (self.nv,):
            raise DimensionError(f"got {values.shape} joint values; this arm has nv = {self.nv}")
        return values.copy() if self.is_vector_space else self.integrate(self.neutral(), values)

    def difference(self, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
        """Tangent vector v with q2 = integrate(q1, v), shape (nv,) [rad]."""
        return np.asarray(pin.difference(self.model, q1, q2))

    def distance(self, q1: np.ndarray, q2: np.ndarray) -> float:
        """Configuration distance ||difference(q1, q2)|| [rad]."""
        return float(np.linalg.norm(pin.difference(self.model, q1, q2)))

    def integrate(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Configuration reached from q by the tangent step v [rad]."""
        return np.asarray(pin.integrate(self.model, q, v))

    def interpolate(self, q1: np.ndarray, q2: np.ndarray, t: float) -> np.ndarray:
        """Configuration at fraction t in [0, 1] of the way from q1 to q2."""
        return np.asarray(pin.interpolate(self.model, q1, q2, float(t)))

    def interpolate_batch(self, q1: np.ndarray, q2: np.ndarray, ts: np.ndarray) -> np.ndarray:
        """Configurations at fractions ``ts`` from q1 to q2, shape (len(ts), nq).

        On a Euclidean configuration space this is the closed form q1 + t (q2 - q1), which
        equals ``pin.interpolate`` there; otherwise ``pin.interpolate`` for each t.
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

    def random_configuration(self, rng: np.random.Generator) -> np.ndarray:
        """A configuration drawn uniformly inside the joint limits.

        Joints with infinite limits take [-pi, pi]; continuous joints (nq = 2) a uniform angle.
        """
        return self.random_configurations(rng, 1)[0]

    def random_configurations(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` configurations (count, nq), each as :meth:`random_configuration` draws it.

        The draws are those of ``count`` calls of :meth:`random_configuration` in turn (per
        configuration: the bounded joints' values, then one angle per continuous joint, each
        ``low + (high - low) u``), taken from the generator in one call.
        """
        low, high = self.limits.sampling_box()
        bounded = self.limits.q_index
        continuous, other = [], []
        for joint in self.model.joints[1:]:
            if joint.nq == 2 and joint.nv == 1:
                continuous.append(joint.idx_q)
            elif not (joint.nq == 1 and joint.nv == 1):
                other.append(joint)
        u = rng.random((count, len(bounded) + len(continuous)))
        q = np.empty((count, self.nq))
        q[:, bounded] = low + (high - low) * u[:, : len(bounded)]
        angles = -np.pi + (2 * np.pi) * u[:, len(bounded) :]
        for k, i in enumerate(continuous):
            q[:, i], q[:, i + 1] = np.cos(angles[:, k]), np.sin(angles[:, k])
        for joint in other:  # other joint types: Pinocchio's own sampler within the limits
            i, n = joint.idx_q, joint.nq
            for row in q:
                row[i : i + n] = pin.randomConfiguration(self.model)[i : i + n]
        return q

    def chart(self, q_ref: np.ndarray, bounded: bool = True) -> Chart:
        """Optimiser coordinates around ``q_ref`` (:class:`Chart`).

        ``bounded`` False drops the joint limits.
        """
        q_ref = np.asarray(q_ref, dtype=float)
        limits = self.limits
        if self.is_vector_space:
            lower = limits.lower if bounded else np.full(self.nq, -np.inf)
            upper = limits.upper if bounded else np.full(self.nq, np.inf)
            return Chart(q_ref.copy(), lower.copy(), upper.copy(), _same)
        lower, upper = np.full(self.nv, -np.inf), np.full(self.nv, np.inf)
        if bounded:
            vi, qi = limits.v_index, limits.q_index
            lower[vi], upper[vi] = limits.lower[qi] - q_ref[qi], limits.upper[qi] - q_ref[qi]
        return Chart(np.zeros(self.nv), lower, upper, functools.partial(self.integrate, q_ref))

    def wrap(self, q: np.ndarray) -> np.ndarray:
        """Revolute angles shifted by multiples of 2 pi into [-pi, pi) where the limits allow.

        ``q`` is one configuration (nq,) or stacked ones (N, nq).
        """
        out = np.array(q, dtype=float)
        for joint in self.model.joints[1:]:
            if joint.nq != 1 or not joint.shortname().startswith("JointModelR"):
                continue
            i = joint.idx_q
            wrapped = (out[..., i] + np.pi) % (2 * np.pi) - np.pi
            inside = (self.limits.lower[i] <= wrapped) & (wrapped <= self.limits.upper[i])
            out[..., i] = np.where(inside, wrapped, out[..., i])
        return out

    def __repr__(self) -> str:
        return (
            f"Arm(source={self.source!r}, frame={self.frame_name!r}, "
            f"task_map={self.kind.value!r}, nq={self.nq}, nv={self.nv}, m={self.m})"
        )
