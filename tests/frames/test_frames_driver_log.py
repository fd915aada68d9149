"""A log as the ROS drivers write it (official ``mcap`` writer, ``mcap_ros2``): driver
topic names, realsense2_camera's TF tree through ``camera_link``, a
robot_state_publisher ``/tf``; read end to end by ``hri filter`` and compared with its
plain twin (the hri-format fixture it was cut from). Bad topics and frames: exit 2,
one line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from driver_log import DriverLog, optical_rotation, write_driver_log

from hri_tools.frames import FrameSource, Topics
from hri_tools.geometry.transforms import invert
from hri_tools.logs import LogReader, schemas
from hri_tools.robot import load_robot

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "fixtures" / "static_obstacles.mcap"
N_FRAMES = 6


@pytest.fixture(scope="module")
def twin(tmp_path_factory) -> dict:
    """The fixture's first frames, and the pieces to write them again as a driver log."""
    model = load_robot()
    with LogReader(FIXTURE) as r:
        T_bd = FrameSource(r, model).extrinsics.T_bd
        cam = r.image_camera().camera
        depth = [(f.stamp_ns, np.array(f.array)) for _, f in
                 zip(range(N_FRAMES), r.images(schemas.DEPTH_TOPIC), strict=False)]
        end = depth[-1][0] + 100_000_000
        traj = r.joint_states()
    keep = traj.stamps_ns <= end
    # realsense2_camera: base_link → camera_link (the mount, here solved for the
    # fixture's pose) → camera_depth_frame → camera_depth_optical_frame
    T_link_depth = np.eye(4)
    T_link_depth[:3, 3] = [0.0, 0.015, 0.0]
    T_link_opt = T_link_depth @ optical_rotation()
    T_base_link = T_bd @ invert(T_link_opt)
    return {"model": model, "T_bd": T_bd, "depth": depth,
            "intrinsics": (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy),
            "names": traj.names, "stamps": traj.stamps_ns[keep],
            "positions": traj.position[keep],
            "static": [("base_link", "camera_link", T_base_link),
                       ("camera_link", "camera_depth_frame", T_link_depth),
                       ("camera_depth_frame", "camera_depth_optical_frame",
                        optical_rotation())],
            "dir": tmp_path_factory.mktemp("driver")}


def _log(twin: dict, name: str, **kw) -> Path:
    fields = {"depth": twin["depth"], "intrinsics": twin["intrinsics"],
              "joint_names": twin["names"], "joint_stamps": twin["stamps"],
              "joint_positions": twin["positions"], "static_tf": twin["static"]}
    fields.update(kw)
    return write_driver_log(twin["dir"] / name, DriverLog(**fields))


def _bogus_robot_tf(twin: dict) -> list:
    """A robot_state_publisher /tf with a wrong pose for a robot link (FK must win)."""
    bad = np.eye(4)
    bad[:3, 3] = [9.0, 9.0, 9.0]
    return [(int(t), "base_link", "torso_link_b1", bad) for t in twin["stamps"][::10]]


def test_driver_log_gives_the_twins_camera_pose(twin) -> None:
    path = _log(twin, "rs.mcap", tf=_bogus_robot_tf(twin))
    with LogReader(path) as r:
        src = FrameSource(r, twin["model"], Topics(depth="/camera/depth/image_rect_raw"))
        assert src.extrinsics.source == "tf_static"
        assert "camera_link → camera_depth_frame" in src.extrinsics.detail
        np.testing.assert_allclose(src.extrinsics.T_bd, twin["T_bd"], atol=1e-9)
        frames = list(src.frames())
    assert len(frames) == N_FRAMES and not any(f.skipped for f in frames)


def test_the_mount_on_tf_at_10hz_and_a_wrong_robot_link_edge(twin) -> None:
    """ROS1's static_transform_publisher: the mount base_link → camera_link on /tf at
    10 Hz (the default 20 ms tolerance), beside a robot_state_publisher /tf with a wrong
    robot-link pose, which is ignored (FK): every frame gets the twin's T_bd."""
    mount = twin["static"][0]
    t0 = max(twin["depth"][0][0] - 100_000_000, 0)
    t1 = twin["depth"][-1][0] + 100_000_000
    tf = [(t, *mount) for t in range(t0, t1, 100_000_000)] + _bogus_robot_tf(twin)
    path = _log(twin, "rs_tf_mount.mcap", static_tf=twin["static"][1:], tf=tf)
    with LogReader(path) as r:
        src = FrameSource(r, twin["model"], Topics(depth="/camera/depth/image_rect_raw"))
        assert src.extrinsics.source == "tf"
        assert src.extrinsics.chain.dynamic == ("base_link → camera_link",)
        frames = list(src.frames())
    assert len(frames) == N_FRAMES and not any(f.skipped for f in frames), \
        [f.skipped for f in frames]
    for f in frames:
        np.testing.assert_allclose(f.T_bd, twin["T_bd"], atol=1e-9)


