"""Command-line layer: ``rik-pin solve|study|view``, thin argument parsing over the API."""

from __future__ import annotations

# the function, bound after its module is imported (so the module cannot shadow it later)
from .main import main

__all__ = ["main"]
