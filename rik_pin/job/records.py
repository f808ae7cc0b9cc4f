"""Frozen option values to JSON records and back, by their type hints.

A job's parts (``ArmSpec``, ``LoopSpec``, ``BandOptions``, ``CollisionSpec``,
``TimingOptions``, :class:`~rik_pin.job.Choice`) are frozen dataclasses of numbers,
strings, enums, tuples and other such dataclasses; :func:`to_plain` writes one as plain
JSON and :func:`from_plain` rebuilds an equal value from it, so a results file records its
job exactly.
"""

from __future__ import annotations

import collections.abc
import dataclasses
import math
import types
import typing
from enum import Enum
from typing import Any

import numpy as np

from ..errors import ResultsFileError, RikError

#: How :func:`to_plain` writes the floats JSON has no number for (JSON writers make them null).
NON_FINITE = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf}


def to_plain(value: Any) -> Any:
    """``value`` as JSON-ready data: dataclasses as dicts, enums as values, tuples as lists.

    A NaN or infinite float is written as the string ``"nan"``, ``"inf"`` or ``"-inf"``
    (:data:`NON_FINITE`), which :func:`from_plain` reads back as that float.
    """
    if isinstance(value, float | np.floating) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, dict):
        return {str(k): to_plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        finite = value.dtype.kind not in "fc" or bool(np.all(np.isfinite(value)))
        return value.tolist() if finite else to_plain(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def from_plain(kind: Any, data: Any, where: str = "record") -> Any:
    """The value of type ``kind`` that :func:`to_plain` wrote as ``data``.

    Raises:
        ResultsFileError: ``data`` does not fit ``kind`` (the message names ``where``).
    """
    origin = typing.get_origin(kind)
    if origin in (typing.Union, types.UnionType):
        return _from_union(kind, data, where)
    if origin in (list, collections.abc.Sequence, tuple):
        return _from_items(kind, data, where)
    if kind is Any:
        return data
    if isinstance(kind, type) and issubclass(kind, tuple) and hasattr(kind, "_fields"):
        hints = typing.get_type_hints(kind)
        if not isinstance(data, list | tuple) or len(data) != len(kind._fields):
            raise ResultsFileError(f"{where}: expected {len(kind._fields)} items, got {data!r}")
        return kind(
            *(from_plain(hints[n], v, where) for n, v in zip(kind._fields, data, strict=True))
        )
    if isinstance(kind, type) and issubclass(kind, Enum):
        try:
            return kind(data)
        except ValueError:
            valid = ", ".join(str(m.value) for m in kind)
            raise ResultsFileError(f"{where}: {data!r} is not one of {valid}") from None
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return _from_dataclass(kind, data, where)
    return _from_scalar(kind, data, where)


def _from_union(kind: Any, data: Any, where: str) -> Any:
    """The value of the first type of the union ``kind`` that ``data`` fits (None if allowed)."""
    options = typing.get_args(kind)
    if data is None and type(None) in options:
        return None
    errors = []
    for option in options:
        if option is type(None):
            continue
        try:
            return from_plain(option, data, where)
        except (ResultsFileError, TypeError, ValueError) as exc:
            errors.append(str(exc))
    raise ResultsFileError(f"{where}: {data!r} fits none of {kind} ({'; '.join(errors)})")


def _from_items(kind: Any, data: Any, where: str) -> tuple[Any, ...]:
    """A tuple from a list: ``list[T]``, ``Sequence[T]``, ``tuple[T, ...]`` or a fixed tuple."""
    args = typing.get_args(kind)
    if not isinstance(data, list | tuple):
        raise ResultsFileError(f"{where}: expected a list, got {data!r}")
    if typing.get_origin(kind) is not tuple:
        (item,) = args
        return tuple(from_plain(item, v, where) for v in data)
    if len(args) == 2 and args[1] is Ellipsis:
        return tuple(from_plain(args[0], v, where) for v in data)
    if len(args) != len(data):
        raise ResultsFileError(f"{where}: expected {len(args)} items, got {data!r}")
    return tuple(from_plain(a, v, where) for a, v in zip(args, data, strict=True))


def _from_dataclass(kind: Any, data: Any, where: str) -> Any:
    """A frozen dataclass from its record: every key a field, the value's own checks run."""
    if not isinstance(data, dict):
        raise ResultsFileError(f"{where}: expected a {kind.__name__} record, got {data!r}")
    hints = typing.get_type_hints(kind)
    values = {}
    for f in dataclasses.fields(kind):
        if f.name in data:
            values[f.name] = from_plain(hints[f.name], data[f.name], f"{where}.{f.name}")
    unknown = set(data) - {f.name for f in dataclasses.fields(kind)}
    if unknown:
        raise ResultsFileError(f"{where}: unknown keys {sorted(unknown)} of {kind.__name__}")
    try:
        return kind(**values)
    except (RikError, TypeError, ValueError) as exc:  # the value's own checks refuse it
        raise ResultsFileError(f"{where}: {exc}") from None


def _from_scalar(kind: Any, data: Any, where: str) -> Any:
    """A float (``"nan"``, ``"inf"``, ``"-inf"`` included), int, str or bool."""
    if kind is float:
        if isinstance(data, str) and data in NON_FINITE:
            return NON_FINITE[data]
        if isinstance(data, bool) or not isinstance(data, int | float):
            raise ResultsFileError(f"{where}: expected a number, got {data!r}")
        return float(data)
    if kind is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ResultsFileError(f"{where}: expected an integer, got {data!r}")
        return data
    if kind in (str, bool):
        if not isinstance(data, kind):
            raise ResultsFileError(f"{where}: expected a {kind.__name__}, got {data!r}")
        return data
    raise TypeError(f"{where}: cannot rebuild a {kind!r}")


def pack_value(value: Any, prefix: str) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """A frozen dataclass as (JSON record, arrays): array fields under ``prefix + name``.

    Fields declared ``compare=False`` (wall times) go in the record too, so a read-back
    value keeps them.
    """
    record: dict[str, Any] = {}
    arrays: dict[str, np.ndarray] = {}
    for f in dataclasses.fields(value):
        item = getattr(value, f.name)
        if isinstance(item, np.ndarray):
            arrays[prefix + f.name] = item
            record[f.name] = {"array": prefix + f.name}
        else:
            record[f.name] = to_plain(item)
    return record, arrays


def unpack_value(
    kind: type, record: Any, arrays: collections.abc.Mapping[str, np.ndarray], where: str
) -> Any:
    """The value :func:`pack_value` wrote, of dataclass type ``kind``.

    Raises:
        ResultsFileError: the record or an array is missing or does not fit ``kind``.
    """
    if not isinstance(record, dict):
        raise ResultsFileError(f"{where}: expected a {kind.__name__} record, got {record!r}")
    hints = typing.get_type_hints(kind)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(kind):
        if f.name not in record:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ResultsFileError(f"{where}: lacks {f.name!r}")
            continue
        item = record[f.name]
        if isinstance(item, dict) and set(item) == {"array"}:
            key = item["array"]
            if key not in arrays:
                raise ResultsFileError(f"{where}: the array {key!r} is missing")
            values[f.name] = np.asarray(arrays[key])
        else:
            values[f.name] = from_plain(hints[f.name], item, f"{where}.{f.name}")
    try:
        return kind(**values)
    except (TypeError, ValueError) as exc:
        raise ResultsFileError(f"{where}: {exc}") from None
