"""``replay.mcap`` is Foxglove-ready, read with the official ``mcap`` reader, ``mcap_ros2``'s
decoder and rosbags (not our reader): the URDF on ``/robot_description`` (latched) parses
and its links are the TF tree's frames, each with one parent; the tree composes to
pybullet's FK of the logged joint states; the clouds are in the tree; ``--compare`` writes
both runs; ``hri_msgs/msg/ControlStatus`` parses with rosbags and holds the records; the
shipped layout names topics and fields the file has; the robot's points are kept for it
only and written unsorted, the same rows as the sorted grid."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from hri_tools.config import Config
from hri_tools.control.status import FLAGS, Status
from hri_tools.logs import cdr_series, schemas
from hri_tools.replay.foxglove_layout import SHIPPED, layout_json
from hri_tools.replay.output import WORLD_FRAME, write_replay_log
from hri_tools.replay.report import variants
from hri_tools.replay.run import ReplayOptions, replay_log
from hri_tools.robot import load_robot, parse_urdf

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the helper beside this file
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "logs"))
from bullet_link_frames import BulletFrames
from mcap_tf_tree import edges_at, parents, pose_in, read_mcap, stamp_ns, urdf_links

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def runs():
    """The --compare pair of exp1's first 3.2 s (the operator within ρ from 2.4 s):
    (name, ReplayRun)."""
    cfg = Config()
    log = ROOT / "fixtures" / "exp1_closed_loop.mcap"
    return [(name, replay_log(log, cfg, opt, keep_clouds=True))
            for name, opt in variants(ReplayOptions(end=3.2), "avoidance", cfg)]


@pytest.fixture(scope="module")
def compare_log(runs, tmp_path_factory) -> Path:
    return write_replay_log(runs, tmp_path_factory.mktemp("fx") / "replay.mcap", "digest")


@pytest.fixture(scope="module")
def single_log(runs, tmp_path_factory) -> Path:
    return write_replay_log(runs[0][1], tmp_path_factory.mktemp("fx") / "replay.mcap", "d")


def _check_tree(log, links: set[str], prefix: str, root_parent: str | None) -> None:
    """The frames ``prefix + link`` are exactly the URDF's links (plus the camera), each
    with one parent; the root hangs under ``root_parent`` (None: it is the root)."""
    par = parents(log)
    mine = {f for f in {*par, *(p for ps in par.values() for p in ps)} if f.startswith(prefix)}
    camera = prefix + schemas.DEPTH_FRAME
    assert mine - {camera} == {prefix + ln for ln in links}
    for f in mine:
        assert len(par.get(f, ())) <= 1, (f, par.get(f))
    roots = [f for f in mine if f not in par]
    if root_parent is None:
        assert len(roots) == 1
    else:
        assert not roots
        assert [f for f in mine if par[f] == {root_parent}] == [prefix + load_robot().root]
    assert par[camera] == {prefix + load_robot().root}


def test_robot_description_parses_and_is_latched(single_log):
    log = read_mcap(single_log, ["/robot_description"])
    [(_, msg)] = log.messages["/robot_description"]
    assert log.schema["/robot_description"] == "std_msgs/msg/String"
    desc = parse_urdf(msg.data, "/robot_description")  # ours
    assert set(desc.links) == urdf_links(msg.data) == set(load_robot().links)  # xml.etree
    for topic in ("/robot_description", "/tf_static"):
        [qos] = parse_qos(log.metadata[topic]["offered_qos_profiles"])
        assert qos.durability.name == "TRANSIENT_LOCAL" and qos.reliability.name == "RELIABLE"
        assert qos.history.name == "KEEP_LAST" and qos.depth == 1


def test_one_run_tree_is_the_urdf(single_log, runs):
    log = read_mcap(single_log, ["/robot_description", "/tf_static", "/tf",
                                 "/replay/obstacles", "/replay/removed"])
    [(_, msg)] = log.messages["/robot_description"]
    links = urdf_links(msg.data)
    _check_tree(log, links, "", None)
    frames = {f for f in parents(log)} | {load_robot().root}
    for topic in ("/replay/obstacles", "/replay/removed"):
        clouds = log.messages[topic]
        assert clouds and all(m.header.frame_id in frames for _, m in clouds)
    # the obstacle cloud is the one the controller saw
    first = np.frombuffer(bytes(log.messages["/replay/obstacles"][0][1].data), "<f4")
    np.testing.assert_array_equal(first.reshape(-1, 3),
                                  runs[0][1].obstacle_clouds[0].astype(np.float32))


def test_compare_writes_both_runs_each_a_whole_tree(compare_log, runs):
    log = read_mcap(compare_log)
    [(_, msg)] = log.messages["/robot_description"]
    links = urdf_links(msg.data)
    for name, run in runs:
        _check_tree(log, links, f"{name}/", WORLD_FRAME)
        for sub in ("joint_states", "control_status", "obstacles", "removed", "ee_pose"):
            assert log.messages[f"/{name}/{sub}"], (name, sub)
        assert len(log.messages[f"/{name}/control_status"]) == len(run.records["t"])
        tree = {f"{name}/{ln}" for ln in links} | {f"{name}/{schemas.DEPTH_FRAME}"}
        for sub in ("obstacles", "removed", "ee_path", "control_status", "ee_pose"):
            assert {m.header.frame_id for _, m in log.messages[f"/{name}/{sub}"]} <= tree
    meta = json.loads(_metadata(compare_log)["runs"])
    assert {n: m["frame_prefix"] for n, m in meta.items()} == {
        "avoidance": "avoidance/", "no_avoidance": "no_avoidance/"}
    assert "/joint_states" not in log.messages  # every topic of a run under its prefix


def _metadata(path: Path) -> dict[str, str]:
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        for rec in make_reader(f).iter_metadata():
            if rec.name == "hri":
                return dict(rec.metadata)
    raise AssertionError("no hri metadata")


@pytest.mark.parametrize("which", ["single", "compare"])
def test_composed_tf_is_the_fk_of_the_logged_joint_states(which, single_log, compare_log,
                                                          runs):
    """The TF chain of every URDF link composes to pybullet's URDF link frame (not the
    model's FK, which wrote it) at the logged joint positions (pybullet rounds its
    frames to ~3e-7: atol 1e-6)."""
    model = load_robot()
    path, names = (single_log, [("", "/joint_states")]) if which == "single" else \
        (compare_log, [(f"{n}/", f"/{n}/joint_states") for n, _ in runs])
    log = read_mcap(path, ["/tf_static", "/tf", *(t for _, t in names)])
    bullet = BulletFrames(model.description.source)
    try:
        for prefix, topic in names:
            states = log.messages[topic]
            assert len(states) > 10
            for _, js in states[:: max(1, len(states) // 7)]:
                t = stamp_ns(js.header)
                edges = edges_at(log, t)
                ref = bullet.frames(dict(zip(js.name, js.position, strict=True)))
                assert set(ref) == set(model.links)
                root = prefix + bullet.root
                for link, T in ref.items():
                    np.testing.assert_allclose(pose_in(edges, prefix + link, root), T,
                                               atol=1e-6, err_msg=f"{topic} {t} {link}")
                if prefix:  # the run's root under the shared world, identity
                    np.testing.assert_allclose(pose_in(edges, root, WORLD_FRAME), np.eye(4))
    finally:
        bullet.close()


def test_control_status_holds_the_records(compare_log, runs):
    model = load_robot()
    log = read_mcap(compare_log, [f"/{n}/control_status" for n, _ in runs])
    assert [name for name, _ in cdr_series.STATUS_FLAGS] == [f.name.lower() for f in FLAGS]
    assert [bit for _, bit in cdr_series.STATUS_FLAGS] == [int(f) for f in FLAGS]
    for name, run in runs:
        msgs = [m for _, m in log.messages[f"/{name}/control_status"]]
        R = run.records
        assert log.schema[f"/{name}/control_status"] == schemas.CONTROL_STATUS
        chain = model.chain(run.chain)
        assert all(list(m.joint_names) == list(chain.joint_names) for m in msgs[:3])
        np.testing.assert_array_equal([m.qdot_cmd for m in msgs], R["u"])
        d_ee = np.array([m.d_ee_cloud_m for m in msgs])
        finite = np.isfinite(R["d_ee"])
        np.testing.assert_array_equal(d_ee[finite], R["d_ee"][finite])
        assert np.all(np.isnan(d_ee[~finite]))
        clear = R["eta"] - run.segment_radii[None, :]
        got = np.array([m.d_min_cloud_m for m in msgs])
        ok = np.isfinite(clear.min(axis=1))
        assert ok.any()
        np.testing.assert_array_equal(got[ok], clear.min(axis=1)[ok])
        for m, s in zip(msgs, R["status"], strict=True):
            assert m.status == int(s)
            for f in FLAGS:
                assert getattr(m, f.name.lower()) == bool(Status(int(s)) & f)
        assert {m.rho_m for m in msgs} == {run.rho}
        truth = np.array([m.d_min_truth_m for m in msgs])
        assert np.nanmin(truth) == pytest.approx(run.truth_min_robot.min())


def test_control_status_schema_parses_with_rosbags():
    ts = get_typestore(Stores.ROS2_HUMBLE)
    text = schemas.SCHEMAS[schemas.CONTROL_STATUS]
    own = text.split("=" * 80 + "\n")[0]
    ts.register(get_types_from_msg(own, schemas.CONTROL_STATUS))
    generated, _ = ts.generate_msgdef(schemas.CONTROL_STATUS, ros_version=2)
    strip = "\n".join(line for line in text.splitlines() if not line.startswith("#")) + "\n"
    assert generated == strip
    fields = [f[0] for f in ts.fielddefs[schemas.CONTROL_STATUS][1]]
    for name in ("d_min_cloud_m", "d_min_truth_m", "qdot_cmd", "joint_names", "regulating"):
        assert name in fields


def test_rosbags_reads_the_replay(compare_log, runs):
    with AnyReader([compare_log], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as r:
        topics = {c.topic: c for c in r.connections}
        con = [topics["/robot_description"], topics["/no_avoidance/control_status"]]
        got = {}
        for c, _, raw in r.messages(connections=con):
            got.setdefault(c.topic, r.deserialize(raw, c.msgtype))
        assert "<robot" in got["/robot_description"].data
        assert got["/no_avoidance/control_status"].rho_m == runs[1][1].rho
        [qos] = topics["/robot_description"].ext.offered_qos_profiles
        assert qos.durability.name == "TRANSIENT_LOCAL"


def test_replay_mcap_is_deterministic(runs, compare_log, tmp_path):
    again = write_replay_log(runs, tmp_path / "replay.mcap", "digest")
    assert again.read_bytes() == compare_log.read_bytes()


@pytest.mark.parametrize(("name", "which"), [("foxglove-layout.json", "compare"),
                                           ("foxglove-layout-single.json", "single")])
def test_layout_names_what_its_file_holds(name, which, compare_log, single_log):
    """Each shipped layout is current, and every topic and field it names is in the
    replay.mcap it is for; its frames are the file's; its joint-velocity series are the
    chain's joints, labelled with their names."""
    runs = SHIPPED[name]
    text = (ROOT / "docs" / name).read_text(encoding="utf-8")
    assert text == layout_json(runs)  # regenerated by the command docs/replay.md names
    doc = json.loads(text)
    path = compare_log if which == "compare" else single_log
    first = f"/{runs[0]}/control_status" if which == "compare" else "/replay/control_status"
    log = read_mcap(path, [first])
    status = log.messages[first][0][1]

    def walk(node):
        if isinstance(node, dict):
            for k, v in node.items():
                if k in ("value", "topic") and isinstance(v, str):
                    yield v
                yield from walk(v)
                if k == "topics":
                    yield from node[k]
        elif isinstance(node, list):
            for v in node:
                yield from walk(v)

    refs = set(walk(doc))
    assert refs
    for ref in refs:
        topic, _, field = ref.partition(".")
        assert topic in log.schema, ref
        if field:
            assert hasattr(status, field.split("[")[0]), ref
            if "[" in field:
                assert int(field.split("[")[1].rstrip("]")) < len(status.qdot_cmd), ref
    par = parents(read_mcap(path, ["/tf_static"]))
    three = doc["content"]["items"][0]["content"]["config"]
    prefixes = [v["framePrefix"] for v in three["layers"].values()
                if v["layerId"] == "foxglove.Urdf"]
    root = load_robot().root
    if which == "compare":
        assert three["followTf"] == WORLD_FRAME
        assert prefixes == ["avoidance/", "no_avoidance/"]
        for pre in prefixes:  # the URDF layer's frames are the run's, under world
            assert par[pre + root] == {WORLD_FRAME}
    else:
        assert three["followTf"] == root and prefixes == [""]
        assert root not in par and any(root in ps for ps in par.values())  # the tree's root
        assert WORLD_FRAME not in {*par, *(p for ps in par.values() for p in ps)}
    qdot = [p for p in doc["content"]["items"][1]["content"]["items"][2]["content"][
        "config"]["paths"]]
    assert [p["value"] for p in qdot] == [f"{first}.qdot_cmd[{k}]"
                                          for k in range(len(status.qdot_cmd))]
    assert [p["label"] for p in qdot] == list(status.joint_names)


