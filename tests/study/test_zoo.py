"""Any arm out of the box: every fixed-base manipulator of example-robot-data runs its default
task, or is refused with an error that names --frame (or the redundancy it lacks).

The default task of an arm without a paper task is a 10 cm square in the tool's x-y plane
at its start posture, shrunk until reachable; at least the README's count of 10 sampled
entries converges (8 or more). Continuation (``BandOptions.continuation``, on by default)
recovers none of the loops that stop: they all stop at joint limits that the arm meets
along the loop from its entry whichever way the loop is walked (measured: also 0 of the 50
such stops among 50 entries per arm), the same counts as with continuation off.
"""

import numpy as np
import pytest

import rik_pin as rk
from rik_pin.errors import RedundancyError, ToolFrameError
from rik_pin.job import default_loop
from rik_pin.solver import BandOptions, StopReason

#: (robot, tool frame or None for its default).
ARMS = [
    *[(name, None) for name in ("ur3", "ur5", "ur10", "ur3_gripper", "ur5_limited")],
    *[(name, None) for name in ("panda", "panda_collision", "kinova", "z1", "so100", "so101")],
    *[(name, None) for name in ("xarm7", "talos_arm", "bravo7_no_ee", "bravo7_gripper")],
    *[(name, None) for name in ("falcon_bravo7_no_ee", "bluevolta_bravo7_gripper")],
    ("baxter", "left_gripper"),
    ("baxter", "right_gripper"),
    ("tiago", "arm_tool_link"),
]

#: Converged of 10 where the README's table says fewer than 10 (continuation on or off).
FEWER = {
    ("panda", None): 9,
    ("bravo7_gripper", None): 9,
    ("bluevolta_bravo7_gripper", None): 9,
    ("baxter", "left_gripper"): 8,
    ("baxter", "right_gripper"): 8,
}


@pytest.mark.parametrize(("name", "frame"), ARMS)
def test_default_task_converges_from_most_entries(name, frame):
    arm = rk.load_robot(name, frame=frame)
    loop = default_loop(arm)
    entries = rk.sample_entry_configurations(arm, loop.start, 10, np.random.default_rng(0))
    loops = rk.solve_all(arm, loop, entries.configurations)
    converged = sum(result.converged for result in loops)
    assert converged >= FEWER.get((name, frame), 10), [r.message for r in loops if not r.converged]
    for result in loops:
        if result.converged:
            np.testing.assert_array_equal(result.q[0], result.q[-1])
        elif result.status in (StopReason.NEWTON_FAILED, StopReason.JOINT_LIMITS):
            assert "continuation from s=" in result.message  # tried before giving up
    off = rk.solve_all(arm, loop, entries.configurations, BandOptions(continuation=0))
    recovered = sum(a.converged and not b.converged for a, b in zip(loops, off, strict=True))
    assert recovered == 0  # the README's count


@pytest.mark.parametrize("name", ["baxter", "tiago", "tiago_dual"])
def test_robots_with_several_or_hidden_arms_ask_for_a_frame(name):
    with pytest.raises(ToolFrameError, match="--frame") as raised:
        rk.load_robot(name)
    assert raised.value.candidates


@pytest.mark.parametrize("name", ["asr_twodof", "double_pendulum", "finger_edu"])
def test_arms_without_redundancy_are_refused(name):
    with pytest.raises(RedundancyError, match="redundancy"):
        rk.load_robot(name)
