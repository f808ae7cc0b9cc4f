"""Playback layer: meshcat scenes of Q-loops side by side, live on 127.0.0.1 or offline HTML.

:func:`build_scene` draws one arm copy per labelled Q-loop (:func:`playback_entries`) and
animates them evenly in the X-loop's arc length, or in real time along their timed cycles
(:func:`timed_playback_entries`); :func:`write_html` writes it as one
self-contained page, :func:`play_live` serves it, :func:`screenshot_html` renders a page.
"""

from .entries import (
    NoConvergedLoopError,
    UnknownCandidateError,
    playback_entries,
    timed_playback_entries,
)
from .live import LiveViewer, play_live
from .offline import RecordingWindow, write_html
from .scene import (
    PlaybackOptions,
    SceneInfo,
    band_configurations,
    build_scene,
    timed_configurations,
)
from .screenshot import CHROMIUM_ARGS, screenshot_html

__all__ = [
    "CHROMIUM_ARGS",
    "LiveViewer",
    "NoConvergedLoopError",
    "PlaybackOptions",
    "RecordingWindow",
    "SceneInfo",
    "UnknownCandidateError",
    "band_configurations",
    "build_scene",
    "play_live",
    "playback_entries",
    "screenshot_html",
    "timed_configurations",
    "timed_playback_entries",
    "write_html",
]
