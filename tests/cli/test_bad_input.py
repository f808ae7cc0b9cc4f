"""Every bad input of the command line: a named error, the right exit code, no traceback.

One table of cases (the argument vector, the exit code, a pattern the message must match);
``{tmp}`` in an argument is a scratch folder holding the files below, ``{out}`` a results
file (``.npz``) that already exists: a refused run must leave it as it was. The ``.json``
results files are of the earlier schema 1, which ``view`` still reads.
"""

from __future__ import annotations

import json
import os
import pwd
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path

import numpy as np
import pytest

from rik_pin.cli.main import main
from rik_pin.job import JobResult
from rik_pin.solver import StopReason

ROOT = Path(__file__).resolve().parents[2]
PEND5 = str(ROOT / "urdf" / "pend5.urdf")
#: A small study of any arm (two entries of pend5 on a 5 cm line).
STUDY = "--robot pend5 --task-space xy --loop line --R 0.05 --samples 2 --jobs 1 --quiet"

FILES = {
    "closed.csv": "3.5,0.1\n3.5,0.6\n3.4,0.6\n3.5,0.1\n",
    "open.csv": "3.5,0.1\n3.5,0.6\n3.4,0.6\n",
    "three.csv": "3.5,0.1,0\n3.5,0.6,0\n3.5,0.1,0\n",
    "nan.csv": "3.5,0.1\nnan,0.6\n3.5,0.1\n",
    "inf.csv": "3.5,0.1\n3.5,inf\n3.5,0.1\n",
    "words.csv": "x,y\n3.5,zero\n",
    "empty.csv": "",
    "notjson.json": "this is not JSON\n",
    "truncated.json": '{"schema": 1, "robot": {"source": "robot:pe',
    "nokeys.json": '{"a": 1}\n',
    "list.json": "[]\n",
    "file.txt": "a file, not a folder\n",
    "nojoint.urdf": '<robot name="empty"><link name="base"/></robot>\n',
    "empty.urdf": "",
}

