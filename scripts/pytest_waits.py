"""Where the test suite waits instead of working: each test's wall time against the CPU
time of its process and of its reaped children (docs/testing.md, "Measured").

Usage::

    HRI_WAITS_DIR=/tmp/waits PYTHONPATH=scripts .venv/bin/python -m pytest -q -p pytest_waits
    .venv/bin/python scripts/pytest_waits.py /tmp/waits

The first command is the whole suite with this file as a pytest plugin: each worker
writes ``DIR/waits-<worker>.json`` ((test, wall s, CPU s) per test). The second
prints each worker's wall and CPU sums and the tests that waited most (wall − CPU).
A forked command's CPU counts when its parent reaps it, so a test whose commands are
forked by a helper process that outlives it looks idle.
"""

from __future__ import annotations

import json
import os
import resource
import sys
import time
from pathlib import Path
from typing import Any

import pytest

_rows: list[tuple[str, float, float]] = []


def _cpu() -> float:
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: Any, nextitem: Any) -> Any:
    """Time each test, its setup and teardown with it."""
    t0, c0 = time.perf_counter(), _cpu()
    result = yield
    _rows.append((item.nodeid, time.perf_counter() - t0, _cpu() - c0))
    return result


def pytest_sessionfinish(session: Any) -> None:
    """Write this process's rows (a worker's, under pytest-xdist)."""
    folder = Path(os.environ.get("HRI_WAITS_DIR", "waits"))
    folder.mkdir(parents=True, exist_ok=True)
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    (folder / f"waits-{worker}.json").write_text(json.dumps(_rows))


def main(folder: str, most: int = 20) -> None:
    """Print the sums per worker and the ``most`` tests that waited longest."""
    rows: list[tuple[str, str, float, float]] = []
    for path in sorted(Path(folder).glob("waits-*.json")):
        worker = path.stem.removeprefix("waits-")
        rows += [(worker, *r) for r in json.loads(path.read_text())]
    print("| worker | tests | wall s | CPU s | waited s |\n| --- | ---: | ---: | ---: | ---: |")
    for w in sorted({r[0] for r in rows}):
        mine = [r for r in rows if r[0] == w]
        wall, cpu = sum(r[2] for r in mine), sum(r[3] for r in mine)
        print(f"| {w} | {len(mine)} | {wall:.1f} | {cpu:.1f} | {wall - cpu:.1f} |")
    print("\n| test | wall s | CPU s |\n| --- | ---: | ---: |")
    for _, name, wall, cpu in sorted(rows, key=lambda r: r[3] - r[2])[:most]:
        print(f"| {name} | {wall:.2f} | {cpu:.2f} |")


if __name__ == "__main__":
    main(sys.argv[1])
