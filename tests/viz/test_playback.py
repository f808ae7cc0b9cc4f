"""Playback without a browser: which loops play, the recorded scene, the offline page."""

import base64
import re

import meshcat
import numpy as np
import pytest
import umsgpack

from rik_pin.errors import InvalidOptionError, RikError
from rik_pin.solver import QLoop
from rik_pin.viz import (
    NoConvergedLoopError,
    PlaybackOptions,
    RecordingWindow,
    UnknownCandidateError,
    band_configurations,
    build_scene,
    playback_entries,
    write_html,
)
from rik_pin.viz.arm_drawing import stick_parts
from rik_pin.viz.shapes import as_3d, cylinder_between


def rejected(loop, q0):
    return QLoop.rejected(loop, q0, "entry rejected for the test")


# --- which loops play -----------------------------------------------------------------------


def test_default_entries_are_the_shortest_and_longest(pend3_loops):
    _, _, loops = pend3_loops
    entries = playback_entries(loops)
    lengths = [q.length_rad for q in loops if q.converged]
    assert [label.split(":")[0] for label, _ in entries] == ["shortest", "longest"]
    assert entries[0][1].length_rad == min(lengths)
    assert entries[1][1].length_rad == max(lengths)
    assert entries[0][0] == f"shortest: L = {entries[0][1].length_deg:.1f} deg"


def test_unconverged_loops_are_never_the_default(pend3_loops):
    _, loop, loops = pend3_loops
    mixed = [rejected(loop, loops[0].q0), loops[3], rejected(loop, loops[1].q0)]
    entries = playback_entries(mixed)
    assert len(entries) == 1  # one converged loop: shortest and longest are the same
    assert entries[0][0].startswith("shortest:") and entries[0][1] is loops[3]


def test_chosen_indices_play_in_order(pend3_loops):
    _, _, loops = pend3_loops
    entries = playback_entries(loops, [4, 0, 4])
    assert [label.split(":")[0] for label, _ in entries] == ["candidate 4", "candidate 0"] + [
        "candidate 4"
    ]
    assert entries[1][1] is loops[0]


def test_no_converged_loop_is_a_rik_error_naming_the_valid_indices(pend3_loops):
    _, loop, loops = pend3_loops
    failed = [rejected(loop, q.q0) for q in loops[:3]]
    with pytest.raises(NoConvergedLoopError) as caught:
        playback_entries(failed)
    assert isinstance(caught.value, RikError) and isinstance(caught.value, ValueError)
    assert "no converged loop" in str(caught.value) and "valid indices: 0..2" in str(caught.value)
    assert playback_entries(failed, [2])[0][0].startswith("candidate 2: L = nan")


def test_no_candidates_at_all(pend3_loops):
    with pytest.raises(NoConvergedLoopError, match="there are no candidates"):
        playback_entries([])
    with pytest.raises(UnknownCandidateError, match=r"valid indices: none \(there are no candid"):
        playback_entries([], [0])


@pytest.mark.parametrize("index", [12, -1, 100])
def test_bad_index_is_a_rik_error_naming_the_valid_range(pend3_loops, index):
    _, _, loops = pend3_loops
    with pytest.raises(UnknownCandidateError) as caught:
        playback_entries(loops, [0, index])
    error = caught.value
    assert isinstance(error, RikError) and isinstance(error, IndexError)
    assert isinstance(error, InvalidOptionError)
    assert str(error) == f"candidate {index} does not exist; valid indices: 0..11"
    assert (error.index, error.count) == (index, 12)


def test_empty_choice_is_refused(pend3_loops):
    _, _, loops = pend3_loops
    with pytest.raises(InvalidOptionError, match=r"choose at least one index in 0\.\.11"):
        playback_entries(loops, [])


def test_playback_errors_pickle_with_their_fields():
    import pickle

    error = pickle.loads(pickle.dumps(UnknownCandidateError(7, 3)))
    assert str(error) == "candidate 7 does not exist; valid indices: 0..2"
    assert (error.index, error.count) == (7, 3)


# --- the scene ------------------------------------------------------------------------------


def test_band_configurations_interpolate_the_nodes(pend3_loops):
    arm, _, loops = pend3_loops
    result = loops[0]
    np.testing.assert_allclose(band_configurations(arm, result, result.s), result.q, atol=1e-12)
    mid = 0.5 * (result.s[0] + result.s[1])
    np.testing.assert_allclose(
        band_configurations(arm, result, [mid])[0], 0.5 * (result.q[0] + result.q[1])
    )
    # outside [0, s_max] the ends are held
    ends = band_configurations(arm, result, [-1.0, result.s[-1] + 1.0])
    np.testing.assert_allclose(ends, [result.q[0], result.q[-1]], atol=1e-12)


def test_band_configurations_track_the_loop(pend3_loops):
    arm, loop, loops = pend3_loops
    s = np.linspace(0.0, loop.s_max, 301)
    for result in loops:
        if result.converged:
            tips = arm.fk_batch(band_configurations(arm, result, s))
            assert np.max(np.linalg.norm(tips - loop.point(s), axis=1)) <= 1e-3 + 1e-9


