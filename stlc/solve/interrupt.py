"""A native search that a signal can stop: Ctrl-C and SIGTERM end a CP-SAT solve within moments.

Python runs a signal's handler only between bytecodes of the main thread, and CP-SAT's search
stays in C++ there: SIGTERM waited for the time limit, and CP-SAT's own SIGINT handler ended
the search as if its time were up (a schedule file of status timeout, exit 1). Python's C-level
handler, which runs at once, also writes the signal's number to a wakeup socket: a watching
thread reads it and asks the solver to stop (CpSolver.StopSearch); the solver returns and the
handler raises in the main thread as it always did (KeyboardInterrupt, the CLI's Terminated).
HiGHS ignores MathOpt's interrupter: there, a signal is handled at the next log line
(stlc.solve.mathopt), up to about 10 s into case 3's search.
"""

from __future__ import annotations

import signal
import socket
import threading
from collections.abc import Callable
from typing import TypeVar

T = TypeVar("T")

STOPPING = frozenset({signal.SIGINT, signal.SIGTERM})


def run_stoppable(solve: Callable[[], T], stop: Callable[[], None]) -> T:
    """solve(), with stop() called from another thread as soon as SIGINT or SIGTERM arrives.
    Off the main thread (a sweep's Dask worker) signals are not this process's to handle, and
    solve() runs as is."""
    if threading.current_thread() is not threading.main_thread():
        return solve()
    reader, writer = socket.socketpair()
    writer.setblocking(False)
    try:
        previous = signal.set_wakeup_fd(writer.fileno(), warn_on_full_buffer=False)
    except (ValueError, OSError):
        reader.close()
        writer.close()
        return solve()
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            try:
                got = reader.recv(64)
            except OSError:
                return
            if not got or done.is_set():
                return
            if STOPPING.intersection(got):
                stop()
                return

    watcher = threading.Thread(target=watch, name="stlc-solve-watch", daemon=True)
    watcher.start()
    try:
        return solve()
    finally:
        signal.set_wakeup_fd(previous)
        done.set()
        try:
            writer.send(b"\0")  # wakes the watcher, which sees `done`
        except OSError:
            pass
        watcher.join()
        reader.close()
        writer.close()
