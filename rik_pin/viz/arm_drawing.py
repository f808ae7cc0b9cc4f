"""The arm in the meshcat scene: its URDF visuals or a stick figure, and their keyframes.

An arm with visual geometry is drawn through Pinocchio's ``MeshcatVisualizer``; one without
is drawn as a stick figure (a cylinder per link between joint origins, a sphere per joint).
The animation keys every drawn node's world transform at every frame, from forward
kinematics on a ``pin.Data`` of the playback's own (never the arm's).
"""

from __future__ import annotations

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer
from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

from ..kinematics import Arm
from .shapes import JOINT_COLOR, STICK_COLOR, cylinder_between


def drawn_visual_model(arm: Arm) -> pin.GeometryModel | None:
    """The arm's visual geometry, or ``None`` when it has none (draw a stick figure)."""
    visual = arm.visual_model
    return visual if visual is not None and visual.ngeoms else None


def stick_parts(arm: Arm) -> list[tuple[int, np.ndarray]]:
    """(joint index, offset [m] of the next joint or the tip in that joint's frame) per link."""
    model = arm.model
    children: dict[int, list[np.ndarray]] = {j: [] for j in range(1, model.njoints)}
    for j in range(2, model.njoints):
        children[model.parents[j]].append(model.jointPlacements[j].translation)
    frame = model.frames[arm.frame_id]
    if frame.parentJoint > 0:
        children[frame.parentJoint].append(frame.placement.translation)
    return [(j, offset) for j, offsets in children.items() for offset in offsets]


def draw_arm(
    base: meshcat.Visualizer, arm: Arm, visual_model: pin.GeometryModel | None, group: str
) -> list[str]:
    """Add the arm's geometry under ``base`` (node ``group``); returns the nodes it moves."""
    if visual_model is not None:
        viz = MeshcatVisualizer(arm.model, None, visual_model)
        viz.initViewer(viewer=base)
        viz.loadViewerModel(rootNodeName="robot")
        return [f"{group}/robot/visuals/{g.name}" for g in visual_model.geometryObjects]
    nodes = []
    for index, (_, offset) in enumerate(stick_parts(arm)):
        node = base[f"robot/stick/link{index}"]
        node["body"].set_object(
            mg.Cylinder(max(np.linalg.norm(offset), 1e-3), 0.02),
            mg.MeshPhongMaterial(color=STICK_COLOR),
        )
        node["body"].set_transform(cylinder_between(offset))
        node["joint"].set_object(mg.Sphere(0.05), mg.MeshPhongMaterial(color=JOINT_COLOR))
        nodes.append(f"{group}/robot/stick/link{index}")
    return nodes


def animate_arm(
    animation: Animation,
    vis: meshcat.Visualizer,
    arm: Arm,
    visual_model: pin.GeometryModel | None,
    group: str,
    configurations: np.ndarray,
) -> None:
    """Key the transform of every node :func:`draw_arm` made at every frame (one q each)."""
    model = arm.model
    data = model.createData()  # the playback's own: the arm's data is private to it
    if visual_model is not None:
        visual_data = visual_model.createData()
        for frame, q in enumerate(configurations):
            with animation.at_frame(vis, frame) as keyed:
                pin.forwardKinematics(model, data, q)
                pin.updateGeometryPlacements(model, data, visual_model, visual_data)
                for index, geometry in enumerate(visual_model.geometryObjects):
                    placement = applyScalingOnHomegeneousTransform(
                        visual_data.oMg[index].homogeneous, geometry.meshScale
                    )
                    keyed[f"{group}/robot/visuals/{geometry.name}"].set_transform(placement)
        return
    joints = [joint for joint, _ in stick_parts(arm)]
    for frame, q in enumerate(configurations):
        with animation.at_frame(vis, frame) as keyed:
            pin.forwardKinematics(model, data, q)
            for index, joint in enumerate(joints):
                keyed[f"{group}/robot/stick/link{index}"].set_transform(data.oMi[joint].homogeneous)
