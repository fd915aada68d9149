"""LogWriter: temp name and rename, statuses, determinism, input checks, signals."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from hri_tools.logs import LogReader, LogWriteError, LogWriter, partial_path


def _meta(path: Path) -> dict[str, dict[str, str]]:
    with open(path, "rb") as f:
        return {m.name: m.metadata for m in make_reader(f).iter_metadata()}


def test_writes_to_partial_then_renames(tmp_path: Path) -> None:
    out = tmp_path / "rec.mcap"
    with LogWriter(out, {"source": "sim"}) as w:
        w.write_depth(0, np.zeros((4, 5), np.uint16))
        assert w.partial == partial_path(out) == tmp_path / "rec.mcap.partial"
        assert w.partial.exists() and not out.exists()
    assert out.exists() and not partial_path(out).exists()
    meta = _meta(out)
    assert meta["hri"] == {"format_version": "1", "hri_version": meta["hri"]["hri_version"],
                           "source": "sim"}
    assert meta["hri_recording"] == {"status": "complete", "messages": "1"}


def test_failed_recording_keeps_partial_name(tmp_path: Path) -> None:
    out = tmp_path / "rec.mcap"
    with pytest.raises(RuntimeError), LogWriter(out) as w:
        w.write_depth(0, np.zeros((4, 5), np.uint16))
        raise RuntimeError("boom")
    assert not out.exists()
    assert _meta(partial_path(out))["hri_recording"]["status"] == "failed"
    with LogReader(partial_path(out)) as r:  # finished properly: a valid log
        assert r.message_count == 1


def test_refuses_to_clobber_an_unfinished_recording(tmp_path: Path) -> None:
    out = tmp_path / "rec.mcap"
    partial_path(out).write_bytes(b"left by a crash")
    with pytest.raises(LogWriteError, match="unfinished recording"):
        LogWriter(out)
    assert partial_path(out).read_bytes() == b"left by a crash"
    other = tmp_path / "other.mcap"
    with pytest.raises(LogWriteError, match="must be str"):
        LogWriter(other, {"seed": 1})  # type: ignore[dict-item]
    assert not partial_path(other).exists()  # a failed open leaves nothing behind
    LogWriter(other).close()


def test_keyboard_interrupt_finishes_and_keeps_the_partial(tmp_path: Path) -> None:
    out = tmp_path / "rec.mcap"
    out.write_bytes(b"an older recording")
    with pytest.raises(KeyboardInterrupt), LogWriter(out) as w:
        w.write_depth(0, np.zeros((4, 5), np.uint16))
        raise KeyboardInterrupt
    assert out.read_bytes() == b"an older recording"  # the final name is never taken
    assert _meta(partial_path(out))["hri_recording"]["status"] == "interrupted"


def test_same_input_same_bytes(tmp_path: Path, logkit) -> None:  # type: ignore[no-untyped-def]
    a, b, c = tmp_path / "a.mcap", tmp_path / "b.mcap", tmp_path / "c.mcap"
    logkit.write(a, n_frames=6, chunk_size=8_000)
    logkit.write(b, n_frames=6, chunk_size=8_000)
    logkit.write(c, n_frames=6, chunk_size=8_000, background=True)
    assert a.read_bytes() == b.read_bytes() == c.read_bytes()
    with LogReader(a) as r:
        assert len(r.index.chunk_indexes) >= 6  # chunks were flushed as they filled


@pytest.mark.parametrize("compression", ["lz4", ""])
def test_other_compressions_read_back(tmp_path: Path, compression: str, logkit) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "x.mcap"
    exp = logkit.write(out, n_frames=3, compression=compression)
    with LogReader(out) as r:
        frames = list(r.frames())
        assert {c.compression for c in r.index.chunk_indexes} == {compression}
    for f, (t, d) in zip(frames, exp.depth, strict=True):
        assert f.stamp_ns == t
        np.testing.assert_array_equal(f.depth_mm, d)


def test_bad_inputs_raise_one_clear_error(tmp_path: Path) -> None:
    with LogWriter(tmp_path / "x.mcap") as w:
        cases = [
            (lambda: w.write_depth(0, np.zeros((4, 5), np.float32)), "float32"),
            (lambda: w.write_depth(0, np.zeros((4, 5, 1), np.uint16)), r"\(H, W\)"),
            (lambda: w.write_rgb(0, np.zeros((4, 5), np.uint8)), r"\(H, W, 3\)"),
            (lambda: w.write_labels(0, np.zeros((4, 5), np.int32)), "labels"),
            (lambda: w.write_joint_state(0, ["a", "b"], [1.0]), "position has 1 values"),
            (lambda: w.write_joint_state(0, ["a"], [1.0], [1.0, 2.0]), "velocity"),
            (lambda: w.write_pose("/p", 0, "base_link", np.eye(3)), "4x4"),
            (lambda: w.write_pose("/p", 0, "base_link", np.full((4, 4), np.nan)), "finite"),
            (lambda: w.write_pointcloud("/c", 0, "base_link", np.zeros((3, 2))), r"\(N, 3\)"),
            (lambda: w.write_pointcloud("/c", 0, "b", np.zeros((3, 3)),
                                        fields={"l": np.zeros(2)}), "field 'l'"),
            (lambda: w.write_target_observation(0, float("nan"), 1.0, 2.0), "finite"),
            (lambda: w.write_target_observation(0, 1.0, 1.0, 2.0, position=[1, 2]), "3 values"),
            (lambda: w.write_depth(-5, np.zeros((4, 5), np.uint16)), "outside"),
            (lambda: w.write_camera_info(0, "cam", "f", "/i"), "PinholeCamera"),  # type: ignore[arg-type]
            (lambda: w.add_metadata("m", {"k": 1}), "must be str"),  # type: ignore[dict-item]
            (lambda: w.write_pose("relative", 0, "b", np.eye(4)), "must start with"),
        ]
        for call, pattern in cases:
            with pytest.raises(LogWriteError, match=pattern):
                call()
        w.write_pose("/p", 0, "base_link", np.eye(4))
        with pytest.raises(LogWriteError, match="already written as geometry_msgs/msg/Pose"):
            w.write_depth(0, np.zeros((4, 5), np.uint16), topic="/p")
    with pytest.raises(LogWriteError, match="closed"):
        w.write_pose("/p", 0, "base_link", np.eye(4))
    with LogReader(tmp_path / "x.mcap") as r:  # the file is fine: bad calls wrote nothing
        assert r.message_count == 1


_RECORDER = textwrap.dedent("""
    import sys, time, numpy as np
    from hri_tools.logs import LogWriter, RecordingInterrupted
    out = sys.argv[1]
    try:
        with LogWriter(out, {"source": "test"}, chunk_size=50_000, handle_signals=True,
                       background=sys.argv[2] == "bg") as w:
            i = 0
            while True:
                w.write_depth(i * 1000, np.full((40, 50), i % 60000, np.uint16))
                w.write_joint_state(i * 1000, ["a"], [float(i)])
                i += 1
                if i == 200:
                    print("ready", flush=True)
                if i > 200:
                    time.sleep(0.001)
    except RecordingInterrupted as exc:
        print("interrupted", exc.signum, flush=True)
        sys.exit(3)
