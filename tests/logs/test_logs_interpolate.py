"""Joint states at frame stamps: against a brute-force reference, tolerance edges, streaming."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hri_tools.logs import LogReader, LogTopicError, LogWriter
from hri_tools.logs import frames as frames_mod
from hri_tools.logs.interpolate import JointStream, JointTrajectory, match

MS = 1_000_000


def brute(stamps: np.ndarray, q: np.ndarray, t: int, tol: int) -> np.ndarray | None:
    """Reference: scan every sample for the nearest at-or-before and at-or-after."""
    before = [k for k in range(len(stamps)) if stamps[k] <= t]
    after = [k for k in range(len(stamps)) if stamps[k] >= t]
    if not before or not after:
        return None
    i, j = before[-1], after[0]
    if t - stamps[i] > tol or stamps[j] - t > tol:
        return None
    if stamps[j] == stamps[i]:
        return q[i]
    return q[i] + (q[j] - q[i]) * ((t - stamps[i]) / (stamps[j] - stamps[i]))


def test_matches_brute_force_reference() -> None:
    rng = np.random.default_rng(0)
    stamps = np.cumsum(rng.integers(1 * MS, 45 * MS, 300)).astype(np.int64)
    q = rng.normal(size=(300, 15))
    traj = JointTrajectory("/j", tuple(f"j{i}" for i in range(15)), stamps, q, None)
    ts = rng.integers(stamps[0] - 50 * MS, stamps[-1] + 50 * MS, 500)
    ts = np.concatenate([ts, stamps[::7]])  # exact hits too
    Q, ok = traj.at_many(ts, 20 * MS)
    n_match = 0
    for t, row, flag in zip(ts, Q, ok, strict=True):
        ref = brute(stamps, q, int(t), 20 * MS)
        m = traj.at(int(t), 20 * MS)
        assert flag == (ref is not None) == m.matched
        if ref is not None:
            n_match += 1
            np.testing.assert_allclose(row, ref, rtol=0, atol=1e-12)
            np.testing.assert_allclose(m.position, ref, rtol=0, atol=1e-12)
        else:
            assert np.all(np.isnan(row)) and m.position is None and m.reason
    assert 100 < n_match < len(ts)  # both outcomes are exercised


def test_tolerance_on_both_sides() -> None:
    stamps = [0, 15 * MS, 40 * MS, 100 * MS]
    q = [np.array([0.0]), np.array([1.5]), np.array([4.0]), np.array([10.0])]
    m = match(stamps, q, None, 30 * MS, 20 * MS)  # 15 ms before, 10 ms after
    assert m.matched and m.position[0] == pytest.approx(3.0)  # type: ignore[index]
    m = match(stamps, q, None, 60 * MS, 20 * MS)  # 20 ms after 40, 40 ms before 100
    assert not m.matched and "after" in m.reason and m.before_ns == 40 * MS
    m = match(stamps, q, None, 80 * MS, 20 * MS)  # 40 ms after the last before
    assert not m.matched and "before" in m.reason
    m = match(stamps, q, None, 100 * MS, 20 * MS)  # exact hit on the last sample
    assert m.matched and m.position[0] == 10.0  # type: ignore[index]
    m = match(stamps, q, None, 101 * MS, 20 * MS)  # nothing after: never extrapolated
    assert not m.matched and m.after_ns is None
    m = match(stamps, q, None, -1, 20 * MS)
    assert not m.matched and m.before_ns is None


def test_stream_reorders_names_and_rejects_bad_samples() -> None:
    s = JointStream("/j")
    s.add(0, ("a", "b"), np.array([1.0, 2.0]), np.zeros(0))
    s.add(10, ("b", "a"), np.array([20.0, 10.0]), np.zeros(0))
    np.testing.assert_array_equal(s.positions[1], [10.0, 20.0])
    assert s.velocities is None
    with pytest.raises(LogTopicError, match="joint names change"):
        s.add(20, ("a", "c"), np.array([1.0, 2.0]), np.zeros(0))
    with pytest.raises(LogTopicError, match="go backwards"):
        s.add(5, ("a", "b"), np.array([1.0, 2.0]), np.zeros(0))


def test_frames_stream_equals_trajectory(sample_log) -> None:  # type: ignore[no-untyped-def]
    path, exp = sample_log
    with LogReader(path) as r:
        traj = r.joint_states()
        frames = list(r.frames())
    assert len(frames) == len(exp.depth)
    for f in frames:
        ref = traj.at(f.stamp_ns)
        assert f.matched == ref.matched
        np.testing.assert_array_equal(f.joints.position, ref.position)  # type: ignore[union-attr]
        np.testing.assert_array_equal(f.joints.velocity, ref.velocity)  # type: ignore[union-attr]


def _lagging_log(path: Path, lag_ns: int, gap: tuple[int, int] | None = None) -> None:
    """Frames at 30 Hz; joint states at 100 Hz logged ``lag_ns`` late; optional stamp gap."""
    with LogWriter(path) as w:
        for k in range(60):
            t = k * 33 * MS
            w.write_depth(t, np.full((2, 3), k, np.uint16))
        for k in range(200):
            t = k * 10 * MS
            if gap and gap[0] <= t < gap[1]:
                continue
            w.write_joint_state(t, ["a", "b"], [t * 1e-9, -t * 1e-9], log_time_ns=t + lag_ns)


@pytest.mark.parametrize("max_pending", [256, 4])
def test_unmatched_frames_are_reported(tmp_path: Path, monkeypatch, max_pending: int) -> None:  # type: ignore[no-untyped-def]
    """A stamp gap in the joint states leaves frames unmatched, never matched to a far
    sample; the preload path (many frames pending) gives the same answer."""
    monkeypatch.setattr(frames_mod, "MAX_PENDING", max_pending)
    calls = []
    real = frames_mod._preload
    monkeypatch.setattr(frames_mod, "_preload", lambda *a: calls.append(1) or real(*a))
    out = tmp_path / "x.mcap"
    _lagging_log(out, lag_ns=300 * MS, gap=(500 * MS, 700 * MS))
    with LogReader(out) as r:
        frames = list(r.frames(require_camera_info=False))
    assert [int(f.depth_mm[0, 0]) for f in frames] == list(range(60))
    stamps = np.array([k * 10 * MS for k in range(200) if not 500 <= k * 10 < 700])
    q = np.stack([stamps * 1e-9, -stamps * 1e-9], axis=1)
    n_unmatched = 0
    for f in frames:
        t = f.stamp_ns
        assert f.matched == (brute(stamps, q, t, 20 * MS) is not None), t
        assert f.matched == (not 490 * MS < t < 700 * MS), t
        n_unmatched += not f.matched
        if f.matched:
            np.testing.assert_allclose(f.joints.position, [t * 1e-9, -t * 1e-9], atol=1e-12)  # type: ignore[union-attr]
        else:
            assert f.joints.reason  # type: ignore[union-attr]
    assert n_unmatched == 7  # stamps 495, 528, ..., 693 ms
    assert len(calls) == (max_pending == 4)  # the preload path ran only when frames piled up
