"""Value semantics for frozen dataclasses that hold numpy arrays.

Equality and hashing by content: arrays by shape, dtype and bytes; NaN equals NaN. Caches an
object keeps in its ``__dict__`` (native handles) are left out of its pickled state.
"""

from __future__ import annotations

import math
from dataclasses import fields
from enum import Enum
from typing import Any

import numpy as np


def _freeze(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return ("array", value.shape, value.dtype.str, np.ascontiguousarray(value).tobytes())
    if isinstance(value, (list, tuple)):
        return tuple(_freeze(v) for v in value)
    if isinstance(value, dict):
        return tuple(sorted((str(k), _freeze(v)) for k, v in value.items()))
    if isinstance(value, Enum):
        return value
    if isinstance(value, (float, np.floating)):
        return ("nan",) if math.isnan(value) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


class ArrayValue:
    """Mixin: ``==`` and ``hash`` over the dataclass fields, arrays compared by content.

    Fields declared with ``compare=False`` (wall-clock timings) are left out.
    """

    def _value_key(self) -> tuple[Any, ...]:
        return tuple(
            _freeze(getattr(self, f.name))
            for f in fields(self)  # type: ignore[arg-type]
            if f.compare
        )

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        assert isinstance(other, ArrayValue)
        return self._value_key() == other._value_key()

    def __hash__(self) -> int:
        return hash(self._value_key())


#: Attribute-name prefixes of caches kept in an object's ``__dict__`` (native handles, lazily
#: read geometry): left out of the pickled and deep-copied state and rebuilt on first use.
CACHE_PREFIXES = ("_native", "_cached")


def without_caches(state: dict[str, Any]) -> dict[str, Any]:
    """A copy of an object's ``__dict__`` without its cache entries (:data:`CACHE_PREFIXES`)."""
    return {k: v for k, v in state.items() if not k.startswith(CACHE_PREFIXES)}
