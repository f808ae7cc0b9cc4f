"""Property: no argument vector and no CSV content ends in a traceback (hypothesis).

Random vectors mix real options with bad values (non-numbers, NaN, inf, negative, zero,
huge); each run must end with exit code 0, 1 or 2 and no exception, and anything on stderr
must be a named error (``error: ...`` or argparse's usage).
"""

from __future__ import annotations

import traceback
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from rik_pin.cli.main import main

VALUES = ["0", "1", "-1", "3", "2.5", "nan", "inf", "-inf", "1e9", "abc", "", "3.5", "0.1"]
#: Options of solve with how many values they take (a bounded amount of work each).
OPTIONS = {
    "--x0": 2, "--delta": 2, "--width": 1, "--height": 1, "--radius": 1, "--side1": 2,
    "--side2": 2, "--q0": 5, "--q-start": 5, "--samples": 1, "--grid": 1, "--seed": 1,
    "--tolerance": 1, "--entry-tolerance": 1, "--max-nodes": 1, "--top": 1, "--show": 1,
    "--orientation-weight": 1, "--lock": 1,
}  # fmt: skip
FLAGS = ["--relative", "--faithful", "--ignore-limits", "--close", "--allow-unreachable"]
CHOICES = {
    "--loop": ["line", "rectangle", "circle", "parallelogram", "csv", "spiral"],
    "--select": ["e1", "lhat", "e9"],
    "--variant": ["q0", "band", "zz"],
    "--task-space": ["xy", "xyz", "pose"],
    "--cycle": ["stop", "continuous", "zz"],
    "--rank-by": ["length", "time", "zz"],
    "--backend": ["native", "python"],  # gone from solve (issue 17): refused, exit 2
}

option = st.one_of(
    st.sampled_from(sorted(OPTIONS)).flatmap(
        lambda name: st.lists(
            st.sampled_from(VALUES), min_size=OPTIONS[name], max_size=OPTIONS[name]
        ).map(lambda v: [name, *v])  # fmt: skip
    ),
    st.sampled_from(FLAGS).map(lambda f: [f]),
    st.sampled_from(sorted(CHOICES)).flatmap(
        lambda name: st.sampled_from(CHOICES[name]).map(lambda v: [name, v])
    ),
)


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as stop:
        code = int(stop.code or 0)
    except BaseException:  # noqa: BLE001 - the property under test
        pytest.fail(f"rik-pin {' '.join(argv)} raised:\n{traceback.format_exc()}")
    return code, capsys.readouterr().err


def check(code: int, err: str) -> None:
    event(f"exit code {code}")
    assert code in (0, 1, 2), err
    assert "Traceback" not in err
    if code == 2:
        assert "error: " in err


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(option, max_size=5))
def test_random_solve_arguments_never_raise(capsys, parts):
    argv = ["solve", "--robot", "pend5", "--quiet", "--samples", "3", "--max-nodes", "60"]
    argv += [word for part in parts for word in part]
    check(*run(argv, capsys))


cell = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["3.5", "0.1", "0.6", "x", "", " ", "1e400", "--", "3,5"]),
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(rows=st.lists(st.lists(cell, min_size=0, max_size=4), max_size=6),
       close=st.booleans())  # fmt: skip
def test_random_csv_files_never_raise(tmp_path: Path, capsys, rows, close):
    path = tmp_path / "fuzz.csv"
    path.write_text("\n".join(",".join(row) for row in rows))
    argv = ["solve", "--robot", "pend5", "--quiet", "--samples", "2", "--loop", "csv"]
    argv += ["--csv", str(path), "--max-nodes", "60", *(["--close"] if close else [])]
    check(*run(argv, capsys))
