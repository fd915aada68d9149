"""``hri calibrate LOG`` with a depth camera whose lens leaves pixels without a ray
(cli/calibrate.py): the same one-line note on stderr as ``hri filter`` and ``hri
replay`` print, also among ``--json``'s ``log.warnings``, when the target's depth is
read from the depth image; none when it is not (``--depth-from area``)."""

from __future__ import annotations

import json

import pytest
from calib_logs import FIXTURE, derive, image_stamps

from hri_tools.geometry import DistortedCamera, lens_note
from hri_tools.logs import LogReader
from hri_tools.logs import schemas as sch
from hri_tools.logs.images import camera_model

#: plumb_bob with k3 only: within 1.1 % of a pinhole at r = 0.5, it folds at r = 0.767
#: (distorted r 0.657), inside the fixture's 320 × 240 corners (r 0.695)
FOLD_CORNERS_D = (0.0, 0.0, 0.0, 0.0, -0.7)
#: the folding log is read alike with and without --json (tests/calibration/conftest.py)
pytestmark = pytest.mark.usefixtures("each_log_read_once")


@pytest.fixture(scope="module")
def folding_log(tmp_path_factory):
    """Every fourth frame of the calibration fixture, its depth CameraInfo with
    :data:`FOLD_CORNERS_D`; and the note the library gives for that camera."""
    with LogReader(FIXTURE) as r:
        info = next(r.decode(i, m) for i, m in r.messages([sch.DEPTH_INFO_TOPIC]))
    pin = camera_model(info, sch.DEPTH_INFO_TOPIC).camera
    lens = DistortedCamera(pin.width, pin.height, pin.fx, pin.fy, pin.cx, pin.cy,
                           "plumb_bob", FOLD_CORNERS_D)
    assert 0 < lens.n_invalid_rays < pin.width * pin.height // 50  # corners only
    kept = set(image_stamps()[::4].tolist())

    def extra(w):
        w.write_camera_info(info.stamp_ns, lens, info.frame_id, sch.DEPTH_INFO_TOPIC)

    path = derive(tmp_path_factory.mktemp("lens") / "folding.mcap",
                  drop=[sch.DEPTH_INFO_TOPIC], keep_image=lambda _t, s: s in kept,
                  extra=extra)
    return path, lens_note(lens, sch.DEPTH_TOPIC)


def test_depth_read_through_a_folding_lens_is_noted(hri_cli, folding_log):
    path, note = folding_log
    assert note is not None and "have no ray" in note
    code, out, err = hri_cli("calibrate", path, "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["log"]["depth_from"] == "depth"
    assert [ln for ln in err.splitlines() if "no ray" in ln] == [
        f"hri: warning: {path}: {note}"]
    assert note in d["log"]["warnings"]
    code, out, err = hri_cli("calibrate", path)  # the tables: the same line on stderr
    assert code == 0 and f"hri: warning: {path}: {note}" in err.splitlines(), err
    assert "no ray" not in out


def test_no_note_when_the_depth_image_is_not_read(hri_cli, folding_log):
    path, _ = folding_log
    code, out, err = hri_cli("calibrate", path, "--depth-from", "area", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["log"]["depth_from"] == "area"
    assert "no ray" not in err and not any("no ray" in w for w in d["log"]["warnings"])
