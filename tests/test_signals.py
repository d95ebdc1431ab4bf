"""Signals and compiled kernels: one that lands in a kernel's callback into Python is
sent again a moment later and handled outside it; any other at once."""

import signal
import threading
import time
import types

import pytest
from numba.core import serialize

from pathfollow_drake.common.signals import RETRY, signals_held, signals_outside_kernels

IN_CALLBACK = types.SimpleNamespace(f_code=serialize._numba_unpickle.__code__)
ELSEWHERE = types.SimpleNamespace(f_code=(lambda: 0).__code__)


def test_a_signal_in_a_kernels_callback_comes_again_outside_it():
    """Ctrl-C inside ``_numba_unpickle`` (as a compiled kernel calls it): no exception
    there; the same signal comes again RETRY later and raises KeyboardInterrupt here."""
    with signals_outside_kernels():
        signal.getsignal(signal.SIGINT)(signal.SIGINT, IN_CALLBACK)  # no raise
        with pytest.raises(KeyboardInterrupt):
            deadline = time.monotonic() + 50 * RETRY
            while time.monotonic() < deadline:
                time.sleep(RETRY / 10)


def test_a_signal_elsewhere_is_raised_at_once_and_handlers_come_back():
    before = signal.getsignal(signal.SIGINT)
    with signals_outside_kernels():
        with pytest.raises(KeyboardInterrupt):
            signal.getsignal(signal.SIGINT)(signal.SIGINT, ELSEWHERE)
    assert signal.getsignal(signal.SIGINT) is before


def test_signals_held_over_a_block_are_raised_after_it_in_order():
    seen = []
    with pytest.raises(KeyboardInterrupt):
        with signals_held():
            signal.raise_signal(signal.SIGINT)
            seen.append("still in the block")
    assert seen == ["still in the block"]
    assert threading.current_thread() is threading.main_thread()
