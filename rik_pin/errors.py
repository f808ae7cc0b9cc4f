"""Errors raised by rik_pin.

Every error derives from :class:`RikError`, so a caller can catch them all at once;
each subclass names the bad input and, where there is a finite set, the valid choices.
"""

from __future__ import annotations

from collections.abc import Iterable


def _choices(valid: Iterable[str]) -> str:
    return ", ".join(sorted(str(v) for v in valid))


class RikError(Exception):
    """Base class of every error raised by rik_pin."""


class UrdfNotFoundError(RikError, FileNotFoundError):
    """The URDF file does not exist or cannot be parsed."""


class UnknownFrameError(RikError, KeyError):
    """A frame name is not in the model."""

    def __init__(self, name: str, valid: Iterable[str]):
        self.name = name
        super().__init__(f"unknown frame {name!r}; frames of this model: {_choices(valid)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class UnknownChoiceError(RikError, ValueError):
    """A string option takes a value outside its finite set of choices."""

    def __init__(self, what: str, value: object, valid: Iterable[str]):
        self.what = what
        self.value = value
        self.valid = sorted(str(v) for v in valid)
        super().__init__(f"unknown {what} {value!r}; valid choices: {_choices(self.valid)}")


class UnknownTaskMapError(UnknownChoiceError):
    """The task map is not one of the supported ones."""

    def __init__(self, value: object, valid: Iterable[str]):
        super().__init__("task map", value, valid)


class UnknownLoopKindError(UnknownChoiceError):
    """The X-loop kind is not one of the supported ones."""

    def __init__(self, value: object, valid: Iterable[str]):
        super().__init__("loop kind", value, valid)


class UnknownScoreError(UnknownChoiceError):
    """A score name is not one of the supported ones."""

    def __init__(self, value: object, valid: Iterable[str]):
        super().__init__("score", value, valid)


class InvalidLoopError(RikError, ValueError):
    """The parameters of an X-loop do not describe a closed path."""


class DimensionError(RikError, ValueError):
    """An array has the wrong shape for the arm or the task map."""


class RedundancyError(RikError, ValueError):
    """The arm is not redundant for the chosen task map (n - m <= 0)."""


class OffLoopConfigurationError(RikError, ValueError):
    """An entry configuration q0 does not satisfy k(q0) = x(0)."""


class UnreachableTargetError(RikError, ValueError):
    """No configuration of the arm reaches a task-space point."""


class InvalidBasisError(RikError, ValueError):
    """A direction or a subspace basis breaks the paper's conditions on B."""


class SingularJacobianError(RikError, ValueError):
    """The Jacobian is rank-deficient where a full-rank one is needed."""
