"""The results file of a solve run: everything needed to check every loop without rik_pin.

It holds the arm (URDF path, tip frame, task map, nq), the X-loop (kind, parameters and a
sampling of it), the solver options, and one record per candidate with its entry
configuration, status, length and the nodes (s_k, q_k, x(s_k)).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_json_atomic
from .._ranking import ranked
from ..errors import ResultsFileError
from .qloop import QLoop

#: Version of the results-file layout; files of version 1 (every rik_pin so far) load.
SCHEMA_VERSION = 1


@dataclass(frozen=True)
class SolveRun:
    """Every candidate loop of one solve run and what they were solved for.

    Attributes:
        robot: arm record (:meth:`~rik_pin.kinematics.Arm.describe`).
        loop: X-loop record (:func:`~rik_pin.loops.loop_to_record`).
        options: solver options (:meth:`~rik_pin.solver.BandOptions.to_dict`).
        candidates: one QLoop per entry configuration, in candidate order.
        seed: seed of the entry-configuration sampling, if any.
        collisions: the collision check's record (model, options, one check per
            candidate), when the run checked collisions; written as ``collisions``.
    """

    robot: dict[str, Any]
    loop: dict[str, Any]
    options: dict[str, Any]
    candidates: tuple[QLoop, ...]
    seed: int | None = None
    collisions: dict[str, Any] | None = None

    def __hash__(self) -> int:
        return hash(self.candidates)

    def ranking(self) -> list[int]:
        """Indices of the converged candidates, shortest loop first (ties by index)."""
        lengths = np.array([c.length_rad for c in self.candidates], float)
        converged = np.array([c.converged for c in self.candidates], bool)
        return ranked(lengths, converged).tolist()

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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        extra = {} if self.collisions is None else {"collisions": self.collisions}
        return {
            "schema_version": SCHEMA_VERSION,
            "robot": self.robot,
            "loop": self.loop,
            "options": self.options,
            "seed": self.seed,
            "candidates": [c.to_dict() for c in self.candidates],
            "shortest": self.shortest,
            "longest": self.longest,
            **extra,
        }

    def write(self, path: str | Path) -> Path:
        """Write the run to ``path`` as JSON, atomically."""
        return write_json_atomic(path, self.to_dict())

    @classmethod
    def read(cls, path: str | Path) -> SolveRun:
        """Read a run written by :meth:`write`.

        Raises:
            ResultsFileError: the file is missing, not JSON, of an unknown schema version,
                or lacks a key (the message names it).
        """
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except FileNotFoundError:
            raise ResultsFileError(f"results file not found: {str(path)!r}") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ResultsFileError(f"{path}: not a results file ({exc})") from None
        if not isinstance(data, dict):
            raise ResultsFileError(f"{path}: not a results file (a JSON object is expected)")
        version = data.get("schema_version", 1)
        if version != SCHEMA_VERSION:
            raise ResultsFileError(
                f"{path}: schema version {version!r}; this rik_pin reads {SCHEMA_VERSION}"
            )
        try:
            return cls(
                robot=dict(data["robot"]),
                loop=dict(data["loop"]),
                options=dict(data["options"]),
                candidates=tuple(QLoop.from_dict(c) for c in data["candidates"]),
                seed=data.get("seed"),
                collisions=data.get("collisions"),
            )
        except KeyError as exc:
            raise ResultsFileError(f"{path}: the results file lacks the key {exc}") from None
        except (TypeError, ValueError) as exc:
            raise ResultsFileError(f"{path}: malformed results file ({exc})") from None
