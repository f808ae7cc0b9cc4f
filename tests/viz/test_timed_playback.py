"""Playback in real time along timed cycles: which cycles play, their labels, the frames."""

import meshcat
import numpy as np
import pytest
import umsgpack

from rik_pin.errors import DimensionError, InvalidOptionError
from rik_pin.solver import QLoop
from rik_pin.timing import time_candidates
from rik_pin.viz import (
    NoConvergedLoopError,
    PlaybackOptions,
    RecordingWindow,
    build_scene,
    playback_entries,
    timed_configurations,
    timed_playback_entries,
    write_html,
)


@pytest.fixture(scope="module")
def timed_pend3(pend3_loops):
    arm, loop, loops = pend3_loops
    return arm, loop, loops, time_candidates(arm, loop, loops)


def test_default_timed_entries_are_the_fastest_and_slowest(timed_pend3):
    _, _, loops, times = timed_pend3
    entries, cycles = timed_playback_entries(loops, times)
    assert [label.split(":")[0] for label, _ in entries] == ["fastest", "slowest"]
    assert entries[0][1] is loops[times.fastest] and cycles[0] is times.loops[times.fastest]
    fast = loops[times.fastest]
    assert entries[0][0] == (
        f"fastest: L = {fast.length_deg:.1f} deg, T = {cycles[0].duration:.3f} s"
    )
    assert cycles[0].duration < cycles[1].duration


def test_chosen_entries_must_be_timed(timed_pend3):
    _, loop, loops, times = timed_pend3
    entries, cycles = timed_playback_entries(loops, times, [3, 1])
    assert [label.split(":")[0] for label, _ in entries] == ["candidate 3", "candidate 1"]
    assert cycles == [times.loops[3], times.loops[1]]
    untimed = [QLoop.rejected(loop, loops[0].q0, "for the test"), *loops[1:]]
    partial = time_candidates(timed_pend3[0], loop, untimed)
    with pytest.raises(InvalidOptionError, match="candidate 0 has no timed cycle"):
        timed_playback_entries(untimed, partial, [0])
    nothing = time_candidates(timed_pend3[0], loop, untimed[:1])
    with pytest.raises(NoConvergedLoopError):
        timed_playback_entries(untimed[:1], nothing)


def test_the_animation_runs_in_real_time_and_the_faster_arm_waits(timed_pend3):
    arm, loop, loops, times = timed_pend3
    entries, cycles = timed_playback_entries(loops, times)
    window = RecordingWindow()
    options = PlaybackOptions(fps=50)
    info = build_scene(meshcat.Visualizer(window=window), arm, loop, entries, options, cycles)
    slowest = max(c.duration for c in cycles)
    assert info.frames == int(np.ceil(slowest * 50))
    commands = [umsgpack.unpackb(c) for c in window.commands]
    animation = next(c for c in commands if c["type"] == "set_animation")
    assert {len(a["clip"]["tracks"][0]["keys"]) for a in animation["animations"]} == {
        info.frames + 1
    }
    assert {a["clip"]["fps"] for a in animation["animations"]} == {50}
    # each copy follows its own clock: at t = 0 and from its T on it is at its entry
    fast = cycles[0]
    t = np.array([0.0, fast.duration, fast.duration + 0.1, slowest])
    q = timed_configurations(arm, fast, t)
    for row in q:
        assert arm.distance(row, entries[0][1].q0) < 1e-9
    halfway = timed_configurations(arm, fast, np.array([0.5 * fast.duration]))[0]
    assert arm.distance(halfway, entries[0][1].q0) > 1e-3


def test_one_cycle_per_entry(timed_pend3):
    arm, loop, loops, times = timed_pend3
    entries, cycles = timed_playback_entries(loops, times)
    with pytest.raises(DimensionError, match="1 timed cycles for 2 playback entries"):
        build_scene(
            meshcat.Visualizer(window=RecordingWindow()), arm, loop, entries, timed=cycles[:1]
        )


def test_offline_page_of_timed_cycles(timed_pend3, tmp_path):
    arm, loop, loops, times = timed_pend3
    entries, cycles = timed_playback_entries(loops, times)
    page = write_html(tmp_path / "timed.html", arm, loop, entries, timed=cycles).read_text()
    untimed = write_html(tmp_path / "even.html", arm, loop, playback_entries(loops)).read_text()
    assert "new MeshCat.Viewer" in page and page != untimed
