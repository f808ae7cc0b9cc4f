"""Parsing of enum choices at the API boundary: strings become members or a named error."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from enum import Enum
from typing import TypeVar

from .errors import RikError, UnknownChoiceError

E = TypeVar("E", bound=Enum)


def parse_choice(
    cls: type[E],
    value: E | str,
    what: str = "",
    error: Callable[[object, Iterable[object]], RikError] | None = None,
) -> E:
    """The member of ``cls`` named by ``value`` (a member or its value string).

    Raises:
        UnknownChoiceError: ``value`` is not a member's value (the message lists them); or
            ``error(value, valid)`` when given.
    """
    if isinstance(value, cls):
        return value
    try:
        return cls(value)
    except ValueError:
        valid = [m.value for m in cls]
        if error is not None:
            raise error(value, valid) from None
        raise UnknownChoiceError(what or cls.__name__, value, valid) from None
