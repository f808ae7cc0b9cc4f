"""Command-line layer: ``rik-pin solve|study|view``, thin argument parsing over the API."""

from .main import main

__all__ = ["main"]
