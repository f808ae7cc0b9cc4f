"""The machine a benchmark ran on, for its JSON results."""

from __future__ import annotations

import os
import platform


def machine() -> dict[str, object]:
    """Python version, processor and CPU count."""
    return {
        "python": platform.python_version(),
        "processor": platform.machine(),
        "cpus": os.cpu_count(),
    }
