"""Fault injection: helpers to run ``hri`` in-process or in a bounded subprocess and to
check the outcome (exit code, one line on stderr, inputs untouched, no final output)."""

from __future__ import annotations

import contextlib
import hashlib
import resource
import subprocess
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"
#: The entry point as the console script runs it (common.run over the click group).
RUNNER = "import sys; from cli.common import run; from cli.main import hri; sys.exit(run(hri))"
#: Address-space cap of a bounded subprocess: imports (numba, pybullet) plus headroom.
MEMORY_CAP = 3 * 1024**3


class Outcome:
    """Exit code and captured streams of one ``hri`` invocation."""

    def __init__(self, code: int, out: str, err: str) -> None:
        self.code, self.out, self.err = code, out, err

    def one_line(self, code: int, *needles: str) -> str:
        """Assert the exit code and a single ``hri: ...`` line on stderr holding
        every needle; return the line."""
        lines = [ln for ln in self.err.splitlines() if ln.strip()]
        assert self.code == code, (self.code, self.err)
        assert "Traceback" not in self.err, self.err
        assert len(lines) == 1, self.err
        assert lines[0].startswith("hri: "), lines[0]
        for n in needles:
            assert str(n) in lines[0], (n, lines[0])
        return lines[0]


#: Address space an in-process call may add to the test process (bytes).
IN_PROCESS_HEADROOM = 2 * 1024**3


def _address_space() -> int:
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize in /proc/self/status")  # pragma: no cover


@contextlib.contextmanager
def bounded_memory(headroom: int = IN_PROCESS_HEADROOM) -> Iterator[None]:
    """Cap this process's address space at its current size plus ``headroom`` for the
    block (the soft limit; restored afterwards)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    cap = _address_space() + headroom
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@pytest.fixture()
def hri(capsys):
    """Run ``hri ARGS`` in-process (as the console script would), its address space
    bounded (:func:`bounded_memory`) → :class:`Outcome`."""
    from cli.common import run
    from cli.main import hri as group

    def call(*args: object) -> Outcome:
        capsys.readouterr()
        with bounded_memory():
            code = run(group, [str(a) for a in args])
        cap = capsys.readouterr()
        return Outcome(code, cap.out, cap.err)

    return call


def _limit() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def hri_bounded(*args: object, cwd: Path | None = None, timeout: float = 120) -> Outcome:
    """Run ``hri ARGS`` in a subprocess whose address space is capped at MEMORY_CAP:
    a value that asks for unbounded memory fails there instead of swapping."""
    r = subprocess.run([sys.executable, "-c", RUNNER, *map(str, args)], capture_output=True,
                       text=True, timeout=timeout, preexec_fn=_limit, cwd=cwd or ROOT)
    return Outcome(r.returncode, r.stdout, r.stderr)


def digests(paths: Iterable[Path]) -> dict[Path, str]:
    """SHA-256 of each file (to assert inputs are byte-identical afterwards)."""
    return {Path(p): hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths}


def listing(folder: Path) -> list[str]:
    """Every path under ``folder``, relative, sorted (hidden temporaries included)."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.fixture()
def log_copy(tmp_path) -> Path:
    """A copy of a bundled log (inputs are never the committed fixtures themselves)."""
    dst = tmp_path / "in.mcap"
    dst.write_bytes((FIXTURES / "static_obstacles.mcap").read_bytes())
    return dst
