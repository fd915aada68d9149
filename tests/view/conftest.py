"""Fixtures of the live-view tests."""

from __future__ import annotations

import os
import sys

import pytest

_HERE = os.path.dirname(__file__)
if _HERE not in sys.path:  # for the helper module beside this file (fox_client)
    sys.path.insert(0, _HERE)

from fox_client import Server  # noqa: E402


@pytest.fixture()
def server_proc():
    """Start ``hri`` servers; each is killed at the end of the test if still running."""
    started: list[Server] = []

    def start(*args: str, stream: str = "stdout") -> Server:
        s = Server(*map(str, args), stream=stream)
        started.append(s)
        return s

    yield start
    for s in started:
        if s.proc.poll() is None:
            s.proc.kill()
            s.proc.communicate()
