"""What a command is doing, told while it does it: the kernels compiling, then progress.

On a terminal progress is a tqdm bar; otherwise (a pipe, a log file) one plain line on
stderr every few seconds of wall time, from a background thread, so that a long step (the
kernels compiling, a slow integrator step) still shows the command is alive.
"""

import sys
import threading
import time

__all__ = ["KernelCompiles", "Progress", "eta"]

LINE_PERIOD = 5.0  # s of wall time between two progress lines off a terminal


class KernelCompiles:
    """Counts numba compilations while it is installed (``numba:compile`` events)."""

    def __init__(self):
        self.count = 0
        self._listener = None

    def __enter__(self):
        from numba.core import event

        counter = self

        class _Listener(event.Listener):
            def on_start(self, ev):
                counter.count += 1

            def on_end(self, ev):
                pass

        self._listener = _Listener()
        event.register("numba:compile", self._listener)
        return self

    def __exit__(self, *exc):
        from numba.core import event

        event.unregister("numba:compile", self._listener)
        return False


class Progress:
    """Progress of ``total`` units (simulated seconds of a run, runs of a study).

    ``update(done)`` records how far the work is (any thread).  On a terminal
    (``tty=None``: if stderr is one) a tqdm bar is drawn; otherwise the line
    ``line(done, total, rate, elapsed)`` is written to stderr every ``period`` s of wall
    time, also before the first update (then ``idle(elapsed)`` says why); ``rate`` is
    units per wall second since the first update.
    """

    def __init__(self, total: float, line, idle=None, bar_format: str | None = None,
                 unit: str = "s", tty: bool | None = None, period: float = LINE_PERIOD,
                 initial: float = 0.0, stream=None):
        self.total = float(total)
        self._line, self._idle = line, idle
        self._stream = stream if stream is not None else sys.stderr
        self._tty = self._stream.isatty() if tty is None else tty
        self._period = period
        self._done = float(initial)
        self._initial = float(initial)
        self._start = time.perf_counter()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._bar = None
        self._thread = None
        self._first = None  # (wall time, done) at the first update: the rate starts there
        if self._tty:
            import shutil

            from tqdm import tqdm

            # a terminal that reports no size (0 x 0) would get no bar: 80 x 24 then
            size = shutil.get_terminal_size()
            self._bar = tqdm(total=self.total, initial=initial, unit=unit,
                             bar_format=bar_format, file=self._stream,
                             ncols=size.columns, nrows=size.lines)
        else:
            self._thread = threading.Thread(target=self._heartbeat, daemon=True,
                                            name="pathfollow-progress")
            self._thread.start()

    @property
    def elapsed(self) -> float:
        return time.perf_counter() - self._start

    def update(self, done: float):
        with self._lock:
            step = done - self._done
            self._done = float(done)
            if self._first is None:
                self._first = (time.perf_counter(), self._initial)
            if self._bar is not None and step:
                self._bar.update(step)

    def _heartbeat(self):
        while not self._stop.wait(self._period):
            text = self.text()
            if text:
                self._stream.write(text + "\n")
                self._stream.flush()

    def rate(self) -> float:
        """Units per wall second since the first update."""
        with self._lock:
            first, done = self._first, self._done
        if first is None:
            return 0.0
        wall = time.perf_counter() - first[0]
        return (done - first[1]) / wall if wall > 0 else 0.0

    def text(self) -> str:
        """The line for now: ``idle(elapsed)`` before the first update, else ``line``."""
        with self._lock:
            done, started = self._done, self._first is not None
        if not started and self._idle is not None:
            return self._idle(self.elapsed)
        return self._line(done, self.total, self.rate(), self.elapsed)

    def close(self):
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2 * self._period)
        if self._bar is not None:
            self._bar.close()


def eta(done: float, total: float, rate: float) -> str:
    """The remaining wall time at ``rate`` units per second, in words."""
    if rate <= 0 or done >= total:
        return "ETA --" if done < total else "done"
    left = (total - done) / rate
    if left < 90:
        return f"ETA {left:.0f} s"
    if left < 5400:
        return f"ETA {left / 60:.0f} min"
    return f"ETA {left / 3600:.1f} h"