def test_the_mount_on_both_tf_static_and_tf_exit_2(twin, hri_cli) -> None:
    mount = twin["static"][0]
    back = (mount[1], mount[0], invert(mount[2]))  # the same pair, the other direction
    tf = [(int(t), *back) for t in twin["stamps"][::10]]
    for name, static in (("rs_both.mcap", twin["static"]),  # /tf_static alone links it
                         ("rs_both_cut.mcap", twin["static"][:2])):  # /tf needed
        path = _log(twin, name, static_tf=static, tf=tf)
        code, _, err = hri_cli("filter", path, "--depth-topic", "/camera/depth/image_rect_raw")
        assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
        assert "camera_link → base_link is on both /tf_static and /tf" in err and name in err


def test_the_image_header_frame_id_wins_over_the_camera_info_one(twin, hri_cli) -> None:
    path = _log(twin, "rs_info_frame.mcap", info_frame_id="camera_link")
    with LogReader(path) as r:
        src = FrameSource(r, twin["model"], Topics(depth="/camera/depth/image_rect_raw"))
        frames = list(src.frames())
        assert src.extrinsics.frame == "camera_depth_optical_frame"
        np.testing.assert_allclose(src.extrinsics.T_bd, twin["T_bd"], atol=1e-9)
        assert "camera_depth_optical_frame" in src.extrinsics.detail
        assert len(src.notes) == 1 and "'camera_link'" in src.notes[0]
    assert not any(f.skipped for f in frames)
    for f in frames:
        np.testing.assert_allclose(f.T_bd, twin["T_bd"], atol=1e-9)
    typo = _log(twin, "rs_info_typo.mcap", info_frame_id="camera_typo")  # images fine
    with LogReader(typo) as r:
        src = FrameSource(r, twin["model"], Topics(depth="/camera/depth/image_rect_raw"))
        np.testing.assert_allclose(src.extrinsics.T_bd, twin["T_bd"], atol=1e-9)
        assert "'camera_typo'" in src.notes[0]
    code, out, err = hri_cli("filter", typo, "--depth-topic", "/camera/depth/image_rect_raw",
                             "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["filtered"] == N_FRAMES and "'camera_typo'" in d["notes"][0]
    assert "camera_depth_optical_frame" in d["extrinsics"]["detail"]


def test_hri_filter_reads_the_driver_log_like_its_twin(twin, hri_cli, tmp_path) -> None:
    path = _log(twin, "rs_filter.mcap")
    config = tmp_path / "driver.yaml"
    config.write_text("topics:\n  joints: /joint_states\n  depth_info: /camera/depth/camera_info\n")
    code, out, err = hri_cli("filter", path, "--depth-topic", "/camera/depth/image_rect_raw",
                             "--config", config, "--json")
    assert code == 0, err
    got = json.loads(out)
    code, out, err = hri_cli("filter", FIXTURE, "--max-frames", N_FRAMES, "--json")
    assert code == 0, err
    want = json.loads(out)
    assert got["filtered"] == want["filtered"] == N_FRAMES
    assert got["pixels"] == want["pixels"]
    assert got["pixels"]["robot"] > 1000
    assert got["extrinsics"]["source"] == "tf_static"


def test_a_topic_not_in_the_log_exit_2_one_line(twin, hri_cli) -> None:
    path = _log(twin, "rs_topics.mcap")
    code, _, err = hri_cli("filter", path, "--json")  # the default /camera/depth/image_raw
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert str(path) in err and "/camera/depth/image_raw" in err
    assert "/camera/depth/image_rect_raw" in err  # the log's image topics, listed
    code, _, err = hri_cli("filter", path, "--depth-topic", "/camera/depth/image_rect_raw",
                           "--joints-topic", "/arm/joint_states")
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "/arm/joint_states" in err and "/joint_states" in err.split("/arm/joint_states")[1]


def test_a_frame_not_in_the_tf_tree_exit_2_one_line(twin, hri_cli) -> None:
    path = _log(twin, "rs_frame.mcap", frame_id="camera_color_optical_frame")
    code, _, err = hri_cli("filter", path, "--depth-topic", "/camera/depth/image_rect_raw")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "'camera_color_optical_frame'" in err and "/camera/depth/image_rect_raw" in err
    assert "camera_depth_frame" in err  # the frames the tree has
    cut = _log(twin, "rs_cut.mcap", static_tf=twin["static"][1:])  # no base_link → camera_link
    code, _, err = hri_cli("filter", cut, "--depth-topic", "/camera/depth/image_rect_raw")
    assert code == 2 and "not linked to the robot" in err
    empty = _log(twin, "rs_empty.mcap", frame_id="")
    code, _, err = hri_cli("filter", empty, "--depth-topic", "/camera/depth/image_rect_raw")
    assert code == 2 and "empty frame_id" in err and len(err.strip().splitlines()) == 1


def test_depth_scale_reads_other_16uc1_units(twin, hri_cli) -> None:
    """16UC1 in 0.1 mm units with ``--depth-scale 0.0001`` gives the twin's cloud."""
    tenth = [(t, (d.astype(np.uint32) * 10).astype(np.uint16)) for t, d in twin["depth"]]
    assert max(int(d.max()) for _, d in twin["depth"]) * 10 < 65536
    path = _log(twin, "rs_scale.mcap", depth=tenth)
    args = ("--depth-topic", "/camera/depth/image_rect_raw", "--json")
    code, out, err = hri_cli("filter", path, *args, "--depth-scale", "0.0001")
    assert code == 0, err
    got = json.loads(out)["pixels"]
    code, out, err = hri_cli("filter", FIXTURE, "--max-frames", N_FRAMES, "--json")
    want = json.loads(out)["pixels"]
    for k, v in want.items():
        assert abs(got[k] - v) <= 1e-4 * sum(want.values()), (k, got, want)
    out_log = twin["dir"] / "scaled_out.mcap"
    code, _, err = hri_cli("filter", path, *args, "--depth-scale", "0.0001", "-o", out_log)
    assert code == 0, err
    with LogReader(out_log) as r:  # the depth written as read: float32 metres
        first = next(iter(r.images(schemas.DEPTH_TOPIC)))
        assert first.encoding == "32FC1"
        np.testing.assert_allclose(first.array, twin["depth"][0][1] / 1000.0, atol=1e-6)
    code, out, err = hri_cli("filter", path, *args)  # read as mm: 10× too far, no robot
    assert code == 0, err
    assert json.loads(out)["pixels"]["robot"] < 0.01 * want["robot"]


def test_configuration_topics_and_options_over_them(twin, hri_cli, tmp_path) -> None:
    path = _log(twin, "rs_config.mcap")
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("topics:\n  depth: /camera/depth/nothing\n")
    code, _, err = hri_cli("filter", path, "--config", wrong)
    assert code == 2 and "/camera/depth/nothing" in err and len(err.strip().splitlines()) == 1
    code, out, err = hri_cli("filter", path, "--config", wrong, "--depth-topic",
                             "/camera/depth/image_rect_raw", "--json")
    assert code == 0, err  # the option over the configuration
    assert json.loads(out)["filtered"] == N_FRAMES
    bad = tmp_path / "bad.yaml"
    bad.write_text("topics:\n  joints: joint_states\n")
    code, _, err = hri_cli("filter", path, "--config", bad)
    assert code == 2 and "topics.joints" in err
    code, _, err = hri_cli("filter", path, "--depth-topic", "/camera/depth/image_rect_raw",
                           "--camera-info-topic", "/camera/color/camera_info")
    assert code == 2 and "/camera/color/camera_info" in err and "/camera/depth/camera_info" \
        in err  # the log's CameraInfo topics listed


def test_hri_replay_reads_the_driver_log(twin, hri_cli, tmp_path) -> None:
    path = _log(twin, "rs_replay.mcap")
    code, out, err = hri_cli("replay", path, "--depth-topic", "/camera/depth/image_rect_raw",
                             "--end", "0.15", "-o", tmp_path / "out", "--no-figures",
                             "--no-mcap", "--json")
    assert code == 0, err
    assert json.loads(out)["results"][0]["runs"]
    code, _, err = hri_cli("replay", path, "--end", "0.15", "-o", tmp_path / "out2")
    assert code == 2 and "/camera/depth/image_rect_raw" in err