#: (argument vector, exit code, pattern of the message on stderr)
CASES = [
    # 2. a loop whose dimension does not match the task map
    ("solve --loop csv --csv {tmp}/three.csv", 2, r"3 coordinates but the task map 'xy'"),
    ("solve --robot ur5 --loop line --x0 0.3 0.1 --delta 0 0.1", 2, r"2 coordinates .* 'xyz'"),
    ("solve --robot ur5 --loop csv --csv {tmp}/closed.csv", 2, r"2 coordinates .* 'xyz'"),
    # 3. non-finite joint values
    ("solve --q0 nan 0 0 0 0", 2, r"argument --q0: got nan; expected a finite number"),
    ("solve --q-start inf 0 0 0 0 --relative", 2, r"argument --q-start: got inf"),
    ("solve --lock joint1=nan", 2, r"--lock joint1=nan: the value must be finite"),
    # 4. numbers out of range
    ("solve --tolerance 0", 2, r"argument --tolerance: got 0; expected .* in \(0, 1\]"),
    ("solve --tolerance -1", 2, r"argument --tolerance: got -1"),
    ("solve --orientation-weight 0", 2, r"argument --orientation-weight: got 0; .* > 0"),
    ("solve --orientation-weight -2", 2, r"argument --orientation-weight: got -2"),
    ("solve --lock joint1=abc", 2, r"--lock joint1=abc: 'abc' is not a number"),
    ("solve --grid 0", 2, r"argument --grid: got 0; expected .* in \(0, 360\]"),
    ("solve --seed -1", 2, r"argument --seed: got -1; expected an integer >= 0"),
    ("study --table1 --jobs 0 --out {tmp}/st", 2, r"argument --jobs: got 0; .* \[1, 256\]"),
    # 5. outputs that cannot be written: refused before any work
    ("solve --out /proc/rik.npz", 2, r"--out /proc/rik.npz: cannot write in /proc"),
    ("solve --out {tmp}/file.txt/r.npz", 2, r"--out .*: .*file.txt is a file, not a folder"),
    ("solve --out {tmp}/nosuch/deeper/r.npz", 2, r"the folder .*nosuch/deeper does not exist"),
    (
        "solve --out {tmp}/r.json",
        2,
        r"--out .*r.json: the results file is a .npz .* ending in .npz",
    ),
    ("solve --out {tmp}/r", 2, r"--out .*/r: the results file is a .npz archive"),
    ("solve --out {tmp}", 2, r"--out .*: is a directory; give a file name"),
    ("solve --out ''", 2, r"argument --out: an empty file name"),
    ("solve --html /no/such/folder/p.html", 2, r"--html .*: the folder /no/such/folder"),
    ("solve --out {out} --html {out}", 2, r"--html .*: it is also --out"),
    # 6. results files that are not
    ("view {tmp}/notjson.json --html {tmp}/p.html", 2, r"notjson.json: not a results file"),
    ("view {tmp}/truncated.json --html {tmp}/p.html", 2, r"truncated.json: not a results file"),
    ("view {tmp}/nokeys.json --html {tmp}/p.html", 2, r"lacks the key 'robot'"),
    ("view {tmp}/list.json --html {tmp}/p.html", 2, r"a JSON object is expected"),
    ("view {tmp} --html {tmp}/p.html", 2, r": cannot be read \(.*Is a directory"),
    ("view {tmp}/nosummary.npz --html {tmp}/p.html", 2, r"lacks its 'summary.json' array"),
    ("view {tmp}/schema7.npz --html {tmp}/p.html", 2, r"schema version 7; this rik_pin reads 2"),
    ("view {tmp}/nojob.npz --html {tmp}/p.html", 2, r"nojob.npz: the results file lacks"),
    ("view {tmp}/missing.npz --html {tmp}/p.html", 2, r"results file not found"),
    ("view {tmp}/truncated.npz --html {tmp}/p.html", 2, r"truncated\.npz: truncated"),
    ("view {tmp}/empty.npz --html {tmp}/p.html", 2, r"empty\.npz: .*the file is empty"),
    ("view {out} --html {out}", 2, r"--html .*: it is also results"),
    ("view {out} --candidates 7 --html {tmp}/p.html", 2, r"candidate 7 does not exist"),
    # 8. loop options without a loop, or without effect for the loop given
    ("solve --x0 6 0", 2, r"--x0 has no effect without --loop \(circle, csv, line"),
    ("solve --x0 nan", 2, r"argument --x0: got nan"),
    ("solve --delta 0 0", 2, r"--delta has no effect without --loop"),
    ("solve --loop line --x0 3.5 0.1 --delta 0 1 --radius 1", 2, r"--radius has no effect with"),
    ("solve --loop line --x0 3.5 0.1 --delta 0 0", 2, r"delta must be non-zero|non-zero"),
    ("solve --relative --x0 1 1", 2, r"--x0 has no effect with --relative alone"),
    ("solve --allow-unreachable", 2, r"--allow-unreachable has no effect without --loop"),
    ("solve --top 3", 2, r"--top has no effect without --select"),
    ("solve --variant q0", 2, r"--variant has no effect without --select or --optimize"),
    ("solve --q0 0 0 0 0 0 --samples 4", 2, r"--samples has no effect with --q0"),
    ("solve --grid 30 --seed 2", 2, r"--seed has no effect with --grid"),
    ("solve --faithful --ignore-limits", 2, r"--ignore-limits has no effect with --faithful"),
    ("solve --orientation-weight 2", 2, r"--orientation-weight has no effect with the xy"),
    ("solve --robot pend5 --package-dir {tmp}", 2, r"--package-dir has no effect with --robot"),
    ("study --task 1 --samples 3 --out {tmp}/st", 2, r"--samples has no effect without --robot"),
    ("study --robot ur5 --pend3-grid 3 --out {tmp}/st", 2, r"--pend3-grid has no effect with"),
    # 10. an output that is an input
    (f"solve --urdf {PEND5} --out {PEND5}", 2, r"it is also --urdf"),
    ("solve --loop csv --csv {tmp}/closed.csv --out {tmp}/closed.csv", 2, r"it is also --csv"),
    # 11. values accepted before, now refused
    ("solve --tolerance nan", 2, r"argument --tolerance: got nan"),
    ("solve --max-nodes 1", 2, r"argument --max-nodes: got 1; .* \[3, 100000\]"),
    ("solve --max-nodes 0", 2, r"argument --max-nodes: got 0"),
    ("solve --max-nodes -3", 2, r"argument --max-nodes: got -3"),
    ("solve --select e1 --top 0", 2, r"argument --top: got 0; expected an integer >= 1"),
    ("solve --select e1 --top -2", 2, r"argument --top: got -2"),
    ("solve --entry-tolerance 0", 2, r"argument --entry-tolerance: got 0"),
    ("solve --lock joint1=100", 2, r"joint 'joint1' cannot be locked at 100: outside its limits"),
    ("solve --q0 9 0 0 0 0", 2, r"--q0: joint1 = 9 outside \[-3.14159, 3.14159\]"),
    ("view {out} --frames-per-meter 0", 2, r"argument --frames-per-meter: got 0"),
    ("view {out} --frames-per-meter -5", 2, r"argument --frames-per-meter: got -5"),
    ("view {out} --frames-per-meter 1e6", 2, r"argument --frames-per-meter: got 1e6"),
    ("solve --loop csv --csv {tmp}/open.csv", 2, r"the path is open .* --close"),
    (
        "solve --samples 1e8",
        2,
        r"argument --samples: got 1e8; expected an integer in \[1, 100000\]",
    ),
    ("solve --grid 1e-9", 2, r"grid step 1e-09 deg gives .* choose a step of at least 3.6 deg"),
    ("study --task 3 --pend5-grid 1 --out {tmp}/st", 2, r"choose at least 3.6"),
    # 12. no loop converges: exit 1, every loop still recorded
    ("solve --max-nodes 3 --samples 3 --out {tmp}/none.npz", 1, r"none of the 3 loops converged"),
    ("solve --loop line --x0 6 0 --delta 0 1", 2, r"the loop leaves the workspace"),
    # 13. messages that name the real cause
    ("solve --loop csv --csv {tmp}/nan.csv", 2, r"nan.csv: row 2 is not finite"),
    ("solve --loop csv --csv {tmp}/inf.csv", 2, r"inf.csv: row 2 is not finite"),
    ("solve --loop csv --csv {tmp}/words.csv", 2, r"words.csv: row 2 is not numeric"),
    ("solve --loop csv --csv {tmp}/empty.csv", 2, r"empty.csv: no waypoints"),
    ("solve --loop line --x0 3.5 nan --delta 0 1", 2, r"argument --x0: got nan"),
    ("solve --loop line --x0 3.5 0.1 --delta 0 inf", 2, r"argument --delta: got inf"),
    ("solve --loop circle --x0 3.5 0.1 --radius nan", 2, r"argument --radius: got nan"),
    ("solve --samples 0", 2, r"argument --samples: got 0"),
    ("solve --samples -5", 2, r"argument --samples: got -5"),
    ("solve --grid -10", 2, r"argument --grid: got -10"),
    ("solve --entry-tolerance -1", 2, r"argument --entry-tolerance: got -1"),
    # 15. a directory where a file is expected
    ("solve --urdf {tmp}", 2, r"URDF file is a directory"),
    ("solve --loop csv --csv {tmp}", 2, r"CSV file is a directory"),
    # the timing and collision options follow the same rules
    ("solve --rate 0", 2, r"argument --rate: got 0; expected .* in \(0, 10000\]"),
    ("solve --rate 100", 2, r"--rate has no effect without --trajectory"),
    ("solve --trajectory-candidate 3", 2, r"--trajectory-candidate has no effect without"),
    ("solve --no-timing --cycle continuous", 2, r"--cycle has no effect with --no-timing"),
    ("solve --no-timing --trajectory {tmp}/t.csv", 2, r"--no-timing cannot be combined"),
    ("solve --trajectory {tmp}/t.txt", 2, r"unknown file type '.txt'; valid: .csv, .json"),
    ("solve --plot {tmp}/t.jpg", 2, r"unknown file type '.jpg'; valid: .png"),
    ("solve --out {tmp}/a.json --trajectory {tmp}/a.json", 2, r"--trajectory .*: it is also --out"),
    ("solve --velocity-scale 2", 2, r"argument --velocity-scale: got 2; .* in \(0, 1\]"),
    ("solve --accel-limit -1", 2, r"argument --accel-limit: got -1; expected .* > 0"),
    # torque limits and the payload (issue 18)
    ("solve --torque-limits --payload 0", 2, r"argument --payload: got 0; expected .* > 0"),
    ("solve --torque-limits --payload -3", 2, r"argument --payload: got -3; expected .* > 0"),
    ("solve --torque-limits --payload nan", 2, r"argument --payload: got nan; expected"),
    ("solve --torque-limits --payload inf", 2, r"argument --payload: got inf; expected"),
    # the torque margin and jerk limits (issue 26)
    ("solve --torque-limits --torque-margin 1", 2, r"torque_margin must be a fraction in \[0, 1\)"),
    ("solve --torque-limits --torque-margin -0.1", 2, r"torque_margin must be a fraction"),
    ("solve --torque-margin 0.1", 2, r"--torque-margin has no effect without --torque-limits"),
    ("solve --jerk-limit 0", 2, r"argument --jerk-limit: got 0; expected .* > 0"),
    ("solve --jerk-limit nan", 2, r"argument --jerk-limit: got nan; expected"),
    ("solve --jerk-limit 1 2", 2, r"2 jerk limits for 5 joints"),
    (
        "solve --jerk-limits",
        2,
        r"arm 'pend5' has no default jerk limit .*arms with defaults: panda",
    ),
    ("solve --no-timing --jerk-limits", 2, r"--jerk-limits has no effect with --no-timing"),
    ("solve --payload 3", 2, r"--payload has no effect without --torque-limits"),
    ("solve --effort-limit joint1=5", 2, r"--effort-limit has no effect without --torque-lim"),
    ("solve --no-timing --torque-limits", 2, r"--torque-limits has no effect with --no-timing"),
    ("solve --no-timing --payload 3", 2, r"--payload has no effect with --no-timing"),
    ("solve --no-timing --effort-limit joint1=5", 2, r"--effort-limit has no effect with --no-t"),
    ("solve --torque-limits --effort-limit joint1=0", 2, r"--effort-limit: joint1: got 0; exp"),
    ("solve --torque-limits --effort-limit joint1=-2", 2, r"--effort-limit: joint1: got -2"),
    ("solve --torque-limits --effort-limit joint1=inf", 2, r"--effort-limit: joint1: got inf"),
    ("solve --torque-limits --effort-limit joint1", 2, r"'joint1' is not JOINT=VALUE"),
    ("solve --torque-limits --effort-limit =4", 2, r"'=4' is not JOINT=VALUE"),
    ("solve --torque-limits --effort-limit nosuch=4", 2, r"unknown joint 'nosuch'; joints of"),
    (
        "solve --torque-limits --effort-limit joint1=4 joint1=5",
        2,
        r"effort limit of 'joint1' given more than once",
    ),
    ("view {out} --cycle continuous --html {tmp}/p.html", 2, r"--cycle has no effect without"),
    ("solve --obstacles {tmp}/closed.csv", 2, r"--obstacles need --check-collisions"),
    ("solve --check-collisions --collision-step 0", 2, r"--collision-step must be a finite"),
    # options that are gone (issue 17: the reference backend left the command line)
    ("solve --backend native", 2, r"unrecognized arguments: --backend native"),
    ("solve --backend python --samples 2", 2, r"unrecognized arguments: --backend python"),
    ("study --table1 --backend python --out {tmp}/st", 2, r"unrecognized arguments: --backend"),
    ("view {out} --backend native --html {tmp}/p.html", 2, r"unrecognized arguments: --backend"),
    # unknown names list the valid ones
    ("solve --robot nosuch", 2, r"unknown robot 'nosuch'; valid choices: .*panda"),
    ("solve --frame nosuch", 2, r"unknown frame 'nosuch'; frames of this model: .*tip"),
    ("solve --lock nosuch", 2, r"unknown joint to lock 'nosuch'; valid choices: joint1"),
    ("frobnicate", 2, r"unknown command 'frobnicate'; valid commands: solve, study, view"),
    # issue 19: the last tracebacks and silent acceptances
    ("solve --urdf {tmp}/nojoint.urdf", 2, r"has no movable joints"),
    ("solve --urdf {tmp}/empty.urdf", 2, r"URDF file .*empty.urdf' is empty"),
    ("solve --urdf /dev/null", 2, r"URDF file is a device or a pipe, not a URDF file: '/dev/null'"),
    ("solve --q0 0 0 0 0 0 --select lhat", 2, r"--select has no effect with --q0"),
    ("solve --lock joint1=0.1 joint1=0.2", 2, r"joint joint1 is locked more than once"),
    ("solve --robot ''", 2, r"the robot name is empty"),
    ("solve --urdf urdf/pend5.urdf --package-dir {tmp}/nosuch", 2, r"package folder .* not exist"),
    ("solve --q0 0 0 0", 2, r"--q0: .*shape \(3,\); this arm needs \(5,\)"),
    # issue 19: a study folder is probed before any work, with the messages solve gives
    (f"study {STUDY} --out /proc/st", 2, r"--out /proc/st: cannot create a folder in /proc"),
    (f"study {STUDY} --out /proc", 2, r"--out /proc: cannot write in /proc"),
    (f"study {STUDY} --out {{tmp}}/file.txt", 2, r"--out .*file.txt: is a file; a folder is"),
    (f"study {STUDY} --out {{tmp}}/file.txt/st", 2, r"file.txt is a file, not a folder"),
    (f"study {STUDY} --out {{tmp}}/nosuch/st", 2, r"the folder .*nosuch does not exist"),
    (f"study {STUDY} --out {{tmp}}/withfile", 2, r"withfile/units is a file; a folder is"),
    ("study --task 1 --out /proc/st", 2, r"--out /proc/st: cannot create a folder in /proc"),
    # issue 19: a results file with no converged loop has nothing to play by default
    (
        "view {tmp}/unconverged.npz --html {tmp}/p.html",
        2,
        r"unconverged.npz: none of its 2 loops converged \(node_cap\), .* --candidates \(0\.\.1\)",
    ),
    ("view {tmp}/unconverged.npz --real-time --html {tmp}/p.html", 2, r"none of its 2 loops"),
    ("view {tmp}/unconverged.npz", 2, r"none of its 2 loops converged"),  # nor served live
]


