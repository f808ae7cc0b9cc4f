"""An independent model of an arm's exact collision meshes, for the collision tests."""

import coal
import numpy as np
import pinocchio as pin


class MeshOracle:
    """The URDF's collision meshes on the full model, with the tested pairs, by object name."""

    def __init__(self, arm, model):
        self.arm = arm
        self.full = pin.buildModelFromUrdf(arm.urdf_file)
        dirs = list(arm.package_dirs)
        self.geometry = pin.buildGeomFromUrdf(
            self.full, arm.urdf_file, pin.GeometryType.COLLISION, package_dirs=dirs
        )
        names = [o.name for o in model.geometry.geometryObjects]
        for p in model.geometry.collisionPairs:
            a = self.geometry.getGeometryId(names[p.first])
            b = self.geometry.getGeometryId(names[p.second])
            self.geometry.addCollisionPair(pin.CollisionPair(a, b))
        assert len(self.geometry.collisionPairs) == model.pair_count
        shapes = [o.geometry for o in self.geometry.geometryObjects]
        assert not any(isinstance(shape, coal.ConvexBase) for shape in shapes)  # no hulls
        self.data = self.full.createData()
        self.geometry_data = pin.GeometryData(self.geometry)

    def full_q(self, q):
        arm, full = self.arm, self.full
        q_full = pin.neutral(full)
        for name in arm.joint_names:
            joint = full.joints[full.getJointId(name)]
            mine = arm.model.joints[arm.model.getJointId(name)]
            q_full[joint.idx_q : joint.idx_q + joint.nq] = q[mine.idx_q : mine.idx_q + mine.nq]
        for name, value in arm.locked.items():
            q_full[full.joints[full.getJointId(name)].idx_q] = value
        return q_full

    def distances(self, q) -> np.ndarray:
        """Every tested pair's mesh distance [m] at q (the arm's configuration)."""
        q_full = self.full_q(q)
        pin.computeDistances(self.full, self.data, self.geometry, self.geometry_data, q_full)
        return np.array([r.min_distance for r in self.geometry_data.distanceResults])
