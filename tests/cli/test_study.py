"""``rik-pin study``: a coarse paper task, a study of any arm, resuming, bad options."""

import json

import pytest

from rik_pin.cli.study import build_parser, main
from rik_pin.study import load_unit, unit_key

TASK1 = ["--task", "1", "--R", "0.1", "0.2", "--pend3-grid", "10", "--jobs", "1", "--quiet"]


@pytest.fixture(scope="module")
def task1_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    assert main([*TASK1, "--out", str(out)]) == 0
    return out


def test_task_study_writes_every_output(task1_study):
    out = task1_study
    for name in ("candidates.csv", "summary.json", "report.md"):
        assert (out / name).stat().st_size > 0
    for name in ("task1_coefficients.png", "task1_scatter.png", "task1_postures.png"):
        assert (out / "figures" / name).stat().st_size > 10_000
    units = sorted(p.name for p in (out / "units").iterdir())
    assert units == [f"{unit_key(1, 0.1)}.json", f"{unit_key(1, 0.2)}.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert sorted({c["R"] for c in summary["correlations"]}) == [0.1, 0.2]
    report = (out / "report.md").read_text()
    assert "Produced by `rik-pin study --task 1 --R 0.1 0.2 --pend3-grid 10" in report


def test_resumed_study_does_not_recompute(task1_study, monkeypatch, capsys):
    out = task1_study
    files = sorted((out / "units").glob("*.json"))
    stamps = [f.stat().st_mtime_ns for f in files]
    before = [load_unit(f) for f in files]

    def no_pool(*args, **kwargs):
        raise AssertionError("a process pool was started: finished units were run again")

    monkeypatch.setattr("rik_pin.study.runner.ProcessPoolExecutor", no_pool)
    assert main([*TASK1, "--out", str(out)]) == 0
    assert [f.stat().st_mtime_ns for f in files] == stamps
    assert [load_unit(f) for f in files] == before
    assert "2 units (60 entries: 60 loops solved, 60 converged) in" in capsys.readouterr().out


def test_study_of_any_arm(tmp_path, capsys):
    argv = ["--robot", "ur5", "--loop", "line", "--R", "0.05", "--samples", "5", "--jobs", "1"]
    assert main([*argv, "--quiet", "--out", str(tmp_path)]) == 0
    unit = load_unit(tmp_path / "units" / f"{unit_key(100, 0.05)}.json")
    assert len(unit.q0) == 5 and unit.converged.sum() >= 3
    report = (tmp_path / "report.md").read_text()
    # titled by its robot and loop, not "Task 100", and not judged by the paper's claims
    title = "ur5 (xyz), line of size R in the tool frame"
    assert report.startswith(f"# rik_pin study of {title}: correlation")
    assert f"## {title}\n" in report
    assert "Task 100" not in report and "paper's claims" not in report
    assert json.loads((tmp_path / "summary.json").read_text())["claims"] == []
    converged = int(unit.converged.sum())
    assert (
        f"1 units (5 entries: 5 loops solved, {converged} converged) in " in capsys.readouterr().out
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--robot", "nope"], "unknown robot 'nope'; valid choices:"),
        (["--urdf", "missing.urdf"], "URDF file not found: 'missing.urdf'"),
        (["--robot", "ur5", "--frame", "nose"], "unknown frame 'nose'"),
        (["--task", "1", "--R", "0.33"], "no unit has R in [0.33]; valid R: [0.1, 0.2"),
    ],
)
def test_bad_input_exits_2_before_any_unit_runs(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err
    assert not (out / "units").exists() or not list((out / "units").iterdir())


def test_a_study_is_required(capsys):
    with pytest.raises(SystemExit) as exited:
        main([])
    assert exited.value.code == 2
    err = capsys.readouterr().err
    assert "one of the arguments --task --table1 --all --robot --urdf is required" in err


def test_only_the_papers_tasks(capsys):
    with pytest.raises(SystemExit):
        main(["--task", "6"])
    assert "invalid choice: 6 (choose from 1, 2, 3, 4, 5)" in capsys.readouterr().err


def test_help_documents_the_outputs():
    text = build_parser().format_help()
    assert "candidates.csv" in text and "report.md" in text and "--pend5-grid" in text