def test_layout_of_another_chain_has_its_joints():
    doc = json.loads(layout_json(("a", "b", "c"), joint_names=("j1", "j2"), root="r"))
    qdot = doc["content"]["items"][1]["content"]["items"][2]["content"]["config"]["paths"]
    assert [(p["value"], p["label"]) for p in qdot] == [
        ("/a/control_status.qdot_cmd[0]", "j1"), ("/a/control_status.qdot_cmd[1]", "j2")]
    urdf = [v["framePrefix"] for v in doc["content"]["items"][0]["content"]["config"][
        "layers"].values() if v["layerId"] == "foxglove.Urdf"]
    assert urdf == ["a/", "b/", "c/"]
    with pytest.raises(ValueError, match="distinct"):
        layout_json(("a", "a"))


def test_the_robot_s_points_are_kept_for_replay_mcap_only(runs):
    """``keep_removed`` False keeps the obstacle clouds (the snapshot's) and computes no
    robot points; by default they follow ``keep_clouds``, one per processed frame."""
    log = ROOT / "fixtures" / "exp1_closed_loop.mcap"
    run = replay_log(log, Config(), ReplayOptions(end=0.5), keep_clouds=True,
                     keep_removed=False)
    assert len(run.obstacle_clouds) == len(run.frames.t) > 0 and run.removed_clouds == []
    first = runs[0][1]
    assert len(first.removed_clouds) == len(first.frames.t)
    assert sum(len(c) for c in first.removed_clouds) > 0


@pytest.mark.parametrize("voxel", [0.02, 0.1])  # a grid sorted by key / indexed directly
def test_unordered_voxel_rows_are_the_sorted_ones(voxel):
    """The robot's points are written unsorted (``ordered=False``): the same rows as the
    sorted grid (open3d's, tests/replay/test_replay_perception.py), in an order that
    depends only on the input."""
    from hri_tools.replay.perception import voxel_downsample

    rng = np.random.default_rng(7)
    pts = np.concatenate([rng.uniform(-1.5, 2.0, (4000, 3)),
                          rng.normal([0.5, 0.2, 1.0], 0.03, (3000, 3))])
    got = voxel_downsample(pts, voxel, ordered=False)
    want = voxel_downsample(pts, voxel)
    np.testing.assert_array_equal(got[np.lexsort((got[:, 2], got[:, 1], got[:, 0]))], want)
    np.testing.assert_array_equal(voxel_downsample(pts.copy(), voxel, ordered=False), got)
