"""URDF models of the paper's pendula, built with yourdfpy's model classes.

The planar pendulum of eq. (19) has ``n`` revolute joints about z and links of
length ``a_i`` along x. The spatial 2+2 arm of eq. (23) is a planar 2-link pendulum
(joints about z) carrying a second 2-link pendulum whose joints turn about the axis of
link 2, so that the second pendulum moves in the plane perpendicular to link 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yourdfpy as ud

LINK_RADIUS = 0.05  # [m] visual cylinder radius
JOINT_RADIUS = 0.09  # [m] visual sphere radius
TIP_FRAME = "tip"

_LINK_COLOR = ud.Material(name="link", color=ud.Color(rgba=np.array([0.2, 0.45, 0.85, 1.0])))
_JOINT_COLOR = ud.Material(name="joint", color=ud.Color(rgba=np.array([0.9, 0.4, 0.1, 1.0])))


def _origin(xyz: Sequence[float] = (0, 0, 0), rpy: Sequence[float] = (0, 0, 0)) -> np.ndarray:
    """Homogeneous transform from a translation [m] and roll-pitch-yaw angles [rad]."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    transform = np.eye(4)
    transform[:3, :3] = rz @ ry @ rx
    transform[:3, 3] = xyz
    return transform


def _link(name: str, length: float, along: str) -> ud.Link:
    """A link body of ``length`` [m] along its local ``x`` or ``y`` axis, with a joint sphere."""
    if along == "x":
        cyl_origin = _origin((length / 2, 0, 0), (0, np.pi / 2, 0))
    else:
        cyl_origin = _origin((0, length / 2, 0), (-np.pi / 2, 0, 0))
    visuals = [
        ud.Visual(
            name=f"{name}_body",
            origin=cyl_origin,
            geometry=ud.Geometry(cylinder=ud.Cylinder(radius=LINK_RADIUS, length=length)),
            material=_LINK_COLOR,
        ),
        ud.Visual(
            name=f"{name}_joint",
            origin=_origin(),
            geometry=ud.Geometry(sphere=ud.Sphere(radius=JOINT_RADIUS)),
            material=_JOINT_COLOR,
        ),
    ]
    inertial = ud.Inertial(origin=_origin(), mass=1.0, inertia=np.eye(3) * 1e-3)
    return ud.Link(name=name, visuals=visuals, inertial=inertial)


def _revolute(
    name: str, parent: str, child: str, xyz: Sequence[float], axis: Sequence[float]
) -> ud.Joint:
    return ud.Joint(
        name=name,
        type="revolute",
        parent=parent,
        child=child,
        origin=_origin(xyz),
        axis=np.asarray(axis, dtype=float),
        limit=ud.Limit(effort=10.0, velocity=10.0, lower=-np.pi, upper=np.pi),
    )


def _tip(parent: str, xyz: Sequence[float]) -> tuple[ud.Link, ud.Joint]:
    tip_link = ud.Link(
        name=TIP_FRAME,
        visuals=[
            ud.Visual(
                name="tip_marker",
                origin=_origin(),
                geometry=ud.Geometry(sphere=ud.Sphere(radius=0.6 * JOINT_RADIUS)),
                material=_JOINT_COLOR,
            )
        ],
    )
    joint = ud.Joint(
        name="tip_joint", type="fixed", parent=parent, child=TIP_FRAME, origin=_origin(xyz)
    )
    return tip_link, joint


def planar_pendulum(n: int, lengths: Sequence[float] | None = None) -> ud.URDF:
    """Planar n-link pendulum of eq. (19): joints about z, link i of length ``a_i`` [m] along x."""
    if n < 1:
        raise ValueError(f"a pendulum needs at least one link, got n={n}")
    lengths = [1.0] * n if lengths is None else [float(a) for a in lengths]
    if len(lengths) != n:
        raise ValueError(f"got {len(lengths)} link lengths for n={n} links")
    links = [ud.Link(name="base")]
    joints = []
    parent, offset = "base", 0.0
    for i, a in enumerate(lengths, start=1):
        child = f"link{i}"
        links.append(_link(child, a, "x"))
        joints.append(_revolute(f"joint{i}", parent, child, (offset, 0, 0), (0, 0, 1)))
        parent, offset = child, a
    tip_link, tip_joint = _tip(parent, (offset, 0, 0))
    links.append(tip_link)
    joints.append(tip_joint)
    robot = ud.Robot(
        name=f"pend{n}", links=links, joints=joints, materials=[_LINK_COLOR, _JOINT_COLOR]
    )
    return ud.URDF(robot=robot, load_meshes=False)


def arm22(lengths: Sequence[float] = (1.0, 1.0, 1.0, 1.0)) -> ud.URDF:
    """Spatial 2+2 arm of eq. (23), link lengths ``a_1..a_4`` [m].

    Joints 1 and 2 turn about z with links along x; joints 3 and 4 turn about the axis of
    link 2 (its x axis), their links point along the local y axis at zero angle.
    """
    a1, a2, a3, a4 = (float(a) for a in lengths)
    links = [ud.Link(name="base"), _link("link1", a1, "x"), _link("link2", a2, "x")]
    links += [_link("link3", a3, "y"), _link("link4", a4, "y")]
    joints = [
        _revolute("joint1", "base", "link1", (0, 0, 0), (0, 0, 1)),
        _revolute("joint2", "link1", "link2", (a1, 0, 0), (0, 0, 1)),
        _revolute("joint3", "link2", "link3", (a2, 0, 0), (1, 0, 0)),
        _revolute("joint4", "link3", "link4", (0, a3, 0), (1, 0, 0)),
    ]
    tip_link, tip_joint = _tip("link4", (0, a4, 0))
    links.append(tip_link)
    joints.append(tip_joint)
    robot = ud.Robot(
        name="arm22", links=links, joints=joints, materials=[_LINK_COLOR, _JOINT_COLOR]
    )
    return ud.URDF(robot=robot, load_meshes=False)


def write_paper_urdfs(directory: str | Path) -> list[Path]:
    """Write ``pend3.urdf``, ``pend5.urdf`` and ``arm22.urdf`` into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, model in (
        ("pend3", planar_pendulum(3)),
        ("pend5", planar_pendulum(5)),
        ("arm22", arm22()),
    ):
        path = directory / f"{name}.urdf"
        model.write_xml_file(str(path))
        written.append(path)
    return written
