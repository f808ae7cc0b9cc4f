"""Files: atomic writes, JSON with NaN as null, ``.npz`` array files, and back.

Every output of rik_pin goes through :func:`atomic_file`: the bytes are written to a
temporary file in the target's folder, flushed to disk and renamed over the target, so a
reader sees the old file or the new one, never half of one. The new file gets the
permissions a plain ``open(path, "w")`` would give (0o666 less the umask).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
import zipfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import IO, Any, cast

import numpy as np

from .errors import ResultsFileError

#: Key of the JSON summary inside an ``.npz`` file written by :func:`write_npz_atomic`.
SUMMARY_KEY = "summary.json"

#: Tries at a fresh temporary name before :func:`atomic_file` gives up.
_TEMPORARY_TRIES = 100


def _create_temporary(path: Path) -> tuple[int, Path]:
    """Create a new, empty temporary file next to ``path``: (descriptor, its path).

    The file is opened with mode 0o666, so the kernel applies the umask exactly as for a
    plain ``open()`` (``tempfile.mkstemp`` would make it 0o600, which the rename would then
    give the target).
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(_TEMPORARY_TRIES):
        temporary = path.parent / f".{path.name}.{secrets.token_hex(6)}.tmp"
        try:
            return os.open(temporary, flags, 0o666), temporary
        except FileExistsError:
            continue
    raise FileExistsError(f"no free temporary name next to {str(path)!r}")


@contextlib.contextmanager
def atomic_file(path: str | Path) -> Iterator[IO[bytes]]:
    """A binary stream whose content replaces ``path`` at once when the block ends.

    The folder is made if needed. The stream writes a temporary file in the same folder;
    on a clean exit it is flushed, synced to disk and renamed over ``path``; on an error the
    temporary file is removed and ``path`` is left as it was.

    Args:
        path: the file to write.

    Yields:
        The binary stream to write to.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = _create_temporary(path)
    try:
        with os.fdopen(handle, "wb") as stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and rename."""
    path = Path(path)
    with atomic_file(path) as stream:
        stream.write(data)
    return path


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes_atomic(path, text.encode())


