"""The configuration schema: defaults, merging, validation naming the key."""

from __future__ import annotations

import pytest

from hri_tools import config as cfg


def test_defaults_are_the_dissertations():
    c = cfg.Config().controller
    assert (c.k_p, c.k_o, c.k_lo, c.eta_lim, c.v_max, c.rho, c.b, c.fdot_r_max, c.c) == (
        50.0, 0.05, 0.05, 0.6, 0.35, 0.6, 9.0, 1.0, 9.0)
    assert c.p0 == [0.816, 0.656, 1.337] and c.rate_hz == 500.0
    assert cfg.Config().filter.lam == 5
    s = cfg.Config().sensor
    assert (s.depth.width, s.depth.height, s.min_range, s.max_range) == (320, 240, 0.4, 4.0)


def test_link_radii_defaults():
    seg = cfg.Config().robot.segments
    want = {"torso": 0.15, "arm_left_link_1_s": 0.09, "arm_left_link_2_l": 0.08,
            "arm_left_link_3_e": 0.08, "arm_right_link_4_u": 0.07, "arm_right_link_5_r": 0.07,
            "arm_left_link_6_b": 0.06, "arm_right_link_7_t": 0.05}
    for name, r in want.items():
        assert seg[name].radius == r


def test_merge_keeps_other_values():
    c = cfg.from_dict({"controller": {"k_p": 10}})
    assert c.controller.k_p == 10.0 and c.controller.k_o == 0.05
    c2 = cfg.from_dict({"controller": {"k_o": 1}}, base=c)
    assert (c2.controller.k_p, c2.controller.k_o) == (10.0, 1.0)


@pytest.mark.parametrize(("data", "message"), [
    ({"controler": {}}, "controler: unknown key"),
    ({"controller": {"kp": 1}}, "controller.kp: unknown key"),
    ({"controller": {"k_p": "fast"}}, "controller.k_p: expected a number"),
    ({"controller": {"k_p": 0}}, "controller.k_p: value 0.0 out of range"),
    ({"controller": {"p0": [1, 2]}}, "controller.p0: expected 3 values, got 2"),
    ({"filter": {"method": "boxes"}}, "filter.method: 'boxes' is not one of"),
    ({"filter": {"lam": 2.5}}, "filter.lam: expected an integer"),
    ({"robot": {"segments": {"extra": {"radius": 0.1}}}}, "robot.segments.extra: needs both"),
    ({"sensor": {"depth": {"fx": -1}}}, "sensor.depth.fx: value -1.0 out of range"),
])
def test_validation_names_the_key(data, message):
    with pytest.raises(cfg.ConfigError, match=message.replace(".", r"\.").replace("(", r"\(")):
        cfg.from_dict(data)


def test_yaml_round_trip(tmp_path):
    c = cfg.from_dict({"controller": {"k_lo": 0.001}})
    p = tmp_path / "c.yaml"
    p.write_text(cfg.to_yaml(c))
    assert cfg.load(p) == c
    assert cfg.load(p).digest() == c.digest() != cfg.Config().digest()


def test_file_errors(tmp_path):
    with pytest.raises(cfg.ConfigError, match="cannot read"):
        cfg.load(tmp_path / "missing.yaml")
    p = tmp_path / "bad.yaml"
    p.write_text("a: [1, 2\n")
    with pytest.raises(cfg.ConfigError, match="not valid YAML"):
        cfg.load(p)
    p.write_text("- 1\n- 2\n")
    with pytest.raises(cfg.ConfigError, match="top level must be a mapping"):
        cfg.load(p)


@pytest.mark.parametrize(("data", "message"), [
    ({"controller": {"k_p": float("inf")}}, "controller.k_p: expected a finite number"),
    ({"controller": {"p0": [float("nan"), 0, 0]}}, r"controller.p0\[0\]: expected a finite"),
    ({"controller": {"k_p": 10**400}}, "controller.k_p: expected a finite number"),
    ({"sensor": {"depth": {"width": 0}}}, r"sensor.depth.width: value 0 out of range \(must"),
    ({"filter": {"lam": 10**6}}, "cap of 5000 shapes"),
    ({"filter": {"voxel": 1e-12}}, "filter.voxel: value 1e-12 out of range"),
    ({"robot": {"controlled_chain": "arm_middle"}}, "unknown chain 'arm_middle'"),
    ({"controller": {"k_p": 600.0}}, "rate_hz"),
])
def test_non_finite_and_capped_values_name_the_key(data, message):
    with pytest.raises(cfg.ConfigError, match=message) as info:
        cfg.from_dict(data)
    assert info.value.key is not None


def test_check_lam_names_the_cap():
    cfg.check_lam(5, 16)
    with pytest.raises(cfg.ConfigError, match=r"--lam: .*\(MAX_SHAPES\)"):
        cfg.check_lam(cfg.MAX_SHAPES, 2, "--lam")


def test_range_text():
    assert str(cfg.Range(0.0, 1.0, open_lo=True)) == "must be > 0 and ≤ 1"
    assert cfg.Range(0.0, open_lo=True)(1e9) and not cfg.Range(0.0, open_lo=True)(0.0)
