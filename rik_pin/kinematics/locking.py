"""Locking joints out of a model, and reading a URDF's geometry reduced the same way.

A locked joint is fixed at a value (its neutral value unless given) by Pinocchio's reduced
model (``pin.buildReducedModel``). :func:`lock_joints` validates the locks and reduces the
model; :func:`reduced_geometry` reads a URDF's visual or collision geometry and reduces it
with the same locks, so that it matches the locked arm's model. The loaders lock once, at
load; the :class:`~.arm.Arm` reads its geometry with :func:`reduced_geometry` only when
something draws it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import JointValueError, UnknownChoiceError

#: Joints to lock: names (locked at their neutral value) or name -> value [rad or m]
#: (None: neutral; a continuous joint's value is its angle).
Lock = Sequence[str] | Mapping[str, float | None]


def lock_values(lock: Lock) -> dict[str, float | None]:
    """Joints to lock as name -> value (None: neutral), from names or a mapping."""
    return dict(lock) if isinstance(lock, Mapping) else dict.fromkeys(lock)


def lock_reference(model: pin.Model, lock: Lock) -> tuple[list[int], np.ndarray, dict[str, float]]:
    """The joint ids to lock, the configuration they are locked at, and the record of locks.

    The record maps each locked joint to its value [rad or m], a continuous joint to its
    angle, so that locking by the record gives the same model again.

    Raises:
        UnknownChoiceError: a joint is not in the model, or a joint locked at a value is
            neither one-dof nor continuous.
        JointValueError: a value is not finite or outside the joint's limits.
    """
    names = list(model.names)[1:]
    reference = pin.neutral(model)
    ids: list[int] = []
    locked: dict[str, float] = {}
    for name, value in lock_values(lock).items():
        if name not in names:
            raise UnknownChoiceError("joint to lock", name, names)
        joint_id = model.getJointId(name)
        joint = model.joints[joint_id]
        i = joint.idx_q
        continuous = joint.nq == 2 and joint.nv == 1  # (cos, sin) of its angle
        if value is not None:
            if not np.isfinite(value):
                raise JointValueError(f"joint {name!r} cannot be locked at {value}: not finite")
            if continuous:
                reference[i : i + 2] = np.cos(float(value)), np.sin(float(value))
            elif joint.nq == 1:
                low, high = model.lowerPositionLimit[i], model.upperPositionLimit[i]
                if not low <= value <= high:
                    raise JointValueError(
                        f"joint {name!r} cannot be locked at {value:g}: outside its limits "
                        f"[{low:g}, {high:g}]"
                    )
                reference[i] = float(value)
            else:
                raise UnknownChoiceError(
                    "joint to lock at a value (one-dof or continuous joints only)", name, names
                )
        locked[name] = (
            float(np.arctan2(reference[i + 1], reference[i])) if continuous else float(reference[i])
        )
        ids.append(joint_id)
    return ids, reference, locked


def lock_joints(model: pin.Model, lock: Lock) -> tuple[pin.Model, dict[str, float]]:
    """Pinocchio's reduced model with the ``lock`` joints fixed, and the record of locks.

    Raises:
        UnknownChoiceError, JointValueError: as :func:`lock_reference`.
    """
    if not lock:
        return model, {}
    ids, reference, locked = lock_reference(model, lock)
    return pin.buildReducedModel(model, ids, reference), locked


def reduced_geometry(
    urdf_file: str,
    package_dirs: Sequence[str],
    locked: Mapping[str, float],
    kind: pin.GeometryType,
) -> pin.GeometryModel | None:
    """A URDF's geometry of ``kind`` (its meshes parsed), with the ``locked`` joints reduced.

    Args:
        urdf_file: the URDF file.
        package_dirs: folders of ``package://`` paths (none: the URDF's folder).
        locked: locked joints and their values, as recorded by :func:`lock_reference`.
        kind: ``pin.GeometryType.VISUAL`` or ``COLLISION``.

    Returns:
        The geometry, or None when the file or its meshes cannot be read (the playback then
        draws sticks).
    """
    dirs = [str(d) for d in package_dirs] or [str(Path(urdf_file).parent)]
    try:
        model = pin.buildModelFromUrdf(urdf_file)
        geometry = pin.buildGeomFromUrdf(model, urdf_file, kind, package_dirs=dirs)
    except (RuntimeError, ValueError):
        return None
    if not locked:
        return geometry
    ids, reference, _ = lock_reference(model, dict(locked))
    _, reduced = pin.buildReducedModel(model, geometry, ids, reference)
    return reduced
