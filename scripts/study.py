"""Shim: `python scripts/study.py ...` is `rik-pin study ...`."""

import sys

from rik_pin.cli.study import main

sys.exit(main())
