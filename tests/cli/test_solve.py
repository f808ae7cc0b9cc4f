"""``rik-pin solve``: the README's main job, the results file checked with Pinocchio alone."""

import json
import re

import numpy as np
import pinocchio as pin
import pytest

from rik_pin import load_robot, sample_entry_configurations
from rik_pin.cli.solve import build_parser, main
from rik_pin.job import (
    OPTIMUM,
    GivenEntries,
    GridEntries,
    JobResult,
    SampledEntries,
    default_loop,
)
from rik_pin.loops import loop_to_record

#: The optional ``binds`` cell of a timed table (the limit that binds the cycle).
BINDS = r"(?:\s+(?:j\d+ (?:velocity|acceleration|torque)|-))?"
ROW = re.compile(
    r"^\s*(\d+)\s+(\d+)\s+([\d.]+)\s+([\d.]+|nan)" + BINDS + r"\s+([\d.e+-]+)\s+(\d+)\s+converged"
    r"(\s+<- ((?:shortest|longest|fastest|slowest)(?:, (?:shortest|longest|fastest|slowest))*))?$"
)


def ranked_rows(text):
    """(rank, candidate, L [deg], mark) of every printed row of the ranked table."""
    rows = []
    for line in text.splitlines():
        match = ROW.match(line)
        if match:
            rank, candidate, length, _, _, _, _, marks = match.groups()
            # the length marks (the time marks are checked in tests/cli/test_trajectory.py)
            kept = [m for m in (marks or "").split(", ") if m in ("shortest", "longest")]
            rows.append((int(rank), int(candidate), float(length), kept[0] if kept else None))
    return rows


# --- the README's main job ------------------------------------------------------------------


def test_readme_main_job_prints_a_ranked_table(run, root):
    done = run("python", "scripts/solve.py", "--urdf", "urdf/pend5.urdf", cwd=root)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    first = out.splitlines()[:2]
    assert first == [
        "arm: pend5 (urdf/pend5.urdf), tool frame tip, 5 joints (joint1..joint5), task xy [m], "
        "redundancy 3",
        "loop: line from (3.5, 0.1) to (3.5, 1.1) and back, s_max = 2 m",
    ]
    assert "100 entry configurations; tolerance 0.001 m" in out
    header = r"^rank\s+cand\s+L \[deg\]\s+T \[s\]\s+binds\s+max err \[m\]\s+nodes\s+status$"
    assert re.search(header, out, re.M)
    rows = ranked_rows(out)
    assert len(rows) == 20  # --show 10 at each end
    assert re.search(r"^\s+\.\.\.$", out, re.M)  # the elided middle
    converged = int(re.search(r"^(\d+) of 100 loops converged$", out, re.M).group(1))
    assert converged >= 90
    ranks = [r[0] for r in rows]
    assert ranks == list(range(1, 11)) + list(range(converged - 9, converged + 1))
    lengths = [r[2] for r in rows]
    assert lengths == sorted(lengths)
    assert rows[0][3] == "shortest" and rows[-1][3] == "longest"
    assert [r[3] for r in rows[1:-1]] == [None] * 18
    assert "Traceback" not in done.stderr


def test_robot_name_and_urdf_path_give_the_same_loops(tmp_path, root, monkeypatch):
    monkeypatch.chdir(root)
    by_name, by_path = tmp_path / "name.npz", tmp_path / "path.npz"
    common = ["--samples", "8", "--seed", "2", "--quiet"]
    assert main(["--robot", "pend5", *common, "--out", str(by_name)]) == 0
    assert main(["--urdf", "urdf/pend5.urdf", *common, "--out", str(by_path)]) == 0
    a, b = JobResult.read(by_name), JobResult.read(by_path)
    assert a.loop == b.loop and loop_to_record(a.loop) == loop_to_record(b.loop)
    np.testing.assert_allclose(
        [c.length_rad for c in a.candidates], [c.length_rad for c in b.candidates], rtol=1e-12
    )
    assert a.robot["urdf"] == "robot:pend5" and b.robot["urdf"] == "urdf/pend5.urdf"


def test_default_robot_is_pend5(tmp_path, capsys):
    assert main(["--samples", "3", "--quiet", "--out", str(tmp_path / "r.npz")]) == 0
    assert capsys.readouterr().out.startswith("arm: pend5, tool frame tip, 5 joints")
    assert JobResult.read(tmp_path / "r.npz").robot["urdf"] == "robot:pend5"


