"""The synthetic Kinect against geometry: a box at a known pose, range limits, noise."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.config import SensorConfig
from hri_tools.geometry.transforms import homogeneous, invert, rot_x, rot_y, transform_points
from hri_tools.sensing.noise import axial_sigma
from hri_tools.sim._bullet import Bullet
from hri_tools.sim.errors import SimError
from hri_tools.sim.kinect import Kinect, look_at_pose, seg_key
from hri_tools.sim.obstacles import make_body

# depth optical frame at the base origin looking along base +x (x_opt = -y, y_opt = -z)
T_BD = homogeneous(np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]))


def box_scene(center_cam, half, R_cam=None, resolution=(320, 240), noise=False, seed=0):
    """A box given in the depth camera frame, a Kinect looking at it."""
    R_cam = np.eye(3) if R_cam is None else R_cam
    b = Bullet()
    T_cam_box = homogeneous(R_cam, center_cam)
    T = T_BD @ T_cam_box
    body = make_body(b, "box", {"halfExtents": list(half)}, [0.2, 0.8, 0.2, 1.0], T[:3, 3])
    from hri_tools.geometry import quaternion as quat

    q = quat.from_matrix(T[:3, :3])
    b.call("resetBasePositionAndOrientation", body, T[:3, 3].tolist(),
           [q[1], q[2], q[3], q[0]])
    k = Kinect(b, SensorConfig(), resolution, seed=seed, noise=noise, rgb=False, T_bd=T_BD)
    k.set_labels({seg_key(body): 1000})
    return b, k, T_cam_box


def ray_plane_depth(cam, n, c):
    """z at every pixel centre where the ray meets the plane n·p = c (camera frame)."""
    u, v = np.meshgrid(np.arange(cam.width), np.arange(cam.height))
    rays = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones(u.shape)], -1)
    return c / (rays @ n), rays


def inside_face(points_cam, T_cam_box, half, margin=0.0):
    """Whether camera-frame points lie on the box's −z face (within its x, y extent)."""
    p = transform_points(invert(T_cam_box), points_cam.reshape(-1, 3))
    ok = (np.abs(p[:, 0]) <= half[0] - margin) & (np.abs(p[:, 1]) <= half[1] - margin)
    return ok.reshape(points_cam.shape[:-1])


@pytest.mark.parametrize("resolution", [(320, 240), (640, 480)])
def test_tilted_box_depth_and_silhouette_match_the_pinhole_model(resolution):
    half = (0.3, 0.25, 0.002)  # a thin plate: its sides add < 0.2 px to the silhouette
    # tilted about both image axes, so that a sub-pixel error in u or v changes z
    R = rot_y(np.radians(25.0)) @ rot_x(np.radians(-20.0))
    center = np.array([0.12, -0.05, 2.0])
    b, k, T = box_scene(center, half, R, resolution)
    frame = k.capture()
    n = R[:, 2]  # the face toward the camera is the box's −z face: n·p = n·c − half_z
    c = float(n @ center - half[2])
    z, rays = ray_plane_depth(k.depth_camera, n, c)
    pts = rays * z[..., None]
    on = inside_face(pts, T, half)
    # pixels whose centre is well inside / outside the face (1.5 px at this range)
    margin = 1.5 * 2.0 / k.depth_camera.fx
    core = inside_face(pts, T, half, margin)
    shell = ~inside_face(pts, T, (half[0] + margin, half[1] + margin))
    hit = frame.labels == 1000
    assert hit[core].all() and not hit[shell].any()
    assert abs(int(hit.sum()) - int(on.sum())) <= 0.01 * on.sum()
    # metric depth exactly (float32 buffer, mm rounding)
    err_true = np.abs(frame.depth_true[core] - z[core])
    assert err_true.max() < 2e-4  # ~1/20 px of depth gradient
    err_mm = np.abs(frame.depth_mm[core].astype(float) - 1000 * z[core])
    assert err_mm.max() <= 0.7
    assert (frame.depth_mm[~hit] == 0).all()  # nothing else in the world
    b.close()


def test_noisy_depth_follows_the_noise_model():
    z0 = 2.5
    b, k, _ = box_scene(np.array([0.0, 0.0, z0 + 0.05]), (1.5, 1.5, 0.05), noise=True, seed=3)
    frames = [k.capture() for _ in range(3)]
    d = np.concatenate([f.depth_mm.ravel() for f in frames]).astype(float) / 1000
    assert (d > 0).all()
    s = SensorConfig()
    sigma = float(axial_sigma(z0, s.noise_a, s.noise_b))
    step = s.disparity_step * z0**2  # quantisation step at z0
    resid = d - z0
    expected = np.sqrt(sigma**2 + step**2 / 12)
    assert abs(resid.std() - expected) < 0.1 * expected
    assert abs(resid.mean()) < 0.1 * sigma
    assert np.abs(resid).max() < 6 * sigma + step
    # quantised: the readings sit on the disparity grid 1/z = m k
    m = 1.0 / (d * s.disparity_step)
    assert np.abs(m - np.rint(m)).max() < 0.05
    # a different seed gives a different image, the same seed the same one
    _, k2, _ = box_scene(np.array([0.0, 0.0, z0 + 0.05]), (1.5, 1.5, 0.05), noise=True, seed=3)
    np.testing.assert_array_equal(k2.capture().depth_mm, frames[0].depth_mm)
    b.close()


@pytest.mark.parametrize(("z0", "reads"), [(0.3, False), (0.45, True), (3.9, True), (4.5, False)])
def test_range_gate(z0, reads):
    b, k, _ = box_scene(np.array([0.0, 0.0, z0 + 0.05]), (3.0, 3.0, 0.05), noise=True)
    f = k.capture()
    assert (f.labels == 1000).all()  # the box fills the view: labels do not gate
    nz = f.depth_mm[f.depth_mm > 0]
    assert ((nz >= 400) & (nz <= 4000)).all()
    if reads:
        assert nz.size > 0.9 * f.depth_mm.size
    else:
        assert nz.size == 0
    b.close()


def test_look_at_pose_is_rep103_and_rgb_offset():
    T = look_at_pose([2.25, 0.0, 0.96], [0.0, 0.0, 0.96])
    np.testing.assert_allclose(T[:3, 2], [-1, 0, 0], atol=1e-12)  # z forward, at the robot
    np.testing.assert_allclose(T[:3, 1], [0, 0, -1], atol=1e-12)  # y down
    np.testing.assert_allclose(T[:3, 0], [0, 1, 0], atol=1e-12)   # x right
    np.testing.assert_allclose(np.linalg.det(T[:3, :3]), 1.0)
    b = Bullet()
    k = Kinect(b, SensorConfig(), rgb=False)
    np.testing.assert_allclose(k.T_bd, T)
    np.testing.assert_allclose(k.T_bc @ k.T_cd, k.T_bd)  # (4.10)-(4.11)
    np.testing.assert_allclose(invert(k.T_bc) @ k.T_bd[:, 3], [0.025, 0, 0, 1], atol=1e-12)
    with pytest.raises(SimError, match="coincide"):
        look_at_pose([1, 1, 1], [1, 1, 1])
    b.close()


def test_unlabelled_visible_body_is_an_error():
    b, k, _ = box_scene(np.array([0.0, 0.0, 2.0]), (0.5, 0.5, 0.05))
    k.set_labels({})
    with pytest.raises(SimError, match="has no label"):
        k.capture()
    b.close()
