"""TF composition against an independent computation (scipy's Rotation and Slerp):
static chains, interpolated /tf edges, frames above the robot's root, robot-robot
edges left to FK, and the tolerance at the ends of an edge's samples."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from hri_tools.frames import FramesError
from hri_tools.frames.tf_tree import TfTree, edge_series, slerp


def _pose(rng: np.random.Generator) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.random(random_state=rng).as_matrix()
    T[:3, 3] = rng.uniform(-1, 1, 3)
    return T


def _scipy_compose(*steps: tuple[Rotation, np.ndarray]) -> tuple[Rotation, np.ndarray]:
    """(R, p) of a chain of (R_i, p_i), composed as p = p1 + R1 (p2 + R2 (...))."""
    R, p = Rotation.identity(), np.zeros(3)
    for Ri, pi in steps:
        p = p + R.apply(pi)
        R = R * Ri
    return R, p


def _rp(T: np.ndarray) -> tuple[Rotation, np.ndarray]:
    return Rotation.from_matrix(T[:3, :3]), T[:3, 3]


def test_static_chain_matches_scipy_composition() -> None:
    rng = np.random.default_rng(0)
    A, B, C = _pose(rng), _pose(rng), _pose(rng)
    # edges stored parent → child, one of them reversed (child → parent in the log)
    tree = TfTree({("base", "cam_link"): A, ("cam_frame", "cam_link"): np.linalg.inv(B),
                   ("cam_frame", "optical"): C})
    chain = tree.chain("optical", ["base", "link1"])
    assert chain is not None and chain.link == "base"
    assert chain.path == ("base", "cam_link", "cam_frame", "optical")
    assert len(chain.steps) == 1  # the static edges composed once
    R, p = _scipy_compose(_rp(A), _rp(B), _rp(C))
    T = chain.constant
    np.testing.assert_allclose(T[:3, :3], R.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], p, atol=1e-12)
    assert tree.chain("elsewhere", ["base"]) is None
    assert tree.chain("base", ["base"]).constant is not None  # a robot link itself


def test_dynamic_edge_interpolates_like_scipy_slerp() -> None:
    rng = np.random.default_rng(1)
    stamps = np.array([0, 100, 250, 400]) * 1_000_000
    Rs = Rotation.random(4, random_state=rng)
    ps = rng.uniform(-1, 1, (4, 3))
    samples = []
    for i, t in enumerate(stamps):
        T = np.eye(4)
        T[:3, :3] = Rs[i].as_matrix()
        T[:3, 3] = ps[i]
        samples.append((int(t), T))
    ser = edge_series("world", "mover", samples[::-1])  # any order in, sorted
    ref = Slerp(stamps / 1e9, Rs)
    tol = 200_000_000  # wide enough for the whole span, to test the interpolation alone
    for t in np.linspace(0, 400e6, 23).astype(np.int64):
        got = ser.at(int(t), tol)
        assert got.T is not None, got.reason
        i = min(np.searchsorted(stamps, t, side="right") - 1, 2)
        w = (t - stamps[i]) / (stamps[i + 1] - stamps[i])
        np.testing.assert_allclose(got.T[:3, :3], ref([t / 1e9])[0].as_matrix(), atol=1e-9)
        np.testing.assert_allclose(got.T[:3, 3], ps[i] + w * (ps[i + 1] - ps[i]), atol=1e-12)


def test_edge_outside_its_samples_by_more_than_the_tolerance_gives_no_pose() -> None:
    T = np.eye(4)
    ser = edge_series("a", "b", [(1_000_000_000, T), (1_100_000_000, T)])
    tol = 20_000_000
    assert ser.at(1_000_000_000 - 15_000_000, tol).T is not None  # within: the first sample
    before = ser.at(1_000_000_000 - 25_000_000, tol)
    assert before.T is None and "before its first sample" in before.reason
    after = ser.at(1_100_000_000 + 21_000_000, tol)
    assert after.T is None and "after its last sample" in after.reason and "/tf a → b" in \
        after.reason
    # a dropout: 10 Hz samples with 1 s missing; stamps inside it are not interpolated
    stamps = [k * 100_000_000 for k in (*range(10), *range(20, 30))]
    ser = edge_series("a", "b", [(t, T) for t in stamps])
    assert ser.median_period_ns == 100_000_000 and ser.max_gap_ns(tol) == 200_000_000
    gap = ser.at(1_500_000_000, tol)
    assert gap.T is None and "gap of 1100.0 ms" in gap.reason and "/tf a → b" in gap.reason
    assert ser.at(850_000_000, tol).T is not None  # a 100 ms interval: interpolated


def test_a_10hz_edge_poses_every_30hz_frame_at_the_default_tolerance() -> None:
    """A ROS1 static_transform_publisher (the mount on /tf at 10 Hz, here moving a
    little): every 30 Hz frame between two samples gets a pose, 20 ms tolerance, equal
    to scipy's Slerp and linear translation."""
    rng = np.random.default_rng(4)
    stamps = np.arange(11) * 100_000_000 + 3_000_000  # 10 Hz, 1 s
    Rs = Rotation.random(len(stamps), random_state=rng)
    ps = rng.uniform(-1, 1, (len(stamps), 3))
    ser = edge_series("base_link", "camera_link", [
        (int(t), np.block([[Rs[i].as_matrix(), ps[i][:, None]], [np.zeros((1, 3)), 1.0]]))
        for i, t in enumerate(stamps)])
    ref = Slerp(stamps / 1e9, Rs)
    frames = np.arange(0, 1_050_000_000, 33_333_333)  # 30 Hz
    inside = frames[(frames >= stamps[0]) & (frames <= stamps[-1])]
    assert len(inside) >= 29
    for t in inside:
        got = ser.at(int(t), 20_000_000)
        assert got.T is not None, got.reason
        i = min(int(np.searchsorted(stamps, t, side="right")) - 1, len(stamps) - 2)
        w = (t - stamps[i]) / (stamps[i + 1] - stamps[i])
        np.testing.assert_allclose(got.T[:3, :3], ref([t / 1e9])[0].as_matrix(), atol=1e-9)
        np.testing.assert_allclose(got.T[:3, 3], ps[i] + w * (ps[i + 1] - ps[i]), atol=1e-12)
    assert ser.at(0, 20_000_000).T is not None  # 3 ms before the first: that sample
    np.testing.assert_allclose(ser.at(0, 20_000_000).T[:3, 3], ps[0])
    late = ser.at(int(stamps[-1]) + 25_000_000, 20_000_000)
    assert late.T is None and "after its last sample" in late.reason  # never extrapolated


