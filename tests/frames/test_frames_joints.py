"""The model's joint order in a JointState name list (one function for filtering,
replay and calibration): every joint needed, or only some (−1 for the others), extra
names ignored, the missing ones named with the log and topic on the error."""

from __future__ import annotations

import numpy as np
import pytest

from hri_tools.frames import FramesError
from hri_tools.frames.joints import columns
from hri_tools.robot import load_robot


def test_columns_of_names() -> None:
    model = load_robot()
    names = ["gripper", *reversed(model.joint_names)]
    order = columns(names, model, path="log.mcap", topic="/joint_states")
    assert [names[i] for i in order] == list(model.joint_names)
    q = np.arange(len(names), dtype=float)
    assert q[order][0] == len(names) - 1  # the first model joint was listed last
    without = [n for n in names if n != model.joint_names[3]]
    with pytest.raises(FramesError, match=r"log.mcap: /joint_states lacks joints "
                                          + model.joint_names[3]) as err:
        columns(without, model, path="log.mcap", topic="/joint_states")
    assert err.value.path == "log.mcap" and err.value.topic == "/joint_states"


def test_optional_joints_are_minus_one() -> None:
    model = load_robot()
    absent = model.joint_names[-1]
    names = [n for n in model.joint_names if n != absent]
    cols = columns(names, model, required=model.joint_names[:3])
    assert cols[-1] == -1
    assert [names[i] for i in cols[:-1]] == list(model.joint_names[:-1])
    assert (columns([], model, required=False) == -1).all()
    with pytest.raises(FramesError, match=absent) as err:
        columns(names, model, required=[absent], why="to move the target", topic="/js")
    assert "to move the target" in str(err.value) and err.value.topic == "/js"


def test_state_at_names_when_the_caller_says(tmp_path) -> None:
    """A logged value beyond the URDF limits is refused, the error saying when (the
    caller's words; by default the stamp), not a fixed "at the start"."""
    from hri_tools.frames.joints import state_at
    from hri_tools.logs import LogReader, LogWriter

    model = load_robot()
    q = np.zeros(model.n)
    q[0] = model.upper[0] + 50.0
    path = tmp_path / "bad_joints.mcap"
    with LogWriter(path) as w:
        for t in (0, 10_000_000, 20_000_000):
            w.write_joint_state(t, list(model.joint_names), q, np.zeros(model.n))
    with LogReader(path) as r:
        with pytest.raises(FramesError, match="at frame 7 is beyond"):
            state_at(r, model, 10_000_000, 20_000_000, when="at frame 7")
        with pytest.raises(FramesError, match="at stamp 10000000 ns is beyond"):
            state_at(r, model, 10_000_000, 20_000_000)