@pytest.fixture(scope="module")
def unconverged(tmp_path_factory: pytest.TempPathFactory) -> bytes:
    """A results file of two pend3 loops that reached the node cap: none converged."""
    path = tmp_path_factory.mktemp("unconverged") / "unconverged.npz"
    argv = ["solve", "--robot", "pend3", "--samples", "2", "--max-nodes", "3", "--quiet"]
    assert main([*argv, "--out", str(path)]) == 1
    return path.read_bytes()


@pytest.fixture
def scratch(tmp_path: Path, unconverged: bytes) -> tuple[Path, Path]:
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "withfile").mkdir()
    (tmp_path / "withfile" / "units").write_text("a file where the study keeps its units\n")
    out = tmp_path / "existing.npz"
    assert main(["solve", "--robot", "pend3", "--samples", "2", "--quiet", "--out", str(out)]) == 0
    whole = out.read_bytes()
    (tmp_path / "truncated.npz").write_bytes(whole[: len(whole) // 3])
    (tmp_path / "unconverged.npz").write_bytes(unconverged)
    (tmp_path / "empty.npz").write_bytes(b"")
    np.savez(tmp_path / "nosummary.npz", entries=np.zeros((2, 3)))
    for name, summary in (
        ("schema7.npz", {"schema_version": 7}),
        ("nojob.npz", {"schema_version": 2}),
    ):
        text = np.frombuffer(json.dumps(summary).encode(), dtype=np.uint8)
        np.savez(tmp_path / name, **{"summary.json": text})
    return tmp_path, out


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    """Exit code and stderr of one in-process run; any exception but SystemExit fails."""
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's own usage errors
        code = int(stop.code or 0)
    except BaseException:  # noqa: BLE001 - a traceback is the failure under test
        pytest.fail(f"{argv} raised:\n{traceback.format_exc()}")
    return code, capsys.readouterr().err


@pytest.mark.parametrize(("command", "code", "pattern"), CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_a_named_error(command, code, pattern, scratch, capsys):
    tmp, out = scratch
    before = out.read_bytes()
    files = sorted(tmp.rglob("*"))
    argv = [a.format(tmp=tmp, out=out) for a in shlex.split(command)]
    got, err = run_cli(argv, capsys)
    assert got == code, err
    assert "Traceback" not in err
    assert re.search(pattern, err), err
    assert out.read_bytes() == before, "a refused run changed an existing output"
    if code == 2:  # refused before any work: no output of its own either
        assert sorted(tmp.rglob("*")) == files, "a refused run wrote a file"


def test_a_run_where_nothing_converges_still_writes_every_loop(scratch, capsys):
    tmp, _ = scratch
    argv = ["solve", "--max-nodes", "3", "--samples", "3", "--out", str(tmp / "none.npz")]
    assert run_cli(argv, capsys)[0] == 1
    result = JobResult.read(tmp / "none.npz")
    assert [c.status for c in result.candidates] == [StopReason.NODE_CAP] * 3
    assert result.shortest is None and len(result.order) == 0


def test_an_output_that_fails_at_the_end_is_saved_elsewhere(scratch, capsys, monkeypatch):
    # the disk fills up between the check and the write: the loops are kept in the temp folder
    import errno

    tmp, _ = scratch
    target = tmp / "full.npz"
    real_write = JobResult.write

    def write(self: JobResult, path: str | Path) -> Path:
        if Path(path) == target:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_write(self, path)

    monkeypatch.setattr(JobResult, "write", write)
    monkeypatch.setattr("tempfile.tempdir", str(tmp / "fallback"))
    (tmp / "fallback").mkdir()
    argv = ["solve", "--robot", "pend3", "--samples", "2", "--no-timing", "--out", str(target)]
    code, err = run_cli(argv, capsys)
    assert code == 1 and not target.exists()
    match = re.search(r"No space left on device\); written to (\S+) instead", err)
    assert match, err
    saved = JobResult.read(match.group(1))
    assert len(saved.candidates) == 2 and saved.shortest is not None


def test_unconverged_loops_play_when_chosen_by_index(scratch, capsys):
    tmp, _ = scratch
    page = tmp / "chosen.html"
    argv = ["view", str(tmp / "unconverged.npz"), "--candidates", "0", "1", "--html", str(page)]
    code, err = run_cli(argv, capsys)
    assert code == 0, err
    assert page.stat().st_size > 0


def test_a_closed_csv_with_a_byte_order_mark_is_solved(scratch, capsys):
    tmp, _ = scratch
    (tmp / "bom.csv").write_bytes(b"\xef\xbb\xbf" + FILES["closed.csv"].encode())
    argv = ["solve", "--loop", "csv", "--csv", str(tmp / "bom.csv"), "--samples", "2"]
    code, err = run_cli([*argv, "--quiet", "--no-timing"], capsys)
    assert code in (0, 1), err  # solved (whether the loops converge is not the point)
    assert "the path is open" not in err and "Traceback" not in err


def test_help_describes_the_real_default_loop(capsys):
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    text = capsys.readouterr().out
    assert "any other\narm a 10 cm square in the tool's x-y plane" in text


@pytest.mark.parametrize(
    "command", ["solve --samples 0", "solve --bogus", "study --jobs 0", "view", "solve --loop x"]
)
def test_usage_errors_are_one_line_naming_the_help(command, capsys):
    code, err = run_cli(shlex.split(command), capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err  # not argparse's usage block first
    prog = "rik-pin " + command.split()[0]
    assert lines[0].startswith(f"{prog}: error: ") and lines[0].endswith(f"(see {prog} --help)")


def _commands_into(folder: Path) -> list[tuple[list[str], str]]:
    """solve and study with their outputs in ``folder``, and the message each must give."""
    study = shlex.split(STUDY)
    return [
        (["solve", "--samples", "2", "--out", str(folder / "r.npz")], r"--out .*r\.npz: cannot"),
        (["study", *study, "--out", str(folder / "st")], r"cannot create a folder in"),
        (["study", *study, "--out", str(folder)], r"--out .*: cannot write in"),
    ]


def test_an_immutable_folder_is_refused_before_any_work(tmp_path, capsys):
    folder = tmp_path / "immutable"
    folder.mkdir()
    made = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"cannot make a folder immutable here: {made.stderr.strip() or 'chattr'}")
    try:
        for argv, pattern in _commands_into(folder):
            code, err = run_cli(argv, capsys)
            assert code == 2 and "Traceback" not in err, err
            assert re.search(pattern, err) and "Operation not permitted" in err, err
        assert list(folder.iterdir()) == []
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=True)


def _as_nobody(argv: list[str]) -> tuple[int, str]:
    """Run ``main(argv)`` in a forked child as the user nobody; its exit code and stderr.

    A fork, not a new interpreter: this interpreter may live where nobody cannot read it
    (``/root/.pyenv``). The commands' modules are imported first, so the child reads no file
    of the interpreter's.
    """
    import rik_pin.cli.solve
    import rik_pin.cli.study  # noqa: F401 - imported before the fork

    nobody = pwd.getpwnam("nobody")
    read, write = os.pipe()
    child = os.fork()
    if child == 0:  # pragma: no cover - the child
        code = 99
        try:
            os.close(read)
            os.dup2(write, 2)
            os.setgroups([])
            os.setgid(nobody.pw_gid)
            os.setuid(nobody.pw_uid)
            sys.stderr = os.fdopen(2, "w", buffering=1)
            code = main(argv)
        except BaseException:  # noqa: BLE001 - the traceback is the parent's to see
            traceback.print_exc()
        finally:
            sys.stderr.flush()
            os._exit(code)
    os.close(write)
    with os.fdopen(read) as pipe:
        err = pipe.read()
    _, status = os.waitpid(child, 0)
    return os.waitstatus_to_exitcode(status), err


def test_a_read_only_folder_is_refused_for_a_user_who_cannot_write_it(capsys):
    if os.geteuid() == 0:
        try:
            pwd.getpwnam("nobody")
        except KeyError:
            pytest.skip("running as root and there is no user 'nobody' to run as")
        run_as = _as_nobody
    else:
        run_as = None
    base = Path(tempfile.mkdtemp(prefix="rik-pin-readonly-"))  # /tmp: nobody can reach it
    try:
        base.chmod(0o755)
        folder = base / "readonly"
        folder.mkdir(mode=0o555)
        folder.chmod(0o555)
        if os.geteuid() != 0 and os.access(folder, os.W_OK):
            pytest.skip("this user can write in a mode-555 folder")
        for argv, pattern in _commands_into(folder):
            code, err = run_as(argv) if run_as else run_cli(argv, capsys)
            assert code == 2 and "Traceback" not in err, err
            assert re.search(pattern, err) and "Permission denied" in err, err
        assert list(folder.iterdir()) == []
    finally:
        folder.chmod(0o755)
        shutil.rmtree(base)
