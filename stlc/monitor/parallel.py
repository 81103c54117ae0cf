"""Independent jobs side by side, one thread per CPU: the requirements of a spec on a long trace.

numpy lets go of the GIL inside its loops over large arrays, so the window kernels of two
requirements run on two cores at once. Each job is what it would be alone (the same
operations on the same arrays: results are bit-identical); the results come back in the
jobs' order, and the first job's error (in that order) is raised, as a loop would raise it.
A Ctrl-C (in the caller's thread, where Python delivers it) is raised at once: the threads
are daemons, so the process does not wait for their jobs to exit.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from typing import TypeVar

T = TypeVar("T")


def run_all(jobs: Sequence[Callable[[], T]], workers: int) -> list[T]:
    """Every job's result, in order; up to `workers` threads take the next job as they finish one."""
    if workers <= 1 or len(jobs) <= 1:
        return [job() for job in jobs]
    results: list[T | None] = [None] * len(jobs)
    errors: dict[int, BaseException] = {}
    lock = threading.Lock()
    queue = iter(range(len(jobs)))

    def work() -> None:
        while True:
            with lock:
                i = next(queue, None)
            if i is None:
                return
            try:
                results[i] = jobs[i]()
            except Exception as exc:  # raised in the caller's thread below; Ctrl-C there at once
                errors[i] = exc

    threads = [threading.Thread(target=work, daemon=True) for _ in range(min(workers, len(jobs)) - 1)]
    for th in threads:
        th.start()
    work()
    for th in threads:
        th.join()
    if errors:
        raise errors[min(errors)]
    return results  # type: ignore[return-value]  # every job returned
