"""Shim: `python scripts/view.py ...` is `rik-pin view ...`."""

import sys

from rik_pin.cli.main import main  # light: the command loads inside, where Ctrl-C exits 130

sys.exit(main(["view", *sys.argv[1:]]))
