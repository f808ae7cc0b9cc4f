"""``python -m rik_pin`` runs the ``rik-pin`` command."""

import sys

from .cli.main import main

sys.exit(main())
