"""Fixtures of the playback tests: solved pend3 loops and a real headless Chromium."""

import os
import shutil

import numpy as np
import pytest

from rik_pin import line, sample_entry_configurations, solve_all
from rik_pin.viz import CHROMIUM_ARGS

#: Chromium executable of the browser tests (Debian's package by default).
CHROMIUM = os.environ.get("RIK_PIN_CHROMIUM", "/usr/bin/chromium")


@pytest.fixture(scope="session")
def pend3_loops(pend3):
    """(arm, loop, 12 solved Q-loops) of a 0.5 m out-and-back line of pend3."""
    loop = line([2.0, 0.1], [0.0, 0.5])
    entries = sample_entry_configurations(pend3, loop.start, 12, np.random.default_rng(0))
    loops = solve_all(pend3, loop, entries.configurations)
    assert sum(q.converged for q in loops) >= 2
    return pend3, loop, loops


@pytest.fixture(scope="session")
def chromium() -> str:
    if not shutil.which(CHROMIUM) and not os.path.exists(CHROMIUM):
        if os.environ.get("CI"):
            pytest.fail(f"Chromium not found at {CHROMIUM}: CI must install Debian's chromium")
        pytest.skip(f"Chromium not found at {CHROMIUM} (apt-get install chromium)")
    return CHROMIUM


@pytest.fixture(scope="module")
def browser(chromium):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=chromium, args=list(CHROMIUM_ARGS))
        yield instance
        instance.close()
