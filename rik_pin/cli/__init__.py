"""Command-line layer: ``rik-pin solve|study|view``, thin argument parsing over the API."""

from __future__ import annotations


def main(argv: list[str] | None = None) -> int:
    """The ``rik-pin`` command (:func:`rik_pin.cli.main.main`)."""
    from .main import main as run

    return run(argv)


__all__ = ["main"]
