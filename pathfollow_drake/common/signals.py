"""The interrupting signals where Python can act on them: held over a step that must not
be cut in two (:func:`signals_held`), and kept out of the compiled kernels' callbacks into
Python (:func:`signals_outside_kernels`)."""

import contextlib
import signal
import threading

__all__ = ["HELD", "RETRY", "signals_held", "signals_outside_kernels"]

#: The signals a user stops a command with: Ctrl-C, SIGTERM, a closed terminal.
HELD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextlib.contextmanager
def signals_held():
    """SIGINT, SIGTERM and SIGHUP held while the block runs and raised after it, in the
    order they came.  Python runs its signal handlers in the main thread, so the handlers
    are swapped for ones that only note the signal (a thread mask would not do: another
    thread of the process would take the signal)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []
    previous = {signum: signal.signal(signum, lambda signum, frame: caught.append(signum))
                for signum in HELD}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(caught):
            signal.raise_signal(signum)


#: How long a signal that lands in a compiled kernel's callback waits before it is sent
#: again (the callbacks take microseconds), s.
RETRY = 1e-3


def _callback_codes() -> set:
    """The code objects of the Python functions that compiled kernels call back into:
    numba's ``_numba_unpickle`` fetches the ``ndarray`` class each time a kernel boxes
    an array, a dozen times per step."""
    from numba.core import serialize

    return {serialize._numba_unpickle.__code__}


@contextlib.contextmanager
def signals_outside_kernels():
    """The Python handlers of SIGINT, SIGTERM and SIGHUP, wrapped while the block runs so
    that none raises inside a compiled kernel's callback into Python: compiled code
    cannot pass an exception on, so the interrupt would be lost, or end the run with a
    traceback.  A signal that lands there is sent again :data:`RETRY` later, from a
    timer thread, and handled as usual outside the callback; any other is handled at
    once.  Outside the main thread, or for a signal without a Python handler, nothing
    changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    codes = _callback_codes()
    previous = {}
    for signum in HELD:
        handler = signal.getsignal(signum)
        if not callable(handler):
            continue

        def wrapped(number, frame, handler=handler):
            if frame is not None and frame.f_code in codes:
                threading.Timer(RETRY, signal.raise_signal, (number,)).start()
            else:
                handler(number, frame)

        previous[signum] = handler
        signal.signal(signum, wrapped)
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
