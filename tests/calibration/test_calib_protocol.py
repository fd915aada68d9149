"""The §4.1.1 simulation protocol: seeded, the documented noise model, solver agreement."""

from __future__ import annotations

import numpy as np

from hri_tools.calibration import protocol
from hri_tools.geometry.transforms import euler_zyx_to_matrix


def test_trial_follows_the_documented_setup():
    t = protocol.make_trial(np.random.default_rng(3))
    obs = t.obs
    assert len(obs) == 10
    assert np.all(obs.p_base >= protocol.BOX_LOW) and np.all(obs.p_base <= protocol.BOX_HIGH)
    exact = (obs.p_base - protocol.TRUE_P) @ euler_zyx_to_matrix(protocol.TRUE_PHI)
    rel = obs.p_cam / exact - 1.0
    assert np.abs(rel).max() <= 0.05 and np.abs(rel).max() > 0.02  # "up to 5%"
    # the camera looks along +y at the robot: depth z_c = y_b + 2 in [1.6, 2.4] m
    assert np.allclose(exact[:, 2], obs.p_base[:, 1] + 2.0)
    # inside a 57° × 43° view
    assert np.all(np.abs(exact[:, 0] / exact[:, 2]) < np.tan(np.radians(28.5)))
    assert np.all(np.abs(exact[:, 1] / exact[:, 2]) < np.tan(np.radians(21.5)))


def test_seeded_and_deterministic():
    a = protocol.run_protocol(6, seed=4)
    b = protocol.run_protocol(6, seed=4)
    c = protocol.run_protocol(6, seed=5)
    assert a.stats == b.stats
    assert a.stats != c.stats


def test_noiseless_protocol_is_exact_for_all_solvers():
    r = protocol.run_protocol(5, seed=1, noise=0.0)
    for s in r.stats:
        assert s.failures == 0
        assert s.position_p90 < 1e-9 and s.rotation_p90 < 1e-9 and s.euler_p90 < 1e-9


def test_newton_equals_closed_form_when_converged_and_robust_uses_the_weights():
    r = protocol.run_protocol(30, seed=0)
    st = {s.solver: s for s in r.stats}
    assert set(st) == set(protocol.SOLVERS)
    ok = ~r.failed["newton"] & ~r.failed["closed-form"]
    assert np.allclose(r.position_errors["newton"][ok], r.position_errors["closed-form"][ok],
                       atol=1e-9)
    # under this noise model z_c carries most of the noise: weighting pays
    assert st["robust"].position_median < 0.6 * st["closed-form"].position_median
    d = protocol.to_dict(r)
    assert d["dissertation"]["position_error"] == 0.032
    assert d["dissertation"]["orientation_error"] == 0.011


def test_progress_callback_and_euler_error_wrap():
    calls = []
    protocol.run_protocol(3, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 3), (2, 3), (3, 3)]
    R = euler_zyx_to_matrix(protocol.TRUE_PHI + np.array([2 * np.pi, 0.0, 0.01]))
    assert abs(protocol.euler_error(R) - 0.01) < 1e-12


def test_fig_4_2_curves_end_at_the_final_errors_and_fall():
    """The per-iteration errors (Fig. 4.2) of each Newton trial end at the trial's
    final errors; the median falls from the start x0 = 0 to its plateau."""
    res = protocol.run_protocol(30, seed=3)
    np.testing.assert_allclose(res.newton_position[:, -1], res.position_errors["newton"])
    np.testing.assert_allclose(res.newton_euler[:, -1], res.euler_errors["newton"])
    assert res.newton_position.shape == (30, protocol.ITERATIONS + 1)
    np.testing.assert_allclose(res.newton_position[:, 0], np.linalg.norm(protocol.TRUE_P))
    med = np.median(res.newton_position, axis=0)
    assert med[0] > 10 * med[-1]
    d = protocol.to_dict(res)
    assert len(d["fig_4_2"]["position_error"]["median"]) == protocol.ITERATIONS + 1


def test_the_printed_run_percentile_by_brute_force():
    res = protocol.run_protocol(40, seed=1)
    ok = ~res.failed["newton"]
    p = res.position_errors["newton"][ok]
    e = res.euler_errors["newton"][ok]
    want_p = 100.0 * sum(x <= 0.032 for x in p) / len(p)
    want_e = 100.0 * sum(x <= 0.011 for x in e) / len(e)
    assert res.reported_percentile() == {"position": want_p, "orientation": want_e}
    assert protocol.to_dict(res)["dissertation_percentile"]["position"] == want_p


def test_protocol_png_draws():
    from hri_tools.calibration import plots

    png = plots.protocol_png(protocol.run_protocol(5, seed=0))
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
