"""The budget search's two processes: the exact search here, the LNS worker beside it
(stlc.solve.lns says why and how; stlc.solve.lns_worker is the worker)."""

from __future__ import annotations

import atexit
import contextlib
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from stlc.milp.ir import Hint, Model, Origin, Row, Var, VarKind
from stlc.solve.base import Backend, Progress, ProgressFn, SolveResult, Status
from stlc.solve.lns import LnsOptions

if TYPE_CHECKING:
    import subprocess


@dataclass
class Worker:
    """A running LNS worker: its process, the file its best schedule is written to, and the
    objectives it has reported so far."""

    proc: subprocess.Popen[bytes]
    folder: Path
    found: list[float] = field(default_factory=list)
    _buffer: bytes = b""

    @property
    def best_path(self) -> Path:
        return self.folder / "best.npy"

    def poll(self) -> list[float]:
        """The objectives reported since the last poll (never blocks)."""
        assert self.proc.stdout is not None
        try:
            chunk = os.read(self.proc.stdout.fileno(), 1 << 16)
        except BlockingIOError:
            return []
        self._buffer += chunk
        *lines, self._buffer = self._buffer.split(b"\n")
        new = [float(x) for x in lines if x.strip()]
        self.found.extend(new)
        return new

    def stop(self) -> tuple[np.ndarray | None, float | None]:
        """Ends the worker and returns the best schedule it wrote (values, objective).

        It is killed, not waited for: at the lowest priority on a loaded machine it may take
        a few tenths of a second to be scheduled and exit, which an easy problem would pay.
        Its file is whole at any moment (written by rename), so it is read at once; the
        process is reaped later if it has ended by then (`reap`)."""
        if self.proc.poll() is None:
            self.proc.kill()
        with contextlib.suppress(OSError, ValueError):
            while self.poll():
                pass
        values = None
        with contextlib.suppress(OSError, ValueError):
            values = np.load(self.best_path)
        if self.proc.stdout is not None:
            self.proc.stdout.close()
        import shutil

        shutil.rmtree(self.folder, ignore_errors=True)
        if self.proc.poll() is None:
            _DYING.append(self.proc)
        return values, (min(self.found) if self.found and values is not None else None)


_DYING: list[subprocess.Popen[bytes]] = []


@atexit.register
def reap() -> None:
    """Reaps the killed workers that have ended, without waiting for the others: at nice 19
    on a loaded machine a killed worker can take 1-2 s to be scheduled and exit, which case 1
    paid at its exit (6.5 s against 8.1 s wall at load 7); one not yet ended is reaped by
    init when this process exits. Its CPU time is then not counted with this process's."""
    for proc in list(_DYING):
        if proc.poll() is not None:
            _DYING.remove(proc)


Packed = tuple[list[tuple[str, float, float, bool]], list[tuple[tuple[int, ...], tuple[float, ...], float, float,
                                                             tuple[tuple[int, bool], ...], float]],
               list[int], list[float], float, bool]


def pack(model: Model) -> Packed:
    """`model` as plain tuples, without names and origins (a worker needs neither): pickled in
    a fifth of the time the dataclasses take (case 2: ~10 ms against ~50), on the exact
    search's path before it starts."""
    return ([(v.kind.value, v.lo, v.hi, v.implied_int) for v in model.vars],
            [(r.index, r.coef, r.lo, r.hi, r.enforce, r.big_m) for r in model.rows],
            list(model.obj_index), list(model.obj_coef), model.obj_const, model.maximize)


def unpack(packed: Packed) -> Model:
    """The model `pack` was given, with empty names and one origin (the same MILP)."""
    variables, rows, obj_index, obj_coef, obj_const, maximize = packed
    origin = Origin("lns-worker")
    return Model(vars=[Var("", VarKind(k), lo, hi, implied) for k, lo, hi, implied in variables],
                 rows=[Row("", idx, coef, lo, hi, origin, enforce, big_m) for idx, coef, lo, hi, enforce, big_m in rows],
                 obj_index=obj_index, obj_coef=obj_coef, obj_const=obj_const, maximize=maximize)


def start_worker(model: Model, steps: Sequence[Sequence[int]], hint: Hint | None, options: LnsOptions,
                 deadline: float | None) -> Worker:
    """Starts the LNS worker on `model`; `deadline` is a time.monotonic() value or None."""
    # here, not at the top: a compile that never starts a worker (one proven within its first
    # seconds, case 1) need not import subprocess, pickle and tempfile (~10 M instructions)
    import pickle
    import subprocess
    import tempfile

    folder = Path(tempfile.mkdtemp(prefix="stlc-lns-"))
    job = folder / "job.pickle"
    job.write_bytes(pickle.dumps({"model": pack(model), "steps": [tuple(s) for s in steps], "hint": hint,
                                  "options": options, "deadline": deadline, "out": str(folder / "best.npy"),
                                  "parent": os.getpid()},
                                 protocol=pickle.HIGHEST_PROTOCOL))
    root = str(Path(__file__).resolve().parents[2])  # this stlc, whichever sys.path found it
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])]))
    proc = subprocess.Popen([sys.executable, "-m", "stlc.solve.lns_worker", str(job)], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    import fcntl  # POSIX only, as the whole worker is (solve_within_budget checks)

    assert proc.stdout is not None
    fd = proc.stdout.fileno()
    fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) | os.O_NONBLOCK)
    return Worker(proc, folder)


