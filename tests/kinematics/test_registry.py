"""The robot registry: example-robot-data's files found without building the robot."""

from pathlib import Path

import example_robot_data
import pytest

from rik_pin.errors import UnknownChoiceError
from rik_pin.kinematics.registry import robot_files


@pytest.mark.parametrize("name", ["ur5", "ur10", "panda", "kinova", "z1"])
def test_robot_files_are_the_loaders_own(name):
    files = robot_files(name)
    instance = example_robot_data.ROBOTS[name]()  # builds the robot (parses every mesh)
    assert files.urdf == instance.df_path and Path(files.urdf).is_file()
    assert files.package_dirs[1] == instance.model_path
    srdf = instance.srdf_path
    expected = str(Path(srdf).resolve()) if srdf and Path(srdf).is_file() else None
    assert files.srdf == expected


def test_robot_files_of_an_unknown_robot():
    with pytest.raises(UnknownChoiceError, match="unknown robot 'ur6'.*ur5"):
        robot_files("ur6")
