"""Joint states decoded as one block agree with the message-by-message decode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hri_tools.logs import LogReader, LogWriter
from hri_tools.logs.errors import LogTopicError
from hri_tools.logs.interpolate import JointStream
from hri_tools.logs.joint_block import decode_block
from hri_tools.robot import joint_names

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures"
NAMES = joint_names()


def one_by_one(r: LogReader) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray | None]:
    """The reference: every message through cdr_decode.joint_state and JointStream."""
    stream = JointStream("/joint_states")
    for _, msg in r._decoded_js("/joint_states", {}):
        stream.add(msg.stamp_ns, msg.names, msg.position, msg.velocity)
    vel = None if stream.velocities is None else np.array(stream.velocities)
    return (stream.names or (), np.array(stream.stamps), np.array(stream.positions), vel)


def raw(r: LogReader) -> list[bytes]:
    return [bytes(m.data) for _, m in r.messages(["/joint_states"])]


@pytest.mark.parametrize("name", ["exp1_closed_loop.mcap", "operator_approach.mcap"])
def test_block_equals_message_by_message_on_fixtures(name: str) -> None:
    with LogReader(FIXTURES / name) as r:
        assert decode_block(raw(r)) is not None  # the block path is the one taken
        traj = r.joint_states()
        names, stamps, pos, vel = one_by_one(r)
    assert traj.names == names
    np.testing.assert_array_equal(traj.stamps_ns, stamps)
    np.testing.assert_array_equal(traj.position, pos)
    assert vel is not None and traj.velocity is not None
    np.testing.assert_array_equal(traj.velocity, vel)


def write(path: Path, rows: list[tuple[int, list[str], np.ndarray, np.ndarray | None]]) -> None:
    with LogWriter(path, {}) as w:
        for k, (t, names, q, qd) in enumerate(rows):
            w.write_joint_state(t, names, q, qd, log_time_ns=k)


def test_names_in_another_order_fall_back_to_the_same_values(tmp_path: Path) -> None:
    perm = list(reversed(NAMES))
    q = np.arange(15.0)
    rows = [(0, NAMES, q, q + 1), (10, perm, q[::-1] + 0.5, q[::-1] + 1.5), (20, NAMES, q, q)]
    write(tmp_path / "a.mcap", rows)
    with LogReader(tmp_path / "a.mcap") as r:
        assert decode_block(raw(r)) is None
        traj = r.joint_states()
    np.testing.assert_array_equal(traj.position[1], q + 0.5)  # back in the first order
    np.testing.assert_array_equal(traj.velocity[1], q + 1.5)  # type: ignore[index]


def test_no_velocity_gives_none_and_stamps_are_exact(tmp_path: Path) -> None:
    rows = [(t, NAMES, np.full(15, t * 1e-7), None) for t in (5, 1_000_000_007, 3_000_000_000)]
    write(tmp_path / "b.mcap", rows)
    with LogReader(tmp_path / "b.mcap") as r:
        block = decode_block(raw(r))
        traj = r.joint_states()
    assert block is not None and block.velocity is None and traj.velocity is None
    assert traj.stamps_ns.tolist() == [5, 1_000_000_007, 3_000_000_000]
    np.testing.assert_array_equal(traj.position[:, 0], [5e-7, 100.0000007, 300.0])


def test_backwards_stamps_still_raise(tmp_path: Path) -> None:
    q = np.zeros(15)
    write(tmp_path / "c.mcap", [(20, NAMES, q, q), (10, NAMES, q, q)])
    with LogReader(tmp_path / "c.mcap") as r, pytest.raises(LogTopicError, match="go backwards"):
        r.joint_states()


@pytest.mark.parametrize("name", ["exp1_closed_loop.mcap", "calibration.mcap"])
def test_last_stamp_and_a_window_read_only_part_of_the_log(name: str) -> None:
    with LogReader(FIXTURES / name) as r:
        traj = r.joint_states()
        assert r.last_stamp() == int(traj.stamps_ns[-1])
        lo, hi = int(traj.stamps_ns[10]), int(traj.stamps_ns[40])
        part = r.joint_states(start_ns=lo, end_ns=hi)  # log time = stamp in our logs
    np.testing.assert_array_equal(part.stamps_ns, traj.stamps_ns[10:40])
    np.testing.assert_array_equal(part.position, traj.position[10:40])


def _cdr_joint_states(effort: list[float]) -> list[bytes]:
    """Three JointState messages serialized by rosbags (not our encoder), the second with
    ``effort``."""
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    JS, Header, Time = (ts.types[t] for t in ("sensor_msgs/msg/JointState",
                                             "std_msgs/msg/Header",
                                             "builtin_interfaces/msg/Time"))
    out = []
    for k in range(3):
        eff = np.array(effort if k == 1 else [0.0] * len(NAMES), dtype=float)
        msg = JS(header=Header(stamp=Time(sec=k, nanosec=0), frame_id=""), name=list(NAMES),
                 position=np.zeros(len(NAMES)), velocity=np.zeros(len(NAMES)), effort=eff)
        out.append(bytes(ts.serialize_cdr(msg, "sensor_msgs/msg/JointState")))
    return out


def test_block_and_message_paths_check_effort_alike() -> None:
    from hri_tools.logs.reader import decode_checked
    from hri_tools.logs.validate import BadValueError

    datas = _cdr_joint_states([0.0] * 14 + [float("nan")])
    with pytest.raises(BadValueError, match="effort"):
        decode_block(datas)
    with pytest.raises(BadValueError, match="effort"):
        decode_checked("sensor_msgs/msg/JointState", "/joint_states", datas[1])
    block = decode_block(_cdr_joint_states([1.0] * 15))  # finite effort: the block path
    assert block is not None and block.position.shape == (3, 15)
