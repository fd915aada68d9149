"""ḟ_r of Algorithm I with a cloud held between 30 Hz camera frames
(hri_tools.control.direction_change.frame_rate) against the same obstacle seen
every cycle."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hri_tools.control import Controller, Regulation
from hri_tools.control.direction_change import frame_rate

DT = 0.002  # 500 Hz
FRAME = 1.0 / 30.0  # 30 Hz
C = 9.0  # §3.5
FDOT_MAX = 1.0


def _rate_state():
    return np.zeros(3), np.zeros((2, 3)), np.zeros(1), np.ones(2, dtype=np.bool_)


def _rates(f_of_t, stamps, n):
    """frame_rate over n cycles: f_r(t) given, the cloud of each cycle stamped stamps[k]."""
    state = _rate_state()
    out = np.zeros((n, 3))
    for k in range(n):
        frame_rate(f_of_t(k), DT, stamps[k], *state, out[k])
    return out


def test_a_cloud_of_every_cycle_gives_the_backward_difference(rng) -> None:
    f = rng.normal(size=(50, 3))
    got = _rates(lambda k: f[k], [k * DT for k in range(50)], 50)
    np.testing.assert_array_equal(got[0], 0.0)  # no previous f_r
    np.testing.assert_allclose(got[1:], np.diff(f, axis=0) / DT, rtol=1e-9, atol=1e-9)


def test_a_held_cloud_gives_the_obstacle_rate_plus_the_end_effector_rate() -> None:
    """f_r = a (frame stamp) + b t: the obstacle's part steps with the frames, the end
    effector's part changes every cycle. After two frames ḟ_r = a + b exactly, not
    b between frames and (a ΔT)/dt at one cycle."""
    a, b = np.array([0.3, -0.2, 0.1]), np.array([0.05, 0.0, -0.02])
    n = 200
    stamps = [math.floor(k * DT / FRAME + 1e-9) * FRAME for k in range(n)]
    got = _rates(lambda k: a * stamps[k] + b * k * DT, stamps, n)
    late = np.arange(n) * DT > 2 * FRAME + DT
    np.testing.assert_allclose(got[late], np.broadcast_to(a + b, got[late].shape), atol=1e-9)
    plain = np.diff([a * stamps[k] + b * k * DT for k in range(n)], axis=0) / DT
    assert np.linalg.norm(plain, axis=1).max() > 5 * np.linalg.norm(a + b)  # the kicks


P0 = np.array([0.816, 0.656, 1.337])


def _approach(chain, segments, q0, *, held: bool, stamped: bool = True,
              closed: bool = False, T: float = 2.6):
    """Regulation at p_0 while 30 points approach the EE at 0.25 m/s (to ~5 cm);
    the cloud moves every cycle or is held between 30 Hz frames. Open loop (θ
    fixed) unless ``closed`` (θ̇ = u). Rows: t, ḟ_r (3), β, γ, turn angle."""
    rng = np.random.default_rng(1)
    blob = rng.normal(0.0, 0.03, (30, 3))
    start = P0 + np.array([0.7, -0.2, 0.1])
    vel = (P0 - start) / np.linalg.norm(P0 - start) * 0.25
    ctl = Controller(chain, segments, Regulation(P0))
    q = q0.copy()
    rows = []
    for k in range(int(T / DT)):
        t = k * DT
        tf = math.floor(t / FRAME + 1e-9) * FRAME if held else t
        u, rec = ctl.step(q, start + vel * tf + blob, t, DT, tf if stamped else None)
        f, m = rec.f_r, rec.f_r_mod
        nf, nm = np.linalg.norm(f), np.linalg.norm(m)
        turn = math.acos(min(1.0, f @ m / (nf * nm))) if nf > 0 else 0.0
        rows.append([t, *rec.fdot_r, rec.beta, rec.gamma, turn])
        if closed:
            q = q + u * DT
    return np.array(rows)


def test_held_cloud_rate_follows_the_continuous_one(chain, segments, q0) -> None:
    """Open loop, so that only the estimate differs. ḟ_r from a held cloud is the
    mean rate over the last frame interval, seen until the next frame: it lags the
    continuous ḟ_r by at most 1.5 frame intervals, so the tolerance is
    1.5 T_frame × max ‖f̈_r‖ over the last two frames (f̈_r by finite differences
    of the continuous run). The turn γ − β = (π/2 − β) σ(‖ḟ_r‖) then differs by at
    most |Δβ| + (π/2)(2c/ḟ_r,max)/4 |Δ‖ḟ_r‖| (σ's slope is at most 1/4)."""
    cont = _approach(chain, segments, q0, held=False)
    held = _approach(chain, segments, q0, held=True)
    old = _approach(chain, segments, q0, held=True, stamped=False)
    fc, fh = cont[:, 1:4], held[:, 1:4]
    f2 = np.linalg.norm(np.gradient(fc, DT, axis=0), axis=1)
    span = round(2 * FRAME / DT)
    local = np.array([f2[max(0, k - span):k + 1].max() for k in range(len(f2))])
    err = np.linalg.norm(fh - fc, axis=1)
    late = cont[:, 0] > 2 * FRAME
    assert np.linalg.norm(fc, axis=1).max() > 0.5  # the approach does excite ḟ_r
    assert np.all(err[late] <= 1.5 * FRAME * local[late] + 1e-9)
    # the turned f_r
    on = late & np.isfinite(cont[:, 4]) & np.isfinite(held[:, 4])
    d_beta = np.abs(held[on, 4] - cont[on, 4])
    d_norm = np.abs(np.linalg.norm(fh, axis=1) - np.linalg.norm(fc, axis=1))[on]
    bound = d_beta + (math.pi / 2) * (2 * C / FDOT_MAX) / 4 * d_norm
    assert np.all(np.abs(held[on, 6] - cont[on, 6]) <= bound + 1e-9)
    # what it replaces: the plain 500 Hz difference on the held cloud kicks at > 10 ḟ_r,max
    assert np.linalg.norm(old[:, 1:4], axis=1).max() > 10 * FDOT_MAX
    assert np.linalg.norm(fh, axis=1).max() < 1.2 * np.linalg.norm(fc, axis=1).max()


@pytest.mark.parametrize("stamped", [True, False])
def test_closed_loop_turns_as_often_as_with_a_continuous_cloud(chain, segments, q0,
                                                               stamped) -> None:
    """In the loop (θ̇ = u) the cycles that turn f_r by more than 0.1 rad: within 10%
    of the continuous cloud's with the frame stamps; a quarter of them without
    (one-cycle kicks: the issue's 50 against 210)."""
    cont = _approach(chain, segments, q0, held=False, closed=True)
    held = _approach(chain, segments, q0, held=True, stamped=stamped, closed=True)
    n_cont, n_held = int((cont[:, 6] > 0.1).sum()), int((held[:, 6] > 0.1).sum())
    assert n_cont > 100
    if stamped:
        assert abs(n_held - n_cont) <= 0.1 * n_cont
    else:
        assert n_held < 0.4 * n_cont
