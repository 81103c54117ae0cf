"""A long trace's requirements are judged side by side in threads (stlc.monitor.parallel): the
same verdicts, signals, times and errors as one after the other, the progress counted once."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stlc.errors import TraceError
from stlc.logic.formula import Always, CoreSpec, Eventually, Pred, Requirement
from stlc.monitor import evaluate, parallel
from stlc.monitor import result as result_module
from stlc.source import Span

from .strategies import formulas, traces


def _both(spec: CoreSpec, trace: dict[str, np.ndarray], monkeypatch: pytest.MonkeyPatch):  # type: ignore[no-untyped-def]
    monkeypatch.setattr(result_module, "PARALLEL_SAMPLES", 10**18)
    one_by_one = evaluate(spec, trace)
    monkeypatch.setattr(result_module, "PARALLEL_SAMPLES", 1)
    monkeypatch.setattr(result_module, "cpus", lambda: 3)
    return one_by_one, evaluate(spec, trace)


@settings(max_examples=60, deadline=None)
@given(st.lists(formulas, min_size=1, max_size=5), traces())
def test_side_by_side_equals_one_after_the_other(phis, trace):
    spec = CoreSpec(tuple(Requirement(f"r{i}", phi) for i, phi in enumerate(phis)), ts=0.25)
    with pytest.MonkeyPatch.context() as mp:
        a, b = _both(spec, trace, mp)
    assert list(a.requirements) == list(b.requirements)
    for name, r in a.requirements.items():
        s = b.requirements[name]
        assert np.array_equal(r.signal, s.signal, equal_nan=True)
        assert (r.robustness, r.verdict, r.worst_time, r.first_violation, r.bounds) == \
               (s.robustness, s.verdict, s.worst_time, s.first_violation, s.bounds)


def test_the_first_requirements_error_is_raised(monkeypatch):
    x = {"x": np.array([1.0, 1.0, -1.0, 1.0])}
    far = [Requirement(f"late{i}", Always(0, 50_000_000 * (i + 1), Pred((("x", 1.0),), 0.0)), span=Span(i + 1, 1, i + 1, 5, 0, 4))
           for i in range(4)]
    spec = CoreSpec((Requirement("ok", Eventually(0, 2, Pred((("x", 1.0),), 0.0))), *far), ts=0.02, path="s.stl")
    monkeypatch.setattr(result_module, "PARALLEL_SAMPLES", 1)
    monkeypatch.setattr(result_module, "cpus", lambda: 4)
    with pytest.raises(TraceError, match=r"^s\.stl:1:1: error: requirement 'late0'"):
        evaluate(spec, x)


def test_jobs_run_on_threads_and_come_back_in_order():
    seen: set[int] = set()
    started = threading.Barrier(2, timeout=10)

    def job(i: int):  # type: ignore[no-untyped-def]
        def run() -> int:
            if i < 2:
                started.wait()  # the first two are running at once, or this times out
            seen.add(threading.get_ident())
            return i * i
        return run

    assert parallel.run_all([job(i) for i in range(6)], workers=2) == [i * i for i in range(6)]
    assert len(seen) == 2


def test_progress_counts_every_subformula_once_from_threads(monkeypatch):
    calls: list[tuple[int, int]] = []
    x = Pred((("x", 1.0),), 0.0)
    spec = CoreSpec((Requirement("a", Always(0, None, x)), Requirement("b", Eventually(0, 2, Always(0, 1, x)))), ts=0.5)
    monkeypatch.setattr(result_module, "PARALLEL_SAMPLES", 1)
    monkeypatch.setattr(result_module, "cpus", lambda: 2)
    evaluate(spec, {"x": np.arange(4.0)}, progress=lambda done, total: calls.append((done, total)))
    assert sorted(calls) == [(k, 5) for k in range(1, 6)]


def test_ctrl_c_in_the_callers_thread_does_not_wait_for_the_others():
    release = threading.Event()
    main = threading.get_ident()

    def job():  # type: ignore[no-untyped-def]
        if threading.get_ident() == main:
            raise KeyboardInterrupt
        release.wait(30)  # a long job on the other thread
        return 0

    try:
        start = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            parallel.run_all([job, job, job], workers=2)
        assert time.monotonic() - start < 10  # raised while the other thread's job still ran (30 s)
    finally:
        release.set()