@pytest.mark.parametrize(
    ("argv", "arm", "loop"),
    [
        (
            [
                "--robot",
                "panda",
                "--task-space",
                "pose",
                "--loop",
                "line",
                "--delta",
                "0.1",
                "0",
                "0",
            ],
            r"arm: panda, tool frame panda_hand_tcp, 7 joints \(panda_joint1\.\.panda_joint7\), "
            r"2 locked \(panda_finger_joint1 = 0, panda_finger_joint2 = 0\), task pose "
            r"\[m; rad counted as 0\.1 m/rad\], redundancy 1",
            r"loop: line from \(([-\d.]+), ([-\d.]+), ([-\d.]+)\) to \(([-\d.]+), \2, \3\) and "
            r"back; orientation held at rpy \(180, 0, [-\d.]+\) \[deg\], s_max = 0\.2 m",
        ),
        (
            ["--robot", "ur5", "--loop", "circle", "--radius", "0.05"],
            r"arm: ur5, tool frame tool0, 6 joints \(shoulder_pan_joint\.\.wrist_3_joint\), "
            r"task xyz \[m\], redundancy 3",
            r"loop: circle of radius 0\.05 m about \(.*\) in the (plane of u = \(.*\) and v = "
            r"\(.*\)|\S+ plane), from \(.*\), s_max = 0\.3142 m",
        ),
        (
            ["--robot", "kinova", "--loop", "rectangle", "--width", "0.04", "--height", "0.02"],
            r"arm: kinova, tool frame j2s6s200_end_effector, 6 joints \(j2s6s200_joint_1\.\."
            r"j2s6s200_joint_6; nq = 9, nv = 6\), task xyz \[m\], redundancy 3",
            r"loop: rectangle 0\.04 m by 0\.02 m, corners (\([-\d., ]+\)(, )?){4}, s_max = 0\.12 m",
        ),
    ],
    ids=["panda pose line", "ur5 circle", "kinova rectangle"],
)
def test_the_arm_and_loop_are_printed_as_a_person_reads_them(argv, arm, loop, capsys):
    # the first lines of a run, before any solving: no repr, no dict, no 1e-16
    assert main([*argv, "--samples", "1", "--quiet", "--no-timing"]) == 0
    lines = capsys.readouterr().out.splitlines()
    notes = [line for line in lines if line.startswith("note: ")]
    first = lines[len(notes) : len(notes) + 2]
    assert re.fullmatch(arm, first[0]), first[0]
    assert re.fullmatch(loop, first[1]), first[1]
    assert not re.search(r"e-1\d|\[\[|\{|Arm\(", "\n".join(first))


@pytest.mark.parametrize("argv", [["--robot", "pend6"], ["--robot", "ur5", "--frame", "nose"]])
def test_bad_robot_exits_2_without_a_traceback(argv, run, tmp_path):
    done = run("python", "-m", "rik_pin", "solve", *argv, "--quiet", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.startswith("error: ")
    assert "valid choices" in done.stderr or "frames of this model" in done.stderr
    assert "Traceback" not in done.stderr


def test_bad_robot_name_lists_the_valid_ones(capsys):
    assert main(["--robot", "pend6", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'pend6'; valid choices:" in err
    assert all(name in err for name in ("arm22", "pend3", "pend5", "ur5", "panda"))


# --- the results file, checked without rik_pin ----------------------------------------------


def polygon_point(vertices, s):
    """x(s) on the closed polygon through ``vertices`` (a line runs out and back) [m]."""
    corners = np.vstack([vertices, vertices[:1]])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(corners, axis=0), axis=1))])
    return np.array([np.interp(s, arc, corners[:, i]) for i in range(corners.shape[1])]).T, arc[-1]


def numpy_file(path):
    """(summary, candidates) of a results file read with numpy and json alone.

    Each candidate is a dict of its status name, nodes s, q, x [per node], L [rad] and
    largest tracking error [m], cut out of the flat ``cand/...`` arrays by ``nodes_offset``.
    """
    with np.load(path) as npz:  # allow_pickle=False: nothing in the file is pickled
        summary = json.loads(bytes(npz["summary.json"]))
        arrays = {key: npz[key] for key in npz.files}
    offsets, names = arrays["cand/nodes_offset"], arrays["cand/status_names"]
    candidates = []
    for i in range(len(offsets) - 1):
        nodes = slice(int(offsets[i]), int(offsets[i + 1]))
        candidates.append(
            {
                "status": str(names[arrays["cand/status"][i]]),
                "s": arrays["cand/s"][nodes],
                "q": arrays["cand/q"][nodes],
                "x": arrays["cand/x"][nodes],
                "length_rad": float(arrays["cand/length_rad"][i]),
                "max_error": float(arrays["cand/max_error"][i]),
            }
        )
    return summary, candidates


