"""``hri view LOG``: a Foxglove WebSocket client subscribes and receives the log's own
messages, byte for byte, in log-time order; errors are one line and exit 2."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

from fox_client import ROOT, decode, listen
from mcap.reader import make_reader

LOG = ROOT / "fixtures" / "operator_approach.mcap"  # 4 s, /tf at 100 Hz, depth at 30 Hz
TOPICS = ["/tf", "/tf_static", "/joint_states", "/camera/depth/image_raw"]


def _file_messages(path: Path, topic: str) -> list[tuple[int, bytes]]:
    with open(path, "rb") as f:
        return [(m.log_time, m.data) for _, _, m in
                make_reader(f).iter_messages(topics=[topic], log_time_order=True)]


def _schemas(path: Path) -> dict[str, tuple[str, str, bytes, str]]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding,
                      summary.schemas[c.schema_id].data, c.message_encoding)
            for c in summary.channels.values()}


def test_a_client_receives_the_logs_messages_as_the_file_holds_them(server_proc):
    srv = server_proc("view", LOG, "--port", "0", "--speed", "4")
    port = srv.port()
    # until the playback ends with every message of the file in (then 0.3 s more)
    s = listen(port, TOPICS, expect={t: len(_file_messages(LOG, t)) if t != "/tf_static"
                                     else 1 for t in TOPICS})
    code, out, err = srv.interrupt()
    assert code == 0, err
    assert "stopped: sent" in out and not err.strip()
    assert s.info["op"] == "serverInfo"
    assert {"time", "playbackControl"} <= set(s.info["capabilities"])
    assert s.info["dataStartTime"] == {"sec": 0, "nsec": 0}
    # every topic advertised with the file's own schema and encodings
    for topic, (name, enc, data, menc) in _schemas(LOG).items():
        ch = s.channels[topic]
        assert (ch["schemaName"], ch["schemaEncoding"], ch["encoding"]) == (name, enc, menc)
        assert ch["schema"] == data.decode()
    for topic in TOPICS:
        want = _file_messages(LOG, topic)
        got = s.messages[topic]
        assert got, topic
        if topic == "/tf_static":  # latched: sent at the start (and to new subscribers)
            assert got[0] == want[0]
            continue
        assert got == want, f"{topic}: {len(got)} of {len(want)} messages, or not the same"
    # the first /tf, decoded by mcap_ros2, is the file's first (base_link -> each link)
    name, _, text, _ = _schemas(LOG)["/tf"]
    first = decode(name, text.decode(), s.messages["/tf"][0][1])
    with open(LOG, "rb") as f:
        from mcap_ros2.decoder import DecoderFactory

        _, _, _, ref = next(make_reader(f, decoder_factories=[DecoderFactory()])
                            .iter_decoded_messages(topics=["/tf"]))
    assert [t.child_frame_id for t in first.transforms] == \
        [t.child_frame_id for t in ref.transforms]
    assert first.transforms[3].transform.rotation.w == ref.transforms[3].transform.rotation.w
    # the server's clock is the log's: time ops rise within the log's range
    assert s.times and s.times == sorted(s.times)
    assert s.times[0] >= 0 and s.times[-1] <= 4_000_000_000


def _one_line(r: subprocess.CompletedProcess) -> str:
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    return lines[0]


def test_a_port_in_use_is_one_line_and_exit_2():
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "hri_tools", "view", str(LOG), "--port",
                            str(port)], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert f"127.0.0.1:{port}" in _one_line(r) and "in use" in r.stderr


def test_not_a_log_and_a_folder_of_several_logs_are_refused(tmp_path, hri_cli):
    bad = tmp_path / "notes.mcap"
    bad.write_text("not a log\n")
    code, _, err = hri_cli("view", bad, "--port", "0")
    assert code == 2 and str(bad) in err and len(err.strip().splitlines()) == 1
    code, _, err = hri_cli("view", ROOT / "fixtures", "--port", "0")
    assert code == 2 and "name the one to serve" in err
    code, _, err = hri_cli("view", tmp_path / "missing", "--port", "0")
    assert code == 2 and "no such file or folder" in err
