"""``hri_tools/forked.py``: a child's value or exception comes back through its pipe; an
interrupt while waiting leaves the child to :func:`end_all` (ended and reaped, its pipe
closed once); a child is waited for once."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import pytest

from hri_tools.errors import InputError
from hri_tools.forked import ChildError, Forked, can_fork, end_all

pytestmark = pytest.mark.skipif(not can_fork(), reason="forks on Linux only")


def _value(n: int) -> np.ndarray:
    return np.arange(n, dtype=float) * 0.5


def _fails() -> None:
    raise InputError("bad input in the child")


def _sleeps() -> None:
    time.sleep(60)


def test_the_value_comes_back_once() -> None:
    child = Forked(_value, 100_000)  # 800 kB: more than a pipe holds
    np.testing.assert_array_equal(child.result(), _value(100_000))
    with pytest.raises(ChildError, match="already waited for"):
        child.result()
    with pytest.raises(ChildProcessError):
        os.waitpid(child.pid, os.WNOHANG)  # reaped


def test_the_exception_comes_back_as_is() -> None:
    with pytest.raises(InputError, match=r"^bad input in the child$"):
        Forked(_fails).result()


def test_an_interrupt_while_waiting_leaves_the_child_to_end_all() -> None:
    child = Forked(_sleeps)

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 0.2)
    try:
        with pytest.raises(KeyboardInterrupt):
            child.result()
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    t0 = time.monotonic()
    end_all([child])  # SIGTERM: the child unwinds at once; its pipe is not closed twice
    assert time.monotonic() - t0 < 4
    with pytest.raises(ChildProcessError):
        os.waitpid(child.pid, os.WNOHANG)
    end_all([child])  # again: nothing left to do


def test_the_child_ignores_ctrl_c() -> None:
    child = Forked(_value, 3)
    os.kill(child.pid, signal.SIGINT)
    np.testing.assert_array_equal(child.result(), _value(3))


def _ended(pid: int) -> bool:
    """Whether process ``pid`` has ended: gone, or a zombie (ended, not yet reaped by
    the process that adopted it: here PID 1 reaps orphans up to 2 s later)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone (before or while reading)
        return True


def test_a_child_ends_when_its_caller_is_killed(tmp_path) -> None:
    """The caller killed outright (SIGKILL: no handler runs): its child gets SIGTERM
    (it would sleep a minute otherwise; no pipe of this test is left open to it)."""
    import subprocess
    import sys

    pid_file = tmp_path / "pid"
    script = ("import os, signal, sys, time\n"
              "from hri_tools.forked import Forked\n"
              "child = Forked(time.sleep, 60)\n"
              f"open({str(pid_file)!r}, 'w').write(str(child.pid))\n"
              "os.kill(os.getpid(), signal.SIGKILL)\n")
    r = subprocess.run([sys.executable, "-c", script], stdin=subprocess.DEVNULL,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)
    assert r.returncode == -signal.SIGKILL
    pid = int(pid_file.read_text())
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        if _ended(pid):
            break
        time.sleep(0.02)
    else:
        os.kill(pid, signal.SIGKILL)
        raise AssertionError(f"the child {pid} outlived its caller")
