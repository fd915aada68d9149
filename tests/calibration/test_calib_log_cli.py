"""``hri calibrate LOG``: the fixture calibration log against its ground truth, wrong
detections, outputs, and bad logs (one line, exit code 2)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest
from calib_logs import FIXTURE, derive, detections_log, image_stamps

from cli import common
from cli.main import hri
from hri_tools.calibration import load_extrinsics
from hri_tools.logs import schemas as sch

S = 1_000_000_000


def call(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    """Run the CLI in-process through the same error mapping as the console script."""
    monkeypatch.setattr(sys, "argv", ["hri", *args])
    code = common.run(hri)
    out = capsys.readouterr()
    return code, out.out, out.err


#: the fixture run and the saved-observations run read the fixture alike, the detections
#: log is read with and without --json (tests/calibration/conftest.py)
pytestmark = pytest.mark.usefixtures("each_log_read_once")


@pytest.fixture(scope="module")
def fixture_json(tmp_path_factory):
    """``hri calibrate fixtures/calibration.mcap --json -o ... --plot ...`` (run once)."""
    d = tmp_path_factory.mktemp("fixture_run")
    mp = pytest.MonkeyPatch()
    mp.setattr(sys, "argv", ["hri", "calibrate", str(FIXTURE), "--json", "-o",
                             str(d / "ext.yaml"), "--plot", str(d / "res.png")])
    import io
    from contextlib import redirect_stdout
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = common.run(hri)
    mp.undo()
    assert code == 0
    return json.loads(buf.getvalue()), d


def _row(d, model, solver):
    return next(r for r in d["ground_truth"]["comparison"]
                if r["model"] == model and r["solver"] == solver)


def test_fixture_default_within_5mm_and_03deg(fixture_json):
    d, _ = fixture_json
    assert d["solver"] == "robust" and d["log"]["depth_from"] == "depth"
    gt = d["ground_truth"]
    assert gt["position_error_mm"] <= 5.0 and gt["rotation_error_deg"] <= 0.3
    assert _row(d, "depth", "robust")["position_error_mm"] == gt["position_error_mm"]
    # the area models' errors are reported beside it, for every solver
    for model in ("area-exact", "area-printed"):
        for solver in ("robust", "closed-form", "newton"):
            r = _row(d, model, solver)
            assert np.isfinite(r["position_error_mm"]) and np.isfinite(r["rotation_error_deg"])
    assert len(d["T_bc"]["sigma_position_mm"]) == 3
    assert d["log"]["T_cd"]["source"] == "/tf_static"
    assert d["log"]["ground_truth"]["source"] == sch.GT_RGB_CAMERA_POSE_TOPIC


def test_fixture_outputs(fixture_json):
    d, out = fixture_json
    ext = load_extrinsics(out / "ext.yaml")
    assert np.allclose(ext.T_bc[:3, 3], d["T_bc"]["translation"])
    truth = np.array(d["log"]["ground_truth"]["T_bc"]["matrix"])
    assert np.linalg.norm(ext.T_bd[:3, 3] - (truth @ np.array(d["log"]["T_cd"]["matrix"]))[:3, 3]
                          ) <= 0.005
    assert (out / "res.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(d["residuals_mm"]) == d["log"]["usable"] == d["n_observations"]


def test_fixture_table_and_area_model(monkeypatch, capsys):
    code, out, _ = call(monkeypatch, capsys, "calibrate", str(FIXTURE), "--depth-from", "area")
    assert code == 0
    assert "Against the log's ground truth" in out and "area exact" in out
    assert "robust ◀" in out and f"{len(image_stamps())} RGB frames" in out


def test_saved_observations_reproduce_the_estimate(monkeypatch, capsys, tmp_path):
    """The default (robust) solver too: the file keeps each observation's covariance,
    the weights and the rejection threshold it solved with."""
    csv = tmp_path / "obs.csv"
    code, out, _ = call(monkeypatch, capsys, "calibrate", str(FIXTURE),
                        "--save-observations", str(csv), "--json")
    assert code == 0
    a = json.loads(out)
    assert "cov_zz_c" in csv.read_text().splitlines()[0]
    code, out, _ = call(monkeypatch, capsys, "calibrate", "--observations", str(csv),
                        "--json")
    assert code == 0
    b = json.loads(out)
    assert np.allclose(a["T_bc"]["matrix"], b["T_bc"]["matrix"], rtol=0, atol=1e-9)
    assert a["rejected"] == b["rejected"]


def test_wrong_detections_robust_within_1cm(monkeypatch, capsys, tmp_path):
    """20% of the frames show the target as seen at another pose (RGB and depth of a
    frame ≥ 1.5 s away): detection and depth fit pass, the observations are wrong."""
    stamps = image_stamps()
    rng = np.random.default_rng(7)
    bad = rng.choice(len(stamps), size=round(0.2 * len(stamps)), replace=False)
    swap = {}
    for i in bad:
        far = np.nonzero(np.abs(stamps - stamps[i]) >= 1.5 * S)[0]
        swap[int(stamps[i])] = int(stamps[rng.choice(far)])
    path = derive(tmp_path / "wrong.mcap", swap=swap)
    code, out, err = call(monkeypatch, capsys, "calibrate", str(path), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["log"]["usable"] == len(stamps)
    gt = d["ground_truth"]
    assert gt["position_error_mm"] <= 10.0 and gt["rotation_error_deg"] <= 0.5
    rejected = {round(float(x[:-1]) * 1e9 / 1e6) for x in d["rejected"]}
    wrong = {round(s / 1e6) for s in swap}
    assert len(wrong & rejected) >= 0.9 * len(wrong)
    for solver in ("closed-form", "newton"):  # reported beside it, and far off
        assert _row(d, "depth", solver)["position_error_mm"] > 20.0


def test_detections_log(monkeypatch, capsys, tmp_path):
    """A log with /calibration/target detections (positions, some without an area), 20%
    wrong: the robust solver stays within 1 cm / 0.5°, the least-squares ones do not."""
    path, n_invalid, n_wrong, _ = detections_log(tmp_path, wrong_fraction=0.2)
    code, out, err = call(monkeypatch, capsys, "calibrate", str(path), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["log"]["kind"] == "detections" and d["log"]["depth_from"] == "position"
    assert d["log"]["rejected"] == {"occluded": n_invalid}
    assert d["n_observations"] - d["n_inliers"] >= 0.9 * n_wrong
    gt = d["ground_truth"]
    assert gt["position_error_mm"] <= 10.0 and gt["rotation_error_deg"] <= 0.5
    # some detections have no area: the area models are not compared
    assert {r["model"] for r in gt["comparison"]} == {"position"}
    assert _row(d, "position", "closed-form")["position_error_mm"] > 20.0
    code, out, _ = call(monkeypatch, capsys, "calibrate", str(path))
    assert code == 0 and "logged detections" in out and "logged" in out


def _grey(stamp: int, rgb: np.ndarray) -> np.ndarray:
    g = rgb.mean(axis=2, keepdims=True).astype(np.uint8)
    return np.repeat(g, 3, axis=2)


def _first_second(topic: str, stamp: int) -> bool:
    """Images of the first second only (30 of 271: a log refused for what every frame
    lacks is refused as well on fewer frames)."""
    return stamp < S


# the calibration scenario holds its first pose for 0.3 s, moves for 0.4 s, then pauses
# 0.3 s at the second pose (hri_tools/sim/scenarios/calibration.yaml)
BAD = {
    "few": (dict(keep_image=lambda t, s: s <= image_stamps()[1]), "2 usable observation(s)"),
    "coincident": (dict(keep_image=lambda t, s: s <= 0.3 * S), "condition number inf"),
    "nearly_collinear": (dict(keep_image=lambda t, s: s <= 0.3 * S or 0.7 * S <= s <= 1.0 * S),
                         "nearly collinear (condition number"),
    "no_rgb": (dict(drop=(sch.RGB_TOPIC, sch.RGB_INFO_TOPIC)), "no RGB topic"),
    "never_detected": (dict(edit_rgb=_grey, keep_image=_first_second), "never detected"),
    "joints_off_stamps": (dict(joint_shift_ns=20 * S, keep_image=_first_second),
                          "no joint state on /joint_states"),
    "no_joints": (dict(drop=(sch.JOINT_STATES_TOPIC,), keep_image=_first_second),
                  "no topic /joint_states"),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_logs_one_line_exit_2(monkeypatch, capsys, tmp_path, kind):
    changes, match = BAD[kind]
    path = derive(tmp_path / f"{kind}.mcap", **changes)
    code, _, err = call(monkeypatch, capsys, "calibrate", str(path))
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert match in lines[0] and str(path) in lines[0] and "Traceback" not in err