@pytest.fixture(scope="module")
def results(tmp_path_factory, root):
    out = tmp_path_factory.mktemp("solve") / "results.npz"
    import os

    previous = os.getcwd()
    os.chdir(root)  # the README's relative path
    try:
        argv = ["--urdf", "urdf/pend5.urdf", "--samples", "6", "--seed", "1", "--quiet"]
        assert main([*argv, "--out", str(out)]) == 0
    finally:
        os.chdir(previous)
    return out


def test_results_file_loads(results):
    result = JobResult.read(results)
    data, candidates = numpy_file(results)
    assert data["schema_version"] == 2 and data["job"]["entries"]["seed"] == 1
    assert len(result.candidates) == len(candidates) == 6
    assert result.job.entries == SampledEntries(count=6, seed=1)
    assert data["shortest"] == result.shortest and data["longest"] == result.longest
    assert result.robot == data["robot"] and loop_to_record(result.loop) == data["loop"]
    assert data["robot"]["urdf"] == "urdf/pend5.urdf" and data["robot"]["nq"] == 5
    assert data["robot"]["tip_frame"] == "tip" and data["robot"]["task_map"] == "xy"
    assert data["job"]["band"]["tolerance"] == 1e-3 and result.job.band.tolerance == 1e-3
    np.testing.assert_array_equal(result.entry_index, np.arange(6))  # candidate i is entry i
    for mine, theirs in zip(result.candidates, candidates, strict=True):
        assert mine.status.value == theirs["status"]
        np.testing.assert_array_equal(mine.q, theirs["q"])
        assert mine.length_rad == theirs["length_rad"]


def test_every_converged_loop_closes_and_tracks_the_loop_in_raw_pinocchio(results, root):
    data, candidates = numpy_file(results)  # numpy and Pinocchio only, no rik_pin
    model = pin.buildModelFromUrdf(str(root / data["robot"]["urdf"]))
    model_data = model.createData()
    frame = model.getFrameId(data["robot"]["tip_frame"])
    tolerance = data["job"]["band"]["tolerance"]
    vertices = np.array(data["loop"]["parameters"]["vertices"])
    _, perimeter = polygon_point(vertices, 0.0)
    assert data["loop"]["s_max"] == pytest.approx(perimeter)

    def tip(q):
        pin.framesForwardKinematics(model, model_data, q)
        return model_data.oMf[frame].translation[:2].copy()

    converged = [i for i, c in enumerate(candidates) if c["status"] == "converged"]
    assert len(converged) >= 5
    lengths = []
    for index in converged:
        candidate = candidates[index]
        q, s = candidate["q"], candidate["s"]
        np.testing.assert_array_equal(q[0], q[-1])  # the Q-loop closes
        assert s[0] == 0.0 and s[-1] == pytest.approx(perimeter)
        np.testing.assert_allclose(candidate["x"], polygon_point(vertices, s)[0], atol=1e-12)
        worst = 0.0
        for k in range(len(s) - 1):
            for t in np.linspace(0.0, 1.0, 33):
                qt = pin.interpolate(model, q[k], q[k + 1], t)
                target = polygon_point(vertices, s[k] + t * (s[k + 1] - s[k]))[0]
                worst = max(worst, float(np.linalg.norm(tip(qt) - target)))
        assert worst <= tolerance, f"tracking error {worst:.3g} m > {tolerance} m"
        # max_error is the band's certified bound (the default tracking check)
        assert 0.5 * candidate["max_error"] <= worst <= candidate["max_error"] * (1 + 1e-12)
        length = sum(
            np.linalg.norm(pin.difference(model, q[k], q[k + 1])) for k in range(len(q) - 1)
        )
        assert candidate["length_rad"] == pytest.approx(length, rel=1e-12)
        lengths.append(length)
    assert data["shortest"] == converged[int(np.argmin(lengths))]
    assert data["longest"] == converged[int(np.argmax(lengths))]
    order = np.load(results)["order"]  # the ranked order: the converged loops, shortest first
    assert sorted(order.tolist()) == converged
    # the order sorts rik_pin's own lengths; numpy's sum of the same steps may differ in the
    # last bit, so compare with the recomputed lengths, sorted, within rounding
    ordered = [candidates[i]["length_rad"] for i in order]
    assert ordered == sorted(ordered)
    assert ordered == pytest.approx(sorted(lengths), rel=1e-12)


