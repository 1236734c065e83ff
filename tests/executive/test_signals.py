"""SIGTERM taken as Ctrl-C, and signals held back while a record is moved into place."""

from __future__ import annotations

import os
import signal
import time

import pytest

from joinery.executive.signals import Terminated, deferred, exit_status, stop_on_sigterm


def test_sigterm_raises_terminated_which_is_a_keyboard_interrupt():
    previous = signal.getsignal(signal.SIGTERM)
    try:
        stop_on_sigterm()
        with pytest.raises(KeyboardInterrupt) as caught:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)
        assert isinstance(caught.value, Terminated) and exit_status(caught.value) == 143
        assert exit_status(KeyboardInterrupt()) == 130
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_signal_during_deferred_steps_arrives_after_them():
    steps = []
    with pytest.raises(KeyboardInterrupt):
        with deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)
            steps.append("both renames")
    assert steps == ["both renames"]
