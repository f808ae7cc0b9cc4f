"""``rik-pin view``: a results file replayed as an offline page; its errors."""

import json
from pathlib import Path

import pytest

from rik_pin.cli.solve import main as solve
from rik_pin.cli.view import main as view


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "r.json"
    assert (
        solve(["--robot", "pend3", "--samples", "5", "--seed", "4", "--out", str(out), "--quiet"])
        == 0
    )
    return out


def test_view_writes_the_shortest_and_longest(results, tmp_path, capsys):
    html = tmp_path / "p.html"
    assert view([str(results), "--html", str(html)]) == 0
    text = html.read_text()
    assert "handle_command_bytearray" in text and "new MeshCat.Viewer" in text
    assert f"wrote {html}" in capsys.readouterr().out


def test_view_plays_chosen_candidates(results, tmp_path):
    html = tmp_path / "c.html"
    assert view([str(results), "--candidates", "0", "3", "--html", str(html)]) == 0
    assert html.stat().st_size > 100_000  # meshcat's viewer script is inlined


def test_frames_per_meter_changes_the_animation(results, tmp_path):
    few, many = tmp_path / "few.html", tmp_path / "many.html"
    assert view([str(results), "--html", str(few), "--frames-per-meter", "5"]) == 0
    assert view([str(results), "--html", str(many), "--frames-per-meter", "200"]) == 0
    assert many.stat().st_size > few.stat().st_size


@pytest.mark.parametrize("index", ["5", "-1", "99"])
def test_bad_candidate_exits_2_naming_the_valid_range(results, tmp_path, capsys, index):
    html = tmp_path / "bad.html"
    assert view([str(results), "--candidates", index, "--html", str(html)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: candidate {index} does not exist; valid indices: 0..4\n"
    assert not html.exists()


def test_no_converged_loop_exits_2(results, tmp_path, capsys):
    data = json.loads(results.read_text())
    for candidate in data["candidates"]:
        candidate["status"] = "node_cap"
    failed = tmp_path / "failed.json"
    failed.write_text(json.dumps(data))
    assert view([str(failed), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "no converged loop to play back among 5 candidates" in err
    assert "valid indices: 0..4" in err
    # a chosen candidate still plays, converged or not
    assert view([str(failed), "--candidates", "1", "--html", str(tmp_path / "x.html")]) == 0


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "results file not found"),
        ("{not json", "not a results file"),
        ('{"schema_version": 7}', "schema version 7; this rik_pin reads 1"),
        ('{"robot": {}}', "lacks the key"),
    ],
)
def test_bad_results_file_exits_2(tmp_path, capsys, content, message):
    path = tmp_path / "r.json"
    if content is not None:
        path.write_text(content)
    assert view([str(path), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err


def test_relative_urdf_replays_from_another_folder(tmp_path, root, monkeypatch, capsys):
    # the results file keeps the URDF path as given on the command line (relative to the
    # folder solve ran in) and its absolute urdf_file; from another folder view uses the latter
    monkeypatch.chdir(root)
    out = tmp_path / "r.json"
    assert solve(["--urdf", "urdf/pend3.urdf", "--samples", "2", "--out", str(out), "--quiet"]) == 0
    record = json.loads(out.read_text())["robot"]
    assert record["urdf"] == "urdf/pend3.urdf"
    assert Path(record["urdf_file"]).is_absolute() and Path(record["urdf_file"]).is_file()
    monkeypatch.chdir(tmp_path)
    assert view([str(out), "--html", str(tmp_path / "there.html")]) == 0
    assert (tmp_path / "there.html").stat().st_size > 0


def test_missing_urdf_is_a_clear_error(tmp_path, root, monkeypatch, capsys):
    monkeypatch.chdir(root)
    out = tmp_path / "r.json"
    assert solve(["--urdf", "urdf/pend3.urdf", "--samples", "2", "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    data["robot"]["urdf"] = data["robot"]["urdf_file"] = str(tmp_path / "gone.urdf")
    out.write_text(json.dumps(data))
    capsys.readouterr()
    assert view([str(out), "--html", str(tmp_path / "there.html")]) == 2
    assert "URDF file not found" in capsys.readouterr().err


def test_view_needs_a_results_file(capsys):
    with pytest.raises(SystemExit) as exited:
        view([])
    assert exited.value.code == 2
    assert "the following arguments are required: results" in capsys.readouterr().err


def test_real_time_replays_the_fastest_and_slowest_cycles(results, tmp_path, capsys):
    """--real-time re-times the loops: the cycle times match the file's, the page differs."""
    data = json.loads(results.read_text())
    times = [c["cycle_time"] for c in data["candidates"] if c["cycle_time"] is not None]
    assert len(times) >= 2
    even, timed = tmp_path / "even.html", tmp_path / "timed.html"
    assert view([str(results), "--html", str(even)]) == 0
    assert view([str(results), "--real-time", "--html", str(timed)]) == 0
    assert timed.read_text() != even.read_text()
    capsys.readouterr()
    html = tmp_path / "chosen.html"
    assert view([str(results), "--real-time", "--cycle", "continuous", "--candidates", "1",
                 "--html", str(html)]) == 0  # fmt: skip
    assert html.exists()


def test_real_time_cycles_equal_the_solve_runs(results):
    from rik_pin.cli.view import band_of
    from rik_pin.kinematics import ArmSpec
    from rik_pin.loops import loop_from_record
    from rik_pin.solver import SolveRun
    from rik_pin.timing import time_candidates

    run = SolveRun.read(results)
    arm = ArmSpec.from_record(run.robot).build()
    loop = loop_from_record(run.loop)
    again = time_candidates(arm, loop, run.candidates, band=band_of(run.options)).durations
    written = [c["cycle_time"] for c in json.loads(results.read_text())["candidates"]]
    for mine, theirs in zip(again, written, strict=True):
        assert (theirs is None and mine != mine) or abs(mine - theirs) < 1e-6 * theirs
