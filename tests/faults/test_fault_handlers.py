"""The CLI's signal handler: SIGINT/SIGTERM become KeyboardInterrupt, except where
Python would print "Exception ignored" and lose it (a finaliser): re-sent there."""

from __future__ import annotations

import signal
import sys

import pytest

from cli import common


def test_handler_raises_keyboard_interrupt_in_ordinary_code():
    with pytest.raises(KeyboardInterrupt, match="signal 15"):
        common._on_signal(signal.SIGTERM, sys._getframe())


def test_finalisers_are_unsafe_places():
    seen = []

    class Finalised:
        def __del__(self) -> None:
            seen.append(common._unsafe(sys._getframe()))

    Finalised()
    assert seen == [True]
    assert not common._unsafe(sys._getframe())


def test_in_process_run_restores_the_handlers(hri):
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    assert hri("config", "show", "--json").code == 0
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before
