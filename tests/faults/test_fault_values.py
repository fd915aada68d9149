"""Validation at the boundary: every number from a configuration, an extrinsics file,
a scenario or an option is finite and in range; sizes are capped, the cap named."""

from __future__ import annotations

import pytest

from tests.faults.conftest import digests

CONFIGS = {
    "k_p: .inf": ("controller:\n  k_p: .inf\n", "controller.k_p"),
    "k_p: .nan": ("controller:\n  k_p: .nan\n", "controller.k_p"),
    "k_p > rate": ("controller:\n  k_p: 1.0e+6\n", "controller.k_p"),
    "cx: .nan": ("sensor:\n  depth:\n    cx: .nan\n", "sensor.depth.cx"),
    "cx outside": ("sensor:\n  depth:\n    cx: 5000.0\n", "sensor.depth.cx"),
    "width 0": ("sensor:\n  depth:\n    width: 0\n", "sensor.depth.width"),
    "width huge": ("sensor:\n  depth:\n    width: 12000\n", "sensor.depth.width"),
    "radius 0": ("robot:\n  segments:\n    torso: {link: torso_link_b1, end: torso_link_top, "
                 "radius: 0}\n", "robot.segments.torso.radius"),
    "unknown chain": ("robot:\n  controlled_chain: arm_middle\n", "robot.controlled_chain"),
    "lam huge": ("filter:\n  lam: 200000000\n", "MAX_SHAPES"),
    "voxel tiny": ("filter:\n  voxel: 1.0e-12\n", "filter.voxel"),
    "voxel 1e-12": ("filter:\n  voxel: 1e-12\n", "filter.voxel"),
    "rate inf": ("sensor:\n  rate_hz: .inf\n", "sensor.rate_hz"),
    "p0 huge": ("controller:\n  p0: [1.0e+300, 0, 0]\n", "controller.p0"),
    "range order": ("sensor:\n  min_range: 5.0\n  max_range: 4.0\n", "sensor.min_range"),
    "padding nan": ("filter:\n  padding_per_link:\n    torso: .nan\n",
                    "filter.padding_per_link.torso"),
}


@pytest.fixture(params=sorted(CONFIGS))
def bad_config(request, tmp_path):
    text, key = CONFIGS[request.param]
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    return p, key


@pytest.mark.parametrize("command", [
    ("config", "check", "{f}"),
    ("filter", "{log}", "--config", "{f}", "-o", "{tmp}/out.mcap"),
    ("replay", "{log}", "--config", "{f}", "-o", "{tmp}/out"),
    ("record", "--scenario", "sim1", "--config", "{f}", "-o", "{tmp}/out.mcap"),
    ("simulate", "--scenario", "sim1", "--config", "{f}", "-o", "{tmp}/out"),
])
def test_bad_config_values_refused_by_every_command(hri, tmp_path, log_copy, bad_config,
                                                    command):
    f, key = bad_config
    before = digests([f, log_copy])
    r = hri(*[a.format(f=f, log=log_copy, tmp=tmp_path) for a in command])
    r.one_line(2, "bad.yaml", key)
    assert digests([f, log_copy]) == before
    assert not any(p.name.startswith("out") for p in tmp_path.iterdir())


def test_config_check_refuses_unknown_links(hri, tmp_path):
    f = tmp_path / "links.yaml"
    f.write_text("robot:\n  chains:\n    arm_left: {base: base_link, tip: nope_link}\n")
    hri("config", "check", f).one_line(2, "links.yaml", "nope_link")
    f.write_text("robot:\n  target_link: nope_link\n")
    hri("config", "check", f).one_line(2, "links.yaml", "robot.target_link")


def test_good_config_passes_check(hri, tmp_path):
    f = tmp_path / "good.yaml"
    f.write_text("controller:\n  k_p: 10\nfilter:\n  voxel: 0\n")
    r = hri("config", "check", f)
    assert r.code == 0 and "ok" in r.out, r.err


@pytest.mark.parametrize(("args", "option"), [
    (("filter", "{log}", "--start", "nan"), "--start"),
    (("filter", "{log}", "--start", "-5"), "--start"),
    (("filter", "{log}", "--end", "inf"), "--end"),
    (("filter", "{log}", "--tolerance-ms", "nan"), "--tolerance-ms"),
    (("filter", "{log}", "--padding", "inf"), "--padding"),
    (("filter", "{log}", "--lam", "100000000"), "MAX_SHAPES"),
    (("replay", "{log}", "--start", "nan"), "--start"),
    (("replay", "{log}", "--start", "-5"), "--start"),
    (("replay", "{log}", "--end", "inf"), "--end"),
    (("replay", "{log}", "--start", "2", "--end", "1"), "--end"),
    (("doctor", "{log}", "--tolerance-ms", "nan"), "--tolerance-ms"),
    (("doctor", "{log}", "--tolerance-ms", "-1"), "--tolerance-ms"),
    (("record", "--scenario", "sim1", "-o", "{tmp}/r.mcap", "--duration", "inf"), "--duration"),
    (("record", "--scenario", "sim1", "-o", "{tmp}/r.mcap", "--duration", "0"), "--duration"),
    (("record", "--scenario", "sim1", "-o", "{tmp}/r.mcap", "--seed", "-1"), "--seed"),
    (("simulate", "--scenario", "sim1", "--duration", "nan"), "--duration"),
    (("calibrate", "{log}", "--sync-ms", "nan"), "--sync-ms"),
    (("calibrate", "--protocol", "thesis-4.1.1", "--seed", "-1"), "--seed"),
])
def test_bad_options_are_one_line_exit_2(hri, tmp_path, log_copy, args, option):
    before = digests([log_copy])
    hri(*[a.format(log=log_copy, tmp=tmp_path) for a in args]).one_line(2, option)
    assert digests([log_copy]) == before
    assert not (tmp_path / "r.mcap").exists()


EXTRINSICS = """format: hri-extrinsics
version: 1
transforms:
  T_bc: {{translation: {t}, rotation_wxyz: {q}}}
  T_cd: {{translation: [0.025, 0, 0], rotation_wxyz: [1, 0, 0, 0]}}
"""


@pytest.mark.parametrize(("t", "q", "field"), [
    ("[.nan, 0, 0]", "[1, 0, 0, 0]", "T_bc.translation"),
    ("[1.0e+300, 0, 0]", "[1, 0, 0, 0]", "T_bc.translation"),
    ("[1, 0, 0]", "[0, 0, 0, 0]", "T_bc.rotation_wxyz"),
    ("[1, 0, 0]", "[.nan, 0, 0, 0]", "T_bc.rotation_wxyz"),
])
def test_bad_extrinsics_are_refused(hri, tmp_path, log_copy, t, q, field):
    f = tmp_path / "ext.yaml"
    f.write_text(EXTRINSICS.format(t=t, q=q))
    hri("filter", log_copy, "--extrinsics", f).one_line(2, "ext.yaml", field)


@pytest.mark.parametrize(("edit", "field"), [
    ("duration: .nan", "duration"),
    ("duration: 1.0e+300", "duration"),
    ("duration: " + "9" * 5000, "cannot be read"),
])
def test_bad_scenario_numbers_are_refused(hri, tmp_path, edit, field):
    from hri_tools.sim.scenarios import _bundled

    text = _bundled()["sim1"].read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("duration:")]
    f = tmp_path / "scn.yaml"
    f.write_text("\n".join([*lines, edit]) + "\n")
    hri("record", "--scenario", f, "-o", tmp_path / "r.mcap").one_line(2, "scn.yaml", field)
    assert not (tmp_path / "r.mcap").exists()
