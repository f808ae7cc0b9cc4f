"""``import rik_pin`` stays light: heavy optional modules load where they are used.

Each check runs in a fresh interpreter, since the test process itself has long imported
toppra (the tests' oracle), matplotlib and the rest. ``pinocchio`` itself loads coal's
bindings, so a module counts as rik_pin's doing only when ``import rik_pin`` loads it and
``import pinocchio`` does not.
"""

import json
import subprocess
import sys
import textwrap

import pytest

from conftest import ROOT

#: Modules that ``import rik_pin`` must not load (beyond what ``import pinocchio`` loads).
HEAVY = (
    "toppra",
    "coal",
    "matplotlib",
    "meshcat",
    "scipy.optimize",
    "scipy.interpolate",
    "scipy.spatial",
    "yaml",
    "tqdm",
)


def run_python(code: str) -> object:
    """The JSON value the last line of ``code``'s output holds, run in a fresh interpreter."""
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def loaded_after(module: str) -> set[str]:
    """The heavy modules in ``sys.modules`` after ``import module`` in a fresh interpreter."""
    code = f"""
        import json, sys
        import {module}
        print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))
    """
    value = run_python(code)
    assert isinstance(value, list)
    return set(value)


@pytest.fixture(scope="module")
def loaded() -> tuple[set[str], set[str]]:
    """(heavy modules after ``import rik_pin``, after ``import pinocchio``)."""
    return loaded_after("rik_pin"), loaded_after("pinocchio")


@pytest.mark.parametrize(
    "module",
    HEAVY,
)
def test_import_rik_pin_leaves_heavy_module_out(module, loaded):
    """``import rik_pin`` loads ``module`` only if ``import pinocchio`` already does."""
    ours, pinocchio = loaded
    assert module not in ours - pinocchio


def test_lazy_paths_work_after_a_plain_import():
    """After ``import rik_pin`` alone, timing, sampling (scipy.spatial for a thousand
    distinct entries) and a collision model with an obstacle (coal's shapes) all work, and
    load their modules only then; timing loads neither toppra (the tests' oracle, not the
    library's timing) nor scipy.interpolate (the native core builds the spline)."""
    value = run_python(
        f"""
        import json, sys
        import numpy as np
        import rik_pin as rk

        before = [m for m in {HEAVY!r} if m in sys.modules]
        pend5 = rk.load_robot("pend5")
        loop = rk.line(start=[3.5, 0.1], delta=[0.0, 1.0])
        entries = rk.sample_entry_configurations(pend5, loop.start, 1000, np.random.default_rng(0))
        qloop = rk.solve(pend5, loop, entries.configurations[0])
        timed = rk.time_loop(pend5, loop, qloop)

        ur5 = rk.load_robot("ur5")
        box = {{"name": "table", "shape": "box", "size": [1, 1, 0.05], "position": [0.5, 0, -0.3]}}
        model = rk.collision_model(ur5, rk.Scene.from_dict({{"obstacles": [box]}}))
        print(json.dumps({{
            "before": before,
            "after": [m for m in {HEAVY!r} if m in sys.modules],
            "entries": len(entries.configurations),
            "duration": timed.duration,
            "obstacle_pairs": model.obstacle_pairs,
            "self_pairs": model.self_pairs,
        }}))
        """
    )
    assert isinstance(value, dict)
    lazy = {"toppra", "scipy.interpolate", "scipy.spatial", "tqdm"}  # tqdm: only for a bar
    assert not lazy & set(value["before"])
    assert not {"toppra", "scipy.interpolate"} & set(value["after"])
    assert {"scipy.spatial", "coal"} <= set(value["after"])
    assert value["entries"] == 1000
    assert 0.0 < value["duration"] < float("inf")
    assert value["obstacle_pairs"] > 0 and value["self_pairs"] > 0


def test_the_library_runs_the_timed_main_job_without_toppra(tmp_path):
    """With toppra made unimportable, ``rik_pin``, its timing and the reference layer import,
    and the main job (``rik-pin solve --urdf urdf/pend5.urdf``, every loop timed) runs to its
    cycle times: toppra is only the tests' oracle, ``rik_pin.reference.timing``, which alone
    then fails to import."""
    code = f"""
        import sys
        sys.modules["toppra"] = None  # import toppra now raises ImportError
        import rik_pin, rik_pin.reference, rik_pin.timing
        from rik_pin.cli.main import main

        code = main(["solve", "--urdf", {str(ROOT / "urdf" / "pend5.urdf")!r}])
        try:
            import rik_pin.reference.timing
        except ImportError as error:
            print("oracle:", error)
        sys.exit(code)
    """
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True, text=True, check=False, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "100 of 100 loops converged" in out.stdout
    assert "cycle time (stop): fastest T = " in out.stdout
    assert out.stdout.splitlines()[-1].startswith("oracle:") and "toppra" in out.stdout
