"""Replay: the offline closed loop over logged scenes, closed-loop recording,
metrics, figures, replay.mcap, and many logs at once."""

from hri_tools.replay.batch import BatchError, run_batch
from hri_tools.replay.closed_loop import record_closed_loop
from hri_tools.replay.loop import ClosedLoop
from hri_tools.replay.metrics import local_minima, replay_metrics
from hri_tools.replay.perception import FrameCloud, Perception, voxel_downsample
from hri_tools.replay.report import ReplayJob, run_job, run_many
from hri_tools.replay.run import ReplayError, ReplayOptions, ReplayRun, replay_log

__all__ = [
    "BatchError",
    "ClosedLoop",
    "FrameCloud",
    "Perception",
    "ReplayError",
    "ReplayJob",
    "ReplayOptions",
    "ReplayRun",
    "local_minima",
    "record_closed_loop",
    "replay_log",
    "replay_metrics",
    "run_batch",
    "run_job",
    "run_many",
    "voxel_downsample",
]
