"""``--check-collisions`` on the command line: option checks before solving, the panda in
the example work cell, and the results file's collision record."""

import math
import re

import numpy as np
import pytest

from rik_pin.cli.collisions import collision_playback
from rik_pin.cli.solve import main
from rik_pin.job import JobResult
from rik_pin.solver import StopReason
from rik_pin.viz import PlaybackOptions, playback_entries


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--obstacles", "examples/table.yaml"], "--obstacles need --check-collisions"),
        (["--srdf", "x.srdf", "--collision-step", "0.02"], "--srdf and --collision-step need"),
        (["--check-collisions", "--collision-step", "0"], "--collision-step must be a finite"),
        (["--check-collisions", "--collision-step", "nan"], "--collision-step must be a finite"),
        (["--check-collisions", "--collision-margin", "-1"], "--collision-margin must be"),
        (["--check-collisions", "--obstacles", "none.yaml"], "scene file not found: 'none.yaml'"),
        (["--check-collisions", "--srdf", "none.srdf"], "SRDF file not found: 'none.srdf'"),
        (["--check-collisions", "--srdf", "a", "--no-srdf"], "--srdf and --no-srdf exclude"),
    ],
)
def test_bad_collision_options_fail_before_solving(argv, message, capsys, monkeypatch, root):
    monkeypatch.chdir(root)
    assert main(["--robot", "panda", "--samples", "3", "--quiet", *argv]) == 2
    captured = capsys.readouterr()
    assert message in captured.err
    assert "entry configurations" not in captured.out  # nothing was sampled or solved


def test_a_bad_scene_entry_is_named(tmp_path, capsys, monkeypatch, root):
    scene = tmp_path / "cell.yaml"
    scene.write_text("obstacles:\n  - {name: post, shape: cone, radius: 1, position: [0, 0, 0]}\n")
    assert main(["--robot", "panda", "--check-collisions", "--obstacles", str(scene)]) == 2
    assert "obstacle 0 ('post'): unknown shape 'cone'" in capsys.readouterr().err


def test_panda_in_the_work_cell_ranks_only_collision_free_loops(
    tmp_path, capsys, monkeypatch, root
):
    monkeypatch.chdir(root)
    out = tmp_path / "run.npz"
    argv = ["--robot", "panda", "--check-collisions", "--obstacles", "examples/table.yaml"]
    assert main([*argv, "--samples", "40", "--quiet", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    header = (
        r"^rank\s+cand\s+L \[deg\]\s+T \[s\]\s+binds\s+max err \[m\]\s+nodes\s+clear \[m\]"
        r"\s+status$"
    )
    assert re.search(header, text, re.M)
    pre = re.search(r"pre-check at q0 and q_m: (\d+) of 40 entries collide", text)
    assert pre is not None
    summary = re.search(
        r"^(\d+) of 40 loops converged and collision-free\ndropped for collisions: (\d+) of "
        r"(\d+) converged loops collide along the loop.*, (\d+) entries rejected by the pre-check",
        text, re.M,
    )  # fmt: skip
    assert summary is not None
    free, along, checked, rejected = map(int, summary.groups())
    assert rejected == int(pre.group(1))
    result = JobResult.read(out)
    statuses = [c.status for c in result.candidates]
    assert statuses.count(StopReason.COLLISION) == along + rejected
    assert statuses.count(StopReason.CONVERGED) == free == len(result.order)
    assert along + rejected > 0  # the post and self-collisions stop some loops here
    record = result.collision_model
    assert record is not None and record["scene_file"] == "examples/table.yaml"
    assert record["self_pairs"] == 44 and record["obstacle_pairs"] > 0
    assert result.precheck is not None and result.precheck.rejected == rejected
    assert len(result.checks) == len(result.candidates)
    for candidate, check in zip(result.candidates, result.checks, strict=True):
        if candidate.status is StopReason.CONVERGED:
            assert check is not None and check.collides is False and check.min_distance > 0
        elif check is not None and check.collides:
            a, b = check.contact_pair
            assert f"between {a} and {b} at s = " in candidate.message
    shortest = result.candidates[result.shortest]
    assert shortest.converged
    assert result.checks[result.shortest].min_distance > 0
    assert not math.isnan(shortest.length_rad)
    # rik-pin view: the obstacles, and the first contact of a colliding candidate
    colliding = [i for i, c in enumerate(result.checks) if c is not None and c.collides]
    assert colliding  # some loop passes the pre-check and touches the post
    played = playback_entries(result.candidates, [colliding[0], result.shortest])
    options = collision_playback(result, played, PlaybackOptions())
    assert [o.name for o in options.obstacles] == ["table", "post"]
    contact, free = options.contacts
    assert contact.collides and contact.contact_pair == result.checks[colliding[0]].contact_pair
    assert not free.collides


def test_rejected_entries_keep_their_index(tmp_path, capsys, monkeypatch, root):
    # candidate i is entry i: an entry the pre-check rejects is listed at its own place
    monkeypatch.chdir(root)
    out = tmp_path / "run.npz"
    argv = ["--robot", "panda", "--check-collisions", "--obstacles", "examples/table.yaml"]
    assert main([*argv, "--samples", "40", "--quiet", "--no-timing", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    result = JobResult.read(out)
    index = result.entry_index
    assert index.tolist() == sorted(index.tolist()) == list(range(40))
    precheck = result.precheck
    assert precheck is not None and 0 < precheck.rejected < 40
    rejected = [i for i, c in enumerate(result.candidates) if c.message.startswith("pre-check")]
    assert len(rejected) == precheck.rejected
    for i in rejected:  # flagged by the pre-check, never solved, never checked along a loop
        assert precheck.colliding[index[i]]
        assert result.candidates[i].status is StopReason.COLLISION
        assert result.checks[i] is None
        np.testing.assert_array_equal(result.candidates[i].q0, result.entries[index[i]])
    assert sorted(index[rejected].tolist()) == np.flatnonzero(precheck.colliding).tolist()
    # the table lists each rejected candidate under its entry's number
    for i in rejected:
        assert re.search(rf"^\s+-\s+{i}\s.*collision: pre-check: ", text, re.M), text
    assert not re.search(r"^rank\s+cand\s+L \[deg\]\s+entry", text, re.M)  # cand is entry


def test_study_checks_collisions_only_on_arms_with_geometry(capsys):
    from rik_pin.cli.study import main as study

    assert study(["--task", "1", "--check-collisions"]) == 2
    assert "--check-collisions needs --robot or --urdf" in capsys.readouterr().err
    assert study(["--robot", "ur5", "--obstacles", "examples/table.yaml"]) == 2
    assert "--obstacles need --check-collisions" in capsys.readouterr().err
