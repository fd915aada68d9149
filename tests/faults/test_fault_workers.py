"""Errors raised in workers (``--jobs``, ``--dask``) come back as the same one-line
errors with the same exit codes, never as a worker's traceback."""

from __future__ import annotations

import pytest

from hri_tools.errors import CheckFailedError, InputError
from hri_tools.replay.batch import WorkerCheckFailed, WorkerInputError, run_batch
from tests.faults.conftest import digests


class OddError(InputError):
    """An error class with its own constructor: it need not pickle."""

    def __init__(self, item: int, why: str) -> None:
        super().__init__(f"item{item}.mcap: {why}")
        self.item = item


def work(x: int) -> int:
    """Module level (picklable): refuse odd items, fail a check on 4."""
    if x % 2:
        raise OddError(x, "odd")
    if x == 4:
        raise CheckFailedError(f"item{x}.mcap: check failed")
    return x * 10


def test_serial_errors_are_the_originals():
    with pytest.raises(OddError, match=r"item1\.mcap: odd"):
        run_batch(work, [2, 1])


@pytest.mark.parametrize(("items", "cls", "message"), [
    ([2, 3, 6], WorkerInputError, "item3.mcap: odd"),
    ([2, 4], WorkerCheckFailed, "item4.mcap: check failed"),
])
def test_pool_errors_come_back_as_one_line(items, cls, message):
    with pytest.raises(cls) as info:
        run_batch(work, items, jobs=2)
    assert str(info.value) == message and info.value.__cause__ is None
    assert isinstance(info.value, InputError if cls is WorkerInputError else CheckFailedError)
    assert run_batch(work, [2, 6], jobs=2) == [20, 60]


def test_dask_errors_come_back_as_one_line():
    from dask import distributed  # a hard dependency: fail, never skip

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=":0") as cluster, \
            pytest.raises(WorkerInputError, match=r"^item1\.mcap: odd$"):
        run_batch(work, [2, 1], dask_address=cluster.scheduler_address)


def test_replay_jobs_2_with_one_bad_log(tmp_path, log_copy, hri):
    """``hri replay GOOD BAD --jobs 2`` in this process (its address space bounded; the
    two jobs run in the pool's own worker processes): the bad log's error comes back
    from its worker as one line, exit 2, and no output folder is left. The pool's fork
    server, which lives as long as this process, is started first, outside the bound,
    so that no later pool of this worker inherits it."""
    assert run_batch(work, [2, 6], jobs=2) == [20, 60]
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 8)
    before = digests([bad, log_copy])
    r = hri("replay", log_copy, bad, "--jobs", "2", "--no-figures", "--end", "0.2",
            "-o", tmp_path / "out")
    r.one_line(2, "bad.mcap")
    assert digests([bad, log_copy]) == before
    assert not (tmp_path / "out" / "in").exists() and not (tmp_path / "out" / "bad").exists()
