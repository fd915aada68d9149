"""Replay: the offline closed loop over logged scenes, closed-loop recording,
metrics, figures, replay.mcap, and many logs at once.

The names below are imported on first use (PEP 562, see :func:`hri_tools.lazy_exports`).
"""

from hri_tools import lazy_exports

_EXPORTS = {
    "BatchError": "batch",
    "run_batch": "batch",
    "record_closed_loop": "closed_loop",
    "ClosedLoop": "loop",
    "local_minima": "metrics",
    "replay_metrics": "metrics",
    "FrameCloud": "perception",
    "Perception": "perception",
    "voxel_downsample": "perception",
    "ReplayJob": "report",
    "run_job": "report",
    "run_many": "report",
    "ReplayError": "run",
    "ReplayOptions": "run",
    "ReplayRun": "run",
    "replay_log": "run",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_exports(globals(), _EXPORTS)
