"""meshcat's viewer server bound to 127.0.0.1 only.

meshcat's own server binds its file server to every interface. Run as
``python -m rik_pin.viz.meshcat_server``; it prints ``zmq_url=...`` and ``web_url=...`` like
meshcat's own server and serves until it is terminated.
"""

from __future__ import annotations

import contextlib
from typing import Any

import tornado.web
from meshcat.servers import zmqserver
from tornado.httpserver import HTTPServer

HOST = "127.0.0.1"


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


def main() -> None:
    """Start the bridge on 127.0.0.1, print its addresses and serve until terminated."""
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


if __name__ == "__main__":
    main()
