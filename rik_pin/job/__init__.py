"""Job layer: the whole solve as one value, run in one place.

A :class:`SolveJob` says what to do (arm, loop, entries, choice, band, collisions, timing,
ranking); :func:`run_job` does it in stages (prepare, pre-check, choose, solve, check, time,
rank: one function each) and returns a :class:`JobResult` that writes and reads its own
file (and reads the JSON files of earlier versions, :mod:`rik_pin.job.legacy`). The command
line, the study, the viewer and a Dask worker all go through here.
"""

from .defaults import DEFAULT_LOOPS, DEFAULT_TOOL_LOOP, default_loop, default_loop_checked
from .records import from_plain, to_plain
from .result import OPTIMUM, SCHEMA_VERSION, JobResult, StageSeconds, rank_result
from .run import retime, run_job
from .setup import INPUT_NAMES, JobSetup, prepare_job
from .spec import (
    MAX_SAMPLES,
    Choice,
    EntrySource,
    GivenEntries,
    GridEntries,
    RankBy,
    SampledEntries,
    SolveJob,
)

__all__ = [
    "Choice",
    "DEFAULT_LOOPS",
    "DEFAULT_TOOL_LOOP",
    "EntrySource",
    "GivenEntries",
    "GridEntries",
    "INPUT_NAMES",
    "JobResult",
    "JobSetup",
    "MAX_SAMPLES",
    "OPTIMUM",
    "RankBy",
    "SCHEMA_VERSION",
    "SampledEntries",
    "SolveJob",
    "StageSeconds",
    "default_loop",
    "default_loop_checked",
    "from_plain",
    "prepare_job",
    "rank_result",
    "retime",
    "run_job",
    "to_plain",
]
