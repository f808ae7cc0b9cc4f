"""Scores of a pose arm (panda, fingers locked) use all six weighted task rows."""

import numpy as np
import pinocchio as pin

from rik_pin.loops import tool_loop
from rik_pin.scores import Score, directional_score, jacobian_svd, scores_at
from rik_pin.solver import sample_entry_configurations


def test_pose_scores_use_the_six_weighted_task_rows(panda):
    loop = tool_loop(panda, "line", delta=(0.1, 0.0, 0.0))
    rng = np.random.default_rng(3)
    entries = sample_entry_configurations(panda, loop.start, 4, rng).configurations
    J = panda.jacobian_batch(entries)
    assert J.shape == (4, 6, 7)
    data = panda.model.createData()
    J6 = pin.computeFrameJacobian(
        panda.model, data, entries[0], panda.frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    np.testing.assert_allclose(J[0, :3], J6[:3])
    np.testing.assert_allclose(J[0, 3:], panda.orientation_weight * J6[3:])
    b = np.zeros(6)
    b[:3] = loop.position.directions[0]
    direct = np.linalg.norm(np.linalg.pinv(J) @ b, axis=1)
    np.testing.assert_allclose(directional_score(jacobian_svd(J), b), direct, rtol=1e-10)
    # the loop's own e4 column is this directional score (one straight run, weight 1)
    e4 = scores_at(panda, loop, entries)[:, Score.E4.column]
    np.testing.assert_allclose(e4, direct, rtol=1e-10)
