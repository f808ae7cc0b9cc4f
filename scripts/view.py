"""Shim: `python scripts/view.py ...` is `rik-pin view ...`."""

import sys

from rik_pin.cli.view import main

sys.exit(main())
