"""A log whose joint values lie far beyond the URDF limits (but under the reader's
absolute bound) is refused by ``hri filter`` and ``hri replay`` with one line, and
``hri doctor`` fails it the same way, exit 2 (issue 14).
The log is written with the official mcap writer and rosbags' serializer."""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"


def _with_joint(src: Path, out: Path, index: int, value: float) -> str:
    """Copy ``src``, setting position[index] of every JointState to ``value``; returns
    the joint's name."""
    from mcap.reader import make_reader
    from mcap.writer import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    name = ""
    with open(src, "rb") as fi, open(out, "wb") as fo:
        reader = make_reader(fi)
        w = Writer(fo)
        w.start(profile=reader.get_header().profile, library="test")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, msg in reader.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding,
                                                       schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id])
            data = msg.data
            if channel.topic == "/joint_states":
                js = ts.deserialize_cdr(data, "sensor_msgs/msg/JointState")
                js.position = js.position.copy()
                js.position[index] = value
                name = js.name[index]
                data = bytes(ts.serialize_cdr(js, "sensor_msgs/msg/JointState"))
            w.add_message(channels[channel.id], msg.log_time, data, msg.publish_time,
                          msg.sequence)
        w.finish()
    return name


@pytest.fixture(scope="module")
def far_joint_log(tmp_path_factory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("joints") / "far.mcap"
    return out, _with_joint(FIXTURES / "static_obstacles.mcap", out, 1, 50.0)


@pytest.mark.parametrize("command", [
    ("filter", "--max-frames", "2"),
    ("replay", "--end", "0.2"),
])
def test_far_joint_values_are_refused(hri_cli, tmp_path, far_joint_log, command):  # type: ignore[no-untyped-def]
    log, joint = far_joint_log
    before = log.read_bytes()
    args = [command[0], str(log), *command[1:]]
    if command[0] == "replay":
        args += ["-o", str(tmp_path / "out")]
    code, _out, err = hri_cli(*args)
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err
    assert str(log) in lines[0] and joint in lines[0] and "URDF limits" in lines[0]
    assert log.read_bytes() == before
    assert not (tmp_path / "out").exists()


def test_doctor_fails_far_joint_values_as_bad_values(hri_cli, far_joint_log):  # type: ignore[no-untyped-def]
    log, joint = far_joint_log
    code, _out, err = hri_cli("doctor", str(log))
    lines = err.strip().splitlines()
    assert code == 2, err
    assert len(lines) == 1 and "joint values (URDF)" in lines[0] and joint in lines[0]
    code, _out, err = hri_cli("doctor", str(FIXTURES / "static_obstacles.mcap"))
    assert code == 0, err  # the unmodified log passes the same check
