"""hri_tools.kernel_cache: numba's cache index shared by processes saving at once."""

from __future__ import annotations

import multiprocessing as mp
import subprocess
import sys
from pathlib import Path

from numba.core.caching import IndexDataCacheFile

from hri_tools import kernel_cache

ROUNDS = 300


def _saver(root: str, who: int, barrier, locked: bool) -> None:
    if locked:
        kernel_cache.install()
    for i in range(ROUNDS):
        f = IndexDataCacheFile(f"{root}/{i}", "k", "stamp")
        barrier.wait()
        f.save(("key", who), ("data", who))


def test_two_processes_saving_at_once_keep_every_entry_and_its_own_data(tmp_path: Path):
    """Two processes add their own key to the same ROUNDS fresh indexes at the same
    moment (a barrier before each save). Without the lock about 1 in 10 indexes loses an
    entry or names the other key's data file (measured: 270 of 3000); locked, every
    index holds both keys, each naming its own data."""
    for i in range(ROUNDS):
        (tmp_path / str(i)).mkdir()
    ctx = mp.get_context("fork")
    barrier = ctx.Barrier(2)
    ps = [ctx.Process(target=_saver, args=(str(tmp_path), w, barrier, True)) for w in (0, 1)]
    for p in ps:
        p.start()
    for p in ps:
        p.join(60)
    assert [p.exitcode for p in ps] == [0, 0]
    lost = wrong = 0
    for i in range(ROUNDS):
        f = IndexDataCacheFile(str(tmp_path / str(i)), "k", "stamp")
        index = f._load_index()
        lost += len(index) != 2
        wrong += sum(f._load_data(name) != ("data", key[1]) for key, name in index.items())
    assert (lost, wrong) == (0, 0)


def test_importing_the_library_locks_the_cache_once_numba_loads():
    """In a fresh process: importing hri_tools does not import numba, and the first
    import of numba (by any module) installs the lock."""
    code = ("import sys, hri_tools; from hri_tools import kernel_cache as k; "
            "a = 'numba' in sys.modules; import numba; print(a, k.installed())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    assert out == ["False", "True"]
