"""A wall-clock limit for one command-line computation (``derive --time-limit``).

SymPy is pure Python, so a ``SIGALRM`` handler interrupts it between bytecodes; the limit raises
:class:`~symfactor.symbolic.errors.TimeLimitExceeded`, which the CLI prints as one line with exit
status 2.  Signals can only be handled in the main thread: elsewhere (a notebook's worker
thread) the limit is not applied, and the computation simply runs.
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time

from symfactor.symbolic.errors import TimeLimitExceeded

__all__ = ["time_limit"]


@contextlib.contextmanager
def time_limit(seconds: float, what: str, option: str = "--time-limit"):
    """Run the body with a wall-clock limit of ``seconds``; on expiry raise ``TimeLimitExceeded``.

    An alarm that is already set (an outer limit, a test harness's watchdog) is respected: if it
    would fire first it is left alone, otherwise it is re-armed with its remaining time on exit.
    """
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "setitimer"):
        yield
        return

    def _expired(signum, frame):
        raise TimeLimitExceeded(what, seconds, option)

    outer_delay, outer_interval = signal.getitimer(signal.ITIMER_REAL)
    if 0 < outer_delay <= seconds:  # the outer alarm fires first: nothing to add
        yield
        return
    start = time.monotonic()
    previous = signal.signal(signal.SIGALRM, _expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        if outer_delay > 0:
            remaining = outer_delay - (time.monotonic() - start)
            signal.setitimer(signal.ITIMER_REAL, max(remaining, 1e-3), outer_interval)
