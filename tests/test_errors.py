"""Every error of rik_pin.errors is a RikError and pickles with its message and fields
(a sweep's worker process sends errors back to its parent)."""

import inspect
import pickle

import pytest

from rik_pin import errors
from rik_pin.errors import RikError

#: One instance of each error class, with the fields it must keep.
EXAMPLES = {
    "RikError": (RikError("something went wrong"), {}),
    "UrdfNotFoundError": (errors.UrdfNotFoundError("URDF file not found: 'a.urdf'"), {}),
    "UnknownFrameError": (
        errors.UnknownFrameError("gripper", ["tip", "base"]),
        {"name": "gripper"},
    ),
    "UnknownChoiceError": (
        errors.UnknownChoiceError("robot", "ur6", ["ur5", "panda"]),
        {"what": "robot", "value": "ur6", "valid": ["panda", "ur5"]},
    ),
    "UnknownTaskMapError": (
        errors.UnknownTaskMapError("joint", ["xy", "xyz", "pose"]),
        {"what": "task map", "value": "joint", "valid": ["pose", "xy", "xyz"]},
    ),
    "UnknownLoopKindError": (
        errors.UnknownLoopKindError("spiral", ["line", "circle"]),
        {"what": "loop kind", "value": "spiral", "valid": ["circle", "line"]},
    ),
    "UnknownScoreError": (
        errors.UnknownScoreError("e9", ["e1", "e2"]),
        {"what": "score", "value": "e9", "valid": ["e1", "e2"]},
    ),
    "InvalidOptionError": (errors.InvalidOptionError("tolerance must be positive"), {}),
    "InvalidLoopError": (errors.InvalidLoopError("line delta must be non-zero"), {}),
    "DimensionError": (errors.DimensionError("configuration has shape (4,)"), {}),
    "RedundancyError": (errors.RedundancyError("n = 3 joints, m = 3"), {}),
    "OffLoopConfigurationError": (errors.OffLoopConfigurationError("k(q0) != x(0)"), {}),
    "UnreachableTargetError": (errors.UnreachableTargetError("leaves the workspace"), {}),
    "UnreachableLoopError": (
        errors.UnreachableLoopError("the loop is out of reach for s in [0.1, 0.2] m"),
        {},
    ),
    "InvalidBasisError": (errors.InvalidBasisError("B is not orthonormal"), {}),
    "SingularJacobianError": (errors.SingularJacobianError("rank 1 < 2"), {}),
    "ResultsFileError": (errors.ResultsFileError("not JSON"), {}),
    "OutputPathError": (errors.OutputPathError("--out x/: the folder x does not exist"), {}),
    "JointValueError": (errors.JointValueError("joint1 = 9 outside [-3.14, 3.14]"), {}),
    "StudyFolderError": (errors.StudyFolderError("study holds units of other parameters"), {}),
    "CollisionModelError": (errors.CollisionModelError("no collision geometry"), {}),
    "SceneFileError": (errors.SceneFileError("obstacle 2 ('post'): radius <= 0"), {}),
    "ToolFrameError": (
        errors.ToolFrameError("two arms and no known tool frame", ["right_hand", "left_hand"]),
        {"reason": "two arms and no known tool frame", "candidates": ["left_hand", "right_hand"]},
    ),
    "MissingLimitError": (
        errors.MissingLimitError("joint1", "velocity", 0.0, "velocity_limit= (--velocity-limit)"),
        {"joint": "joint1", "kind": "velocity", "value": 0.0},
    ),
    "MissingJerkLimitError": (
        errors.MissingJerkLimitError("ur5", "elbow_joint", ["panda"], "--jerk-limit"),
        {"arm": "ur5", "joint": "elbow_joint", "kind": "jerk", "valid": ["panda"]},
    ),
    "NativeError": (errors.NativeError("Pinocchio could not read the model archive"), {}),
    "NativeInputError": (errors.NativeInputError("Q0 must have shape (N, nq) with nq = 5"), {}),
    "SplineTrackingError": (errors.SplineTrackingError("strays 2e-3 m at s = 0.4"), {}),
    "TimingError": (errors.TimingError("no time parametrisation within the limits"), {}),
    "TrajectoryFileError": (errors.TrajectoryFileError("unknown suffix '.txt'"), {}),
}


def error_classes():
    return sorted(
        name
        for name, value in vars(errors).items()
        if inspect.isclass(value) and issubclass(value, BaseException)
    )


def test_every_error_class_has_an_example():
    assert error_classes() == sorted(EXAMPLES)


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_errors_pickle_with_message_and_fields(name):
    error, fields = EXAMPLES[name]
    assert type(error).__name__ == name and isinstance(error, RikError)
    again = pickle.loads(pickle.dumps(error))
    assert type(again) is type(error)
    assert str(again) == str(error) and again.args == error.args
    for field, value in fields.items():
        assert getattr(error, field) == value
        assert getattr(again, field) == value
    # and pickles again (a worker's error re-raised through two processes)
    assert str(pickle.loads(pickle.dumps(again))) == str(error)


def test_messages_name_the_input_and_the_choices():
    frame = errors.UnknownFrameError("gripper", ["tip", "base"])
    assert str(frame) == "unknown frame 'gripper'; frames of this model: base, tip"  # unquoted
    assert isinstance(frame, KeyError)
    choice = errors.UnknownChoiceError("robot", "ur6", ["ur5", "panda"])
    assert str(choice) == "unknown robot 'ur6'; valid choices: panda, ur5"
    assert isinstance(choice, ValueError)
    assert isinstance(errors.UnknownTaskMapError("joint", []), errors.UnknownChoiceError)
    assert isinstance(errors.UrdfNotFoundError("x"), FileNotFoundError)


def test_raised_errors_pickle_after_being_caught():
    try:
        raise errors.UnknownChoiceError("robot", "ur6", ["ur5"])
    except RikError as caught:
        again = pickle.loads(pickle.dumps(caught))
    assert again.valid == ["ur5"] and "ur6" in str(again)