def test_same_seed_same_file(tmp_path, root, monkeypatch):
    monkeypatch.chdir(root)
    paths = [tmp_path / "a.npz", tmp_path / "b.npz"]
    for path in paths:
        argv = ["--urdf", "urdf/pend3.urdf", "--samples", "4", "--seed", "9", "--quiet"]
        assert main([*argv, "--out", str(path)]) == 0
    assert JobResult.read(paths[0]) == JobResult.read(paths[1])
    # every array and the summary alike, but for the wall times ("seconds", at any depth)
    (first, arrays_a), (second, arrays_b) = (numpy_arrays(p) for p in paths)
    assert without_seconds(first) == without_seconds(second)
    assert "seconds" in first and "seconds" in first["reach"]
    assert arrays_a.keys() == arrays_b.keys()
    for key, value in arrays_a.items():
        np.testing.assert_array_equal(value, arrays_b[key], err_msg=key)


def without_seconds(record):
    """``record`` without its wall times: every ``seconds`` key, at any depth."""
    if isinstance(record, dict):
        return {k: without_seconds(v) for k, v in record.items() if k != "seconds"}
    if isinstance(record, list):
        return [without_seconds(v) for v in record]
    return record


def numpy_arrays(path):
    """(summary, every other array) of a results file, by numpy alone."""
    with np.load(path) as npz:
        arrays = {key: npz[key] for key in npz.files}
    return json.loads(bytes(arrays.pop("summary.json"))), arrays


# --- options --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--urdf", "urdf/missing.urdf"], "URDF file not found: 'urdf/missing.urdf'"),
        (["--frame", "hand"], "unknown frame 'hand'; frames of this model:"),
        (["--q0", "0", "0", "0", "0", "0"], "1.5 m from the loop start"),
        (
            ["--loop", "line", "--x0", "6", "0", "--delta", "0", "1"],
            "the loop leaves the workspace",
        ),
        (
            ["--loop", "line", "--x0", "6", "0", "--delta", "0", "1"],
            "beyond the arm's reach of 5 m",
        ),
        (["--loop", "rectangle", "--x0", "3", "0"], "--loop rectangle needs --width --height"),
        (["--lock", "joint1=abc"], "--lock joint1=abc: 'abc' is not a number"),
        (["--lock", "joint1=nan"], "--lock joint1=nan: the value must be finite"),
    ],
)
def test_bad_input_is_a_clear_error(argv, message, root, monkeypatch, capsys):
    monkeypatch.chdir(root)
    assert main(argv + ["--quiet"]) == 2
    out, err = capsys.readouterr()
    assert err.startswith("error: ") and message in err


def test_unknown_loop_kind_is_refused_by_argparse(capsys):
    with pytest.raises(SystemExit) as exited:
        main(["--loop", "spiral"])
    assert exited.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'spiral'" in err and "parallelogram" in err


def test_q0_option_solves_one_loop(tmp_path):
    out = tmp_path / "one.npz"
    arm = load_robot("pend5")
    loop = default_loop(arm)
    q0 = sample_entry_configurations(arm, loop.start, 1, np.random.default_rng(0)).configurations[0]
    assert main(["--q0", *map(str, q0), "--out", str(out), "--quiet"]) == 0
    result = JobResult.read(out)
    assert len(result.candidates) == 1 and result.candidates[0].converged
    np.testing.assert_allclose(result.candidates[0].q0, q0, atol=1e-3)
    assert isinstance(result.job.entries, GivenEntries)  # no sampling, so no seed
    np.testing.assert_allclose(result.job.entries.configurations, [q0])


def test_grid_option_uses_the_pendulum_grid(tmp_path, capsys):
    out = tmp_path / "grid.npz"
    assert main(["--robot", "pend3", "--grid", "20", "--out", str(out), "--quiet"]) == 0
    result = JobResult.read(out)
    assert f"{len(result.candidates)} entry configurations" in capsys.readouterr().out
    assert 5 <= len(result.candidates) <= 40
    assert result.job.entries == GridEntries(20.0)  # not random: no seed


#: A ranked row with the entry column: rank, candidate, entry, L [deg], T [s], then the rest.
ENTRY_ROW = re.compile(
    r"^\s*(\d+)\s+(\d+)\s+(\d+|opt)\s+([\d.]+)\s+([\d.]+)"
    + BINDS
    + r"\s+[\d.e+-]+\s+\d+\s+converged"
)
CHOSEN = re.compile(r"^  #(\d+): entry (\d+) \(candidate (\d+)\), lhat = ([\d.e+-]+)$")


