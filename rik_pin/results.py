"""Results files: atomic writes and the JSON record of a solve run.

A solve-run file holds everything needed to check every loop without the program that
made it: the arm (URDF path, tip frame, task map, nq), the X-loop (kind, parameters and a
sampling of it), the solver options, and one record per candidate with its entry
configuration, status, length and the nodes (s_k, q_k, x(s_k)).
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .elastic_band import QLoop

SCHEMA_VERSION = 1


def _atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder and rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w", newline="") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return path


def _clean(value):
    """Replace NaN and infinities by None, numpy scalars and arrays by Python values."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def write_json_atomic(path: str | Path, data: dict) -> Path:
    """Write ``data`` as JSON (NaN as null) atomically."""
    return _atomic_write_text(path, json.dumps(_clean(data), indent=1, allow_nan=False) + "\n")


def write_csv_atomic(path: str | Path, header: Sequence[str], rows: Iterable[Sequence]) -> Path:
    """Write a CSV file atomically; NaN and None become empty cells."""
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer)
    writer.writerow(header)
    for row in rows:
        writer.writerow(
            ["" if v is None or (isinstance(v, float) and not math.isfinite(v)) else v for v in row]
        )
    return _atomic_write_text(path, buffer.getvalue())


@dataclass(frozen=True)
class SolveRun:
    """Every candidate loop of one solve run and what they were solved for.

    Attributes:
        robot: arm description (``urdf``, ``tip_frame``, ``task_map``, ``nq``, ...).
        loop: X-loop description (``kind``, ``parameters``, ``sampled`` ...).
        options: solver options.
        candidates: one QLoop per entry configuration, in candidate order.
        seed: seed of the entry-configuration sampling, if any.

    """

    robot: dict
    loop: dict
    options: dict
    candidates: tuple[QLoop, ...]
    seed: int | None = None

    def ranking(self) -> list[int]:
        """Indices of the converged candidates, shortest loop first."""
        done = [i for i, c in enumerate(self.candidates) if c.converged]
        return sorted(done, key=lambda i: self.candidates[i].length_rad)

    @property
    def shortest(self) -> int | None:
        """Index of the shortest converged loop (None if no loop converged)."""
        order = self.ranking()
        return order[0] if order else None

    @property
    def longest(self) -> int | None:
        """Index of the longest converged loop (None if no loop converged)."""
        order = self.ranking()
        return order[-1] if order else None

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return {
            "schema_version": SCHEMA_VERSION,
            "robot": self.robot,
            "loop": self.loop,
            "options": self.options,
            "seed": self.seed,
            "candidates": [c.to_dict() for c in self.candidates],
            "shortest": self.shortest,
            "longest": self.longest,
        }

    def write(self, path: str | Path) -> Path:
        """Write the run to ``path`` as JSON, atomically."""
        return write_json_atomic(path, self.to_dict())

    @classmethod
    def read(cls, path: str | Path) -> SolveRun:
        """Read a run written by :meth:`write`."""
        data = json.loads(Path(path).read_text())
        return cls(
            robot=data["robot"],
            loop=data["loop"],
            options=data["options"],
            candidates=tuple(QLoop.from_dict(c) for c in data["candidates"]),
            seed=data.get("seed"),
        )
