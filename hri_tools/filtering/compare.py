"""§4.3.2 with numbers: every method on the same frames, timed and scored.

Per frame and method: the pipeline time (depth → cloud → removal → reach crop), the
removal time alone (shapes at q + removal on the already computed cloud), and the
label image scored against the ground truth (recall of robot points, share of
non-robot points removed, overall and within ``near`` m of a link's surface). On
the first ``brute_frames`` frames the brute-force references run too (removal alone,
and the whole pipeline): their times, and whether the fast path gave exactly the
reference's label image. The first usable frame is run once untimed first (loading
the compiled kernels).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from hri_tools.filtering import fast
from hri_tools.filtering.accuracy import NEAR_DISTANCE, Accuracy, near_robot, score
from hri_tools.filtering.logrun import LogFrame
from hri_tools.filtering.pipeline import RobotFilter
from hri_tools.filtering.reach import crop_floor
from hri_tools.filtering.reference import label_reference, robot_codes
from hri_tools.filtering.segments import padded_segments
from hri_tools.geometry.camera import PinholeCamera
from hri_tools.sensing.cloud import depth_to_cloud_reference


@dataclass
class MethodRun:
    """Times (s) per frame and accumulated accuracy of one method."""

    method: str
    pipeline_s: list[float] = field(default_factory=list)
    removal_s: list[float] = field(default_factory=list)
    brute_s: list[float] = field(default_factory=list)  # brute-force pipeline
    brute_removal_s: list[float] = field(default_factory=list)
    identical: bool = True
    accuracy: Accuracy = field(default_factory=Accuracy)
    scored_frames: int = 0

    @staticmethod
    def _ms(ts: list[float], p: float) -> float:
        return float(np.percentile(np.asarray(ts) * 1e3, p)) if ts else float("nan")

    def stats(self, pixels: int) -> dict[str, float | int | bool | str]:
        """Medians, 95th percentiles, throughput and rates."""
        a = self.accuracy
        rm = self._ms(self.removal_s, 50)
        brute_rm = self._ms(self.brute_removal_s, 50)
        return {
            "method": self.method, "frames": len(self.pipeline_s),
            "pipeline_ms": self._ms(self.pipeline_s, 50),
            "pipeline_p95_ms": self._ms(self.pipeline_s, 95),
            "removal_ms": rm, "removal_p95_ms": self._ms(self.removal_s, 95),
            "mpts_per_s": pixels / rm / 1e3 if rm > 0 else float("nan"),
            "brute_removal_ms": brute_rm, "brute_ms": self._ms(self.brute_s, 50),
            "brute_frames": len(self.brute_s),
            "speedup": brute_rm / rm if rm > 0 else float("nan"),
            "identical_to_brute": self.identical, "scored_frames": self.scored_frames,
            "recall": a.recall, "precision": a.precision, "robot_left": a.robot_left,
            "false_removal_rate": a.false_removal_rate,
            "false_removal_rate_near": a.false_removal_rate_near,
            "obstacle_points": a.obstacle_points,
            "obstacle_removed": a.obstacle_removed, "obstacle_cropped": a.obstacle_cropped,
        }


@dataclass
class Comparison:
    """All methods over the same frames."""

    runs: list[MethodRun]
    frames: int = 0
    filtered: int = 0
    skipped: Counter = field(default_factory=Counter)
    pixels: int = 0
    near: float = NEAR_DISTANCE

    def table(self) -> list[dict[str, float | int | bool | str]]:
        """One row per method."""
        return [r.stats(self.pixels) for r in self.runs]


def compare(frames: Iterable[LogFrame], filters: dict[str, RobotFilter], camera: PinholeCamera,
            brute_frames: int = 3, near: float = NEAR_DISTANCE,
            progress: Callable[[LogFrame], None] | None = None) -> Comparison:
    """Run every filter on every usable frame (see the module docstring)."""
    out = Comparison([MethodRun(m) for m in filters], near=near,
                     pixels=camera.width * camera.height)
    warm = False
    for fr in frames:
        out.frames += 1
        if not fr.skipped and not warm:  # load the compiled kernels before timing
            for f in filters.values():
                f(fr.depth, camera, fr.T_bd, fr.q)
            warm = True
        if fr.skipped:
            out.skipped[fr.skipped] += 1
            if progress is not None:
                progress(fr)
            continue
        assert fr.q is not None and fr.T_bd is not None
        out.filtered += 1
        near_mask = None
        for run, f in zip(out.runs, filters.values(), strict=True):
            t0 = time.perf_counter()
            res = f(fr.depth, camera, fr.T_bd, fr.q)
            run.pipeline_s.append(time.perf_counter() - t0)
            labels = np.empty_like(res.labels)
            t0 = time.perf_counter()
            shapes = f.shapes(fr.q)
            fast.initial_labels(res.cloud, labels, f.threads)
            fast.remove_robot(res.cloud, labels, shapes, camera, fr.T_bd, f.min_range,
                              f.max_range, f.threads)
            run.removal_s.append(time.perf_counter() - t0)
            if len(run.brute_s) < brute_frames:
                t0 = time.perf_counter()
                robot_codes(f.shapes(fr.q), res.cloud.points[res.cloud.valid])
                run.brute_removal_s.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                cloud = depth_to_cloud_reference(fr.depth, camera, fr.T_bd, f.min_range,
                                                 f.max_range)
                ref = label_reference(cloud, shapes, shapes.enlarged(f.reach_margin)
                                      if f.reach_margin is not None else None, f.workspace)
                crop_floor(ref, cloud.points, f.min_height)
                run.brute_s.append(time.perf_counter() - t0)
                run.identical &= bool(np.array_equal(ref, res.labels))
            if fr.gt is not None:
                if near_mask is None:
                    segs = padded_segments(f.model, fr.q, table=f.table)
                    near_mask = near_robot(res.cloud.points, segs, near)
                run.accuracy = run.accuracy + score(res.labels, fr.gt, near_mask)
                run.scored_frames += 1
        if progress is not None:
            progress(fr)
    return out
