import importlib.util
import json

import numpy as np
import pinocchio as pin
import pytest

from conftest import ROOT
from rik_pin import make_loop


def load_script(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def solve_script():
    return load_script("solve")


def test_main_job_writes_a_checkable_results_file(solve_script, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "results.json"
    code = solve_script.main(
        ["--urdf", "urdf/pend5.urdf", "--samples", "6", "--seed", "1", "--out", str(out), "--quiet"]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "<- shortest" in printed and "<- longest" in printed
    data = json.loads(out.read_text())
    assert data["robot"]["urdf"] == "urdf/pend5.urdf" and data["robot"]["nq"] == 5
    assert data["robot"]["tip_frame"] == "tip" and data["robot"]["task_map"] == "xy"
    assert len(data["loop"]["sampled"]["s"]) > 100
    assert data["options"]["tolerance"] == 1e-3
    # check every loop from the file alone, with Pinocchio directly
    model = pin.buildModelFromUrdf(data["robot"]["urdf"])
    model_data = model.createData()
    frame = model.getFrameId(data["robot"]["tip_frame"])
    loop = make_loop(data["loop"]["kind"], **data["loop"]["parameters"])
    lengths = []
    for candidate in data["candidates"]:
        assert candidate["status"] == "converged"
        nodes = candidate["nodes"]
        q = np.array(nodes["q"])
        np.testing.assert_array_equal(q[0], q[-1])
        np.testing.assert_array_equal(q[0], candidate["q0"])
        for s, qk, xk in zip(nodes["s"], q, nodes["x"], strict=True):
            pin.framesForwardKinematics(model, model_data, qk)
            np.testing.assert_allclose(model_data.oMf[frame].translation[:2], xk, atol=1e-9)
            np.testing.assert_allclose(loop.point(np.array([s]))[0], xk, atol=1e-12)
        length = sum(
            np.linalg.norm(pin.difference(model, q[k], q[k + 1])) for k in range(len(q) - 1)
        )
        assert candidate["length_rad"] == pytest.approx(length)
        assert candidate["length_deg"] == pytest.approx(np.degrees(length))
        lengths.append(length)
    assert data["shortest"] == int(np.argmin(lengths))
    assert data["longest"] == int(np.argmax(lengths))


def test_same_seed_same_file(solve_script, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    paths = [tmp_path / "a.json", tmp_path / "b.json"]
    for path in paths:
        solve_script.main(
            [
                "--urdf",
                "urdf/pend3.urdf",
                "--samples",
                "4",
                "--seed",
                "9",
                "--out",
                str(path),
                "--quiet",
            ]
        )
    assert paths[0].read_text() == paths[1].read_text()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--urdf", "urdf/missing.urdf"], "URDF file not found: 'urdf/missing.urdf'"),
        (["--frame", "hand"], "unknown frame 'hand'; frames of this model:"),
        (["--q0", "0", "0", "0", "0", "0"], "1.5 m from the loop start"),
        (
            ["--loop", "line", "--x0", "6", "0", "--delta", "0", "1"],
            "no configuration of the arm reaches x(0) = [6.0, 0.0]",
        ),
        (["--loop", "rectangle", "--x0", "3", "0"], "--loop rectangle needs --width --height"),
    ],
)
def test_bad_input_is_a_clear_error(solve_script, argv, message, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert solve_script.main(argv + ["--quiet"]) == 2
    assert message in capsys.readouterr().err


def test_unknown_loop_kind_is_refused_by_argparse(solve_script, capsys):
    with pytest.raises(SystemExit):
        solve_script.main(["--loop", "spiral"])
    err = capsys.readouterr().err
    assert "invalid choice: 'spiral'" in err and "parallelogram" in err


def test_q0_option_solves_one_loop(solve_script, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "one.json"
    from rik_pin import Arm, line, sample_entry_configurations

    arm = Arm.from_urdf(ROOT / "urdf/pend5.urdf")
    loop = line([3.5, 0.1], [0.0, 1.0])
    q0 = sample_entry_configurations(arm, loop.start, 1, np.random.default_rng(0)).configurations[0]
    assert solve_script.main(["--q0", *map(str, q0), "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert len(data["candidates"]) == 1 and data["candidates"][0]["status"] == "converged"


def test_select_solves_only_the_top_entries(solve_script, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "top.json"
    argv = ["--samples", "20", "--select", "lhat", "--top", "3", "--out", str(out), "--quiet"]
    assert solve_script.main(argv) == 0
    assert "scored 20 entries by lhat (band)" in capsys.readouterr().out
    assert len(json.loads(out.read_text())["candidates"]) == 3


def test_optimize_solves_the_optimised_entry(solve_script, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    out = tmp_path / "opt.json"
    assert (
        solve_script.main(["--samples", "10", "--optimize", "e4", "--out", str(out), "--quiet"])
        == 0
    )
    data = json.loads(out.read_text())
    assert len(data["candidates"]) == 1 and data["candidates"][0]["status"] == "converged"
    assert "optimised over the self-motion manifold" in capsys.readouterr().out
