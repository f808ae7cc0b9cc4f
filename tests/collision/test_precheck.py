"""The pre-check of entries at q0 and q_m."""

import numpy as np

from rik_pin import StopReason, line
from rik_pin.collision import CollisionOptions, precheck_entries


def test_entries_colliding_at_q0_or_q_m_are_rejected(panda_collisions, ready, folded):
    entries = np.array([ready, folded, ready, ready])
    q_m = np.array([ready, ready, folded, np.full(len(ready), np.nan)])
    check = precheck_entries(panda_collisions, entries, q_m)
    assert check.colliding.tolist() == [False, True, True, False]
    assert check.where == ("", "q0", "q_m", "")
    assert check.rejected == 2 and check.free.tolist() == [0, 3]
    assert check.pairs[0] is None and check.pairs[1] is not None
    assert check.distances[1] <= 0 < check.distances[0]
    assert check.distances[3] == check.distances[0]  # a failed q_m (NaN) is skipped
    assert "collide at q0" in check.reason(1) and check.reason(0) == ""
    loop = line(start=[0.3, 0.0, 0.5], delta=[0.1, 0.0, 0.0])
    rejected = check.rejected_loop(loop, entries[1], 1)
    assert rejected.status is StopReason.COLLISION and not rejected.converged
    assert rejected.message == check.reason(1) and np.array_equal(rejected.q0, folded)


def test_without_q_m_only_q0_is_checked(panda_collisions, ready, folded):
    check = precheck_entries(panda_collisions, np.array([ready, folded]))
    assert check.colliding.tolist() == [False, True]
    strict = precheck_entries(
        panda_collisions, np.array([ready]), options=CollisionOptions(margin=1)
    )
    assert strict.colliding.tolist() == [True]
