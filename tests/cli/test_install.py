"""A non-editable install of the package works from another folder.

The package is built from a copy of the checkout (pyproject.toml, README.md, rik_pin/) into
a fresh virtual environment; the copy keeps pip's in-tree build/ and egg-info out of the
checkout. The new environment sees this environment's site-packages through a .pth file (the
dependencies: pinocchio, meshcat, ...), never its editable rik_pin: a path line in a .pth
file adds a folder, but the .pth files inside that folder (the editable finder's) are not
run. The console script is then run from tmp_path.
"""

import json
import shutil
import subprocess
import sys
import sysconfig
import time
import venv
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow

REPOSITORY = Path(__file__).resolve().parents[2]


def _pip(python: Path, *argv: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps"]
    return subprocess.run(
        [*command, "--disable-pip-version-check", "--no-input", *argv],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(bin folder of the new environment, its site-packages) with rik_pin installed."""
    base = tmp_path_factory.mktemp("install")
    source = base / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPOSITORY / name, source / name)
    for folder in ("rik_pin", "native"):  # the package and the C++ core it builds
        shutil.copytree(
            REPOSITORY / folder,
            source / folder,
            ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.so", "build"),
        )
    environment = base / "venv"
    venv.EnvBuilder(with_pip=False, system_site_packages=True).create(environment)
    python = environment / "bin" / "python"
    site = Path(
        subprocess.check_output(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            text=True,
        ).strip()
    )
    ours = sysconfig.get_paths()["purelib"]
    outer = [p for p in sys.path if p.startswith(ours) and Path(p).is_dir()]
    assert outer, sys.path
    (site / "_outer_environment.pth").write_text("\n".join(outer) + "\n")
    # without build isolation the build uses the test extra's scikit-build-core, nanobind,
    # cmeel-eigen and pin (through the .pth above); else pip builds in isolation
    done = _pip(python, "--no-build-isolation", str(source))
    if done.returncode != 0:
        shutil.rmtree(source / "build", ignore_errors=True)
        done = _pip(python, str(source))
    if done.returncode != 0:
        pytest.fail(f"pip install failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    return environment / "bin", site


def run_in(folder: Path, *argv, timeout=120):
    return subprocess.run(
        [str(a) for a in argv],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={"PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg", "HOME": str(folder)},
    )


def test_the_installed_copy_is_imported(installed, tmp_path):
    bin_dir, site = installed
    done = run_in(tmp_path, bin_dir / "python", "-c", "import rik_pin; print(rik_pin.__file__)")
    assert done.returncode == 0, done.stderr
    imported = Path(done.stdout.strip())
    assert imported == site / "rik_pin" / "__init__.py"  # not the checkout's
    data = site / "rik_pin" / "data" / "urdf"
    assert sorted(p.name for p in data.iterdir()) == ["arm22.urdf", "pend3.urdf", "pend5.urdf"]
    assert (site / "rik_pin" / "py.typed").exists()
    assert (bin_dir / "rik-pin").exists()


@pytest.fixture(scope="module")
def solved(installed, tmp_path_factory):
    bin_dir, _ = installed
    folder = tmp_path_factory.mktemp("elsewhere")
    done = run_in(
        folder,
        bin_dir / "rik-pin",
        "solve",
        "--robot",
        "pend5",
        "--samples",
        "10",
        "--out",
        "r.npz",
        "--quiet",
    )
    return folder, done


def test_solve_from_another_folder(solved):
    folder, done = solved
    assert done.returncode == 0, done.stderr
    assert "10 entry configurations" in done.stdout and "<- shortest" in done.stdout
    with np.load(folder / "r.npz") as npz:  # numpy alone opens the results file
        arrays = {key: npz[key] for key in npz.files}
    data = json.loads(bytes(arrays["summary.json"]))
    assert data["schema_version"] == 2
    assert data["robot"]["urdf"] == "robot:pend5" and data["robot"]["nq"] == 5
    assert data["loop"]["kind"] == "line" and data["loop"]["s_max"] == 2.0
    assert data["job"]["band"]["tolerance"] == 1e-3
    assert arrays["entry_index"].tolist() == list(range(10))
    offsets = arrays["cand/nodes_offset"]
    assert len(offsets) == 11 and offsets[0] == 0
    counts = np.diff(offsets)
    assert np.all(counts >= 2)
    for key in ("cand/s", "cand/q", "cand/x"):
        assert len(arrays[key]) == offsets[-1]
    assert arrays["cand/q"].shape[1] == 5
    names = arrays["cand/status_names"][arrays["cand/status"]]
    converged = [i for i, name in enumerate(names) if name == "converged"]
    lengths = {i: float(arrays["cand/length_rad"][i]) for i in converged}
    assert data["shortest"] == min(lengths, key=lengths.get)
    assert data["longest"] == max(lengths, key=lengths.get)


def test_view_from_another_folder(installed, solved):
    bin_dir, _ = installed
    folder, done = solved
    assert done.returncode == 0, done.stderr
    view = run_in(folder, bin_dir / "rik-pin", "view", "r.npz", "--html", "p.html")
    assert view.returncode == 0, view.stderr
    text = (folder / "p.html").read_text()
    assert text.startswith("<!DOCTYPE html>") and "new MeshCat.Viewer" in text


@pytest.fixture(scope="module")
def table1(installed, tmp_path_factory):
    bin_dir, _ = installed
    folder = tmp_path_factory.mktemp("table1")
    argv = ["study", "--table1", "--pend5-grid", "90", "--out", "st", "--jobs", "1", "--quiet"]
    begin = time.monotonic()
    done = run_in(folder, bin_dir / "rik-pin", *argv)
    return folder / "st", done, time.monotonic() - begin


def test_table1_study_runs_quickly_from_another_folder(table1):
    out, done, seconds = table1
    assert seconds < 30, f"the coarse Table 1 took {seconds:.1f} s"
    units = sorted(p.name for p in (out / "units").glob("*.json"))
    assert units == [f"task0_R{R:.3f}.json" for R in (2.5, 3.0, 3.5, 4.0)], done.stderr
    assert not list((out / "units").glob("*.error.txt"))
    assert (out / "candidates.csv").exists() and (out / "summary.json").exists()


def test_table1_study_writes_its_report(table1):
    out, done, _ = table1
    assert done.returncode == 0, done.stderr[-2000:]
    assert "## Table 1" in (out / "report.md").read_text()
    assert (out / "figures" / "table1.png").exists()
