"""``hri replay --view``: a Foxglove WebSocket client sees the replay as it runs (robot,
cloud, status), the same clouds that replay.mcap then holds; ``hri view DIR`` serves
that replay.mcap."""

from __future__ import annotations

import numpy as np
import pytest
from fox_client import ROOT, decode, listen
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from hri_tools.logs import schemas as sch
from hri_tools.robot import load_robot

LOG = ROOT / "fixtures" / "exp1_closed_loop.mcap"
STATUS = "/replay/control_status"
TOPICS = ["/robot_description", "/tf_static", "/tf", "/joint_states", "/replay/obstacles",
          "/replay/removed", STATUS]


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """One live replay of the first second of exp1, watched by a client."""
    from fox_client import Server

    out = tmp_path_factory.mktemp("view") / "out"
    srv = Server("replay", LOG, "--end", "1", "--view", "--port", "0", "--no-figures",
                 "-o", out, stream="stderr")
    try:
        port = srv.port()
        session = listen(port, TOPICS, quiet_s=30.0, limit_s=300.0)  # until the server ends
        code, _, stderr = srv.finish()
    finally:
        if srv.proc.poll() is None:
            srv.proc.kill()
    assert code == 0, stderr
    return session, out, stderr


def _file(out, topic: str, decoded: bool = True) -> list:
    with open(out / "replay.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        if not decoded:
            return [(m.log_time, m.data) for _, _, m in
                    reader.iter_messages(topics=[topic], log_time_order=True)]
        return [(m.log_time, d) for _, _, m, d in
                reader.iter_decoded_messages(topics=[topic], log_time_order=True)]


def _cloud_xyz(msg) -> np.ndarray:
    return np.frombuffer(bytes(msg.data), "<f4").reshape(-1, 3)


def _decode(s, topic: str, k: int = 0):
    ch = s.channels[topic]
    return decode(ch["schemaName"], ch["schema"], s.messages[topic][k][1])


def test_the_live_view_shows_robot_cloud_and_status(live):
    s, out, stderr = live
    assert "live view stopped after" in stderr
    for topic in TOPICS:
        assert s.messages[topic], f"nothing on {topic}"
        assert s.channels[topic]["schema"] == sch.SCHEMAS[s.channels[topic]["schemaName"]]
    model = load_robot()
    # the TF tree: each URDF link under its URDF parent (fixed joints static, movable on
    # /tf), the camera under the root; every frame has exactly one parent
    pairs = [(t.header.frame_id, t.child_frame_id)
             for topic in ("/tf_static", "/tf") for t in _decode(s, topic).transforms]
    assert set(pairs) == {(j.parent, j.child) for j in model.description.joints} | \
        {(model.root, sch.DEPTH_FRAME)}
    children = [c for _, c in pairs]
    assert len(children) == len(set(children))
    # the URDF as robot_state_publisher publishes it, and as replay.mcap holds it
    urdf = _decode(s, "/robot_description").data
    assert "<robot" in urdf and all(f'"{ln}"' in urdf for ln in model.links)
    assert urdf == _file(out, "/robot_description")[0][1].data
    # joint states: the model's joints, stamped with the message's log time
    js = _decode(s, "/joint_states")
    assert list(js.name) == list(model.joint_names)
    stamp = js.header.stamp.sec * 10**9 + js.header.stamp.nanosec
    assert stamp == s.messages["/joint_states"][0][0]
    # one cloud per frame, the ones replay.mcap holds, frame for frame
    clouds = [_decode(s, "/replay/obstacles", k)
              for k in range(len(s.messages["/replay/obstacles"]))]
    ref = _file(out, "/replay/obstacles")
    assert len(clouds) >= 25  # 1 s at 30 Hz
    assert [t for t, _ in s.messages["/replay/obstacles"]] == [t for t, _ in ref]
    for c, (_, r) in zip(clouds, ref, strict=True):
        np.testing.assert_array_equal(_cloud_xyz(c), _cloud_xyz(r))
    # the status: ControlStatus of the cycle before each frame, byte for byte the one
    # replay.mcap holds for that cycle
    status = s.messages[STATUS]
    assert len(status) >= len(clouds) - 1
    file_status = dict(_file(out, STATUS, decoded=False))
    for t, data in status:
        assert data == file_status[t]
    st = _decode(s, STATUS, len(status) - 1)
    assert st.rho_m > 0 and st.eta_lim_m > 0 and len(st.qdot_cmd) == len(st.joint_names)
    assert s.times and s.times == sorted(s.times)


def test_hri_view_serves_an_output_folder(live, server_proc):
    _, out, _ = live
    srv = server_proc("view", out, "--port", "0", "--speed", "20")
    port = srv.port()
    with open(out / "replay.mcap", "rb") as f:
        want = [(m.log_time, m.data) for _, _, m in
                make_reader(f).iter_messages(topics=["/replay/obstacles"], log_time_order=True)]
    s = listen(port, ["/replay/obstacles", "/tf"], expect={"/replay/obstacles": len(want)})
    code, stdout, _ = srv.interrupt()
    assert code == 0 and str(out / "replay.mcap") in stdout
    assert s.messages["/replay/obstacles"] == want


def test_view_needs_one_log_and_a_refused_log_fails_before_waiting(hri_cli, tmp_path):
    code, _, err = hri_cli("replay", LOG, LOG, "--view", "-o", tmp_path / "o")
    assert code == 2 and "--view" in err
    bad = tmp_path / "notes.mcap"
    bad.write_text("not a log\n")
    code, _, err = hri_cli("replay", bad, "--view", "--port", "0", "-o", tmp_path / "p")
    assert code == 2 and "not an MCAP file" in err and not (tmp_path / "p").exists()


def test_with_compare_the_live_view_is_the_first_run_named_as_in_the_file(tmp_path):
    from fox_client import Server

    out = tmp_path / "out"
    srv = Server("replay", LOG, "--end", "0.5", "--compare", "--view", "--port", "0",
                 "--host", "127.0.0.1", "--no-figures", "-o", out, stream="stderr")
    try:
        s = listen(srv.port(), ["/tf_static", "/avoidance/obstacles",
                                "/avoidance/control_status"], quiet_s=30.0, limit_s=300.0)
        code, _, stderr = srv.finish()
    finally:
        if srv.proc.poll() is None:
            srv.proc.kill()
    assert code == 0, stderr
    assert "/no_avoidance/obstacles" not in s.channels
    static = {(t.header.frame_id, t.child_frame_id) for t in _decode(s, "/tf_static").transforms}
    assert ("world", "avoidance/base_link") in static
    assert ("avoidance/base_link", "avoidance/" + sch.DEPTH_FRAME) in static
    for topic in ("/avoidance/obstacles", "/avoidance/control_status"):
        assert s.messages[topic], topic
        file = dict(_file(out, topic, decoded=False))
        assert file and all(file[t] == d for t, d in s.messages[topic]), topic
    # the file written through the CLI holds both runs, each under its prefix
    with open(out / "replay.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    topics = {c.topic for c in summary.channels.values()}
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    for run in ("avoidance", "no_avoidance"):
        for sub in ("joint_states", "control_status", "obstacles", "removed", "ee_path"):
            topic = f"/{run}/{sub}"
            assert topic in topics, topic
            [cid] = [c.id for c in summary.channels.values() if c.topic == topic]
            assert counts.get(cid, 0) > 0, topic
    assert not {t for t in topics if t.startswith("/replay/")}


def test_port_and_host_need_view(hri_cli, tmp_path):
    for option, value in (("--port", "9000"), ("--host", "0.0.0.0")):
        code, _, err = hri_cli("replay", LOG, option, value, "-o", tmp_path / "o")
        assert code == 2 and option in err and "--view" in err, err
        assert not (tmp_path / "o").exists()
