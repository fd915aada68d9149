"""No phantom obstacles: isolated leftover pixels are not obstacles, and the replay
reports how many it dropped per frame."""

from __future__ import annotations

from pathlib import Path

from hri_tools.replay.metrics import replay_metrics
from hri_tools.replay.run import ReplayOptions, replay_log

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def test_calibration_scene_has_no_obstacle_nearer_than_1_m() -> None:
    """The calibration recording has no obstacle near the robot; a leftover robot pixel
    at t = 0.534 s (frame 16) once became one at 0.2 m from a link."""
    run = replay_log(FIXTURES / "calibration.mcap", options=ReplayOptions(end=1.0))
    m = replay_metrics(run)
    lc = m["min_link_clearance_m"]
    assert lc is None or lc >= 1.0
    assert m["min_ee_obstacle_distance_m"] is None or m["min_ee_obstacle_distance_m"] >= 1.0
    frames = m["frames"]
    assert frames["isolated_total"] >= 1  # the leftover pixel, dropped and reported
    assert frames["isolated_total"] == sum(e["count"] for e in frames["isolated_per_frame"])
    assert len(run.frames.isolated) == len(run.frames.t)


def test_without_the_criterion_the_phantom_comes_back() -> None:
    """min_neighbours = 0 keeps every kept pixel: the leftover pixel is an obstacle."""
    from hri_tools.config import from_dict

    cfg = from_dict({"filter": {"min_neighbours": 0}})
    run = replay_log(FIXTURES / "calibration.mcap", cfg, ReplayOptions(end=1.0))
    m = replay_metrics(run, config=cfg)
    assert m["min_link_clearance_m"] is not None and m["min_link_clearance_m"] < 1.0
    assert m["frames"]["isolated_total"] == 0
