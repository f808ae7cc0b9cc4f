"""The kinematic chain that moves a tool frame, and which frames can be tools.

A robot model may carry more than the arm: a second arm, a head, a mobile base, gripper
fingers. For repeatable IK the arm is the chain of joints from the root to the tool frame;
:func:`off_chain_joints` lists the others (to lock with Pinocchio's reduced model), and
:func:`tool_frame_candidates` names the tips of the longest chains when no tool frame is
known. :func:`frame_moves` tells a frame that the joints move (a non-zero Jacobian) from a
fixed sensor frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .limits import JointLimits

#: Joint models whose configuration is a free or planar base (locked for a fixed base).
BASE_JOINTS = ("JointModelFreeFlyer", "JointModelPlanar")


#: Frame types by preference when several frames share a name (a link and its joint).
_TYPE_ORDER = (pin.FrameType.OP_FRAME, pin.FrameType.BODY, pin.FrameType.FIXED_JOINT)


def frame_index(model: pin.Model, name: str) -> int:
    """Index of the frame called ``name``: an operational frame, else a body, else any.

    Raises:
        KeyError: no frame has that name.
    """
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    if not matches:
        raise KeyError(name)
    for kind in _TYPE_ORDER:
        typed = [i for i in matches if model.frames[i].type == kind]
        if typed:
            return typed[0]
    return matches[0]


def _ancestors(model: pin.Model, joint: int) -> list[int]:
    """Ids of the joint and its ancestors up to the root's first joint (root first)."""
    chain = []
    while joint > 0:
        chain.append(joint)
        joint = int(model.parents[joint])
    return chain[::-1]


def chain_joints(model: pin.Model, frame_id: int) -> list[int]:
    """Ids of the joints from the root to the frame's parent joint (root first)."""
    return _ancestors(model, int(model.frames[frame_id].parentJoint))


def off_chain_joints(model: pin.Model, frame_id: int) -> tuple[list[str], list[str]]:
    """(joints not on the chain to the frame, base joints on it) by name: both to lock."""
    on_chain = set(chain_joints(model, frame_id))
    off = [model.names[j] for j in range(1, model.njoints) if j not in on_chain]
    bases = [model.names[j] for j in sorted(on_chain) if model.joints[j].shortname() in BASE_JOINTS]
    return off, bases


def _movable_depth(model: pin.Model, joint: int) -> int:
    """Joints from the root to ``joint``, base joints not counted."""
    chain = _ancestors(model, joint)
    return sum(model.joints[j].shortname() not in BASE_JOINTS for j in chain)


#: Name parts that mark a tool frame, most telling first.
TOOL_WORDS = ("tcp", "tool", "eef", "end_effector", "endpoint", "ee", "gripper", "hand", "tip")

#: A branch shorter than this [m] below a branching joint (summed joint offsets) is a
#: gripper's or a hand's fingers: the tool is on the joint it branches from.
FINGER_LENGTH = 0.3


def _children(model: pin.Model) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        out[int(model.parents[j])].append(j)
    return out


def _tool_joint(model: pin.Model, leaf: int, children: dict[int, list[int]]) -> int:
    """The joint a leaf's tool sits on: the leaf, or the joint its short finger branch leaves."""
    joint, length = leaf, 0.0
    while True:
        parent = int(model.parents[joint])
        length += float(np.linalg.norm(model.jointPlacements[joint].translation))
        if parent <= 0:
            return leaf
        if len(children[parent]) > 1:
            return parent if length < FINGER_LENGTH else leaf
        joint = parent


def _tool_frame_on(model: pin.Model, joint: int) -> str | None:
    frames = [
        f.name
        for f in model.frames
        if int(f.parentJoint) == joint and f.type != pin.FrameType.JOINT
    ]
    for word in TOOL_WORDS:
        named = [f for f in frames if word in f.lower()]
        if named:
            return named[-1]
    return frames[-1] if frames else None


def tool_frame_candidates(model: pin.Model) -> list[str]:
    """Tool frames at the tips of the longest chains, one per arm.

    Leaves of the greatest depth count; a leaf on a short finger branch (a gripper's or a
    hand's fingers) counts as the joint the fingers branch from. On that joint the frame
    whose name looks most like a tool (``tcp``, ``tool``, ``eef``, ... ``hand``, ``tip``)
    is taken, else the last one. For a two-armed robot these are both hands.
    """
    children = _children(model)
    leaves = [j for j in range(1, model.njoints) if not children[j]]
    if not leaves:
        return []
    depths = {j: _movable_depth(model, j) for j in leaves}
    deepest = max(depths.values())
    tips = sorted({_tool_joint(model, j, children) for j in leaves if depths[j] == deepest})
    return [f for f in (_tool_frame_on(model, j) for j in tips) if f is not None]


def frame_moves(model: pin.Model, frame_id: int, samples: int = 4, seed: int = 0) -> bool:
    """Whether the frame's Jacobian is non-zero at any of a few random configurations."""
    data = model.createData()
    rng = np.random.default_rng(seed)
    limits = JointLimits.from_model(model)
    low, high = limits.sampling_box()
    for _ in range(samples):
        q = pin.neutral(model)
        q[limits.q_index] = rng.uniform(low, high)
        J = pin.computeFrameJacobian(
            model, data, q, frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )
        if np.abs(J).max() > 1e-12:
            return True
    return False