def to_json_value(value: Any) -> Any:
    """A JSON-ready copy: NaN and infinities become None, numpy values Python ones."""
    if isinstance(value, dict):
        return {str(k): to_json_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_value(v) for v in value]
    if isinstance(value, np.ndarray):
        if value.dtype.kind == "f":  # whole arrays at once: non-finite entries to None
            finite = np.isfinite(value)
            if finite.all():
                return value.tolist()
            out = value.astype(object)
            out[~finite] = None
            return out.tolist()
        if value.dtype.kind in "biu":
            return value.tolist()
        return to_json_value(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def from_json_float(value: float | None) -> float:
    """A float read back from JSON: null is NaN."""
    return float("nan") if value is None else float(value)


def from_json_array(value: Any) -> np.ndarray:
    """A float array read back from JSON: null entries are NaN (numpy's float conversion)."""
    return np.array(value, dtype=float)


def write_json_atomic(path: str | Path, data: Any, indent: int | None = 1) -> Path:
    """Write ``data`` as JSON (NaN as null) atomically.

    ``indent`` None writes it on one line, by the json module's C encoder (about ten times
    faster on large files; the indented form is encoded in Python).
    """
    text = json.dumps(to_json_value(data), indent=indent, allow_nan=False) + "\n"
    return write_text_atomic(path, text)


#: The first bytes of a zip archive with a member (its local header): every ``.npz`` file.
_ZIP_MAGIC = b"PK\x03\x04"

#: Keys :func:`numpy.savez` takes as its own arguments, so no array may be called so.
_SAVEZ_ARGUMENTS = frozenset({"file", "allow_pickle"})


def write_npz_atomic(
    path: str | Path, arrays: Mapping[str, np.ndarray], summary: Mapping[str, Any]
) -> Path:
    """Write ``arrays`` and a JSON ``summary`` as one uncompressed ``.npz`` file, atomically.

    The summary is stored as UTF-8 JSON (NaN as null, as :func:`write_json_atomic`) in a
    uint8 array under :data:`SUMMARY_KEY`; ``json.loads(bytes(npz["summary.json"]))`` reads
    it back without rik_pin. No array is pickled: ``np.load(path)`` opens the file with its
    default ``allow_pickle=False``. ``path`` is used as given (no ``.npz`` is appended).

    Args:
        path: the file to write; its folder is made if needed.
        arrays: the arrays by key (a key may hold ``/``, e.g. ``"cand/s"``).
        summary: a JSON-ready mapping (numpy scalars and arrays are converted).

    Returns:
        The path written.

    Raises:
        ValueError: a key is :data:`SUMMARY_KEY` or an argument name of ``numpy.savez``,
            or an array has the object dtype (it would need pickling).
    """
    clashes = sorted((set(arrays) & _SAVEZ_ARGUMENTS) | ({SUMMARY_KEY} & set(arrays)))
    if clashes:
        raise ValueError(f"array keys reserved by the .npz layout: {', '.join(clashes)}")
    text = json.dumps(to_json_value(dict(summary)), allow_nan=False)
    members = {str(k): np.asarray(v) for k, v in arrays.items()}
    pickled = sorted(k for k, v in members.items() if v.dtype.hasobject)
    if pickled:  # checked here: numpy < 2.1 has no allow_pickle argument to savez
        raise ValueError(f"object arrays would need pickling: {', '.join(pickled)}")
    members[SUMMARY_KEY] = np.frombuffer(text.encode(), dtype=np.uint8)
    path = Path(path)
    with atomic_file(path) as stream:
        # Any: numpy's stubs would match the mapping against savez's allow_pickle: bool
        np.savez(stream, **cast("dict[str, Any]", members))
    return path


def read_npz(path: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read a file written by :func:`write_npz_atomic`: (summary, arrays).

    Every array is loaded into memory (``allow_pickle=False``); the summary is left out of
    the arrays.

    Args:
        path: the ``.npz`` file.

    Returns:
        The summary (JSON nulls stay None) and the arrays by key.

    Raises:
        ResultsFileError: the file is missing, is not an ``.npz`` (zip) file, is truncated
            or damaged, holds a pickled array, lacks :data:`SUMMARY_KEY`, or its summary is
            not a JSON object; the message names the file and the fault.
    """
    path = Path(path)
    try:
        with path.open("rb") as stream:
            head = stream.read(4)
    except FileNotFoundError:
        raise ResultsFileError(f"results file not found: {str(path)!r}") from None
    except OSError as exc:
        raise ResultsFileError(f"{path}: cannot be read ({exc})") from None
    if not head:
        raise ResultsFileError(f"{path}: not an .npz results file (the file is empty)")
    if head != _ZIP_MAGIC:
        if _ZIP_MAGIC.startswith(head):
            raise ResultsFileError(f"{path}: truncated .npz file ({len(head)} bytes)")
        raise ResultsFileError(f"{path}: not an .npz results file (it is not a zip archive)")
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {key: npz[key] for key in npz.files}
    except (zipfile.BadZipFile, EOFError, OSError) as exc:
        raise ResultsFileError(f"{path}: truncated or damaged .npz file ({exc})") from None
    except ValueError as exc:  # an object array, or a member that is not a .npy array
        raise ResultsFileError(f"{path}: malformed .npz file ({exc})") from None
    raw = arrays.pop(SUMMARY_KEY, None)
    if raw is None:
        raise ResultsFileError(f"{path}: the .npz file lacks its {SUMMARY_KEY!r} array")
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise ResultsFileError(
            f"{path}: {SUMMARY_KEY!r} must be a 1-D uint8 array, not {raw.dtype} {raw.shape}"
        )
    try:
        summary = json.loads(raw.tobytes().decode())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultsFileError(f"{path}: {SUMMARY_KEY!r} is not JSON ({exc})") from None
    if not isinstance(summary, dict):
        raise ResultsFileError(
            f"{path}: {SUMMARY_KEY!r} must be a JSON object, not {type(summary).__name__}"
        )
    return summary, arrays
