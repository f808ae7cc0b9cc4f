"""Fixtures of the command-line tests: the checkout, and running a command in a subprocess."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

#: The repository root (this file is tests/cli/conftest.py).
REPOSITORY = Path(__file__).resolve().parents[2]


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "slow: takes tens of seconds (still in the default run; -m 'not slow' skips)"
    )


@pytest.fixture(scope="session")
def root() -> Path:
    return REPOSITORY


@pytest.fixture(scope="session")
def run():
    """``run(*argv, cwd=..., timeout=...)``: a finished subprocess, output as text.

    ``argv[0] == "python"`` is this interpreter; MPLBACKEND=Agg so no figure opens.
    """

    def call(*argv, cwd=REPOSITORY, timeout=300, env=None):
        argv = [sys.executable if a == "python" else str(a) for a in argv]
        environment = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1", **(env or {})}
        return subprocess.run(
            argv, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=environment
        )

    return call
