"""Q-loops as a few flat numpy arrays, for a binary results file, and back.

:func:`pack_loops` turns N loops into the arrays below (each key after an optional
``prefix``, so one file can hold several sets of loops); :func:`unpack_loops` rebuilds
the loops, equal to the packed ones. The layout is plain numpy, so a reader needs no
rik_pin: loop ``i``'s nodes are rows ``nodes_offset[i]:nodes_offset[i + 1]`` of ``s``,
``q`` and ``x``, and its message is
``message_utf8[message_offset[i]:message_offset[i + 1]].tobytes().decode()``.

========================  ===============  ===============================================
key                       shape, dtype     content
========================  ===============  ===============================================
``nodes_offset``          (N + 1,) int64   first node row of each loop, then the total K
``s``                     (K,) float64     node parameters s_k [m], loop after loop
``q``                     (K, nq) float64  node configurations
``x``                     (K, m) float64   the X-loop at the nodes [m] (m: target size)
``q_m``                   (N, nq) float64  first band step's configuration (NaN if none)
``length_rad``            (N,) float64     L [rad] (NaN unless solved)
``max_error``             (N,) float64     largest tracking error [m]
``integral_error``        (N,) float64     integral of the tracking error [m^2]
``newton_iterations``     (N,) int64       Newton iterations of every band step
``band_steps``            (N,) int64       band steps taken
``recovered_steps``       (N,) int64       band steps recovered by continuation
``status``                (N,) uint8       index into ``status_names``
``status_names``          (S,) unicode     the :class:`StopReason` values, in code order
``message_utf8``          (B,) uint8       every message in UTF-8, one after another
``message_offset``        (N + 1,) int64   first byte of each message, then the total B
========================  ===============  ===============================================

With no loops, ``q``, ``x`` and ``q_m`` are (0, 0). The float arrays keep the loops' own
dtype (float64 for every loop rik_pin makes), so the round trip is exact, NaN included. A
file written before ``recovered_steps`` existed reads with 0 there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ResultsFileError
from .qloop import QLoop, StopReason

#: The array keys :func:`pack_loops` writes (before the prefix).
LOOP_KEYS = (
    "nodes_offset",
    "s",
    "q",
    "x",
    "q_m",
    "length_rad",
    "max_error",
    "integral_error",
    "newton_iterations",
    "band_steps",
    "recovered_steps",
    "status",
    "status_names",
    "message_utf8",
    "message_offset",
)

#: The per-loop numbers among them, QLoop's fields of the same names.
_SCALAR_KEYS = (
    "length_rad",
    "max_error",
    "integral_error",
    "newton_iterations",
    "band_steps",
    "recovered_steps",
)
_STATUS_CODE = {member: code for code, member in enumerate(StopReason)}
#: Messages may hold lone surrogates (any Python str round-trips).
_UTF8_ERRORS = "surrogatepass"


def _offsets(counts: Sequence[int]) -> np.ndarray:
    """(N + 1,) int64: 0, then the running totals of ``counts``."""
    out = np.zeros(len(counts) + 1, dtype=np.int64)
    np.cumsum(np.asarray(counts, dtype=np.int64), out=out[1:])
    return out


def _join(name: str, parts: list[np.ndarray], ndim: int, stack: bool = False) -> np.ndarray:
    """The loops' ``name`` arrays joined along the first axis (stacked if ``stack``).

    Raises:
        ValueError: the parts are not all ``ndim``-D of one width.
    """
    if not parts:
        return np.zeros((0,) * (ndim + stack))
    try:
        out = np.stack(parts) if stack else np.concatenate(parts)
    except ValueError as exc:  # numpy: mixed dimensions or widths
        raise ValueError(f"the loops' {name} arrays do not fit together ({exc})") from None
    if out.ndim != ndim + stack:
        shape = "(nodes,)" if ndim == 1 else "(nodes, width)"
        raise ValueError(f"every loop's {name} must be {ndim}-D, {shape}")
    return out


def pack_loops(loops: Sequence[QLoop], prefix: str = "") -> dict[str, np.ndarray]:
    """The loops as flat arrays (keys and layout in the module docstring).

    Args:
        loops: the loops, in candidate order; they share nq and the target size (one arm,
            one X-loop), as the loops of one run do.
        prefix: put before every key (e.g. ``"cand/"``) so one file holds several sets.

    Returns:
        The arrays by ``prefix + key`` for every key of :data:`LOOP_KEYS`.

    Raises:
        ValueError: a loop's arrays have the wrong number of dimensions or nodes, or the
            loops' widths of ``q``, ``x`` or ``q_m`` differ.
    """
    loops = list(loops)
    s_parts = [loop.s for loop in loops]
    q_parts = [loop.q for loop in loops]
    x_parts = [loop.x for loop in loops]
    s, q, x = _join("s", s_parts, 1), _join("q", q_parts, 2), _join("x", x_parts, 2)
    counts = [len(part) for part in s_parts]
    for name, parts in (("q", q_parts), ("x", x_parts)):
        if [len(part) for part in parts] != counts:
            raise ValueError(f"a loop's {name} has not one row per node of s")
    q_m = _join("q_m", [loop.q_m for loop in loops], 1, stack=True)
    try:
        codes = [_STATUS_CODE[loop.status] for loop in loops]
    except KeyError as exc:
        raise ValueError(f"not a StopReason: {exc.args[0]!r}") from None
    messages = [loop.message.encode("utf-8", _UTF8_ERRORS) for loop in loops]
    arrays = {
        "nodes_offset": _offsets(counts),
        "s": s,
        "q": q,
        "x": x,
        "q_m": q_m,
        "length_rad": np.array([loop.length_rad for loop in loops], dtype=np.float64),
        "max_error": np.array([loop.max_error for loop in loops], dtype=np.float64),
        "integral_error": np.array([loop.integral_error for loop in loops], dtype=np.float64),
        "newton_iterations": np.array([loop.newton_iterations for loop in loops], np.int64),
        "band_steps": np.array([loop.band_steps for loop in loops], dtype=np.int64),
        "recovered_steps": np.array([loop.recovered_steps for loop in loops], np.int64),
        "status": np.array(codes, dtype=np.uint8),
        "status_names": np.array([member.value for member in StopReason], dtype=np.str_),
        "message_utf8": np.frombuffer(bytearray(b"".join(messages)), dtype=np.uint8),
        "message_offset": _offsets([len(m) for m in messages]),
    }
    return {prefix + key: value for key, value in arrays.items()}


def _offsets_check(name: str, offsets: np.ndarray, count: int, total: int) -> None:
    """Raise unless ``offsets`` is (count + 1,) integers rising from 0 to ``total``."""
    if offsets.shape != (count + 1,) or offsets.dtype.kind not in "iu":
        raise ResultsFileError(
            f"{name} must be {count + 1} integers, not {offsets.dtype} {offsets.shape}"
        )
    if offsets[0] != 0 or offsets[-1] != total or np.any(np.diff(offsets) < 0):
        raise ResultsFileError(f"{name} must rise from 0 to {total}")


def unpack_loops(arrays: Mapping[str, np.ndarray], prefix: str = "") -> tuple[QLoop, ...]:
    """The loops :func:`pack_loops` packed, equal to them.

    Every loop's ``s``, ``q`` and ``x`` are views into the packed arrays (no copy).

    Args:
        arrays: the arrays by key (e.g. from :func:`rik_pin._io.read_npz`); other keys are
            ignored.
        prefix: the prefix the loops were packed with.

    Returns:
        The loops, in the packed order.

    Raises:
        ResultsFileError: an array is missing or its shape, dtype or content does not fit
            the layout (the message names the key).
    """

    def get(key: str) -> np.ndarray:
        try:
            return np.asarray(arrays[prefix + key])
        except KeyError:
            raise ResultsFileError(f"the packed loops lack the array {prefix + key!r}") from None

    offsets = get("nodes_offset")
    if offsets.ndim != 1 or len(offsets) == 0:
        raise ResultsFileError(f"{prefix}nodes_offset must be a 1-D array of N + 1 integers")
    count = len(offsets) - 1
    s, q, x, q_m = get("s"), get("q"), get("x"), get("q_m")
    _offsets_check(prefix + "nodes_offset", offsets, count, len(s))
    if s.ndim != 1 or q.ndim != 2 or x.ndim != 2 or len(q) != len(s) or len(x) != len(s):
        raise ResultsFileError(
            f"{prefix}s, q and x must be (K,), (K, nq) and (K, m); they are {s.shape}, "
            f"{q.shape} and {x.shape}"
        )
    if q_m.ndim != 2 or len(q_m) != count:
        raise ResultsFileError(f"{prefix}q_m must be ({count}, nq), not {q_m.shape}")
    scalars: dict[str, list[Any]] = {}
    if prefix + "recovered_steps" not in arrays:  # written before continuation
        scalars["recovered_steps"] = [0] * count
    for key in _SCALAR_KEYS:
        if key in scalars:
            continue
        value = get(key)
        if value.shape != (count,):
            raise ResultsFileError(f"{prefix}{key} must be ({count},), not {value.shape}")
        scalars[key] = value.tolist()
    names = get("status_names")
    try:
        table = [StopReason(str(name)) for name in names.tolist()]
    except ValueError as exc:
        raise ResultsFileError(f"{prefix}status_names: {exc}") from None
    codes = get("status")
    if codes.shape != (count,) or codes.dtype.kind not in "iu":
        raise ResultsFileError(f"{prefix}status must be {count} integer codes")
    if count and (codes.min() < 0 or codes.max() >= len(table)):
        raise ResultsFileError(f"{prefix}status holds a code outside status_names")
    statuses = [table[code] for code in codes.tolist()]
    blob = get("message_utf8")
    if blob.dtype != np.uint8 or blob.ndim != 1:
        raise ResultsFileError(f"{prefix}message_utf8 must be a 1-D uint8 array")
    message_offsets = get("message_offset")
    _offsets_check(prefix + "message_offset", message_offsets, count, len(blob))
    data = blob.tobytes()
    bounds = message_offsets.tolist()
    try:
        messages = [
            data[a:b].decode("utf-8", _UTF8_ERRORS)
            for a, b in zip(bounds[:-1], bounds[1:], strict=True)
        ]
    except UnicodeDecodeError as exc:
        raise ResultsFileError(f"{prefix}message_utf8 is not UTF-8 ({exc})") from None
    starts = offsets.tolist()
    return tuple(
        QLoop(
            s=s[a:b],
            q=q[a:b],
            x=x[a:b],
            status=status,
            message=message,
            q_m=row,
            **{key: scalars[key][i] for key in _SCALAR_KEYS},
        )
        for i, (a, b, status, message, row) in enumerate(
            zip(starts[:-1], starts[1:], statuses, messages, q_m, strict=True)
        )
    )