def recorded(arm, loop, entries, options=PlaybackOptions()):  # noqa: B008
    window = RecordingWindow()
    info = build_scene(meshcat.Visualizer(window=window), arm, loop, entries, options)
    return info, [umsgpack.unpackb(c) for c in window.commands]


def test_play_speed_is_even_in_s_and_equal_for_both_loops(pend3_loops):
    arm, loop, loops = pend3_loops
    info, commands = recorded(arm, loop, playback_entries(loops), PlaybackOptions(40))
    assert info.frames == round(40 * loop.s_max)
    assert info.groups == ("rik/shortest", "rik/longest")
    assert abs(info.offsets[0, 1] - info.offsets[1, 1]) > 0  # side by side
    animation = [c for c in commands if c["type"] == "set_animation"]
    assert len(animation) == 1 and animation[0]["options"]["repetitions"] == float("inf")
    tracks = animation[0]["animations"]
    assert {len(a["clip"]["tracks"][0]["keys"]) for a in tracks} == {info.frames + 1}
    assert {a["clip"]["fps"] for a in tracks} == {30}
    # every moved node of both copies is keyed
    keyed = {a["path"] for a in tracks}
    for group, nodes in zip(info.groups, info.robot_nodes, strict=True):
        assert nodes and all(f"/meshcat/{node}" in keyed for node in nodes), (group, keyed)


def test_short_loops_still_get_two_frames(pend3_loops):
    arm, loop, loops = pend3_loops
    info, _ = recorded(arm, loop, playback_entries(loops), PlaybackOptions(frames_per_meter=0.1))
    assert info.frames == 2


def test_spacing_option_and_labels(pend3_loops):
    arm, loop, loops = pend3_loops
    entries = playback_entries(loops, [0, 1, 2])
    info, commands = recorded(arm, loop, entries, PlaybackOptions(spacing=2.0, repetitions=3))
    np.testing.assert_allclose(info.offsets[:, 1], [-2.0, 0.0, 2.0])
    paths = {c["path"] for c in commands if c["type"] == "set_object"}
    for name in ("candidate_0", "candidate_1", "candidate_2"):
        for part in ("x_loop", "tip_path", "label"):
            assert f"/meshcat/rik/{name}/{part}" in paths
    animation = next(c for c in commands if c["type"] == "set_animation")
    assert animation["options"]["repetitions"] == 3


def test_the_drawn_x_loop_is_the_loop(pend3_loops):
    arm, loop, loops = pend3_loops
    _, commands = recorded(arm, loop, playback_entries(loops), PlaybackOptions(path_samples=50))
    dots = next(c for c in commands if c["path"] == "/meshcat/rik/shortest/x_loop")
    position = dots["object"]["geometries"][0]["data"]["attributes"]["position"]
    points = np.frombuffer(position["array"].data, dtype=np.float32).reshape(-1, 3)
    expected = as_3d(loop.point(np.linspace(0.0, loop.s_max, 50)))
    np.testing.assert_allclose(points, expected, atol=1e-6)


def test_stick_figure_parts_follow_the_joints(pend3):
    parts = stick_parts(pend3)
    assert [joint for joint, _ in parts] == [1, 2, 3]  # two links to the next joint, one to the tip
    for _, offset in parts:
        assert np.linalg.norm(offset) == pytest.approx(1.0)  # unit links


def test_cylinder_between_reaches_the_offset():
    offset = np.array([0.3, -0.4, 1.2])
    transform = cylinder_between(offset)
    np.testing.assert_allclose(transform[:3, :3] @ transform[:3, :3].T, np.eye(3), atol=1e-12)
    # meshcat's cylinder runs along its y axis, centred: its ends are at -+ length / 2
    length = np.linalg.norm(offset)
    tip = transform[:3, :3] @ [0.0, length / 2, 0.0] + transform[:3, 3]
    np.testing.assert_allclose(tip, offset, atol=1e-12)
    np.testing.assert_array_equal(cylinder_between(np.zeros(3)), np.eye(4))


# --- the offline page -----------------------------------------------------------------------


def test_offline_page_is_self_contained(pend3_loops, tmp_path):
    arm, loop, loops = pend3_loops
    path = write_html(tmp_path / "sub" / "playback.html", arm, loop, playback_entries(loops))
    text = path.read_text()
    assert text.startswith("<!DOCTYPE html>") and "new MeshCat.Viewer" in text
    assert not re.search(r"<script[^>]+src=", text)  # the viewer script is inlined
    assert not re.search(r"""(src|href)=["']?https?://""", text)
    listed = re.search(r"const COMMANDS = \[\n(.*?)\n\];", text, re.S)
    assert listed is not None
    commands = re.findall(r'"([^"]+)"', listed.group(1))
    decoded = [umsgpack.unpackb(base64.b64decode(c)) for c in commands]
    assert sum(c["type"] == "set_animation" for c in decoded) == 1
    assert any(c["path"] == "/meshcat/rik/longest/tip_path" for c in decoded)
    assert [p.name for p in path.parent.iterdir()] == ["playback.html"]  # written atomically
