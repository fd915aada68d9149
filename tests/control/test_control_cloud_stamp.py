"""The cloud stamp ḟ_r is measured against (direction_change.frame_rate,
Controller.check_cloud_t): dropped frames, no cloud before the first frame, an
obstacle appearing or leaving at a frame, stamps refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hri_tools.control import ControlInputError, Controller, Regulation
from hri_tools.control.direction_change import frame_rate

DT = 0.002  # 500 Hz
FRAME = 1.0 / 30.0
N_FRAME = round(FRAME / DT)  # cycles per frame, held cloud (≈ 17)


def _run(f_of_k, stamp_of_k, n):
    """frame_rate over n cycles; rows ḟ_r (3) and the held [ḟ_EE; ḟ_obs] (2, 3)."""
    f_prev, rates, stamp, first = np.zeros(3), np.zeros((2, 3)), np.zeros(1), np.ones(2, bool)
    out, held = np.zeros((n, 3)), np.zeros((n, 2, 3))
    for k in range(n):
        frame_rate(np.asarray(f_of_k(k), float), DT, stamp_of_k(k), f_prev, rates, stamp,
                   first, out[k])
        held[k] = rates
    return out, held


def _stamp(k: int, dropped: tuple[int, ...] = ()) -> float:
    """The stamp of the frame held at cycle k (frames every N_FRAME cycles); a
    dropped frame leaves the previous one held."""
    i = k // N_FRAME
    while i in dropped:
        i -= 1
    return i * N_FRAME * DT


def test_a_dropped_frame_lengthens_the_interval_by_the_stamps() -> None:
    """f_r = a (stamp) + b t with frame 3 dropped: from frame 4 on ḟ_r = a + b,
    the step of f_r over the two-frame interval, not twice a."""
    a, b = np.array([0.3, -0.2, 0.1]), np.array([0.05, 0.0, -0.02])
    n = 7 * N_FRAME

    def f(k):
        return a * _stamp(k, (3,)) + b * k * DT

    got, _ = _run(f, lambda k: _stamp(k, (3,)), n)
    for k in (4 * N_FRAME, 4 * N_FRAME + 5, 6 * N_FRAME + 1):
        np.testing.assert_allclose(got[k], a + b, atol=1e-9)


def test_no_cloud_before_the_first_frame_then_the_first_frame_has_no_obstacle_rate() -> None:
    """NaN stamps (no cloud yet): ḟ_r = 0; the first real frame gives ḟ_obs = 0 (no
    previous cloud); the cycles after it the end effector's rate."""
    b = np.array([0.05, 0.01, -0.02])
    first = 10
    got, held = _run(lambda k: b * k * DT, lambda k: math.nan if k < first else first * DT,
                     first + 5)
    np.testing.assert_array_equal(got[:first + 1], 0.0)
    np.testing.assert_array_equal(held[first, 1], 0.0)
    np.testing.assert_allclose(got[first + 1:], np.broadcast_to(b, (4, 3)), rtol=1e-9)


def test_an_obstacle_appearing_or_leaving_at_a_frame_is_spread_over_the_frame() -> None:
    """f_r steps 0 → 0.2 m/s at frame 2 and back at frame 5 (θ fixed: ḟ_EE = 0):
    ‖ḟ_r‖ = 0.2 / T_frame ≈ 6 for one frame interval each time, then 0; the plain
    backward difference is one kick of 0.2 / dt = 100."""
    step = np.array([0.0, 0.2, 0.0])

    def f(k):
        return step if 2 <= k // N_FRAME < 5 else np.zeros(3)

    got, _ = _run(f, _stamp, 7 * N_FRAME)
    norm = np.linalg.norm(got, axis=1)
    interval = N_FRAME * DT
    on, off = slice(2 * N_FRAME, 3 * N_FRAME), slice(5 * N_FRAME, 6 * N_FRAME)
    np.testing.assert_allclose(got[on], np.broadcast_to(step / interval, (N_FRAME, 3)))
    np.testing.assert_allclose(got[off], np.broadcast_to(-step / interval, (N_FRAME, 3)))
    assert math.isclose(norm[2 * N_FRAME], 0.2 / interval) and 5.5 < 0.2 / interval < 6.5
    np.testing.assert_array_equal(norm[3 * N_FRAME:5 * N_FRAME], 0.0)
    np.testing.assert_array_equal(norm[6 * N_FRAME:], 0.0)
    plain = np.linalg.norm(np.diff([f(k) for k in range(7 * N_FRAME)], axis=0), axis=1) / DT
    assert math.isclose(plain.max(), 100.0) and np.count_nonzero(plain) == 2


P0 = np.array([0.816, 0.656, 1.337])
BLOB = P0 + np.array([0.4, -0.1, 0.05]) + np.zeros((5, 3))


def test_stamps_going_backwards_infinite_or_after_the_cycle_are_refused(chain, segments,
                                                                       q0) -> None:
    ctl = Controller(chain, segments, Regulation(P0))
    for k in range(3):  # NaN before the first frame is allowed
        ctl.step(q0, None, k * DT, DT, math.nan)
    ctl.step(q0, BLOB, 3 * DT, DT, 3 * DT)
    ctl.step(q0, BLOB, 4 * DT, DT, 3 * DT)  # held: the same stamp
    for bad, why in ((2 * DT, "before the previous frame"), (math.inf, "finite"),
                     (6 * DT, "at most the cycle time"), (math.nan, "NaN")):
        with pytest.raises(ControlInputError, match=why):
            ctl.step(q0, BLOB, 5 * DT, DT, bad)
    ctl.step(q0, BLOB, 5 * DT, DT, 5 * DT)  # a refused stamp changed nothing
    ctl.reset()
    ctl.step(q0, BLOB, 0.0, DT, 0.0)  # a reset forgets the stamp
