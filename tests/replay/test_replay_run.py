"""Replays: exact reproduction of closed-loop recordings, determinism, batches,
and bad input."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap_copy import copy_log

from hri_tools.config import Config
from hri_tools.logs import LogReader
from hri_tools.replay.report import ReplayJob, run_job, run_many
from hri_tools.replay.run import ReplayError, ReplayOptions, replay_log

HRI = [sys.executable, "-m", "cli.main"]


def test_replay_reproduces_the_closed_loop_recording(closed_loop_log):
    run = replay_log(closed_loop_log)
    traj = LogReader(closed_loop_log).joint_states()
    n = len(run.q)
    assert n == len(traj.stamps_ns) - 1  # every cycle the recorder commanded
    assert np.abs(traj.position[:n] - run.q).max() <= 1e-9
    assert len(run.frames.t) == 45 and not run.skipped
    assert run.extrinsics.startswith("tf_static")


def test_other_gains_change_the_trajectory(closed_loop_log):
    base = replay_log(closed_loop_log, options=ReplayOptions(task="circle"))
    cfg = dataclasses.replace(Config(), controller=dataclasses.replace(
        Config().controller, k_p=10.0))
    other = replay_log(closed_loop_log, cfg, ReplayOptions(task="circle"))
    assert np.abs(base.q - other.q).max() > 1e-5  # identical runs would differ by 0


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def outputs(closed_loop_log, tmp_path_factory) -> list[Path]:
    """Two output folders of the same default job (figures and replay.mcap), built
    once for the tests that only read them."""
    outs = []
    for k in range(2):
        d = tmp_path_factory.mktemp(f"run{k}")
        run_job(ReplayJob(str(closed_loop_log), str(d), Config(), ReplayOptions()))
        outs.append(d)
    return outs


def test_outputs_are_byte_identical(outputs):
    first, second = outputs
    for name in ("metrics.json", "replay.mcap", "distances.png", "errors.png"):
        assert _digest(first / name) == _digest(second / name), name
    m = json.loads((first / "metrics.json").read_text())
    assert m["config_digest"] == Config().digest()
    assert m["versions"]["hri"]
    meta = LogReader(first / "replay.mcap").hri_metadata
    assert meta["config_digest"] == Config().digest()
    assert json.loads(meta["versions"]) == m["versions"]


def test_replay_mcap_has_the_replayed_robot_and_clouds(outputs):
    """The default job's replay.mcap (the first of :func:`outputs`)."""
    r = LogReader(outputs[0] / "replay.mcap")
    for topic in ("/joint_states", "/tf", "/tf_static", "/replay/obstacles", "/replay/removed",
                  "/replay/ee_path", "/replay/ee_pose", "/replay/reference_pose"):
        assert topic in r.topics, topic
    removed = list(r.pointclouds("/replay/removed"))
    assert len(removed) == 45 and all(len(c.points) > 100 for c in removed)


def test_jobs_and_dask_give_the_serial_results(closed_loop_log, circle_log, tmp_path):
    def jobs(tag):
        return [ReplayJob(str(p), str(tmp_path / tag / p.stem), Config(), ReplayOptions(),
                          figures=False) for p in (closed_loop_log, circle_log)]

    serial = run_many(jobs("serial"))
    pooled = run_many(jobs("pool"), n_jobs=2)
    from dask import distributed  # a hard dependency: fail, never skip

    # one worker process (the pool above already runs two): both jobs cross to it
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        dasked = run_many(jobs("dask"), dask_address=cluster.scheduler_address)
    for tag in ("pool", "dask"):
        for p in (closed_loop_log, circle_log):
            a = (tmp_path / "serial" / p.stem / "metrics.json").read_bytes()
            b = (tmp_path / tag / p.stem / "metrics.json").read_bytes()
            assert a == b, (tag, p.name)
    assert [r["runs"] for r in serial] == [r["runs"] for r in pooled] == \
        [r["runs"] for r in dasked]


@pytest.mark.parametrize(("drop", "message"), [
    ({"/camera/depth/image_raw", "/camera/depth/camera_info"}, "no /camera/depth/image_raw"),
    ({"/joint_states"}, "no /joint_states"),
    ({"/tf_static", "/ground_truth/camera_pose"}, "no extrinsics"),
])
def test_bad_logs_one_line_exit_2(closed_loop_log, tmp_path, drop, message, in_process):
    bad = copy_log(closed_loop_log, tmp_path / "bad.mcap", drop=drop)
    r = in_process("replay", str(bad), "-o", str(tmp_path / "out"))
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    """The real console script (one test; the others run in-process)."""
    return subprocess.run([*HRI, *args], capture_output=True, text=True, timeout=300)


@pytest.fixture()
def in_process(hri_cli):
    """``hri ARGS`` in-process through the real error mapping, as a CompletedProcess."""

    def call(*args: str) -> subprocess.CompletedProcess[str]:
        code, out, err = hri_cli(*args)
        return subprocess.CompletedProcess(list(args), code, out, err)

    return call


@pytest.mark.parametrize(("args", "message"), [
    (["--task", "spiral"], "--task"),
    (["--method", "boxes"], "--method"),
])
def test_unknown_method_or_task(closed_loop_log, tmp_path, args, message, in_process):
    r = in_process("replay", str(closed_loop_log), "-o", str(tmp_path), *args)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_truncated_log_replays_what_is_readable(closed_loop_log, tmp_path, in_process):
    data = closed_loop_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) * 2 // 3])
    r = in_process("replay", str(cut), "-o", str(tmp_path / "out"), "--no-figures", "--json")
    assert r.returncode == 1, r.stderr
    assert "readable messages" in r.stderr and "Traceback" not in r.stderr
    out = json.loads(r.stdout)["results"][0]
    assert 0 < out["replayed_s"] < 1.5
    assert (tmp_path / "out" / "metrics.json").is_file()


def test_missing_log_file(tmp_path):
    r = run_cli("replay", str(tmp_path / "nope.mcap"))
    assert r.returncode == 2 and "no such file" in r.stderr


def test_option_errors_in_the_library(closed_loop_log):
    with pytest.raises(ReplayError, match="--task"):
        replay_log(closed_loop_log, options=ReplayOptions(task="spiral"))
    with pytest.raises(ReplayError, match="empty time range"):
        replay_log(closed_loop_log, options=ReplayOptions(start=1.0, end=0.5))
