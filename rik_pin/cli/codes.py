"""Exit codes of the ``rik-pin`` command (a module that imports nothing, for a fast start)."""

#: Exit code of a run where no loop converged (or an output could not be written).
NOT_CONVERGED = 1
#: Exit code of a run stopped by bad input (before any work).
BAD_INPUT = 2
#: Exit code of a run stopped by Ctrl-C (128 + SIGINT), after saving what was finished.
INTERRUPTED = 130


def stopped_by(signum: int) -> int:
    """Exit code of a run a signal stopped: 128 + its number (130 for Ctrl-C, 143 SIGTERM)."""
    return 128 + int(signum)
