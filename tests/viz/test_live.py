"""Live playback: meshcat's server on 127.0.0.1 only, ended on close, SIGTERM or Ctrl-C."""

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import psutil
import pytest

from rik_pin.viz import LiveViewer, build_scene, play_live, playback_entries
from rik_pin.viz.live import SERVER_MODULE

ROOT = Path(__file__).resolve().parents[2]

#: The server's module, as it appears in the child's command line.
SERVER = "rik_pin.viz.meshcat_server"


def wait_gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def server_children(pid: int) -> list[psutil.Process]:
    found = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            if SERVER in " ".join(child.cmdline()):
                found.append(child)
        except (psutil.ZombieProcess, psutil.NoSuchProcess):  # ended meanwhile: not serving
            continue
    return found


def test_the_server_module_is_the_viz_one():
    assert SERVER_MODULE == SERVER
    import importlib

    assert importlib.util.find_spec(SERVER) is not None


def test_live_viewer_serves_the_scene_on_localhost_and_shuts_down(browser, pend3_loops):
    arm, loop, loops = pend3_loops
    viewer = LiveViewer()
    try:
        assert viewer.url.startswith("http://127.0.0.1:") and viewer.url.endswith("/static/")
        assert viewer.zmq_url.startswith("tcp://127.0.0.1:")
        server = psutil.Process(viewer.process.pid)
        assert f"-m {SERVER}" in " ".join(server.cmdline())
        sockets = server.net_connections(kind="inet")
        listening = [c.laddr.ip for c in sockets if c.status == psutil.CONN_LISTEN]
        assert listening and set(listening) == {"127.0.0.1"}, listening
        build_scene(viewer.visualizer, arm, loop, playback_entries(loops))
        page = browser.new_page()
        page.goto(viewer.url)
        page.wait_for_function(
            "() => { let n = 0; viewer.scene.traverse(o => { if (o.name === 'link1_0') n++; });"
            " return n === 2; }",
            timeout=15000,
        )
        page.close()
    finally:
        viewer.close()
    assert viewer.process.poll() is not None, "close() returned with the server still running"
    viewer.close()  # a second close is harmless


def test_live_viewer_as_a_context_manager_ends_the_server_on_error():
    with pytest.raises(KeyError), LiveViewer() as viewer:
        pid = viewer.process.pid
        raise KeyError("boom")
    assert viewer.process.poll() is not None
    assert wait_gone(pid)


def test_play_live_returns_when_asked_and_ends_the_server(pend3_loops, capsys):
    arm, loop, loops = pend3_loops
    seen = []

    def until():
        seen.extend(server_children(psutil.Process().pid))
        return True

    before_term = signal.getsignal(signal.SIGTERM)
    assert play_live(arm, loop, playback_entries(loops), until=until) is None
    assert re.search(r"meshcat viewer: http://127\.0\.0\.1:\d+/static/", capsys.readouterr().out)
    assert len(seen) == 1, "no meshcat server child was found while serving"
    assert wait_gone(seen[0].pid), "the meshcat server outlived play_live"
    assert signal.getsignal(signal.SIGTERM) == before_term  # handlers are restored


def test_view_option_serves_until_terminated():
    command = [
        sys.executable,
        "scripts/solve.py",
        "--urdf",
        "urdf/pend3.urdf",
        "--samples",
        "3",
        "--quiet",
        "--view",
    ]
    process = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        url = None
        deadline = time.time() + 60
        while url is None and time.time() < deadline:
            line = process.stdout.readline()
            if not line and process.poll() is not None:
                break
            match = re.search(r"meshcat viewer: (http://127\.0\.0\.1:\d+/static/)", line)
            url = match.group(1) if match else None
        assert url is not None, "the viewer address was never printed"
        assert b"MeshCat" in urllib.request.urlopen(url, timeout=10).read()
        servers = server_children(process.pid)
        assert len(servers) == 1, "the meshcat server child was not found by its module name"
        server = servers[0].pid
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=20) == 128 + signal.SIGTERM  # 143, as a shell reports it
        assert "stopping the viewer" in process.stdout.read()
        assert wait_gone(server), "the meshcat server outlived the solve run"
        leaked = [
            p
            for p in psutil.process_iter(["pid", "cmdline"])
            if p.info["pid"] == server and SERVER in " ".join(p.info["cmdline"] or [])
        ]
        assert not leaked
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_play_live_tells_which_signal_stopped_it(pend3_loops, capsys):
    arm, loop, loops = pend3_loops

    def ctrl_c():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)  # the handler runs here
        return False

    before = signal.getsignal(signal.SIGINT)
    assert play_live(arm, loop, playback_entries(loops), until=ctrl_c) is signal.SIGINT
    assert "stopping the viewer" in capsys.readouterr().out
    assert signal.getsignal(signal.SIGINT) == before


def test_ctrl_c_in_the_viewer_exits_130_after_the_results_are_written(tmp_path):
    out = tmp_path / "r.npz"
    process, server = start_solve_view("--out", str(out))
    try:
        assert out.is_file()  # written before the viewer starts
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=20) == 130
        rest = process.stdout.read()
        assert "stopping the viewer" in rest and "Traceback" not in rest
        assert wait_gone(server), "the meshcat server outlived the Ctrl-C"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    view = subprocess.Popen(
        [sys.executable, "-m", "rik_pin", "view", str(out)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        wait_for_viewer(view)
        view.send_signal(signal.SIGINT)
        assert view.wait(timeout=20) == 130
        assert "Traceback" not in view.stdout.read()
    finally:
        if view.poll() is None:
            view.kill()
            view.wait()


def wait_for_viewer(process: subprocess.Popen) -> int:
    """Read the output of ``process`` until its viewer serves; the server's pid."""
    deadline = time.time() + 60
    while time.time() < deadline:
        line = process.stdout.readline()
        if "meshcat viewer: http://127.0.0.1:" in line:
            servers = server_children(process.pid)
            assert len(servers) == 1
            return servers[0].pid
        if not line and process.poll() is not None:
            break
    process.kill()
    raise AssertionError("the viewer address was never printed")


def start_solve_view(*extra: str) -> tuple[subprocess.Popen, int]:
    """``solve.py --view`` on pend3, once its viewer serves; returns it and the server's pid."""
    command = [sys.executable, "scripts/solve.py", "--robot", "pend3", "--samples", "3"]
    process = subprocess.Popen(
        [*command, *extra, "--quiet", "--view"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    return process, wait_for_viewer(process)


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGHUP], ids=["SIGKILL", "SIGHUP"])
def test_the_server_ends_when_its_parent_dies(signum):
    process, server = start_solve_view()
    try:
        assert psutil.Process(server).status() != psutil.STATUS_ZOMBIE
        process.send_signal(signum)
        code = process.wait(timeout=20)
        assert code == (-signal.SIGKILL if signum == signal.SIGKILL else 128 + signal.SIGHUP)
        assert wait_gone(server, timeout=5), f"the meshcat server outlived a {signum.name}"
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        with contextlib.suppress(psutil.NoSuchProcess):
            psutil.Process(server).kill()


def test_the_server_ends_itself_if_its_parent_is_gone_before_it_starts():
    # --parent names a process that is not its parent: the server must exit at once
    server = subprocess.Popen([sys.executable, "-m", SERVER, "--parent", "1"])
    assert server.wait(timeout=20) == 0
