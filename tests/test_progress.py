"""The deferred progress bar: no bar (and no tqdm) for short work, tqdm's bar for long."""

from __future__ import annotations

import time

from rik_pin._progress import Progress


def test_short_work_shows_no_bar_and_counts(capsys):
    with Progress(10, "solving loops", "loop", delay=60.0) as bar:
        for _ in range(10):
            bar.update(1)
        assert bar.bar is None and bar.n == 10
    assert "solving loops" not in capsys.readouterr().err


def test_long_work_shows_the_bar_from_the_count_done(capsys):
    bar = Progress(10, "solving loops", "loop", delay=0.05, initial=2)
    bar.update(3)  # before the delay: counted, no bar
    assert bar.bar is None and bar.n == 5
    time.sleep(0.06)
    bar.update(1)  # after it: the bar appears at 6 of 10
    assert bar.bar is not None and bar.bar.n == 6 and bar.bar.total == 10
    bar.update(4)
    assert bar.bar.n == 10
    bar.close()
    assert bar.bar is None
    err = capsys.readouterr().err
    assert "solving loops" in err and "10/10" in err


def test_a_disabled_bar_never_appears(capsys):
    bar = Progress(3, "sampling entries", "entry", enabled=False, delay=0.0)
    time.sleep(0.01)
    bar.update(3)
    assert bar.bar is None
    bar.close()
    assert capsys.readouterr().err == ""
