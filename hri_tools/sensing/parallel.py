"""How many threads the compiled kernels use.

The kernels are compiled with numba's ``parallel=True`` and split image rows over
threads. On a machine whose cores are busy with other work, a parallel region waits
for its slowest thread to be scheduled, which can cost milliseconds per call; one
thread is the robust default, more is an explicit choice.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numba

DEFAULT_THREADS = 1


def resolve_threads(threads: int | None) -> int:
    """``threads`` clipped to [1, numba's maximum]; None → :data:`DEFAULT_THREADS`."""
    n = DEFAULT_THREADS if threads is None else int(threads)
    return max(1, min(n, numba.config.NUMBA_NUM_THREADS))


@contextlib.contextmanager
def kernel_threads(threads: int | None) -> Iterator[int]:
    """Run the enclosed kernel calls on ``threads`` threads, then restore the setting."""
    n = resolve_threads(threads)
    before = numba.get_num_threads()
    if n == before:
        yield n
        return
    numba.set_num_threads(n)
    try:
        yield n
    finally:
        numba.set_num_threads(before)
