"""Warm numba's kernel cache: run every kernel signature the commands use, once.

numba compiles a kernel the first time it is called with a new signature and keeps
the machine code in its on-disk cache (``cache=True``, ``__pycache__`` beside the
source, or ``NUMBA_CACHE_DIR``); the next process loads it in milliseconds.
``scripts/setup.sh`` runs ``python -m cli.warmup`` (the front end of :func:`warm_up`:
it prints the steps) after an install or a change of the code, so that the first
command after set-up runs as fast as the second instead of compiling for minutes
behind a frozen progress bar. With an empty cache the warm-up is almost all
compiling; ``python -m cli.warmup`` runs its step groups (:data:`GROUPS`) side by
side: 135 s on a clean clone at CI on the 2-core machine (its groups 98 s and 134 s;
the "hri warm-up" lines of ``.ci/run``'s output), more when other jobs share it.

Each step runs a command's library path on a bundled fixture (the repository's
``fixtures/``) with the same array types as the command, so that it compiles exactly
the signatures the command will ask for: the README's main job on the whole of
exp1, the other variants on a window of it with obstacles in view (a replay without
obstacle points skips the kernels that only run on obstacles; the warm-up checks it
saw some). The fixtures are 16UC1 millimetres through a pinhole; the filter step also
reads its frames as float32 metres (32FC1, or 16UC1 with a depth scale) and through a
distorted lens (a ray table), the other kernel signatures of ``filter``, ``replay``
and ``calibrate`` (:func:`depth_variants`). ``tests/cli/test_warmup.py`` checks that
the main job asks for no signature the warm-up did not compile.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hri_tools.errors import HriError, InputError
from hri_tools.geometry.camera import PinholeCamera

#: The repository's fixtures (the warm-up runs from a checkout, as scripts/setup.sh does).
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
#: A window of exp1 (s from its first joint state) with obstacle points in every frame.
OBSTACLE_WINDOW = (2.5, 3.5)


class WarmupError(HriError):
    """The warm-up did not exercise what it must (its fixture changed)."""


def _fixture(fixtures: Path, name: str) -> str:
    path = fixtures / name
    if not path.is_file():
        raise InputError(f"{path}: fixture missing (the warm-up runs the commands on it)")
    return str(path)


def _check_obstacles(summary: dict[str, Any], step: str) -> None:
    """Fail loudly if a warm-up replay saw no obstacle point or computed no ground
    truth: the kernels that only run on obstacles (neighbour counts, the logged
    robot's removal, the repulsion, the true distances) would then compile on the
    user's first run."""
    # the ground truth's compiled distances (hri_tools.sim.truth_kernels) run only
    # when the log's scenario is rebuilt with its obstacles
    for field, what in (("min_link_clearance_m", "saw no obstacle point: its window misses "
                         "the obstacles, so their kernels"),
                        ("true_min_robot_obstacle_distance_m", "computed no ground-truth "
                         "distance, so its kernels")):
        missing = [name for name, run in summary["runs"].items() if run[field] is None]
        if missing:
            raise WarmupError(f"{summary['log']}: the warm-up's {step} replay "
                              f"({', '.join(missing)}) {what} would compile on the first "
                              "real run")


def warm_replay(fixtures: Path, out: Path) -> None:
    """``hri replay`` (the README's main job) on the whole log, ``--compare methods``,
    the plant modes on a window with obstacles."""
    from hri_tools.config import Config
    from hri_tools.replay.report import ReplayJob, run_job
    from hri_tools.replay.run import ReplayOptions

    config = Config()
    log = _fixture(fixtures, "exp1_closed_loop.mcap")
    # the main job itself, whole log (in exp1 obstacle points appear from 2.4 s on),
    # with replay.mcap; the figures compile nothing (matplotlib)
    _check_obstacles(run_job(ReplayJob(log, str(out / "replay"), config, ReplayOptions(),
                                       "avoidance", figures=False, mcap=True)), "main job")
    window = ReplayOptions(start=OBSTACLE_WINDOW[0], end=OBSTACLE_WINDOW[1])
    _check_obstacles(run_job(ReplayJob(log, str(out / "methods"), config, window, "methods",
                                       figures=False, mcap=False)), "--compare methods")
    for plant in ("kinematic", "inner_loop"):
        options = dataclasses.replace(window, plant_mode=plant, task="regulation")
        _check_obstacles(run_job(ReplayJob(log, str(out / plant), config, options, None,
                                           figures=False, mcap=False)), f"--plant {plant}")


def warm_record(fixtures: Path, out: Path) -> None:
    """``hri record``, scripted and with ``--controller``."""
    from hri_tools.config import Config
    from hri_tools.replay.closed_loop import record_closed_loop
    from hri_tools.sim.record import record

    config = Config()
    record("exp3", out / "scripted.mcap", duration=0.2, config=config)
    record_closed_loop("exp1", out / "closed.mcap", config=config, duration=0.2)


def warm_simulate(fixtures: Path, out: Path) -> None:
    """``hri simulate`` (Table 3.1) with and without avoidance."""
    from hri_tools.config import Config
    from hri_tools.replay.sim_report import simulate

    simulate("sim1", out / "sim1", mode="compare", config=Config(), duration=0.05,
             figures=False)


#: The lens the warm-up reads its fixture through besides the pinhole (any plumb_bob or
#: rational_polynomial lens compiles the same signatures: a ray table of float64).
WARM_LENS = ("plumb_bob", (-0.05, 0.01, 0.0005, -0.0005, 0.0))


def depth_variants(depth: np.ndarray, camera: PinholeCamera
                   ) -> list[tuple[np.ndarray, PinholeCamera]]:
    """The frame ``depth`` (uint16 mm) with ``camera`` (a pinhole) as the other inputs a
    command may read it as, each a distinct kernel signature: float32 metres (32FC1,
    or 16UC1 with a depth scale; read-only, as ``logs.images.depth_array`` gives it),
    a lens with distortion (:data:`WARM_LENS`, its read-only ray table), and both."""
    from hri_tools.geometry.distortion import DistortedCamera

    metres = np.asarray(depth, dtype=np.float32) * np.float32(0.001)
    metres.flags.writeable = False
    lens = DistortedCamera(camera.width, camera.height, camera.fx, camera.fy, camera.cx,
                           camera.cy, *WARM_LENS)
    return [(metres, camera), (depth, lens), (metres, lens)]


def warm_filter(fixtures: Path, out: Path) -> None:
    """``hri filter`` with each method on a few frames, mm and metres, pinhole and lens.

    The frames as read (uint16 mm, pinhole) and as :func:`depth_variants` (float32 m,
    a distorted lens), with the kernels of the replay's perception (kept points, the
    logged robot's removal) on the variants."""
    import itertools

    from hri_tools.config import Config
    from hri_tools.filtering.logrun import filter_frames
    from hri_tools.filtering.pipeline import RobotFilter
    from hri_tools.filtering.shapes import METHODS
    from hri_tools.frames import log_extrinsics, log_frames
    from hri_tools.logs import LogReader
    from hri_tools.robot import load_robot

    config = Config()
    model = load_robot(config.robot)
    with LogReader(_fixture(fixtures, "operator_approach.mcap")) as reader:
        ext = log_extrinsics(reader)
        camera = reader.image_camera().camera
        for method in METHODS:
            filt = RobotFilter.from_config(model, config, method)
            frames = itertools.islice(log_frames(reader, model, ext, with_labels=True), 2)
            for _ in filter_frames(frames, filt, camera, reuse=True):
                pass
        used = [fr for fr in itertools.islice(log_frames(reader, model, ext), 4)
                if not fr.skipped]
    if not used:
        raise WarmupError(f"{reader.path}: the warm-up's filter step found no usable frame")
    for method in METHODS:
        filt = RobotFilter.from_config(model, config, method)
        for fr in used[:2]:
            assert fr.q is not None and fr.T_bd is not None
            for depth, cam in depth_variants(fr.depth, camera):
                filt(depth, cam, fr.T_bd, fr.q)
                obs = filt.obstacles(depth, cam, fr.T_bd, fr.q, True)
                filt.robot_points(obs.points, cam, fr.T_bd, fr.q)


def warm_logs(fixtures: Path, out: Path) -> None:
    """``hri info`` and ``hri doctor``."""
    from hri_tools.logs.doctor import doctor
    from hri_tools.logs.info import log_info

    log = _fixture(fixtures, "operator_approach.mcap")
    log_info(log)
    doctor(log)


#: The steps, in the order they run.
STEPS: dict[str, Callable[[Path, Path], None]] = {
    "replay": warm_replay,
    "record": warm_record,
    "simulate": warm_simulate,
    "filter": warm_filter,
    "logs": warm_logs,
}


#: Steps that can warm the cache side by side, one process each (``python -m cli.warmup
#: --jobs 2``): similar compile times with an empty cache (replay and logs 98 s;
#: record, simulate and filter 134 s, at CI on the 2-core machine), and few kernels in common (each
#: kernel both ask for is compiled twice; numba's cache takes either, kernel_cache.py).
GROUPS = (("replay", "logs"), ("record", "simulate", "filter"))


def step_groups(steps: tuple[str, ...], jobs: int) -> list[tuple[str, ...]]:
    """``steps`` (in :data:`STEPS` order) in at most ``jobs`` groups of :data:`GROUPS`,
    empty groups left out; ``jobs`` 1: one group, every step."""
    unknown = [s for s in steps if s not in STEPS]
    if unknown:
        raise InputError(f"--step: unknown step {unknown[0]!r} (steps: {', '.join(STEPS)})")
    ordered = tuple(s for s in STEPS if s in steps)
    if jobs <= 1:
        return [ordered] if ordered else []
    groups = [tuple(s for s in ordered if s in g) for g in GROUPS]  # two: jobs ≥ 2 here
    return [g for g in groups if g]


def warm_up(*, fixtures: Path = FIXTURES, steps: tuple[str, ...] = tuple(STEPS),
            on_step: Callable[[int, int, str], None] | None = None) -> None:
    """Run ``steps`` on ``fixtures``, writing into a temporary folder that is removed;
    ``on_step(i, n, name)`` is called before step ``i`` (1-based) of ``n``."""
    with tempfile.TemporaryDirectory(prefix="hri-warmup-") as tmp:
        for i, name in enumerate(steps, 1):
            if on_step is not None:
                on_step(i, len(steps), name)
            out = Path(tmp) / name
            out.mkdir()
            STEPS[name](fixtures, out)
