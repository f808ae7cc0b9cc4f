"""Shim: `python scripts/solve.py ...` is `rik-pin solve ...`."""

import sys

from rik_pin.cli.solve import main

sys.exit(main())
