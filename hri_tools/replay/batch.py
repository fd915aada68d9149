"""Many logs at once: a local process pool, or an existing Dask cluster.

The work function must be a module-level callable (picklable) taking one item
and returning a picklable result. Results come back in the order of the items,
whatever order the workers finish in, so a batch gives the same output serially,
with ``jobs > 1``, or on Dask. An error raised on purpose in a worker (an
:class:`~hri_tools.errors.HriError`) comes back as the same one-line error with
the same exit code, never as the worker's traceback.
"""

from __future__ import annotations

import functools
import multiprocessing
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, TypeVar

from hri_tools.errors import CheckFailedError, HriError, InputError

T = TypeVar("T")
R = TypeVar("R")


class BatchError(InputError):
    """A batch option is invalid (jobs, Dask address)."""


class WorkerInputError(InputError):
    """A worker refused its input (exit 2); the message is the worker's one line."""


class WorkerCheckFailed(CheckFailedError):  # noqa: N818 - a CheckFailedError, exit 1
    """A worker's check failed (exit 1)."""


class WorkerError(HriError):
    """A worker failed on purpose otherwise, or ran out of memory or files (exit 1)."""


@dataclass(frozen=True)
class _Failure:
    """What a worker sends back instead of raising: plain strings always pickle."""

    kind: str
    message: str


def _guarded(fn: Callable[[Any], Any], item: Any) -> Any:
    """``fn(item)``, with an error raised on purpose turned into a :class:`_Failure`."""
    try:
        return fn(item)
    except InputError as exc:
        return _Failure("input", str(exc))
    except CheckFailedError as exc:
        return _Failure("check", str(exc))
    except HriError as exc:
        return _Failure("error", str(exc))
    except (OSError, MemoryError) as exc:
        return _Failure("error", f"{type(exc).__name__}: {exc}")


def _unwrap(result: Any) -> Any:
    if isinstance(result, _Failure):
        cls = {"input": WorkerInputError, "check": WorkerCheckFailed}.get(result.kind,
                                                                          WorkerError)
        raise cls(result.message)
    return result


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
    ctx = _context(fn)
    work = functools.partial(_guarded, fn)
    with ProcessPoolExecutor(max_workers=min(jobs, total), mp_context=ctx) as pool:
        futures = {pool.submit(work, item): k for k, item in enumerate(items)}
        try:
            for done, fut in enumerate(as_completed(futures), 1):
                results[futures[fut]] = _unwrap(fut.result())
                if progress:
                    progress(done, total)
        except BaseException:
            for fut in futures:  # the first error stops the batch
                fut.cancel()
            raise
    return results


def _context(fn: Callable[[Any], Any]) -> Any:
    """The pool's processes: forked from a fresh server process that has imported
    ``fn``'s module once (``forkserver``: no thread, no pybullet client, no numba
    thread pool to inherit), so that each worker starts without the imports; off
    Linux a fresh interpreter each (``spawn``: macOS forks unsafely past its system
    frameworks, as :mod:`hri_tools.forked` says, and Windows has no fork). The server
    lives as long as this process: later pools' workers see its environment and
    limits as they were at the first pool (docs/replay.md, "Many logs")."""
    if not sys.platform.startswith("linux") or \
            "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload([fn.__module__])
    return ctx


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
        futures = client.map(functools.partial(_guarded, fn), list(items), pure=False)
        results: list[Any] = []
        for done, fut in enumerate(futures, 1):  # in item order; all run concurrently
            results.append(_unwrap(client.gather(fut)))
            if progress:
                progress(done, len(items))
        return results
    finally:
        client.close()
