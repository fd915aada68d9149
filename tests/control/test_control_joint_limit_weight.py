"""Joint-limit weight W(θ), eqs. (3.8)-(3.11)."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.control import ControlInputError
from hri_tools.control.joint_limit_weight import (
    JointLimitWeight,
    limit_gradient,
    limit_potential,
    static_weight,
)


def test_gradient_is_derivative_of_potential(chain, rng):
    lo, hi = chain.lower, chain.upper
    h = 1e-6
    for _ in range(100):
        th = rng.uniform(lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
        g = limit_gradient(th, lo, hi)
        for i in range(chain.n):
            e = np.zeros(chain.n)
            e[i] = h
            fd = (limit_potential(th + e, lo, hi) - limit_potential(th - e, lo, hi)) / (2 * h)
            assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-6)


def test_figure_3_2_shape():
    """Fig. 3.2: |∂H/∂θ| for θ ∈ (0°, 180°): zero at the middle, unbounded at the ends."""
    lo, hi = np.array([0.0]), np.array([np.pi])
    mid = limit_gradient(np.array([np.pi / 2]), lo, hi)[0]
    assert mid == 0.0
    near = abs(limit_gradient(np.array([1e-3]), lo, hi)[0])
    assert near > 1e5
    xs = np.linspace(0.05, np.pi / 2, 50)
    vals = np.abs([limit_gradient(np.array([x]), lo, hi)[0] for x in xs])
    assert np.all(np.diff(vals) < 0)  # decreasing toward the middle


def test_identity_at_mid_range(chain):
    mid = (chain.lower + chain.upper) / 2
    assert np.allclose(static_weight(mid, chain.lower, chain.upper), 1.0)
    w = JointLimitWeight(chain.lower, chain.upper)
    assert np.allclose(w.update(mid), 1.0)
    assert np.allclose(w.update(mid), 1.0)


def test_grows_only_while_approaching(chain):
    lo, hi = chain.lower, chain.upper
    w = JointLimitWeight(lo, hi)
    i = 3
    mid = (lo + hi) / 2
    path = np.linspace(mid[i], hi[i] - 0.01, 40)
    values = []
    for x in path:  # toward the upper limit: W_ii = 1 + |∂H/∂θ_i|, growing
        th = mid.copy()
        th[i] = x
        values.append(w.update(th)[i])
    values = np.array(values)
    assert np.all(np.diff(values[1:]) > 0)
    assert values[-1] > 100
    expect = static_weight(th, lo, hi)[i]
    assert values[-1] == pytest.approx(expect)
    for x in path[::-1][1:]:  # moving away: W_ii = 1 (3.11)
        th = mid.copy()
        th[i] = x
        assert w.update(th)[i] == 1.0
    th = mid.copy()
    th[i] = path[-5]
    w.update(th)
    th[i] = path[-4]  # toward it again
    assert w.update(th)[i] == pytest.approx(static_weight(th, lo, hi)[i])


def test_toward_lower_limit_and_stationary(chain):
    lo, hi = chain.lower, chain.upper
    w = JointLimitWeight(lo, hi)
    th = (lo + hi) / 2
    th[0] = lo[0] + 0.05
    first = w.update(th)  # first call: counts as approaching
    assert first[0] == pytest.approx(static_weight(th, lo, hi)[0])
    assert w.update(th)[0] == first[0]  # Δ = 0 counts as approaching (≥ 0)
    th[0] += 0.01
    assert w.update(th)[0] == 1.0


def test_outside_range_freezes_joint(chain):
    w = JointLimitWeight(chain.lower, chain.upper)
    th = (chain.lower + chain.upper) / 2
    th[2] = chain.upper[2] + 0.01
    assert np.isinf(w.update(th)[2])


def test_bad_limits():
    with pytest.raises(ControlInputError):
        JointLimitWeight([0.0, 1.0], [1.0, 1.0])
    with pytest.raises(ControlInputError):
        JointLimitWeight([0.0], [1.0]).update([0.1, 0.2])
