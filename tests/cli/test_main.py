"""The ``rik-pin`` command: dispatch, usage, unknown commands, ``python -m rik_pin``."""

import runpy
import shutil
import sys
import types
from pathlib import Path

import pytest

from rik_pin.cli import main as cli_main
from rik_pin.cli.main import COMMANDS, main

USAGE_LINE = "usage: rik-pin {solve,study,view} [options]"


@pytest.fixture(scope="module")
def console_script():
    """The ``rik-pin`` console script of this interpreter's environment."""
    found = shutil.which("rik-pin", path=str(Path(sys.executable).parent))
    assert found, "the rik-pin console script is not installed next to this python"
    return found


def test_the_package_exports_main(capsys):
    assert cli_main(["--help"]) == 0  # rik_pin.cli.main runs the command
    assert capsys.readouterr().out.startswith(USAGE_LINE)
    assert set(COMMANDS) == {"solve", "study", "view"}


def test_no_arguments_prints_the_usage(capsys):
    assert main([]) == 2
    out, err = capsys.readouterr()
    assert err.startswith(USAGE_LINE) and out == ""
    for command in ("solve", "study", "view"):
        assert f"rik-pin {command} --help" in err


@pytest.mark.parametrize("flag", ["-h", "--help"])
def test_help_prints_the_usage_and_succeeds(flag, capsys):
    assert main([flag]) == 0
    out, err = capsys.readouterr()
    assert out.startswith(USAGE_LINE) and err == ""


def test_unknown_command_exits_2_naming_the_valid_ones(capsys):
    assert main(["slove", "--robot", "pend5"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert "error: unknown command 'slove'; valid commands: solve, study, view" in err
    assert USAGE_LINE in err


def test_commands_dispatch_with_the_rest_of_the_arguments(monkeypatch):
    calls = []
    fake = types.ModuleType("fake_solve")
    fake.main = lambda argv: calls.append(argv) or 7
    monkeypatch.setitem(sys.modules, "fake_solve", fake)
    monkeypatch.setitem(COMMANDS, "solve", "fake_solve")
    assert main(["solve", "--robot", "pend3", "--quiet"]) == 7
    assert calls == [["--robot", "pend3", "--quiet"]]


def test_sys_argv_is_the_default(monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", ["rik-pin", "--help"])
    assert main() == 0
    assert capsys.readouterr().out.startswith(USAGE_LINE)


def test_console_script_without_arguments(console_script, run, tmp_path):
    done = run(console_script, cwd=tmp_path)
    assert done.returncode == 2
    assert USAGE_LINE in done.stderr and "Traceback" not in done.stderr


def test_console_script_unknown_command(console_script, run, tmp_path):
    done = run(console_script, "bogus", cwd=tmp_path)
    assert done.returncode == 2
    assert "valid commands: solve, study, view" in done.stderr
    assert "Traceback" not in done.stderr


def test_python_dash_m_runs_a_command(run, tmp_path):
    done = run("python", "-m", "rik_pin", "solve", "--help", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: rik-pin solve")
    assert "--robot NAME" in done.stdout and done.stderr == ""


@pytest.mark.parametrize("script", ["solve", "study", "view"])
def test_scripts_are_shims_of_the_commands(script, root, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [f"scripts/{script}.py", "--help"])
    with pytest.raises(SystemExit) as exited:
        runpy.run_path(str(root / "scripts" / f"{script}.py"), run_name="__main__")
    assert exited.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: rik-pin {script}")
    text = (root / "scripts" / f"{script}.py").read_text()  # the command's own main, light
    assert "from rik_pin.cli.main import main" in text and f'main(["{script}"' in text


def test_argparse_errors_name_the_command(run, tmp_path):
    done = run("python", "-m", "rik_pin", "solve", "--loop", "spiral", cwd=tmp_path)
    assert done.returncode == 2
    assert "rik-pin solve: error: argument --loop: invalid choice: 'spiral'" in done.stderr
