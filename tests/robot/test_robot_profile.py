"""Robot profiles: a URDF's chains, segments and target replace the stand-in's, and
fitted segments (points in the link frame) move with their link as pybullet moves it."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools import config as cfg
from hri_tools.robot import load_robot
from hri_tools.robot.profile import main_chain, profile_dict, profile_yaml


def test_stand_in_stays_the_default():
    c = cfg.from_dict({"filter": {"padding": 0.01}})
    assert c.robot.urdf == "" and "pedestal" in c.robot.segments
    assert c.robot.controlled_chain == "arm_left"


def test_profile_replaces_the_stand_in(fitted, tmp_path, hri):
    _, desc, fit = fitted("panda")
    profile = tmp_path / "panda.yaml"
    profile.write_text(profile_yaml(fit, desc))
    c = cfg.load(profile)
    assert set(c.robot.chains) == {"arm"} and c.robot.controlled_chain == "arm"
    assert c.robot.target_link == "panda_grasptarget"
    assert all(s.link.startswith("panda_") for s in c.robot.segments.values())
    assert "pedestal" not in c.robot.segments
    # merging more keys over the profile keeps it
    again = cfg.from_dict({"robot": {"urdf": c.robot.urdf}, "filter": {"lam": 4}}, base=c)
    assert again.robot.segments == c.robot.segments
    code, out, err = hri("config", "check", profile)
    assert code == 0, err
    code, out, err = hri("robot", "show", "--config", profile, "--json")
    assert code == 0, err
    assert '"panda_link0"' in out


def test_a_profile_without_chains_or_with_a_wrong_link_is_refused(fitted, tmp_path, hri):
    import yaml

    path, desc, fit = fitted("panda")
    bare = tmp_path / "bare.yaml"
    bare.write_text(yaml.safe_dump({"robot": {"urdf": path}}))
    code, _, err = hri("config", "check", bare)
    assert code == 2 and "robot.chains" in err and err.count("\n") == 1
    robot = profile_dict(fit, desc)
    robot["segments"]["panda_link3"]["end"] = "panda_link33"
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(yaml.safe_dump({"robot": robot}))
    code, _, err = hri("config", "check", wrong)
    assert code == 2 and "panda_link33" in err and "robot.segments.panda_link3" in err
    robot = profile_dict(fit, desc)
    robot["chains"]["arm"]["tip"] = "panda_hand_tcp"
    wrong.write_text(yaml.safe_dump({"robot": robot}))
    code, _, err = hri("config", "check", wrong)
    assert code == 2 and "panda_hand_tcp" in err


@pytest.mark.parametrize("name,tip", [("panda", "panda_grasptarget"),
                                      ("iiwa", "lbr_iiwa_link_7"), ("xarm6", "link6")])
def test_main_chain(name, tip, fitted):
    _, desc, _ = fitted(name)
    assert main_chain(desc)[1] == tip


def test_fitted_segments_move_with_their_links(fitted, bullet_robot):
    """Segment ends at a random q equal the link-frame points placed by pybullet's FK;
    the filter's SegmentPlan and the controller's link segments agree."""
    from hri_tools.control.link_repulsion import LinkSegments as ControlSegments
    from hri_tools.filtering.segments import SegmentPlan, padded_segments
    from hri_tools.geometry.transforms import invert

    path, desc, fit = fitted("panda")
    c = cfg.from_dict({"robot": profile_dict(fit, desc)})
    model = load_robot(c.robot)
    q = np.random.default_rng(5).uniform(np.maximum(model.lower, -2.5),
                                         np.minimum(model.upper, 2.5))
    segs = model.segments(q)
    sim = bullet_robot(path, model, q)
    frame = sim.frame
    T_wr = frame("panda_link1") @ invert(model.link_poses(q)["panda_link1"])
    for k, (name, seg) in enumerate(c.robot.segments.items()):
        if seg.link == model.root:
            continue
        T = invert(T_wr) @ frame(seg.link)
        expect = [T[:3, :3] @ np.array(p) + T[:3, 3] for p in (seg.offset, seg.end_offset)]
        assert segs.ends[k] == pytest.approx(np.array(expect), abs=1e-6), name
    plan = SegmentPlan(model, 0.01, None, c.robot.segments)
    ref = padded_segments(model, q, 0.01, None, c.robot.segments)
    assert plan.at(q).ends == pytest.approx(ref.ends, abs=1e-12)
    chain = model.chain("arm")
    ctl = ControlSegments(chain, c.robot.segments, 0.6, 0.05)
    ends = ctl.ends(chain.frames(q[model.chain_indices("arm")]))
    for k, name in enumerate(ctl.names):
        assert ends[k] == pytest.approx(segs.ends[list(c.robot.segments).index(name)],
                                        abs=1e-9), name
