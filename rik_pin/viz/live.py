"""Live playback: meshcat's server on 127.0.0.1 only, served until Ctrl-C or SIGTERM.

The server runs as a child process (:mod:`rik_pin.viz.meshcat_server`, meshcat's bridge
with its HTTP and ZMQ sockets bound to the loopback address); :class:`LiveViewer` ends it on
``close()``, at the end of its ``with`` block and at interpreter exit, and the server ends
itself when this process dies in any other way (SIGKILL, SIGHUP of a closed terminal).
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from types import FrameType, TracebackType

import meshcat

from ..kinematics import Arm
from ..loops import XLoop
from ..solver import QLoop
from ..timing import TimedLoop
from .scene import PlaybackOptions, build_scene

#: The module run as the server's child process.
SERVER_MODULE = "rik_pin.viz.meshcat_server"


class LiveViewer:
    """meshcat's server on 127.0.0.1 only, with a visualizer; ``close()`` ends the server.

    The server runs as a child process (:mod:`rik_pin.viz.meshcat_server`). Use as a context
    manager so the server ends however the program stops; an exit hook ends it too.

    Args:
        timeout: how long [s] to wait for the server to print its addresses.

    Raises:
        RuntimeError: the server exited or printed no addresses within ``timeout``.
    """

    def __init__(self, timeout: float = 20.0) -> None:
        command = [sys.executable, "-u", "-m", SERVER_MODULE, "--parent", str(os.getpid())]
        self.process: subprocess.Popen[bytes] = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, start_new_session=True
        )
        atexit.register(self.close)
        urls = self._read_urls(timeout)
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            self.visualizer = meshcat.Visualizer(zmq_url=self.zmq_url)

    def _read_urls(self, timeout: float) -> dict[str, str]:
        """The ``zmq_url`` and ``web_url`` lines the server prints, read within ``timeout``."""
        assert self.process.stdout is not None
        descriptor = self.process.stdout.fileno()
        urls: dict[str, str] = {}
        pending = b""
        deadline = time.monotonic() + timeout
        while len(urls) < 2:
            remaining = deadline - time.monotonic()
            ready = remaining > 0 and select.select([descriptor], [], [], remaining)[0]
            chunk = os.read(descriptor, 4096) if ready else b""
            if not chunk:  # timed out, or the server closed its output (it has exited)
                self.close()
                raise RuntimeError("the meshcat server did not start")
            *lines, pending = (pending + chunk).split(b"\n")
            for line in lines:
                key, _, value = line.decode().strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
        return urls

    @property
    def url(self) -> str:
        """The viewer's address (http://127.0.0.1:PORT/static/)."""
        return self.web_url

    def close(self) -> None:
        """End the server process and wait for it."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()


def play_live(
    arm: Arm,
    loop: XLoop,
    entries: Sequence[tuple[str, QLoop]],
    options: PlaybackOptions = PlaybackOptions(),  # noqa: B008 - frozen, immutable
    until: Callable[[], bool] | None = None,
    timed: Sequence[TimedLoop] | None = None,
) -> signal.Signals | None:
    """Serve the playback on 127.0.0.1 until Ctrl-C, SIGTERM or SIGHUP (or ``until()``).

    ``timed`` (one cycle per entry) plays the cycles in real time (:func:`build_scene`).

    These signals end the viewer's server before returning. Call from the main thread (it
    installs signal handlers and restores the previous ones on return).

    Returns:
        The signal that stopped the viewer (``SIGINT`` for Ctrl-C), or None when ``until()``
        did; a command exits with 128 + its number, as a shell reports a process it ended.
    """
    stopped: list[signal.Signals] = []

    def stop(signum: int, frame: FrameType | None) -> None:
        stopped.append(signal.Signals(signum))
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    hangup = signal.signal(signal.SIGHUP, stop) if hasattr(signal, "SIGHUP") else None
    interrupt = signal.signal(signal.SIGINT, stop)
    try:
        with LiveViewer() as viewer:
            build_scene(viewer.visualizer, arm, loop, entries, options, timed)
            try:  # a signal right after the address is printed still stops cleanly
                print(f"meshcat viewer: {viewer.url}  (Ctrl-C to stop)", flush=True)
                while until is None or not until():
                    time.sleep(0.2)
            except KeyboardInterrupt:
                print("\nstopping the viewer", flush=True)
                return stopped[0] if stopped else signal.SIGINT
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, interrupt)
        if hangup is not None:
            signal.signal(signal.SIGHUP, hangup)
    return None
