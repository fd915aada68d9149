"""Perception with two robots (``remove_at="both"``) against a brute-force reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hri_tools.config import from_dict
from hri_tools.filtering import labels as lab
from hri_tools.frames import log_extrinsics, log_frames
from hri_tools.logs import LogReader, schemas
from hri_tools.replay.perception import Perception, PerceptionError, voxel_downsample

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def test_both_removes_either_robot(robot) -> None:
    # the isolated-point drop is off here: this checks the two-robot removal alone
    # against the brute force (the drop has its own tests in tests/filtering)
    cfg = from_dict({"filter": {"min_neighbours": 0}})
    per = Perception(robot, cfg, remove_at="both")
    rng = np.random.default_rng(3)
    checked = 0
    with LogReader(FIXTURES / "operator_approach.mcap") as r:
        ext = log_extrinsics(r)
        cam = r.image_camera(schemas.DEPTH_TOPIC).camera
        for k, fr in enumerate(log_frames(r, robot, ext)):
            if fr.skipped or k % 7:
                continue
            q_rep = np.clip(fr.q + rng.normal(0, 0.15, robot.n), robot.lower, robot.upper)
            got = per(fr.depth, cam, fr.T_bd, fr.q, q_rep, with_removed=True)
            res = per.filter(fr.depth, cam, fr.T_bd, q_rep)
            pts = res.cloud.points[res.labels == lab.KEPT]
            shapes = per.filter.shapes(fr.q)
            hit = np.zeros(len(pts), dtype=bool)
            for s in range(shapes.n_shapes):
                hit |= shapes.contains(pts, s)
            assert got.kept == int((~hit).sum())
            assert got.removed == int(res.robot_mask.sum() + hit.sum())
            np.testing.assert_array_equal(got.points, voxel_downsample(pts[~hit], per.voxel))
            checked += int(hit.sum())
    assert checked > 0  # the logged robot did remove some of the replayed one's points


def test_sorted_rows_is_lexsort_order() -> None:
    from hri_tools.replay.perception import _sorted_rows

    rng = np.random.default_rng(0)
    for n in (0, 1, 2, 7, 300):
        a = rng.integers(0, 4, (n, 3)).astype(float) * 0.5  # many ties in x and y
        np.testing.assert_array_equal(_sorted_rows(a), a[np.lexsort((a[:, 2], a[:, 1], a[:, 0]))])


@pytest.mark.parametrize("seed", [0, 1])
def test_voxel_downsample_equals_open3d(seed):
    """The compiled voxel grid gives open3d's points bit for bit (rows sorted)."""
    import open3d as o3d

    rng = np.random.default_rng(seed)
    pts = np.concatenate([rng.uniform(-1.5, 2.0, (4000, 3)),  # sparse
                          rng.normal([0.5, 0.2, 1.0], 0.03, (3000, 3)),  # dense: many per voxel
                          np.round(rng.uniform(0, 1, (500, 3)), 1)])  # on voxel boundaries
    for voxel in (0.02, 0.05, 0.1):
        pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
        ref = np.asarray(pc.voxel_down_sample(voxel).points)
        ref = ref[np.lexsort((ref[:, 2], ref[:, 1], ref[:, 0]))]
        np.testing.assert_array_equal(voxel_downsample(pts, voxel), ref)


def test_voxel_downsample_refuses_non_finite_points_and_voxels():
    pts = np.array([[0.0, 0.0, 0.0], [0.1, np.nan, 0.2], [0.3, 0.1, np.inf]])
    with pytest.raises(PerceptionError, match="2 of 3 points have a non-finite"):
        voxel_downsample(pts, 0.05)
    with pytest.raises(PerceptionError, match="not finite"):
        voxel_downsample(pts[:1], float("nan"))


def test_voxel_downsample_grid_limit_is_the_int64_key():
    """A grid just under 2^63 voxels still equals open3d; one over it is refused
    (the int64 key would wrap and merge far voxels)."""
    import open3d as o3d

    pts = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.25, 0.75]])
    voxel = 5.2e-7  # (1 / voxel + 1)^3 ≈ 7.1e18 < 2^63 ≈ 9.2e18
    ref = np.asarray(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
                     .voxel_down_sample(voxel).points)
    np.testing.assert_array_equal(voxel_downsample(pts, voxel),
                                  ref[np.lexsort((ref[:, 2], ref[:, 1], ref[:, 0]))])
    with pytest.raises(PerceptionError, match="more than an int64 key holds"):
        voxel_downsample(pts, 4.5e-7)  # ≈ 1.1e19 voxels
    with pytest.raises(PerceptionError, match="more than an int64 key holds"):
        voxel_downsample(np.array([[0.0, 0.0, 0.0], [1e300, 0.0, 0.0]]), 1e-300)
    np.testing.assert_array_equal(voxel_downsample(pts, 0.0), pts)  # 0: off