class Launcher:
    """Starts the worker once this process has used `after_cpu_s` seconds of CPU since the
    launcher was made, from a thread of its own (HiGHS lets go of the interpreter while it
    solves, so the thread runs beside the exact search).

    Why a delay: the worker's start (an interpreter, numpy, OR-Tools, its first solve) took
    the paper's case 1, which the exact search proves in about a second, 0.9-1.7 s of wall
    time at load 6 although it ran at nice 19 (docs/performance.md). A problem proven within
    the delay never starts a worker. The delay is CPU time, not a clock: the same work of the
    exact search at any load."""

    POLL_S = 0.02

    def __init__(self, start: Callable[[], Worker], after_cpu_s: float) -> None:
        self._start = start
        self._lock = threading.Lock()
        self._done = threading.Event()
        self.worker: Worker | None = None
        self._cpu0 = time.process_time()
        self._after = after_cpu_s
        self._thread: threading.Thread | None = None
        if after_cpu_s <= 0:
            self.worker = start()
        else:
            self._thread = threading.Thread(target=self._wait, name="stlc-lns-launcher", daemon=True)
            self._thread.start()

    def _wait(self) -> None:
        while not self._done.wait(self.POLL_S):
            if time.process_time() - self._cpu0 >= self._after:
                with self._lock:
                    if not self._done.is_set():
                        self.worker = self._start()
                return

    @property
    def found(self) -> list[float]:
        return [] if self.worker is None else self.worker.found

    def poll(self) -> list[float]:
        with self._lock:
            return [] if self.worker is None else self.worker.poll()

    def stop(self) -> tuple[np.ndarray | None, float | None]:
        """No worker is started after this; the one started, if any, is stopped (Worker.stop)."""
        with self._lock:
            self._done.set()
        if self._thread is not None:
            self._thread.join()
        return (None, None) if self.worker is None else self.worker.stop()


def objective_of(model: Model, values: np.ndarray) -> float:
    return float(model.obj_const + np.dot(np.asarray(model.obj_coef), values[np.asarray(model.obj_index, dtype=int)]))


def solve_within_budget(solver: Backend, model: Model, steps: Sequence[Sequence[int]], *,
                        time_limit_s: float | None, threads: int, progress: ProgressFn | None,
                        hint: Hint | None, options: LnsOptions) -> SolveResult:
    """Minimise `model` as `solver.solve` does, with the LNS worker beside the exact search.

    `steps[j]` are the variables of the schedule at step j (the binaries and counts), the
    unit a neighbourhood frees or fixes. The result's status, bound and gap are the exact
    search's; its schedule is the cheaper of the two searches'. With one thread, a
    maximisation, no steps or off POSIX, it is the plain exact search."""
    if not options.enabled or model.maximize or not steps or threads < 2 or os.name != "posix":
        return solver.solve(model, time_limit_s=time_limit_s, threads=threads, progress=progress, hint=hint)
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else time.monotonic() + time_limit_s
    worker = Launcher(lambda: start_worker(model, steps, hint, options, deadline), options.start_cpu_s)
    seen: list[float | None] = [None, None]  # the best incumbent and bound reported so far

    def report(p: Progress) -> None:
        assert progress is not None
        for c in worker.poll():
            seen[0] = c if seen[0] is None else min(seen[0], c)
        if p.incumbent is not None:
            seen[0] = p.incumbent if seen[0] is None else min(seen[0], p.incumbent)
        if p.bound is not None:
            seen[1] = p.bound if seen[1] is None else max(seen[1], p.bound)
        progress(Progress(p.time_s, seen[0], seen[1]))

    try:
        exact = solver.solve(model, time_limit_s=time_limit_s, threads=1, progress=None if progress is None else report,
                             hint=hint)
    finally:
        values, _ = worker.stop()
    if exact.status in (Status.OPTIMAL, Status.INFEASIBLE) or values is None or len(values) != len(model.vars):
        return replace(exact, extra={**exact.extra, "lns_found": len(worker.found)})
    objective = objective_of(model, values)  # recomputed here: the file is the worker's word only
    note = f"LNS worker: {len(worker.found)} schedules, best {objective:g}"
    extra: dict[str, object] = {**exact.extra, "lns_found": len(worker.found), "lns_best": objective}
    if exact.objective is not None and exact.values is not None and exact.objective <= objective + 1e-9:
        return replace(exact, detail=f"{exact.detail}; {note}".strip("; "), extra=extra)
    if progress is not None:
        progress(Progress(time.perf_counter() - t0, objective, seen[1]))
    return SolveResult(exact.status, exact.solver, values, objective, exact.bound, time.perf_counter() - t0,
                       f"{exact.detail}; {note}".strip("; "), {**extra, "lns_better": True})
