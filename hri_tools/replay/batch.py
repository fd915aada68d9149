"""Many logs at once: a local process pool, or an existing Dask cluster.

The work function must be a module-level callable (picklable) taking one item
and returning a picklable result. Results come back in the order of the items,
whatever order the workers finish in, so a batch gives the same output serially,
with ``jobs > 1``, or on Dask.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, TypeVar

from hri_tools.errors import InputError

T = TypeVar("T")
R = TypeVar("R")


class BatchError(InputError):
    """A batch option is invalid (jobs, Dask address)."""


def run_batch(fn: Callable[[T], R], items: Sequence[T], *, jobs: int = 1,
              dask_address: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[R]:
    """``[fn(item) for item in items]``, serially, on ``jobs`` processes, or on Dask.

    ``progress(done, total)`` is called after each item completes.
    """
    total = len(items)
    if jobs < 1:
        raise BatchError(f"--jobs must be at least 1, got {jobs}")
    if dask_address is not None:
        return _run_dask(fn, items, dask_address, progress)
    if jobs == 1 or total <= 1:
        out = []
        for k, item in enumerate(items, 1):
            out.append(fn(item))
            if progress:
                progress(k, total)
        return out
    results: list[Any] = [None] * total
    ctx = multiprocessing.get_context("spawn")  # pybullet and numba prefer fresh processes
    with ProcessPoolExecutor(max_workers=min(jobs, total), mp_context=ctx) as pool:
        futures = {pool.submit(fn, item): k for k, item in enumerate(items)}
        for done, fut in enumerate(as_completed(futures), 1):
            results[futures[fut]] = fut.result()
            if progress:
                progress(done, total)
    return results


def _run_dask(fn: Callable[[T], R], items: Sequence[T], address: str,
              progress: Callable[[int, int], None] | None) -> list[R]:
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - dask is a dependency
        raise BatchError("--dask needs the 'distributed' package") from None
    try:
        client = Client(address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise BatchError(f"--dask {address}: cannot connect: {exc}") from None
    try:
        futures = client.map(fn, list(items), pure=False)
        results: list[Any] = []
        for done, fut in enumerate(futures, 1):  # in item order; all run concurrently
            results.append(client.gather(fut))
            if progress:
                progress(done, len(items))
        return results
    finally:
        client.close()
