"""``hri filter -o out.mcap`` is Foxglove-ready, read with the official ``mcap`` reader,
``mcap_ros2``'s decoder and rosbags: the URDF on ``/robot_description`` parses and its
links are the TF tree's frames (each with one parent), the tree composes to the model's
FK of the logged joint states, the clouds are in the tree; for the stand-in and for a
Panda profile (pybullet_data's franka_panda, fitted as ``hri robot shapes`` does)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from urllib.parse import unquote, urlparse

import numpy as np
import pybullet_data
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from hri_tools import config
from hri_tools.filtering.export import OBSTACLES_TOPIC, ROBOT_TOPIC
from hri_tools.logs import schemas
from hri_tools.robot import load_robot, load_urdf, parse_urdf

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "replay"))  # the mcap TF helper lives there
from mcap_tf_tree import edges_at, parents, pose_in, read_mcap, stamp_ns, urdf_links  # noqa: E402

FIXTURE = sorted(p for p in (ROOT / "fixtures").glob("*.mcap")
                 if not p.stem.endswith("_closed_loop"))[0]
Q_READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785, 0.02, 0.02]


@pytest.fixture(scope="module")
def panda(tmp_path_factory) -> tuple[Path, Path]:
    """A Panda profile (fit_robot + profile_yaml) and a 0.5 s log of it: (yaml, log)."""
    from hri_tools.robot.profile import profile_yaml
    from hri_tools.robot.shape_fit import fit_robot
    from hri_tools.sim.urdf_log import CameraSpec, SphereObstacle, record_urdf_log

    d = tmp_path_factory.mktemp("panda")
    urdf = os.path.join(pybullet_data.getDataPath(), "franka_panda/panda.urdf")
    assert os.path.isfile(urdf)  # pybullet_data is a hard dependency: fail, never skip
    profile = d / "panda.yaml"
    profile.write_text(profile_yaml(fit_robot(urdf), load_urdf(urdf)))
    cfg = config.load(profile)
    log = record_urdf_log(
        cfg, d / "panda.mcap", q=Q_READY, duration_s=0.5,
        obstacles=[SphereObstacle(start=(0.7, 0.3, 0.6), velocity=(-0.2, -0.1, 0.0),
                                  radius=0.06, name="ball")],
        camera=CameraSpec(position=(1.2, 0.7, 0.9), look_at=(0.3, 0.0, 0.4),
                          resolution=(160, 120), rate_hz=10.0)).path
    return profile, log


def _check(out: Path, model) -> None:
    log = read_mcap(out)
    [(_, desc)] = log.messages["/robot_description"]
    assert log.schema["/robot_description"] == "std_msgs/msg/String"
    assert "TRANSIENT_LOCAL" not in log.metadata["/robot_description"]["offered_qos_profiles"]
    assert "durability: 1" in log.metadata["/robot_description"]["offered_qos_profiles"]
    links = urdf_links(desc.data)
    assert set(parse_urdf(desc.data, "/robot_description").links) == links == set(model.links)
    par = parents(log)
    frames = {*par, *(p for ps in par.values() for p in ps)}
    assert frames - {schemas.DEPTH_FRAME} == links  # exactly the URDF's links, and the camera
    assert all(len(ps) == 1 for ps in par.values()), par
    assert par[schemas.DEPTH_FRAME] == {model.root}
    for topic in (OBSTACLES_TOPIC, ROBOT_TOPIC):
        assert log.messages[topic]
        assert {m.header.frame_id for _, m in log.messages[topic]} <= frames
    states = log.messages[schemas.JOINT_STATES_TOPIC]
    assert len(states) == len(log.messages[OBSTACLES_TOPIC])  # one per filtered frame
    for _, js in states:
        edges = edges_at(log, stamp_ns(js.header))
        q = model.q_from_mapping(dict(zip(js.name, js.position, strict=True)))
        for link, T in model.link_poses(q).items():
            np.testing.assert_allclose(pose_in(edges, link, model.root), T, atol=1e-9,
                                       err_msg=link)
    for mesh in urdf_meshes(desc.data):  # a viewer reading the topic finds the meshes
        assert "://" in mesh, mesh
        if mesh.startswith("file://"):
            assert Path(unquote(urlparse(mesh).path)).is_file(), mesh
    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        con = [c for c in r.connections if c.topic == "/robot_description"]
        [(c, _, raw)] = list(r.messages(connections=con))
        assert r.deserialize(raw, c.msgtype).data == desc.data


def urdf_meshes(text: str) -> list[str]:
    import xml.etree.ElementTree as ET

    return [el.attrib["filename"] for el in ET.fromstring(text).iter("mesh")]


def test_stand_in_filter_output_is_foxglove_ready(hri_cli, small_log, tmp_path):
    log = small_log(tmp_path / "small.mcap", FIXTURE, n=3)
    out = tmp_path / "out.mcap"
    code, _, err = hri_cli("filter", str(log), "-o", str(out), "--json")
    assert code == 0, err
    _check(out, load_robot())


def test_panda_filter_output_is_foxglove_ready(hri_cli, panda, tmp_path):
    profile, log = panda
    out = tmp_path / "out.mcap"
    code, _, err = hri_cli("filter", str(log), "--config", str(profile), "-o", str(out), "--json")
    assert code == 0, err
    model = load_robot(config.load(profile).robot)
    assert model.root == "panda_link0"
    _check(out, model)
    meshes = urdf_meshes(read_mcap(out, ["/robot_description"])
                         .messages["/robot_description"][0][1].data)
    assert meshes and all(m.startswith("file://") for m in meshes)  # panda's are relative