@pytest.mark.parametrize("reverse", [False, True])
def test_an_edge_on_both_tf_static_and_tf_is_refused(reverse: bool) -> None:
    T = np.eye(4)
    ser = edge_series(*(("cam", "base") if reverse else ("base", "cam")), [(0, T), (10, T)])
    key = ("cam", "base") if reverse else ("base", "cam")
    with pytest.raises(FramesError, match=r"TF edge .* is on both /tf_static and /tf") as e:
        TfTree({("base", "cam"): T}, {key: ser})
    assert e.value.frame == key[1]
    assert TfTree({("base", "cam"): T}, {("cam", "optical"): ser}).dynamic  # others kept


def test_a_constant_chain_is_composed_once() -> None:
    T = _pose(np.random.default_rng(5))
    chain = TfTree({("base", "cam"): T}).chain("cam", ["base"])
    assert chain.constant is chain.constant  # cached, not recomputed


def test_slerp_takes_the_shorter_arc() -> None:
    q0 = np.array([1.0, 0, 0, 0])
    q1 = -Rotation.from_rotvec([0, 0, 0.4]).as_quat(scalar_first=True)  # same rotation, −q
    q = slerp(q0, q1, 0.5)
    want = Rotation.from_rotvec([0, 0, 0.2]).as_quat(scalar_first=True)
    assert np.allclose(q, want) or np.allclose(q, -want)


