"""The ``rik-pin`` command: ``rik-pin solve|study|view [options]``."""

from __future__ import annotations

import sys
from collections.abc import Callable

from . import solve, study, view

COMMANDS: dict[str, Callable[[list[str] | None], int]] = {
    "solve": solve.main,
    "study": study.main,
    "view": view.main,
}

USAGE = """usage: rik-pin {solve,study,view} [options]

  solve   solve a loop from many entry configurations and rank them (rik-pin solve --help)
  study   the paper's correlation study, or a study of any arm (rik-pin study --help)
  view    replay a results file in meshcat (rik-pin view --help)
"""


def main(argv: list[str] | None = None) -> int:
    """Dispatch to the sub-command; returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("-h", "--help"):
        print(USAGE, end="")
        return 0
    if not args:  # a usage error: the usage goes to stderr, as argparse's do
        print(USAGE, end="", file=sys.stderr)
        return 2
    command, rest = args[0], args[1:]
    if command not in COMMANDS:
        valid = ", ".join(COMMANDS)
        print(f"error: unknown command {command!r}; valid commands: {valid}\n", file=sys.stderr)
        print(USAGE, end="", file=sys.stderr)
        return 2
    return COMMANDS[command](rest)


if __name__ == "__main__":
    sys.exit(main())
