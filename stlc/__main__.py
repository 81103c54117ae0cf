"""`python -m stlc` and the `stlc` command: the command line, then a quick exit.

Why the exit is ours: when a command has finished, the interpreter's own shutdown tears down
every module and object one by one (about 85 M instructions, 0.07 s, after a compile; 5 % of
what a compile costs beyond its solve), work nobody waits for the answer of. `run` does what
that shutdown does that can be seen from outside, in its order: waits for the threads that
are not daemons, runs the atexit functions (stlc's caches are written there), flushes stdout
and stderr, and ends the process with the command's exit status. An exception other than
SystemExit (a bug's traceback) takes the interpreter's own way out, unchanged. Before the
command, the garbage collector's first threshold is raised (GC_THRESHOLD).
"""

from __future__ import annotations

import atexit
import os
import sys

# The collector's first threshold: a start creates objects that nearly all live to the end
# (modules, classes, the parser, the model), and at CPython's 700 it walks them again and again;
# at 10,000 a replayed case-1 compile executes 2 % fewer instructions. The rare cyclic garbage
# of a long command waits at most 10,000 allocations longer to be freed.
GC_THRESHOLD = (10_000, 10, 10)


def run() -> None:
    import gc

    gc.set_threshold(*GC_THRESHOLD)
    from stlc.cli import main

    try:
        main()
        code: object = 0
    except SystemExit as exc:
        code = exc.code
    status = exit_status(code)
    threading = sys.modules.get("threading")
    shutdown = getattr(threading, "_shutdown", None)
    if shutdown is not None:
        shutdown()  # as the interpreter does first: a non-daemon thread is waited for
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except Exception:  # noqa: BLE001 - a closed pipe: what the interpreter reports, and its status
            status = status or 120
    os._exit(status)


def exit_status(code: object) -> int:
    """The process status the interpreter gives `sys.exit(code)`: None is 0, an int is itself
    (as the C exit() truncates it), anything else is printed on stderr and is 1."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code & 0xFF
    try:
        print(code, file=sys.stderr)
    except Exception:  # noqa: BLE001 - stderr gone: the status still says it failed
        pass
    return 1


if __name__ == "__main__":
    run()
