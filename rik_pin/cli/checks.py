"""Checks at the command-line boundary, made once before any work.

Numeric options are parsed by :func:`number` (finite, in a documented range, integer where
they must be), so argparse names the option and its range on bad input; output paths are
probed for writability and against the inputs (:func:`check_outputs`); an option that has no
effect with the others given is refused by :func:`refuse_unused`.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from ..errors import InvalidOptionError, OutputPathError


@dataclass(frozen=True)
class Range:
    """A closed or half-open interval of valid option values.

    Attributes:
        low: smallest valid value, or None for no bound.
        high: largest valid value, or None for no bound.
        low_open: whether ``low`` itself is excluded (``> low`` rather than ``>= low``).
        integer: whether the value must be an integer.
    """

    low: float | None = None
    high: float | None = None
    low_open: bool = False
    integer: bool = False

    def describe(self) -> str:
        """The interval in words, e.g. ``a finite number > 0``, ``an integer in [1, 100000]``."""
        what = "an integer" if self.integer else "a finite number"
        if self.low is not None and self.high is not None:
            bracket = "(" if self.low_open else "["
            return f"{what} in {bracket}{self.low:g}, {self.high:g}]"
        if self.low is not None:
            return f"{what} {'>' if self.low_open else '>='} {self.low:g}"
        if self.high is not None:
            return f"{what} <= {self.high:g}"
        return what

    def contains(self, value: float) -> bool:
        """Whether ``value`` is finite and inside the interval."""
        if not math.isfinite(value):
            return False
        if self.low is not None and (value <= self.low if self.low_open else value < self.low):
            return False
        return self.high is None or value <= self.high


def number(valid: Range = Range()) -> Callable[[str], float]:  # noqa: B008 - frozen
    """An argparse ``type`` that parses a number and checks it against ``valid``."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a number; expected {valid.describe()}"
            ) from None
        if valid.integer and not value.is_integer():
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer")
        if not valid.contains(value):
            raise argparse.ArgumentTypeError(f"got {text}; expected {valid.describe()}")
        return int(value) if valid.integer else value

    return parse


#: Any finite number (coordinates, joint values).
FINITE = number()
#: A length, a tolerance or a rate: finite and > 0.
POSITIVE = number(Range(low=0.0, low_open=True))
#: Largest number of random entry configurations of one run.
MAX_SAMPLES = 100_000
#: Largest node cap of one loop.
MAX_NODES = 100_000


def integer(low: int, high: int | None = None) -> Callable[[str], float]:
    """An argparse ``type`` for an integer in [low, high]."""
    return number(Range(low=low, high=high, integer=True))


def output_path(text: str) -> Path:
    """An argparse ``type`` for an output path: any non-empty name (checked later)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty file name; give a path")
    return Path(text)


def given(args: argparse.Namespace, name: str) -> bool:
    """Whether the option ``name`` (an attribute of ``args``) was given (not None/False)."""
    value = getattr(args, name)
    return value is not None and value is not False and value != []


def flag(name: str) -> str:
    """The command-line spelling of an ``args`` attribute: ``q_start`` -> ``--q-start``."""
    return "--" + name.replace("_", "-")


def refuse_unused(args: argparse.Namespace, names: Iterable[str], because: str) -> None:
    """Refuse every option of ``names`` that was given: it has no effect ``because``.

    Raises:
        InvalidOptionError: naming the options and why they have no effect.
    """
    unused = [flag(n) for n in names if given(args, n)]
    if unused:
        verb = "has" if len(unused) == 1 else "have"
        raise InvalidOptionError(f"{' '.join(unused)} {verb} no effect {because}")


def check_outputs(outputs: Mapping[str, Path | None], inputs: Mapping[str, Path | None]) -> None:
    """Check that every output path can be written, before any work.

    A path must be a file name (not empty, not a directory) in an existing directory where a
    file can be created (probed with a temporary file, as the atomic writer will do), and
    must not be one of the inputs or another output.

    Raises:
        OutputPathError: naming the option, the path and the reason.
    """
    seen: dict[Path, str] = {}
    for option, path in inputs.items():
        if path is not None and str(path):
            seen[Path(path).resolve()] = option
    for option, path in outputs.items():
        if path is None:
            continue
        text = str(path)
        if not text or text.endswith(os.sep):
            raise OutputPathError(f"{option} {text!r}: a file name is needed")
        target = Path(path).resolve()
        if target in seen:
            raise OutputPathError(
                f"{option} {text}: it is also {seen[target]}; writing it would overwrite that "
                "file, choose another name"
            )
        if target.is_dir():
            raise OutputPathError(f"{option} {text}: is a directory; give a file name")
        folder = target.parent
        if not folder.is_dir():
            raise OutputPathError(f"{option} {text}: {_missing(folder)}")
        if target.exists() and not os.access(target, os.W_OK):
            raise OutputPathError(f"{option} {text}: the file is not writable")
        _probe_file(option, text, folder)
        seen[target] = option


def check_output_folder(option: str, path: Path, subfolders: Iterable[str] = ()) -> None:
    """Check that an output folder can be written, before any work.

    An existing ``path`` must be a folder in which a file can be created (probed with a
    temporary file, as the atomic writer will do), and so must each of its ``subfolders``
    that exists (a subfolder that does not exist must not be a file either). A ``path`` that
    does not exist must be creatable: its parent is an existing folder in which a folder can
    be made (probed with a temporary folder, removed at once).

    Raises:
        OutputPathError: naming the option, the path and the reason (a file where the
            folder should be, a missing parent, no permission, a read-only file system).
    """
    text = str(path)
    if not text:
        raise OutputPathError(f"{option}: an empty folder name; give a path")
    target = Path(path).resolve()
    if target.exists() and not target.is_dir():
        raise OutputPathError(f"{option} {text}: is a file; a folder is needed here")
    if not target.exists():
        parent = target.parent
        if not parent.is_dir():
            raise OutputPathError(f"{option} {text}: {_missing(parent)}")
        try:
            os.rmdir(tempfile.mkdtemp(dir=parent, prefix=".rik-pin-probe-"))
        except OSError as exc:
            raise OutputPathError(
                f"{option} {text}: cannot create a folder in {parent} ({exc.strerror or exc})"
            ) from None
        return
    _probe_file(option, text, target)
    for name in subfolders:
        inner = target / name
        if inner.exists() and not inner.is_dir():
            raise OutputPathError(f"{option} {text}: {inner} is a file; a folder is needed here")
        if inner.is_dir():
            _probe_file(option, text, inner)


def _missing(folder: Path) -> str:
    """Why ``folder`` (not an existing folder) cannot hold an output.

    A file on its way (``out.npz/x/r.npz``), or that it does not exist.
    """
    for ancestor in (folder, *folder.parents):
        if ancestor.exists():
            if not ancestor.is_dir():
                return f"{ancestor} is a file, not a folder"
            break
    return f"the folder {folder} does not exist"


def _probe_file(option: str, text: str, folder: Path) -> None:
    """Create and remove a temporary file in ``folder``, or raise :class:`OutputPathError`."""
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".rik-pin-probe-"):
            pass
    except OSError as exc:
        raise OutputPathError(
            f"{option} {text}: cannot write in {folder} ({exc.strerror or exc})"
        ) from None