def test_frames_above_the_root_compose_and_robot_edges_are_left_to_fk() -> None:
    """``world → link0`` (the robot's root) and ``world → camera_link → optical``: the
    chain runs up from the root and down to the camera; a /tf edge between two robot
    links (robot_state_publisher) is not used, even when it is shorter."""
    rng = np.random.default_rng(2)
    W0, WC, CO, bogus = _pose(rng), _pose(rng), _pose(rng), _pose(rng)
    ser = edge_series("link0", "link7", [(0, bogus), (10**9, bogus)])
    tree = TfTree({("world", "link0"): W0, ("world", "camera_link"): WC,
                   ("camera_link", "optical"): CO, ("link7", "camera_link"): bogus},
                  {("link0", "link7"): ser})
    links = ["link0", "link7"]
    # link7 → camera_link is a robot-to-camera edge: the eye-in-hand mount, the shortest
    chain = tree.chain("optical", links)
    assert chain is not None and chain.link == "link7"
    del tree.static[("link7", "camera_link")]
    chain = tree.chain("optical", links)
    assert chain is not None and chain.link == "link0"
    assert chain.path == ("link0", "world", "camera_link", "optical")
    R, p = _scipy_compose(_rp(np.linalg.inv(W0)), _rp(WC), _rp(CO))
    np.testing.assert_allclose(chain.constant[:3, :3], R.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(chain.constant[:3, 3], p, atol=1e-12)
    assert not chain.dynamic  # the link0 → link7 series was never a candidate


def test_dynamic_edge_in_a_chain_with_static_parts() -> None:
    """``base → mount`` moving on /tf between static edges: each stamp composes the
    interpolated edge with the constant parts (scipy reference)."""
    rng = np.random.default_rng(3)
    A, C = _pose(rng), _pose(rng)
    M0, M1 = _pose(rng), _pose(rng)
    ser = edge_series("mount", "pan", [(0, M0), (100_000_000, M1)])
    tree = TfTree({("base", "mount"): A, ("pan", "optical"): C}, {("mount", "pan"): ser})
    chain = tree.chain("optical", ["base"])
    assert chain is not None and chain.constant is None and chain.dynamic == ("mount → pan",)
    t = 30_000_000
    got = chain.at(t, 50_000_000).T
    Rm = Slerp([0.0, 0.1], Rotation.from_matrix([M0[:3, :3], M1[:3, :3]]))([0.03])[0]
    pm = M0[:3, 3] + 0.3 * (M1[:3, 3] - M0[:3, 3])
    R, p = _scipy_compose(_rp(A), (Rm, pm), _rp(C))
    np.testing.assert_allclose(got[:3, :3], R.as_matrix(), atol=1e-9)
    np.testing.assert_allclose(got[:3, 3], p, atol=1e-9)
    # an inverted dynamic edge (stored pan → mount) gives the same pose
    inv = edge_series("pan", "mount", [(0, np.linalg.inv(M0)), (100_000_000,
                                                               np.linalg.inv(M1))])
    tree2 = TfTree({("base", "mount"): A, ("pan", "optical"): C}, {("pan", "mount"): inv})
    got2 = tree2.chain("optical", ["base"]).at(0, 20_000_000).T
    np.testing.assert_allclose(got2, A @ M0 @ C, atol=1e-9)
    assert chain.at(400_000_000, 20_000_000).T is None


@pytest.mark.parametrize("n", [1, 2])
def test_realsense_tree(n: int) -> None:
    """realsense2_camera's static tree: camera_link → camera_depth_frame →
    camera_depth_optical_frame with the optical rotation (x right, y down, z forward)."""
    q_opt = [-0.5, 0.5, -0.5, 0.5]  # (x, y, z, w), as the driver publishes it
    O = np.eye(4)
    O[:3, :3] = Rotation.from_quat(q_opt).as_matrix()
    D = np.eye(4)
    D[:3, 3] = [0.0, 0.0 if n == 1 else 0.015, 0.0]
    L = np.eye(4)
    L[:3, 3] = [1.2, 0.0, 0.8]
    tree = TfTree({("base_link", "camera_link"): L, ("camera_link", "camera_depth_frame"): D,
                   ("camera_depth_frame", "camera_depth_optical_frame"): O})
    T = tree.chain("camera_depth_optical_frame", ["base_link"]).constant
    np.testing.assert_allclose(T[:3, 2], [1, 0, 0], atol=1e-12)  # optical z = link x
    np.testing.assert_allclose(T[:3, 0], [0, -1, 0], atol=1e-12)  # optical x = −link y
    np.testing.assert_allclose(T[:3, 3], L[:3, 3] + D[:3, 3], atol=1e-12)
