"""Errors raised by rik_pin.

Every error derives from :class:`RikError`, so a caller can catch them all at once; each
subclass names the bad input and, where there is a finite set, the valid choices. Every
class pickles with its fields (a sweep's worker process can send it back to its parent).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any


def _choices(valid: Iterable[object]) -> str:
    return ", ".join(sorted(str(v) for v in valid))


def _rebuild(cls: type[RikError], args: tuple[Any, ...], state: dict[str, Any]) -> RikError:
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error


class RikError(Exception):
    """Base class of every error raised by rik_pin."""

    def __reduce__(self) -> tuple[Any, ...]:
        # subclasses take their own constructor arguments: rebuild from args and fields
        return (_rebuild, (type(self), self.args, dict(self.__dict__)))


class NativeInputError(RikError, ValueError):
    """The native core refused its input (a shape, a count or an option out of range)."""


class NativeError(RikError, RuntimeError):
    """The native core failed for another reason (e.g. Pinocchio could not read the model)."""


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
    """An option takes a value outside its finite set of choices."""

    def __init__(self, what: str, value: object, valid: Iterable[object]):
        self.what = what
        self.value = value
        self.valid = sorted(str(v) for v in valid)
        super().__init__(f"unknown {what} {value!r}; valid choices: {_choices(self.valid)}")


class UnknownTaskMapError(UnknownChoiceError):
    """The task map is not one of the supported ones."""

    def __init__(self, value: object, valid: Iterable[object]):
        super().__init__("task map", value, valid)


class UnknownLoopKindError(UnknownChoiceError):
    """The X-loop kind is not one of the supported ones."""

    def __init__(self, value: object, valid: Iterable[object]):
        super().__init__("loop kind", value, valid)


class UnknownScoreError(UnknownChoiceError):
    """A score name is not one of the supported ones."""

    def __init__(self, value: object, valid: Iterable[object]):
        super().__init__("score", value, valid)


class ToolFrameError(RikError, ValueError):
    """No tool frame was given and several could be, or the given one does not move."""

    def __init__(self, reason: str, candidates: Iterable[str]):
        self.reason = reason
        self.candidates = sorted(candidates)
        listed = ", ".join(self.candidates) or "none found"
        super().__init__(f"{reason}; choose the tool frame with --frame (frame=...): {listed}")


class InvalidOptionError(RikError, ValueError):
    """An option value is outside its valid range (the message names the option and range)."""


class OutputPathError(InvalidOptionError):
    """An output file cannot be written there, or would overwrite one of the inputs."""


class JointValueError(InvalidOptionError):
    """A joint value is not finite or lies outside the joint's limits (names joint and range)."""


class StudyFolderError(RikError, ValueError):
    """A study folder holds units of other parameters (resume refused; --force starts fresh)."""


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


class UnreachableLoopError(UnreachableTargetError):
    """Part of an X-loop is out of the arm's reach (the message names the s ranges)."""


class InvalidBasisError(RikError, ValueError):
    """A direction or a subspace basis breaks the paper's conditions on B."""


class SingularJacobianError(RikError, ValueError):
    """The Jacobian is rank-deficient where a full-rank one is needed."""


class ResultsFileError(RikError, ValueError):
    """A results file cannot be read (not JSON, missing keys, or an unknown schema)."""


class CollisionModelError(RikError, ValueError):
    """The collision model of an arm cannot be built (no geometry, a bad SRDF, ...)."""


class SceneFileError(RikError, ValueError):
    """An obstacle scene file is missing, does not parse, or has a bad entry (named)."""


class MissingLimitError(RikError, ValueError):
    """A joint has no usable velocity or acceleration limit (missing, zero or not finite)."""

    def __init__(self, joint: str, kind: str, value: float, option: str):
        self.joint = joint
        self.kind = kind
        self.value = value
        self.option = option
        super().__init__(
            f"joint {joint!r} has no usable {kind} limit ({value!r} in the model or URDF); "
            f"give one with {option}"
        )


class MissingJerkLimitError(MissingLimitError):
    """Jerk limits are asked for an arm without defaults, and none are given."""

    def __init__(self, arm: str, joint: str, valid: Iterable[str], option: str):
        self.arm, self.joint, self.option = arm, joint, option
        self.kind, self.value = "jerk", float("nan")
        self.valid = sorted(valid)
        ValueError.__init__(
            self,
            f"arm {arm!r} has no default jerk limit for joint {joint!r} (arms with "
            f"defaults: {_choices(self.valid)}); give the limits with {option}",
        )


class SplineTrackingError(RikError, ValueError):
    """The periodic spline of a Q-loop cannot be brought within the tracking tolerance."""


class TimingError(RikError, ValueError):
    """A path has no time parametrisation within the limits, or cannot be timed as asked.

    The native TOPP-RA raises its subclasses where it can say where (the joint and s where
    gravity alone exceeds a torque limit, the s of an empty controllable set).
    """


class TrajectoryFileError(RikError, ValueError):
    """A trajectory file cannot be read (unknown suffix, not CSV/JSON, missing keys)."""
