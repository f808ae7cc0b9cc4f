"""Offline playback: record the scene's meshcat commands and write one self-contained page.

:func:`write_html` needs no server and no network: a :class:`RecordingWindow` records the
commands a live viewer would receive, and the page replays them into meshcat's viewer
script, inlined.

Every arm copy is its own set of meshcat objects, and each ``set_object`` of a mesh carries
the whole mesh file (a panda link's COLLADA file is 0.5 to 1.7 MB): five copies of an arm
would embed each mesh five times, and an arm that draws one mesh on several links more
often still. The page therefore stores every long string and packed typed array of the
scene's ``set_object`` commands (mesh files, textures, vertices; :data:`SHARED_BLOB_MIN`
bytes or more) once, gzipped and base64-encoded, keyed by its SHA-256; the commands carry
``"rik-blob:<key>"`` in its place. Meshcat's viewer has no cache of its own across commands,
so a small loader in the page inflates the blobs (the browser's ``DecompressionStream``),
then replays the commands, putting each blob back into the decoded command before the
viewer handles it. The page sets ``window.rikPlaybackReady = true`` once the whole scene is
handed to the viewer (``window.rikPlaybackError`` to the message if it could not be).
"""

from __future__ import annotations

import base64
import gzip
import hashlib
import json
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

#: Strings and typed arrays of ``set_object`` commands this long [bytes] or longer (mesh
#: files, textures, vertices) are stored once in the page, gzipped; shorter ones stay inline.
SHARED_BLOB_MIN = 1024

#: Prefix of the string standing in a command for a blob stored once in the page.
BLOB_REFERENCE = "rik-blob:"


class MeshcatCommand(Protocol):
    """A meshcat command (``SetObject``, ``SetTransform``, ...): ``lower()`` gives its dict."""

    def lower(self) -> dict[str, Any]:
        """The command as the plain dict meshcat packs and sends."""
        ...


#: msgpack extension codes of the typed arrays meshcat packs (``meshcat.geometry``), by name.
TYPED_ARRAYS = {0x12: "Uint8Array", 0x15: "Int32Array", 0x16: "Uint32Array", 0x17: "Float32Array"}

#: A blob: a string (a COLLADA or OBJ file, a texture's data URL) or a packed typed array (a
#: binary STL file, vertices).
Blob = str | umsgpack.Ext


def _kind_and_bytes(value: Blob) -> tuple[str, bytes]:
    """The blob's kind ("s" for text, else the typed array's name) and its bytes."""
    if isinstance(value, str):
        return "s", value.encode()
    return TYPED_ARRAYS[value.type], value.data


def blob_key(value: str | bytes | umsgpack.Ext) -> str:
    """The key of a shared blob: SHA-256 (hex) of its kind and bytes.

    A string is text ("s"); ``bytes`` are taken for a Uint8Array, as meshcat packs a binary
    mesh file (``StlMeshGeometry``).
    """
    if isinstance(value, bytes):
        value = umsgpack.Ext(0x12, value)
    kind, data = _kind_and_bytes(value)
    return hashlib.sha256(kind.encode() + b"\0" + data).hexdigest()


def _is_blob(value: Any) -> bool:
    if isinstance(value, str):
        return len(value) >= SHARED_BLOB_MIN
    return (
        isinstance(value, umsgpack.Ext)
        and value.type in TYPED_ARRAYS
        and len(value.data) >= SHARED_BLOB_MIN
    )


