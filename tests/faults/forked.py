"""Commands in processes of their own without each paying the start-up: a parent
process imports the console script's code (``cli``) and the library parts of
``record``, ``filter`` and ``replay`` once, then forks one child per command. The
child runs the console script's own path (``sys.exit(run(hri))`` on its ``sys.argv``)
with its own stdout and stderr (files), so it gets its own signals, exit status and
interpreter shut-down, as a process started from the shell does; only the imports
are done already: no kernel is loaded, no pybullet connection, numba thread pool or
file opened before the fork (numpy's BLAS threads are re-made in the child by its
fork handlers).

A test signals the child by its pid and reads its exit status and stderr."""

from __future__ import annotations

import contextlib
import json
import os
import select
import subprocess
import sys
from pathlib import Path

#: The parent: imports, then one JSON line in per command (argv, stdout and stderr
#: paths), two lines out: the child's pid, then its exit status
#: (``os.waitstatus_to_exitcode``: the code, or minus the signal that ended it).
PARENT = r"""
import importlib, json, os, sys
from cli.common import run
from cli.main import COMMANDS, hri
for name in ("record", "filter", "replay"):
    importlib.import_module(COMMANDS[name].module)
import hri_tools.filtering.logrun, hri_tools.replay.report, hri_tools.replay.run
import hri_tools.sim.record
print("ready", flush=True)
for line in sys.stdin:
    req = json.loads(line)
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        for fd, path in ((1, req["out"]), (2, req["err"])):
            f = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(f, fd)
            os.close(f)
        os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
        sys.argv = ["hri", *req["argv"]]
        sys.exit(run(hri))  # the console script's path; SystemExit leaves the loop
    print(json.dumps({"pid": pid}), flush=True)
    _, status = os.waitpid(pid, 0)
    print(json.dumps({"status": os.waitstatus_to_exitcode(status)}), flush=True)
"""


class Forker:
    """The parent process (:data:`PARENT`), started in ``cwd``."""

    def __init__(self, cwd: Path) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", PARENT], cwd=cwd, text=True,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.pending = False  # a child started and not waited for (a test failed between)
        assert self._line(300) == "ready"

    def _line(self, timeout: float) -> str:
        assert self.proc.stdout is not None
        ready, _, _ = select.select([self.proc.stdout], [], [], timeout)
        assert ready, f"no answer from the parent within {timeout} s"
        line = self.proc.stdout.readline()
        assert line, f"the parent ended (exit {self.proc.wait()})"
        return line.strip()

    def start(self, argv: list[str], out: Path, err: Path) -> int:
        """Fork ``hri ARGV`` (stdout to ``out``, stderr to ``err``); its pid."""
        assert self.proc.stdin is not None
        if self.pending:
            self.wait()
        self.proc.stdin.write(json.dumps({"argv": argv, "out": str(out), "err": str(err)})
                              + "\n")
        self.proc.stdin.flush()
        pid = int(json.loads(self._line(60))["pid"])
        self.pending = True
        return pid

    def wait(self, timeout: float = 300) -> int:
        """The last started child's exit status (minus the signal that ended it)."""
        status = int(json.loads(self._line(timeout))["status"])
        self.pending = False
        return status

    def close(self) -> None:
        if self.proc.stdin is not None:
            self.proc.stdin.close()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def alive(pid: int) -> bool:
    """Whether ``pid`` is still running (not ended, nor a zombie waiting to be reaped)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, ProcessLookupError):  # gone (before or while reading)
        return False


def signal_child(pid: int, sig: int) -> None:
    """Send ``sig`` to ``pid`` if it still runs."""
    if alive(pid):
        with contextlib.suppress(ProcessLookupError):  # ended meanwhile
            os.kill(pid, sig)
