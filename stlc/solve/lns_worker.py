"""The budget search's worker process: the neighbourhood search (stlc.solve.lns) on one job.

    python -m stlc.solve.lns_worker JOB.pickle

The job (written by stlc.solve.portfolio) holds the model (packed), its steps, the hint, the options,
the deadline (a time.monotonic() value, which is system-wide, or None) and where to put the
best schedule. Each cheaper schedule is written there atomically (numpy .npy, every IR
variable's value) before its objective is printed on stdout, one line each, so the parent
can stop this process at any moment and read a whole schedule. The worker ends by itself at
the deadline, after `lns_s`, or (without a deadline) when its search stalls; it also ends
when its parent is gone.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import time
from pathlib import Path

import numpy as np

from stlc.milp.ir import Hint, Model
from stlc.solve import backend
from stlc.solve.lns import LnsOptions, first_schedule, polish
from stlc.solve.mathopt import MathOptBackend
from stlc.solve.portfolio import unpack

# the lowest priority: the worker runs on a core nobody else wants (an idle machine's second
# core) and yields it to any other process, so that the exact search beside it, which proves
# the easy problems, is no slower than alone at any load (docs/performance.md)
NICE = 19


def run(model: Model, steps: list[tuple[int, ...]], hint: Hint | None, options: LnsOptions, deadline: float | None,
        out: Path, solver_name: str = "highs", parent: int | None = None) -> None:
    """The search; `parent` is the pid whose end ends it (default: this process's parent)."""
    parent = os.getppid() if parent is None else parent

    def alive() -> bool:
        return os.getppid() == parent

    if not alive():
        return
    solver = backend(solver_name)
    t0 = time.monotonic()
    end = deadline
    if options.lns_s is not None:
        end = t0 + options.lns_s if end is None else min(end, t0 + options.lns_s)
    left = None if end is None else end - t0
    if left is not None and left <= 0.1:
        return
    # the coarse restriction's first schedules, else the whole model's first: counts of
    # solutions, the same work at any load
    if isinstance(solver, MathOptBackend):
        first = first_schedule(solver, model, steps, time_limit_s=left, hint=hint)
    else:
        first = solver.solve(model, time_limit_s=min(left or 5.0, 5.0), threads=1, progress=None, hint=hint)
    if first.values is None or first.objective is None:
        return
    best = [float("inf")]

    def keep(objective: float, values: np.ndarray) -> None:
        if objective >= best[0]:
            return
        best[0] = objective
        tmp = out.with_suffix(".tmp.npy")
        np.save(tmp, values)
        os.replace(tmp, out)
        print(f"{objective!r}", flush=True)

    keep(first.objective, first.values)  # the parent has a schedule even if its own search has none
    seed = options.seed
    while True:
        polish(solver, model, steps, first.values, first.objective, end=end, options=options,
               on_improve=keep, seed=seed, alive=alive)
        if end is None or time.monotonic() >= end - 0.1 or not alive():
            return
        seed += 1  # stalled with time left: again from the first schedule, another random path


def die_with_parent() -> None:
    """On Linux, SIGKILL when the parent exits, however it exits (killed too): no worker
    outlives its command. A parent gone before this ran, and other systems, are caught by
    run()'s check of os.getppid() before each round."""
    with contextlib.suppress(OSError, AttributeError):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG


def main(argv: list[str]) -> int:
    with contextlib.suppress(AttributeError, OSError):
        os.nice(NICE)
    die_with_parent()
    job = pickle.loads(Path(argv[1]).read_bytes())
    run(unpack(job["model"]), job["steps"], job["hint"], job["options"], job["deadline"], Path(job["out"]),
        job.get("solver", "highs"), job.get("parent"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