class RecordingWindow:
    """A meshcat window that records scene commands instead of sending them to a server.

    Attributes:
        commands: every command as the server would receive it (msgpack), blobs inline.
        page_commands: the same commands as the page replays them: in ``set_object`` ones,
            each blob (:data:`SHARED_BLOB_MIN` bytes or more) replaced by its reference.
        blobs: the blobs the page stores once, by :func:`blob_key`, in order of first use.
    """

    def __init__(self) -> None:
        self.commands: list[bytes] = []
        self.page_commands: list[bytes] = []
        self.blobs: dict[str, Blob] = {}

    def send(self, command: MeshcatCommand) -> None:
        """Record one meshcat command (packed as the server would receive it)."""
        lowered = command.lower()
        self.commands.append(umsgpack.packb(lowered))
        if lowered.get("type") == "set_object":
            lowered = self._share(lowered)
        self.page_commands.append(umsgpack.packb(lowered))

    def _share(self, value: Any) -> Any:
        """A copy of ``value`` with each blob replaced by its reference, stored once."""
        if isinstance(value, dict):
            return {key: self._share(item) for key, item in value.items()}
        if isinstance(value, list):
            return [self._share(item) for item in value]
        if _is_blob(value):
            key = blob_key(value)
            self.blobs.setdefault(key, value)
            return BLOB_REFERENCE + key
        return value

    def static_html(self, title: str = "rik_pin playback", *, share_blobs: bool = True) -> str:
        """One self-contained HTML page: meshcat's viewer script and the recorded commands.

        ``share_blobs=False`` writes the page as before the blobs were shared (every command
        whole, replayed at once), kept to measure what sharing saves.
        """
        script = resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text()
        if not share_blobs:
            return _page(title, script, _OLD_LOADER, self.commands, {})
        return _page(title, script, _LOADER, self.page_commands, self.blobs)


def _packed_blob(value: Blob) -> list[str]:
    """[kind, base64 of the gzipped bytes] of a blob (gzip without a time stamp: repeatable)."""
    kind, data = _kind_and_bytes(value)
    return [kind, base64.b64encode(gzip.compress(data, compresslevel=6, mtime=0)).decode()]


def _page(
    title: str, script: str, loader: str, commands: list[bytes], blobs: dict[str, Blob]
) -> str:
    encoded = ",\n".join(f'"{base64.b64encode(c).decode()}"' for c in commands)
    table = ",\n".join(
        f"{json.dumps(key)}: {json.dumps(_packed_blob(value))}" for key, value in blobs.items()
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
window.rikPlaybackReady = false;  // true once the whole scene is handed to the viewer
function decode(text) {{ return Uint8Array.from(atob(text), c => c.charCodeAt(0)); }}
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
// the scene's meshcat commands (msgpack, base64), in the order they were sent
const COMMANDS = [
{encoded}
];
// each blob once: SHA-256 -> [kind ("s" text, or a typed array's name), base64 of gzip]
const BLOBS = {{
{table}
}};
{loader}
</script>
</body>
</html>
"""


#: The page's loader when blobs are shared: inflate them all, then replay the commands, each
#: reference ("rik-blob:<key>") in a decoded set_object command replaced by its blob.
_LOADER = """const REFERENCE = "rik-blob:";
async function inflate([kind, text]) {
  const stream = new Blob([decode(text)]).stream().pipeThrough(new DecompressionStream("gzip"));
  const response = new Response(stream);
  return kind === "s" ? response.text() : new globalThis[kind](await response.arrayBuffer());
}
function restore(value, blobs) {
  if (typeof value === "string") {
    const key = value.startsWith(REFERENCE) ? value.slice(REFERENCE.length) : null;
    return key !== null && key in blobs ? blobs[key] : value;
  }
  if (Array.isArray(value) || (value !== null && value.constructor === Object)) {
    for (const key of Object.keys(value)) value[key] = restore(value[key], blobs);
  }
  return value;  // numbers, typed arrays (msgpack extensions), ...
}
async function play() {
  if (typeof DecompressionStream === "undefined") {
    throw new Error("this browser has no DecompressionStream: the page's meshes cannot be read");
  }
  const keys = Object.keys(BLOBS);
  const values = await Promise.all(keys.map(key => inflate(BLOBS[key])));
  const blobs = Object.fromEntries(keys.map((key, i) => [key, values[i]]));
  // meshcat's handle_command_bytearray decodes a command and passes it to handle_command:
  // for the replay, the viewer's own handle_command runs on the restored command
  viewer.handle_command = command => MeshCat.Viewer.prototype.handle_command.call(
    viewer, command.type === "set_object" ? restore(command, blobs) : command);
  try {
    for (const command of COMMANDS) viewer.handle_command_bytearray(decode(command));
  } finally {
    delete viewer.handle_command;
  }
}
play().then(
  () => { window.rikPlaybackReady = true; },
  error => {
    window.rikPlaybackError = String(error);
    document.body.insertAdjacentText("afterbegin", "rik_pin playback: " + error);
    throw error;
  });"""

#: The loader of the page without shared blobs: replay every command as it was sent.
_OLD_LOADER = """for (const command of COMMANDS) viewer.handle_command_bytearray(decode(command));
window.rikPlaybackReady = true;"""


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
