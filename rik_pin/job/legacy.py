"""Results files of rik_pin before the ``.npz`` (JSON, schema 1), read for :meth:`JobResult.read`.

The old command line wrote one JSON object: the arm record, the X-loop record, the band
options, one record per candidate (:meth:`~rik_pin.solver.QLoop.to_dict`, with its
``cycle_time`` once timed) and, when timed, a ``timing`` record with the timing options and
limits. :func:`read_legacy` reads such a file into a :class:`LegacyRun`, the parts of a
:class:`~rik_pin.job.JobResult` (the job rebuilt from the file's arm, band and timing
options, with the candidates' q0 as given entries: candidate i is entry i). Nothing writes
this layout any more.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import _ZIP_MAGIC
from ..errors import ResultsFileError, RikError
from ..kinematics import ArmSpec
from ..loops import XLoop, loop_from_record
from ..solver import BandOptions, QLoop
from ..timing import TimingLimits, TimingOptions
from .records import from_plain
from .spec import GivenEntries, SampledEntries, SolveJob

#: The layout version of the JSON results files :func:`read_legacy` reads.
LEGACY_SCHEMA_VERSION = 1


@dataclass(frozen=True, eq=False)
class LegacyRun:
    """What a schema-1 results file holds, as typed values.

    Attributes:
        job: the job: the file's arm, band options and timing options (its
            ``timing.options``, so that :func:`~rik_pin.job.retime` gives its T), with the
            candidates' q0 as given entries.
        robot: the arm record (:meth:`~rik_pin.kinematics.Arm.describe`).
        loop: the X-loop.
        entries: the candidates' q0 (C, nq); candidate i is entry i.
        candidates: one Q-loop per entry configuration, in candidate order.
        cycle_times: T of each candidate [s] (C,), NaN where the file has none.
        timing_limits: the limits the cycles were timed within (None: not timed).
    """

    job: SolveJob
    robot: dict[str, Any]
    loop: XLoop
    entries: np.ndarray
    candidates: tuple[QLoop, ...]
    cycle_times: np.ndarray
    timing_limits: TimingLimits | None


def is_legacy_file(path: Path) -> bool:
    """Whether ``path`` is a file that is not (the start of) a zip archive: a JSON file."""
    try:
        with path.open("rb") as stream:
            head = stream.read(len(_ZIP_MAGIC))
    except OSError:
        return False  # the .npz reader names what is wrong
    return bool(head) and not _ZIP_MAGIC.startswith(head)


def read_legacy(path: Path) -> LegacyRun:
    """Read a schema-1 JSON results file.

    Raises:
        ResultsFileError: the file is missing, not JSON, of another schema version, lacks a
            key or holds a malformed record (the message names the file and what is wrong).
    """
    data = _read_object(path)
    version = data.get("schema_version", LEGACY_SCHEMA_VERSION)
    if version != LEGACY_SCHEMA_VERSION:
        raise ResultsFileError(
            f"{path}: schema version {version!r}; this rik_pin reads {LEGACY_SCHEMA_VERSION}"
        )
    try:
        robot, loop, options = dict(data["robot"]), dict(data["loop"]), dict(data["options"])
        candidates = tuple(QLoop.from_dict(c) for c in data["candidates"])
    except KeyError as exc:
        raise ResultsFileError(f"{path}: the results file lacks the key {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ResultsFileError(f"{path}: malformed results file ({exc})") from None
    limits, timing = _timing_record(data.get("timing"), path)
    try:
        times = [c.get("cycle_time") for c in data["candidates"]]
        cycle_times = np.array([np.nan if t is None else float(t) for t in times])
        entries = np.array([c.q0 for c in candidates]) if candidates else np.zeros((0, 0))
        job = SolveJob(
            arm=ArmSpec.from_record(robot),
            entries=GivenEntries(entries) if candidates else SampledEntries(),
            band=from_plain(BandOptions, _band_record(options), "options"),
            timing=timing,
        )
        xloop = loop_from_record(loop)
    except KeyError as exc:  # only the arm record is read by key here
        raise ResultsFileError(f"{path}: the robot record lacks the key {exc}") from None
    except (RikError, TypeError, ValueError) as exc:  # a record its value refuses
        raise ResultsFileError(f"{path}: malformed results file ({exc})") from None
    return LegacyRun(job, robot, xloop, entries, candidates, cycle_times, limits)


def _timing_record(timing: Any, path: Path) -> tuple[TimingLimits | None, TimingOptions | None]:
    """The limits and options of a file's ``timing`` record (None, None without one).

    Raises:
        ResultsFileError: the record is malformed.
    """
    if timing is None:
        return None, None
    try:
        limits = TimingLimits.from_dict(timing["limits"])
        options = timing.get("options")
        if options is not None:
            options = from_plain(TimingOptions, options, "timing.options")
        return limits, options
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ResultsFileError(f"{path}: malformed timing record ({exc})") from None


def _read_object(path: Path) -> dict[str, Any]:
    """The file's JSON object.

    Raises:
        ResultsFileError: the file is missing, not JSON, or not a JSON object.
    """
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise ResultsFileError(f"results file not found: {str(path)!r}") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ResultsFileError(f"{path}: not a results file ({exc})") from None
    if not isinstance(data, dict):
        raise ResultsFileError(f"{path}: not a results file (a JSON object is expected)")
    return data


def _band_record(options: dict[str, Any]) -> dict[str, Any]:
    """A schema-1 file's ``options`` as a :class:`BandOptions` record (unknown keys dropped)."""
    names = {f.name for f in dataclasses.fields(BandOptions)}
    return {k: v for k, v in options.items() if k in names}


__all__ = ["LEGACY_SCHEMA_VERSION", "LegacyRun", "is_legacy_file", "read_legacy"]