def test_select_solves_only_the_top_entries(tmp_path, capsys):
    out = tmp_path / "top.npz"
    argv = ["--samples", "20", "--select", "lhat", "--top", "3", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "scored 20 entries by lhat (band)" in printed
    assert [line.split(":")[0].strip() for line in printed.splitlines() if "#" in line] == [
        "#1",
        "#2",
        "#3",
    ]
    result = JobResult.read(out)
    assert len(result.candidates) == 3
    assert result.job.choice.select is not None and result.job.choice.top == 3


def test_select_table_names_each_candidates_entry(tmp_path, capsys):
    out = tmp_path / "top.npz"
    argv = ["--samples", "20", "--select", "lhat", "--top", "3", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    result = JobResult.read(out)
    index = result.entry_index.tolist()
    assert len(index) == 3 and index == sorted(index)  # the chosen entries, in entry order
    assert re.search(r"^rank\s+cand\s+entry\s+L \[deg\]\s+T \[s\]", printed, re.M)
    rows = [ENTRY_ROW.match(line) for line in printed.splitlines()]
    rows = [m.groups() for m in rows if m]
    assert len(rows) == 3
    for _, candidate, entry, _, _ in rows:  # the table's entry is the file's
        assert int(entry) == index[int(candidate)]
    assert sorted(int(r[1]) for r in rows) == [0, 1, 2]
    # "#k: entry E (candidate C)": E is the k-th best by the score, and candidate C solved it
    chosen = [m.groups() for m in map(CHOSEN.match, printed.splitlines()) if m]
    assert [int(c[0]) for c in chosen] == [1, 2, 3]
    assert [int(c[1]) for c in chosen] == result.ranking[:3].tolist()
    for _, entry, candidate, value in chosen:
        assert index[int(candidate)] == int(entry)
        scores = result.scores.column(result.job.choice.select, result.job.choice.variant)
        assert float(value) == pytest.approx(scores[int(entry)], rel=1e-5)
        np.testing.assert_array_equal(
            result.candidates[int(candidate)].q0, result.entries[int(entry)]
        )


def test_optimize_solves_the_optimised_entry(tmp_path, capsys):
    out = tmp_path / "opt.npz"
    assert main(["--samples", "10", "--optimize", "e4", "--out", str(out), "--quiet"]) == 0
    result = JobResult.read(out)
    assert len(result.candidates) == 1 and result.candidates[0].converged
    assert result.entry_index.tolist() == [OPTIMUM] and result.optimum is not None
    printed = capsys.readouterr().out
    assert "optimised over the self-motion manifold" in printed
    assert "candidate 0 is the optimised entry" in printed


def test_world_frame_rectangle(tmp_path, root, monkeypatch):
    monkeypatch.chdir(root)
    out = tmp_path / "rect.npz"
    argv = ["--urdf", "urdf/pend3.urdf", "--loop", "rectangle", "--x0", "1.5", "0.1"]
    argv += ["--width", "0.5", "--height", "1.0", "--samples", "3", "--seed", "3", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    loop = JobResult.read(out).loop
    assert loop.record_kind == "rectangle" and loop.s_max == pytest.approx(3.0)
    assert loop.parameters()["vertices"][2] == [2.0, 1.1]


def test_relative_loop_of_an_example_robot_data_arm(tmp_path, capsys):
    out = tmp_path / "ur5.npz"
    argv = ["--robot", "ur5", "--loop", "circle", "--radius", "0.05", "--samples", "2"]
    assert main([*argv, "--quiet", "--out", str(out)]) == 0
    result = JobResult.read(out)
    loop = result.loop
    assert loop.record_kind == "circle" and loop.s_max == pytest.approx(2 * np.pi * 0.05)
    assert result.robot["urdf"] == "robot:ur5" and result.robot["tip_frame"] == "tool0"
    assert all(c.converged for c in result.candidates)


def test_html_option_writes_the_playback(tmp_path, capsys):
    html = tmp_path / "solve.html"
    assert main(["--robot", "pend3", "--samples", "4", "--html", str(html), "--quiet"]) == 0
    assert "new MeshCat.Viewer" in html.read_text()
    assert f"wrote {html}" in capsys.readouterr().out


def test_help_names_every_option_with_its_unit():
    text = build_parser().format_help()
    for option in ("--urdf", "--robot", "--loop", "--x0", "--samples", "--select", "--out"):
        assert option in text
    assert "[m]" in text and "[rad" in text and "[deg]" in text


def test_the_jobs_own_notes_are_printed(capsys):
    # a note the job adds while running (not the setup's) is a "note:" line on stdout too
    assert main(["--samples", "4", "--select", "lhat", "--top", "6", "--quiet", "--no-timing"]) == 0
    out, err = capsys.readouterr()
    assert "note: top 6 asked for, 4 entries drawn: all solved" in out
    assert "note:" not in err and "4 of 4 loops converged" in out
