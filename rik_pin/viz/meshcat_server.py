"""meshcat's viewer server bound to 127.0.0.1 only.

meshcat's own server binds its file server to every interface. Run as
``python -m rik_pin.viz.meshcat_server [--parent PID]``; it prints ``zmq_url=...`` and
``web_url=...`` like meshcat's own server and serves until it is terminated, or until its
parent process ``PID`` ends for any reason (SIGKILL included): on Linux the kernel sends it
SIGTERM then (``PR_SET_PDEATHSIG``), and on any system a watchdog thread sees the parent go.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from typing import Any

import tornado.web
from meshcat.servers import zmqserver
from tornado.httpserver import HTTPServer

HOST = "127.0.0.1"
#: prctl option: the signal the kernel sends this process when its parent ends (Linux).
PR_SET_PDEATHSIG = 1
#: How often the watchdog looks at the parent [s].
WATCH_PERIOD = 0.5


class LoopbackApplication(tornado.web.Application):
    """A tornado application whose ``listen`` always binds the loopback address."""

    def listen(self, port: int, address: str | None = HOST, **kwargs: Any) -> HTTPServer:
        """Listen on ``port`` of 127.0.0.1, whatever ``address`` is asked for."""
        return super().listen(port, address=HOST, **kwargs)


class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's ZMQ-to-websocket bridge with the file server on 127.0.0.1."""

    def make_app(self) -> tornado.web.Application:
        """Meshcat's application (static viewer files and websocket) on 127.0.0.1."""
        return LoopbackApplication(
            [
                (
                    r"/static/(.*)",
                    zmqserver.StaticFileHandlerNoCache,
                    {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                ),
                (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
            ]
        )


def follow_parent(parent: int) -> None:
    """End this process when process ``parent`` (the one that started it) ends.

    On Linux the kernel sends SIGTERM at the parent's death (``PR_SET_PDEATHSIG``); on every
    system a daemon thread polls ``os.getppid()`` (it changes once the parent is gone) and
    exits. A parent that died before this call is seen at once.
    """
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)
    if os.getppid() != parent:
        os._exit(0)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_PERIOD)
        os._exit(0)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def main(argv: list[str] | None = None) -> None:
    """Start the bridge on 127.0.0.1, print its addresses and serve until terminated."""
    parser = argparse.ArgumentParser(prog="python -m rik_pin.viz.meshcat_server")
    parser.add_argument("--parent", type=int, default=None, help="end when this process ends")
    args = parser.parse_args(argv)
    if args.parent is not None:
        follow_parent(args.parent)
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


if __name__ == "__main__":
    main()
