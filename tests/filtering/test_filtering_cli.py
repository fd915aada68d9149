"""``hri filter``: one method, outputs, --compare, and bad input (exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from hri_tools.calibration import Extrinsics as CalExtrinsics
from hri_tools.calibration import save_extrinsics, t_cd_from_offset
from hri_tools.config import Config
from hri_tools.filtering import RobotFilter
from hri_tools.filtering import labels as lab
from hri_tools.filtering.export import LABELS_TOPIC, OBSTACLES_TOPIC, ROBOT_TOPIC
from hri_tools.frames import log_extrinsics, log_frames
from hri_tools.logs import LogReader, schemas

ROOT = Path(__file__).resolve().parents[2]
# the scripted recordings, which carry ground-truth labels (the closed-loop
# fixtures exp*_closed_loop.mcap do not, to stay small)
FIXTURES = sorted(p for p in (ROOT / "fixtures").glob("*.mcap")
                  if not p.stem.endswith("_closed_loop"))
assert FIXTURES, f"no fixture logs in {ROOT / 'fixtures'}"  # a hard dependency: fail, never skip


@pytest.fixture(scope="module")
def log(tmp_path_factory, small_log) -> Path:
    return small_log(tmp_path_factory.mktemp("f") / "small.mcap", FIXTURES[0], n=4)


def test_filter_json_summary(hri_cli, log: Path) -> None:
    code, out, err = hri_cli("filter", str(log), "--method", "ellipsoids", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["method"] == "ellipsoids" and d["filtered"] == 4 and d["skipped"] == 0
    assert d["extrinsics"]["source"] == "tf_static"
    assert sum(d["pixels"].values()) == 4 * 320 * 240
    assert d["accuracy"]["recall"] >= 0.99
    assert d["ms_per_frame"]["median"] > 0


def test_filter_writes_an_mcap_with_clouds_and_labels(hri_cli, log: Path, tmp_path: Path,
                                                      robot) -> None:
    out = tmp_path / "out.mcap"
    code, _, err = hri_cli("filter", str(log), "-o", str(out), "--json")
    assert code == 0, err
    with LogReader(out) as r:
        for t in (LABELS_TOPIC, OBSTACLES_TOPIC, ROBOT_TOPIC, schemas.DEPTH_TOPIC,
                  schemas.DEPTH_INFO_TOPIC, schemas.TF_TOPIC):
            assert r.topics[t].count == 4, t
        labels = [np.array(f.array) for f in r.images(LABELS_TOPIC)]
        kept = [len(c.points) for c in r.pointclouds(OBSTACLES_TOPIC)]
        robot_clouds = list(r.pointclouds(ROBOT_TOPIC))
    with LogReader(log) as r:
        cam = r.image_camera().camera
        f = RobotFilter.from_config(robot, Config())  # what the CLI runs by default
        for k, fr in enumerate(log_frames(r, robot, log_extrinsics(r))):
            expected = f(fr.depth, cam, fr.T_bd, fr.q).labels
            np.testing.assert_array_equal(labels[k], expected)
            assert kept[k] == int((expected == lab.KEPT).sum())
            codes = robot_clouds[k].fields["link"]
            np.testing.assert_array_equal(np.sort(codes), np.sort(expected[
                lab.robot_mask(expected)].astype(np.float32)))


def test_filter_writes_a_ply(hri_cli, log: Path, tmp_path: Path) -> None:
    import open3d as o3d

    out = tmp_path / "frame.ply"
    code, _, err = hri_cli("filter", str(log), "-o", str(out), "--frame", "1", "--json")
    assert code == 0, err
    pcd = o3d.io.read_point_cloud(str(out))
    d = json.loads(hri_cli("filter", str(log), "--json", "--max-frames", "2")[1])
    assert len(pcd.points) > 1000 and pcd.has_colors()
    assert len(pcd.points) < d["pixels"]["robot"] + d["pixels"]["kept"] + \
        d["pixels"]["out_of_reach"]


def test_compare_json_and_plot(hri_cli, log: Path, tmp_path: Path) -> None:
    png = tmp_path / "cmp.png"
    code, out, err = hri_cli("filter", str(log), "--compare", "--json", "--plot", str(png),
                          "--brute-frames", "2")
    assert code == 0, err
    d = json.loads(out)
    rows = {r["method"]: r for r in d["methods"]}
    assert set(rows) == {"spheres", "cylinders", "ellipsoids"}
    for r in rows.values():
        assert r["identical_to_brute"] and r["brute_frames"] == 2
        assert r["frames"] == 4 and r["removal_ms"] > 0 and r["speedup"] > 1
        assert 0 <= r["false_removal_rate_near"] <= 1
    assert rows["spheres"]["recall"] >= 0.99
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, _ = hri_cli("filter", str(log), "--compare")
    assert code == 0 and "spheres" in out and "cylinders" in out


def test_shapes_plot(hri_cli, log: Path, tmp_path: Path) -> None:
    png = tmp_path / "shapes.png"
    code, _, err = hri_cli("filter", str(log), "--plot", str(png), "--max-frames", "1")
    assert code == 0, err
    assert png.stat().st_size > 10_000


def test_extrinsics_file_and_missing_extrinsics(hri_cli, tmp_path: Path, small_log) -> None:
    bare = small_log(tmp_path / "bare.mcap", FIXTURES[0], n=2, tf_static=False,
                     ground_truth=False)
    code, out, err = hri_cli("filter", str(bare))
    assert code == 2 and "no extrinsics" in err and len(err.strip().splitlines()) == 1
    with LogReader(FIXTURES[0]) as r:
        T_bd = log_extrinsics(r).T_bd
    T_cd = t_cd_from_offset()
    path = save_extrinsics(tmp_path / "ext.yaml",
                           CalExtrinsics(T_bd @ np.linalg.inv(T_cd), T_cd))
    code, out, err = hri_cli("filter", str(bare), "--extrinsics", str(path), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["extrinsics"]["source"] == "file" and d["filtered"] == 2


def test_skipped_frames_are_counted(hri_cli, tmp_path: Path, small_log) -> None:
    with LogReader(FIXTURES[0]) as r:
        stamps = [f.stamp_ns for f in r.images(schemas.DEPTH_TOPIC)][:5]
    gapped = small_log(tmp_path / "gap.mcap", FIXTURES[0], n=5,
                       joint_gap=(stamps[2] - 40_000_000, stamps[2] + 40_000_000))
    code, out, err = hri_cli("filter", str(gapped), "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["skipped"] >= 1 and d["filtered"] + d["skipped"] == 5
    assert all(k.startswith("joint state") for k in d["skipped_reasons"])
    code, out, _ = hri_cli("filter", str(gapped))
    assert "skipped" in out


@pytest.mark.parametrize("args,needle", [
    (["--compare", "--method", "spheres"], "--compare"),
    (["-o", "out.txt"], ".mcap, .ply or .pcd"),
    (["--frame", "99", "-o", "x.ply"], "frame 99"),
])
def test_bad_arguments_exit_2(hri_cli, log: Path, tmp_path: Path, args: list[str],
                              needle: str) -> None:
    args = [str(tmp_path / a) if a.endswith((".txt", ".ply")) else a for a in args]
    code, _, err = hri_cli("filter", str(log), *args)
    assert code == 2 and needle in err


def test_missing_log_exit_2(hri_cli, tmp_path: Path) -> None:
    code, _, err = hri_cli("filter", str(tmp_path / "nope.mcap"))
    assert code == 2 and "nope.mcap" in err
