"""Safety: manipulability (3.39), scaling the whole u, NaN detection, status codes."""

from __future__ import annotations

import numpy as np

from hri_tools.control import status as st
from hri_tools.control.safety import (
    first_non_finite,
    manipulability,
    position_scale,
    velocity_scale,
)
from hri_tools.control.status import Status


def test_manipulability_matches_chain(chain, rng):
    for _ in range(20):
        q = rng.uniform(chain.lower, chain.upper)
        J = chain.fk_jacobian(q)[1]
        assert np.isclose(manipulability(J), chain.manipulability(q, 6))
        assert np.isclose(manipulability(J[:3]), chain.manipulability(q, 3))
        sv = np.linalg.svd(J, compute_uv=False)
        assert np.isclose(manipulability(J), np.prod(sv))


def test_velocity_scaling_preserves_direction(chain, rng):
    for _ in range(200):
        u = rng.normal(0, 5, chain.n)
        s = velocity_scale(u, chain.velocity)
        us = s * u
        assert np.all(np.abs(us) <= chain.velocity * (1 + 1e-12))
        if s < 1:
            assert np.isclose(np.max(np.abs(us) / chain.velocity), 1.0)  # tight
        cos = us @ u / (np.linalg.norm(us) * np.linalg.norm(u))
        assert np.isclose(cos, 1.0)
        J = chain.fk_jacobian(rng.uniform(chain.lower, chain.upper))[1]
        assert np.allclose(J @ us, s * (J @ u))  # EE velocity keeps its direction
    assert velocity_scale(np.full(chain.n, 0.1), chain.velocity) == 1.0


def test_position_scale_keeps_joints_inside(rng):
    lo, hi = -np.ones(4), np.ones(4)
    for _ in range(500):
        th = rng.uniform(-0.999, 0.999, 4)
        u = rng.normal(0, 50, 4)
        s = position_scale(th, u, 0.01, lo, hi)
        nxt = th + s * u * 0.01
        assert np.all(nxt < hi) and np.all(nxt > lo)
        assert 0 <= s <= 1
    assert position_scale(np.zeros(4), np.ones(4), 0.01, lo, hi) == 1.0


def test_first_non_finite():
    assert first_non_finite({"a": np.ones(3), "b": 2.0}) is None
    assert first_non_finite({"a": np.ones(3), "b": np.array([1, np.nan]),
                             "c": np.inf}) == "b"


def test_status_names_counts_and_priority():
    s = Status.EE_OBSTACLE | Status.REGULATING | Status.VELOCITY_SCALED
    assert st.names(int(s)) == ["ee_obstacle", "regulating", "velocity_scaled"]
    assert st.names(0) == ["ok"]
    assert st.primary(int(s)) == Status.VELOCITY_SCALED
    assert st.primary(int(s | Status.SINGULAR_STOP)) == Status.SINGULAR_STOP
    assert st.primary(0) == Status.OK
    assert st.is_stopped(int(Status.INVALID_VALUE)) and not st.is_stopped(int(s))
    c = st.count([0, int(s), int(Status.EE_OBSTACLE)])
    assert c["ok"] == 1 and c["ee_obstacle"] == 2 and c["regulating"] == 1
    assert set(c) == {"ok"} | {f.name.lower() for f in st.FLAGS}
