"""Shim: `python scripts/study.py ...` is `rik-pin study ...`."""

import sys

from rik_pin.cli.main import main  # light: the command loads inside, where Ctrl-C exits 130

sys.exit(main(["study", *sys.argv[1:]]))
