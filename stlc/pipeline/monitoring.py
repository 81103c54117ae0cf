"""The monitor job: every requirement of a lowered spec on a recorded or computed trace.

Kept apart from the compile and verify jobs (`stlc.pipeline.jobs`), so that `stlc monitor`
and a notebook's monitor load the DSL and the monitor only: no encoder, plant or simulator.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from stlc.errors import TraceError
from stlc.logic.formula import CoreSpec, Formula, Pred, children, inputs_of, reads
from stlc.logic.span import reach
from stlc.monitor import MonitorResult, evaluate
from stlc.monitor.trace import Trace, require_signals
from stlc.pipeline.inputs import Spec
from stlc.source import NO_SPAN, Diagnostic, Severity

__all__ = ["as_trace", "monitor", "signal_users", "trace_warnings"]


def monitor(spec: Spec, trace: Trace | Mapping[str, npt.ArrayLike] | object, *, ts: float | None = None,
            t0: float = 0.0, progress: Callable[[int, int], None] | None = None) -> MonitorResult:
    """Every requirement of `spec` on a trace: a `stlc.monitor.trace.Trace`, a {signal: samples}
    mapping (uniform step `ts`, default the spec's, from `t0`), or a pandas DataFrame (one
    column per signal; a numeric index other than 0..n-1 is the time)."""
    data = as_trace(trace, ts=ts if ts is not None else spec.core.ts, t0=t0)
    require_signals(data, signal_users(spec.core))
    return evaluate(spec.core, data.signals, ts=data.ts, t0=data.t0, progress=progress)


def signal_users(core: CoreSpec) -> dict[str, str]:
    """Each signal the spec reads, and the first requirement (with its position) that reads it."""
    users: dict[str, str] = {}
    for req in core.requirements:
        where = f" at {core.path}:{req.span.line}:{req.span.col}" if req.span is not None and req.span.line else ""
        booleans = inputs_of(req.formula)
        for name in sorted(reads(req.formula)):
            kind = " as a Boolean input (a schedule's 0/1 column: `stlc verify --csv` writes it)" if name in booleans else ""
            users.setdefault(name, f"used by requirement {req.name}{where}{kind}")
    return users


def as_trace(trace: object, *, ts: float, t0: float = 0.0) -> Trace:
    """A Trace from what a notebook holds: a Trace as it is, a mapping of 1-d arrays (uniform
    step `ts` from `t0`), or a DataFrame (its columns; a numeric index is the time)."""
    if isinstance(trace, Trace):
        return trace
    if hasattr(trace, "columns") and hasattr(trace, "index"):  # a pandas DataFrame, without importing pandas
        return _from_frame(trace, ts=ts, t0=t0)
    if isinstance(trace, Mapping):
        signals = {str(k): np.asarray(v, dtype=float).ravel() for k, v in trace.items()}
        return _uniform(signals, ts=ts, t0=t0, path="<trace>")
    raise TypeError(f"expected a Trace, a mapping of arrays or a DataFrame, got {type(trace).__name__}")


def _from_frame(frame: Any, *, ts: float, t0: float) -> Trace:
    cols = {str(c): np.asarray(frame[c], dtype=np.float64) for c in frame.columns}
    index = np.asarray(frame.index)
    if index.dtype.kind in "fiu" and len(index) > 1 and not np.array_equal(index, np.arange(len(index))):
        steps = np.diff(index.astype(float))
        step = float(np.median(steps))
        if not np.allclose(steps, step, rtol=1e-6, atol=1e-12):
            raise TraceError("<DataFrame>: error: the index (time) is not uniform; resample the frame first")
        return _uniform(cols, ts=step, t0=float(index[0]), path="<DataFrame>")
    return _uniform(cols, ts=ts, t0=t0, path="<DataFrame>")


def _uniform(signals: dict[str, npt.NDArray[np.float64]], *, ts: float, t0: float, path: str) -> Trace:
    lengths = {len(v) for v in signals.values()}
    if len(lengths) > 1:
        raise TraceError(f"{path}: error: the signals have different lengths {sorted(lengths)}")
    bad = [k for k, v in signals.items() if not np.all(np.isfinite(v))]
    if bad:
        raise TraceError(f"{path}: error: {', '.join(bad)}: not every sample is a finite number")
    n = lengths.pop() if lengths else 0
    if n == 0:
        raise TraceError(f"{path}: error: the trace has no samples")
    return Trace(signals=signals, ts=float(ts), t0=float(t0), path=path)


def trace_warnings(spec: Spec, data: Trace) -> tuple[Diagnostic, ...]:
    """What a trace too short for the spec does to its verdicts, as warnings with the spec's
    positions: a requirement that looks further ahead than the trace (W202, its reach:
    the samples past its end are unknown, docs/semantics.md section 7), and a shift that reaches past either end
    (W211: it reads the first or last sample at every step). The verdicts are computed all the
    same; these say what they judge."""
    last = data.samples - 1
    end = data.t0 + last * data.ts
    span_of = f"{data.samples} sample{'s' if data.samples != 1 else ''} from t = {data.t0:g} s"
    out: list[Diagnostic] = []
    for req in spec.core.requirements:
        h = reach(req.formula)  # the future it is judged on, as judged_end counts it
        if h > last:
            out.append(Diagnostic(
                Severity.WARNING, "W202", f"requirement '{req.name}' looks {h * data.ts:g} s ahead, past the trace's "
                f"last sample at {end:g} s ({span_of})", req.span or NO_SPAN, spec.path,
                notes=(f"note: it is judged to {data.t0 + h * data.ts:g} s; the samples past the trace's end are "
                       "unknown, so its verdict is inconclusive unless the samples the trace has decide it "
                       "(docs/semantics.md section 7)",)))
        for pred in dict.fromkeys(_preds(req.formula)):
            far = max((abs(d) for d in pred.lags), default=0)
            if far > last:
                out.append(Diagnostic(
                    Severity.WARNING, "W211", f"a shift of {far * data.ts:g} s reaches past the trace ({span_of})",
                    pred.span or NO_SPAN, spec.path,
                    notes=("note: before the first sample a signal holds its first value and after the last its last "
                           "(docs/semantics.md), so this term reads the same end sample at every step",)))
    return tuple(out)


def _preds(phi: Formula) -> Iterator[Pred]:
    """Every predicate of a formula, last child first (the order its warnings are listed in)."""
    stack: list[Formula] = [phi]
    while stack:
        node = stack.pop()
        if isinstance(node, Pred):
            yield node
        else:
            stack.extend(children(node))
