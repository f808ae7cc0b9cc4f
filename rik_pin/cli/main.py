"""The ``rik-pin`` command: ``rik-pin solve|study|view [options]``."""

from __future__ import annotations

import importlib
import sys

from .codes import INTERRUPTED

#: Sub-commands and their modules (imported only when run, so each starts fast).
COMMANDS = {"solve": "rik_pin.cli.solve", "study": "rik_pin.cli.study", "view": "rik_pin.cli.view"}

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
    try:  # a Ctrl-C while the command's modules load is an exit, not a traceback
        module = importlib.import_module(COMMANDS[command])
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        return INTERRUPTED
    return int(module.main(rest))


if __name__ == "__main__":
    sys.exit(main())
