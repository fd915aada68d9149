"""Batches give the same results serially, on a process pool and on Dask."""

from __future__ import annotations

import os
import sys

import pytest

from hri_tools.replay.batch import BatchError, run_batch


def work(x: int) -> tuple[int, float]:
    """A deterministic function of the item (module level: picklable)."""
    import numpy as np

    rng = np.random.default_rng(x)
    return x, float(rng.normal(size=1000).sum())


def test_serial_pool_and_order():
    items = [5, 1, 4, 2, 3]
    serial = run_batch(work, items)
    assert [r[0] for r in serial] == items
    assert run_batch(work, items, jobs=2) == serial


def parent(_: int) -> int:
    """The worker's parent process (module level: picklable)."""
    return os.getppid()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="a fork server: Linux")
def test_pool_workers_fork_from_one_server():
    """docs/replay.md, "Many logs": the workers are children of one fork server, not of
    this process (as fresh interpreters would be), and a second pool's too."""
    parents = set(run_batch(parent, [1, 2, 3], jobs=2) + run_batch(parent, [1, 2], jobs=2))
    assert len(parents) == 1 and os.getpid() not in parents


def test_progress_counts_every_item():
    seen = []
    run_batch(work, [1, 2, 3], progress=lambda d, t: seen.append((d, t)))
    assert seen == [(1, 3), (2, 3), (3, 3)]


def test_bad_jobs():
    with pytest.raises(BatchError, match="at least 1"):
        run_batch(work, [1], jobs=0)


def test_dask_local_cluster_gives_the_same_results():
    from dask import distributed  # a hard dependency: fail, never skip

    items = [3, 1, 2]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        got = run_batch(work, items, dask_address=cluster.scheduler_address)
    assert got == run_batch(work, items)


def test_dask_unreachable_address(monkeypatch):
    from dask import distributed  # a hard dependency: fail, never skip

    real = distributed.Client
    asked = []

    def quick(address, *, timeout, **kw):  # the library's connect timeout, cut to 1 s
        asked.append(timeout)
        return real(address, timeout="1s", **kw)

    monkeypatch.setattr(distributed, "Client", quick)
    with pytest.raises(BatchError, match="cannot connect"):
        run_batch(work, [1], dask_address="tcp://127.0.0.1:9")
    assert len(asked) == 1 and asked[0]  # the library gives up after a bounded wait
