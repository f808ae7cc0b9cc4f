"""A progress bar that appears only once the work has lasted a moment.

Short work (the main job's 100 loops take 40 ms) shows no bar and never imports tqdm (about
60 ms of a command's start-up); long work gets tqdm's bar from the first update after
``delay`` seconds, starting at the count already done.
"""

from __future__ import annotations

import time
from types import TracebackType
from typing import Any

#: Seconds of work before a bar appears (tqdm's own ``delay``, but without its import).
DELAY = 0.5


class Progress:
    """Counts finished work and shows tqdm's bar once the work has lasted ``delay`` [s].

    Args:
        total: units of work.
        desc: the bar's label.
        unit: the unit's name.
        enabled: whether a bar may appear at all.
        initial: units already done (a resumed sweep).
        delay: seconds before the bar appears.
    """

    def __init__(
        self,
        total: int,
        desc: str,
        unit: str,
        enabled: bool = True,
        initial: int = 0,
        delay: float = DELAY,
    ) -> None:
        self.total, self.desc, self.unit = total, desc, unit
        self.enabled, self.n, self.delay = enabled, initial, delay
        self.started = time.perf_counter()
        self.bar: Any = None
        if enabled and delay <= 0.0:
            self._show()

    def _show(self) -> None:
        from tqdm.auto import tqdm  # only once a bar is due

        self.bar = tqdm(total=self.total, initial=self.n, desc=self.desc, unit=self.unit)

    def update(self, n: int = 1) -> None:
        """Count ``n`` more finished units (and show the bar if it is due)."""
        self.n += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.enabled and time.perf_counter() - self.started >= self.delay:
            self._show()

    def close(self) -> None:
        """Close the bar, if one is shown."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()
