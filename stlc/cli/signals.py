"""Signals and the exit codes they give (docs/cli.md): SIGINT and SIGTERM end a command with
nothing half-written, a closed pipe on stdout ends it quietly.

SIGTERM is raised where the program is, as Python raises KeyboardInterrupt for SIGINT, so every
cleanup that runs for Ctrl-C (atomic_open removing its temporary file, compile saying what the
solve had reached) runs for it too; only the exit code differs, as a shell would report it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType
from typing import NoReturn

EXIT_INTERRUPTED = 130  # 128 + SIGINT
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE
EXIT_TERMINATED = 143  # 128 + SIGTERM


class Terminated(KeyboardInterrupt):
    """SIGTERM: a KeyboardInterrupt, so that `except KeyboardInterrupt` cleanups run for it too."""


def _on_sigterm(signum: int, frame: FrameType | None) -> None:
    # A second SIGTERM while the first one's cleanup runs ends the process at once.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    raise Terminated()


@contextlib.contextmanager
def handled() -> Iterator[None]:
    """SIGTERM raises Terminated while a command runs; the previous handler comes back after it
    (the command may run inside a test runner or another program)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def exit_code(exc: KeyboardInterrupt) -> int:
    """130 for Ctrl-C (SIGINT), 143 for SIGTERM."""
    return EXIT_TERMINATED if isinstance(exc, Terminated) else EXIT_INTERRUPTED


def quiet_broken_pipe() -> NoReturn:
    """The reader of stdout has gone (`stlc ... | head`): exit 141 without a word. stdout is
    pointed at /dev/null first, or the interpreter's last flush would print a BrokenPipeError."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    sys.exit(EXIT_BROKEN_PIPE)
