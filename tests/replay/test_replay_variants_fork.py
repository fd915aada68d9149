"""``--compare`` runs in forked children (``report.replay_variants``): the outputs are
the same bytes as with every run in the process, and the children do run (counted in
a fresh process, where numba's threads have not started); once they have, nothing is
forked."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from hri_tools.forked import can_fork, numba_threads_started
from hri_tools.replay.run import replay_log

ROOT = Path(__file__).resolve().parents[2]
LOG = ROOT / "fixtures" / "exp1_closed_loop.mcap"

#: A fresh process: one compare job on the first 0.6 s of exp1, its other runs forked
#: (numba's threads not started yet), then the same job again, every run in the process
#: (the first job started numba's threads: can_fork says no); the children counted.
SCRIPT = """
import json, sys
from hri_tools import forked
from hri_tools.config import Config
from hri_tools.replay import report
from hri_tools.replay.run import ReplayOptions

started = []
class Counted(forked.Forked):
    def __init__(self, *a):
        super().__init__(*a)
        started.append(self.pid)
report.Forked = Counted
counts = {}
for tag in ("forked", "here"):
    job = report.ReplayJob(sys.argv[1], sys.argv[2] + "/" + tag, Config(),
                           ReplayOptions(end=0.6), compare="methods", figures=False)
    n = len(started)
    summary = report.run_job(job)
    counts[tag] = {"children": len(started) - n, "runs": sorted(summary["runs"])}
print(json.dumps(counts))
"""


@pytest.mark.skipif(not can_fork(), reason="forks on Linux only")
def test_forked_runs_write_the_same_bytes(tmp_path: Path) -> None:
    """``--compare methods``: two of its three runs forked (the avoidance pair takes
    the same path with one), then none: the same files."""
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(LOG), str(tmp_path)],
                       capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout.splitlines()[-1])
    assert got["forked"]["children"] == 2 and got["here"]["children"] == 0
    assert got["forked"]["runs"] == got["here"]["runs"] and len(got["here"]["runs"]) == 3
    names = sorted(os.listdir(tmp_path / "here"))
    assert names == sorted(os.listdir(tmp_path / "forked")) == ["metrics.json", "replay.mcap"]
    for name in names:
        a = (tmp_path / "here" / name).read_bytes()
        b = (tmp_path / "forked" / name).read_bytes()
        assert a == b, name


def test_no_fork_once_numba_threads_run(closed_loop_log: Path) -> None:
    replay_log(closed_loop_log)  # starts numba's thread pool in this process
    assert numba_threads_started()
    assert not can_fork(numba_threads=True)
    assert can_fork() == sys.platform.startswith("linux")  # figures still may
