"""Shim: `python scripts/solve.py ...` is `rik-pin solve ...`."""

import sys

from rik_pin.cli.main import main  # light: the solver loads inside, where Ctrl-C exits 130

sys.exit(main(["solve", *sys.argv[1:]]))
