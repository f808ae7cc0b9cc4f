"""Ctrl-C and closed pipes: no traceback, the finished loops saved, exit 130."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from rik_pin.job import JobResult

ROOT = Path(__file__).resolve().parents[2]
SOLVE = [sys.executable, str(ROOT / "scripts" / "solve.py")]


def test_ctrl_c_while_solving_saves_the_finished_loops(tmp_path):
    out = tmp_path / "partial.npz"
    # at a 1e-5 m tolerance 5000 pend5 loops take several seconds (chunks of 64 entries
    # between progress updates, where Ctrl-C lands): time to interrupt
    command = [*SOLVE, "--robot", "pend5", "--samples", "5000", "--tolerance", "1e-5"]
    command += ["--no-timing"]
    process = subprocess.Popen(
        [*command, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    seen = ""
    deadline = time.time() + 120
    while "solving loops:" not in seen and time.time() < deadline:
        seen += process.stderr.read(1)
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    stderr = seen + stderr
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr
    match = re.search(r"interrupted: (\d+) of 5000 loops were solved", stderr)
    assert match, stderr
    result = JobResult.read(out)
    finished = len(result.candidates)
    assert 0 < finished < 5000 and finished == int(match.group(1))
    assert result.interrupted
    assert result.entry_index.tolist() == list(range(finished))  # the first entries, in order
    assert f"wrote {out}" in stdout


def test_ctrl_c_before_solving_exits_130_quietly():
    process = subprocess.Popen(
        [*SOLVE, "--robot", "pend5", "--samples", "100000", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(4)  # importing and sampling 100 000 entries takes longer than this
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr


def test_a_closed_pipe_is_quiet():
    # 2000 table rows (about 140 kB) overflow the pipe's buffer once head has gone
    command = " ".join(SOLVE) + " --robot pend5 --samples 2000 --show 2000 --quiet | head -1"
    result = subprocess.run(["bash", "-c", command], capture_output=True, text=True, timeout=120)
    assert len(result.stdout.splitlines()) == 1
    assert "Traceback" not in result.stderr and "BrokenPipe" not in result.stderr


def test_ctrl_c_while_timing_keeps_every_loop_and_the_cycles_found(tmp_path, monkeypatch, capsys):
    # timed one loop per native call here; Ctrl-C at the third keeps the two cycles found
    import rik_pin.job.run as job_run
    from rik_pin.cli.solve import main

    real, calls = job_run.time_candidates, []
    monkeypatch.setattr(job_run, "TIMING_CHUNK", 1)

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(job_run, "time_candidates", interrupted)
    out = tmp_path / "partial.npz"
    argv = ["--robot", "pend3", "--samples", "6", "--seed", "1", "--quiet", "--out", str(out)]
    assert main(argv) == 130
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert "interrupted: 6 of 6 loops were solved" in captured.err
    result = JobResult.read(out)
    assert result.interrupted and len(result.candidates) == 6
    assert np.isfinite(result.cycle_times[:2]).all() and np.isnan(result.cycle_times[2:]).all()
    # one line for the loops left untimed, not one per loop
    converged_left = sum(c.converged for c in result.candidates[2:])
    assert converged_left >= 2
    assert captured.err.count("not timed") == 1
    assert f"warning: {converged_left} candidates not timed: interrupted (Ctrl-C)" in captured.err
    assert f"wrote {out}" in captured.out


def test_ctrl_c_while_solving_the_selected_entries(tmp_path, monkeypatch, capsys):
    # --select: Ctrl-C after two of the five chosen loops; the choice still lists all five
    import rik_pin.job.run as job_run
    from rik_pin.cli.solve import main
    from rik_pin.solver import SweepInterrupted

    real = job_run.solve_all

    def interrupted(arm, loop, configurations, *args, **kwargs):
        raise SweepInterrupted(real(arm, loop, configurations[:2], *args, **kwargs))

    monkeypatch.setattr(job_run, "solve_all", interrupted)
    out = tmp_path / "partial.npz"
    argv = ["--samples", "20", "--select", "lhat", "--top", "5", "--quiet", "--no-timing"]
    assert main([*argv, "--out", str(out)]) == 130
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    assert "interrupted: 2 of 5 loops were solved" in captured.err
    result = JobResult.read(out)
    assert result.interrupted and len(result.candidates) == 2
    chosen = sorted(result.ranking[:5].tolist())
    assert result.entry_index.tolist() == chosen[:2]  # the first two chosen, in entry order
    lines = [line for line in captured.out.splitlines() if line.startswith("  #")]
    assert len(lines) == 5
    for line in lines:
        entry = int(line.split("entry ")[1].split(" ")[0])
        if entry in chosen[:2]:
            assert f"(candidate {chosen.index(entry)})" in line
        else:
            assert "(not solved: interrupted)" in line