""")


@pytest.mark.parametrize(("sig", "mode"), [(signal.SIGTERM, "inline"), (signal.SIGINT, "inline"),
                                         (signal.SIGTERM, "bg")])
def test_signal_finishes_the_log(tmp_path: Path, sig: int, mode: str) -> None:
    out = tmp_path / "rec.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _RECORDER, str(out), mode],
                            stdout=subprocess.PIPE,
                            text=True, cwd=Path(__file__).resolve().parents[2])
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.05)
    proc.send_signal(sig)
    rest, _ = proc.communicate(timeout=30)
    assert proc.returncode == 3
    assert rest.split() == ["interrupted", str(int(sig))]
    assert not out.exists() and partial_path(out).exists()
    assert _meta(partial_path(out))["hri_recording"]["status"] == "interrupted"
    with LogReader(partial_path(out)) as r:
        n = r.topics["/camera/depth/image_raw"].count
        assert n >= 200
        values = [int(f.depth_mm[0, 0]) for f in r.frames(require_camera_info=False,
                                                            joints_topic=None)]
        assert values == list(range(n))  # every frame written is there, in order


def test_handle_signals_restores_handlers(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGTERM)
    with LogWriter(tmp_path / "x.mcap", handle_signals=True):
        assert signal.getsignal(signal.SIGTERM) != before
    assert signal.getsignal(signal.SIGTERM) == before
    assert os.path.exists(tmp_path / "x.mcap")


def test_empty_pointcloud_round_trips(tmp_path):
    """A frame with no obstacle points is a valid, empty PointCloud2."""
    import numpy as np

    from hri_tools.logs import LogReader, LogWriter

    p = tmp_path / "empty.mcap"
    with LogWriter(p) as w:
        w.write_pointcloud("/cloud", 5, "base_link", np.zeros((0, 3)))
    clouds = list(LogReader(p).pointclouds("/cloud"))
    assert len(clouds) == 1
    assert np.asarray(clouds[0].points).shape[0] == 0


def _ros_pose(t: tuple, q: tuple) -> np.ndarray:
    return np.array([*t, *q], dtype=float)


@pytest.mark.parametrize(("pose", "field", "detail"), [
    (_ros_pose((0, 0, 0), (0, 0, 0, 0)), "rotation", "zero quaternion"),
    (_ros_pose((np.nan, 0, 0), (0, 0, 0, 1)), "translation", "not finite"),
    (_ros_pose((0, 0, 0), (0, np.inf, 0, 1)), "rotation", "not finite"),
    (_ros_pose((0, -1.0001e4, 0), (0, 0, 0, 1)), "translation", "beyond 10000 m"),
])
def test_poses_the_readers_refuse_are_refused(tmp_path: Path, pose: np.ndarray, field: str,
                                              detail: str) -> None:
    """What validate.pose7 refuses on reading, the writer refuses on writing (every path)."""
    from hri_tools.logs.validate import BadValueError, pose7
    from hri_tools.logs.writer_checks import WriteValueError

    with pytest.raises(BadValueError, match=detail):  # the reader's own verdict
        pose7(tuple(pose))
    good = _ros_pose((1.0, 2.0, 3.0), (0, 0, 0, 1))
    with LogWriter(tmp_path / "a.mcap") as w:
        calls = [lambda: w.write_pose("/p", 1, "world", pose),
                 lambda: w.write_pose_array("/pa", 1, "world", [good, pose]),
                 lambda: w.write_tf(1, [("a", "b", good), ("b", "c", pose)]),
                 lambda: w.write_tf(1, [("a", "b", np.eye(4)), ("b", "c", pose)]),  # mixed
                 lambda: w.encode_tf_series([1, 2], [("a", "b")],
                                            np.stack([good, pose])[:, None])]
        names = ["/p: pose", "/pa: pose 1", "/tf: b->c", "/tf: b->c", "/tf: message 1: a->b"]
        for call, name in zip(calls, names, strict=True):
            with pytest.raises(WriteValueError, match=detail) as err:
                call()
            assert (err.value.name, err.value.field) == (name, field)
            assert str(err.value).startswith(f"{name}: {field}: ")


def test_translation_bound_on_4x4_and_boundary_values_pass_doctor(tmp_path: Path) -> None:
    from hri_tools.logs.doctor import doctor
    from hri_tools.logs.validate import MAX_TRANSLATION_ABS
    from hri_tools.logs.writer_checks import WriteValueError

    far = np.eye(4)
    far[2, 3] = np.nextafter(MAX_TRANSLATION_ABS, np.inf)
    edge = np.eye(4)
    edge[2, 3] = -MAX_TRANSLATION_ABS
    out = tmp_path / "a.mcap"
    with LogWriter(out) as w:
        for call in (lambda: w.write_pose("/p", 1, "world", far),
                     lambda: w.write_tf(1, [("a", "b", far)]),
                     lambda: w.encode_tf_series([1], [("a", "b")], far[None, None])):
            with pytest.raises(WriteValueError, match="translation: beyond"):
                call()
        nan = np.eye(4)
        nan[3, 3] = np.nan
        with pytest.raises(WriteValueError, match="matrix: not finite"):
            w.write_pose("/p", 1, "world", nan)
        w.write_pose("/p", 1, "world", edge)
        w.write_tf(1, [("a", "b", edge), ("b", "c", np.eye(4))])
        w.write_encoded(w.encode_tf_series([2], [("a", "b")], edge[None, None]))
        tiny = _ros_pose((0, 0, 0), (0, 0, 0, 1e-6))  # the smallest quaternion accepted
        w.write_pose("/q", 1, "world", tiny)
    assert not doctor(out).failed
    with LogReader(out) as r:
        assert np.array_equal(r.poses("/p").poses[0], edge)
        assert sum(1 for _ in r.decoded("/tf")) == 2


def test_joint_states_and_camera_info_the_readers_refuse_are_refused(tmp_path: Path) -> None:
    from hri_tools.geometry import PinholeCamera
    from hri_tools.logs.writer_checks import WriteValueError

    with LogWriter(tmp_path / "a.mcap") as w:
        for kwargs, field in ((dict(position=[np.nan]), "position"),
                              (dict(position=[2e3]), "position"),
                              (dict(position=[0.0], velocity=[np.inf]), "velocity"),
                              (dict(position=[0.0], effort=[np.nan]), "effort")):
            with pytest.raises(WriteValueError) as err:
                w.write_joint_state(1, ["j"], **kwargs)
            assert err.value.field == field and str(err.value).startswith("/joint_states: ")
        with pytest.raises(WriteValueError, match="duplicate"):
            w.write_joint_state(1, ["j", "j"], [0.0, 1.0])
        cam = PinholeCamera(4, 3, 2.0, 2.0, 2.0, 1.5)
        with pytest.raises(WriteValueError, match="D: not finite") as err:
            w.write_camera_info(1, cam, "f", "/info", distortion=[np.nan] * 5)
        assert err.value.field == "D"
        with pytest.raises(WriteValueError, match="exceeds the cap"):
            w.write_depth(1, np.zeros((1, 4097 * 4096), np.uint16))
