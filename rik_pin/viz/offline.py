"""Offline playback: record the scene's meshcat commands and write one self-contained page.

:func:`write_html` needs no server and no network: a :class:`RecordingWindow` records the
commands a live viewer would receive, and the page replays them into meshcat's viewer
script, inlined.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

import meshcat
import umsgpack

from .._io import write_text_atomic
from ..kinematics import Arm
from ..loops import XLoop
from ..solver import QLoop
from ..timing import TimedLoop
from .scene import PlaybackOptions, build_scene


class MeshcatCommand(Protocol):
    """A meshcat command (``SetObject``, ``SetTransform``, ...): ``lower()`` gives its dict."""

    def lower(self) -> dict[str, Any]:
        """The command as the plain dict meshcat packs and sends."""
        ...


class RecordingWindow:
    """A meshcat window that records scene commands instead of sending them to a server."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command: MeshcatCommand) -> None:
        """Record one meshcat command (packed as the server would receive it)."""
        self.commands.append(umsgpack.packb(command.lower()))

    def static_html(self, title: str = "rik_pin playback") -> str:
        """One self-contained HTML page: meshcat's viewer script and the recorded commands."""
        script = resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text()
        replay = "\n".join(
            f'viewer.handle_command_bytearray(decode("{base64.b64encode(c).decode()}"));'
            for c in self.commands
        )
        return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{script}</script>
<script>
function decode(text) {{ return Uint8Array.from(atob(text), c => c.charCodeAt(0)); }}
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{replay}
</script>
</body>
</html>
"""


def write_html(
    path: str | Path,
    arm: Arm,
    loop: XLoop,
    entries: Sequence[tuple[str, QLoop]],
    options: PlaybackOptions = PlaybackOptions(),  # noqa: B008 - frozen, immutable
    timed: Sequence[TimedLoop] | None = None,
) -> Path:
    """Write the playback as one self-contained HTML file (no server, no network), atomically.

    ``timed`` (one cycle per entry) plays the cycles in real time (:func:`build_scene`).
    """
    window = RecordingWindow()
    build_scene(meshcat.Visualizer(window=window), arm, loop, entries, options, timed)
    return write_text_atomic(path, window.static_html())
