"""The live view: logs and running replays served to Foxglove over its WebSocket protocol.

``hri view`` plays a log (:mod:`playback`); ``hri replay --view`` publishes a
replay as it runs (:mod:`live`); both on a :class:`~hri_tools.view.server.ViewServer`
(``foxglove-sdk``). Layer: above ``logs`` and ``replay``; nothing below imports it.
The names below are imported on first use (PEP 562), so that importing the package
loads neither ``foxglove`` nor the replay.
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "FrameEvent": "hri_tools.replay.run",
    "LiveReplay": "live",
    "LogPlayer": "playback",
    "PlayStats": "playback",
    "ServedTopic": "playback",
    "serve_log": "playback",
    "ViewError": "server",
    "ViewServer": "server",
    "ViewSourceError": "source",
    "resolve_log": "source",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
