"""Per-requirement verdicts: robustness at k = 0, the worst time and the first violation.

Both locations are read off the requirement's *driving signal* (docs/semantics.md,
"Where a requirement fails"):

* ``always[lo, hi] psi`` / ``eventually[lo, hi] psi`` at the top: rho(psi, .) over the
  window at k = 0, i.e. samples lo .. min(hi, N-1);
* ``and`` / ``or`` at the top: the driving signal of the argument that decides rho at 0
  (the first argument with the least / greatest robustness at 0);
* anything else: rho(phi, .) itself at the single sample k = 0.

The worst time is the earliest sample of that window where the driving signal equals the
requirement's robustness (its min for always, its max for eventually). The first violation
is the first maximal run of samples in that window where the driving signal is < 0, as
(time of its first sample, time of its last sample); None when the requirement holds.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from stlc.cpus import cpus
from stlc.errors import TraceError
from stlc.logic.formula import (
    Always,
    And,
    CoreSpec,
    Eventually,
    Formula,
    Or,
    Requirement,
    When,
    reads,
    subformulas,
    uses_time,
)
from stlc.logic.span import judged_end
from stlc.monitor import parallel
from stlc.monitor.rates import with_rates
from stlc.monitor.semantics import Progress, check_signals, robustness_signals, triggers

HOLDS, FAILS, INCONCLUSIVE = "holds", "fails", "inconclusive"


@dataclass(frozen=True, eq=False)
class RequirementResult:
    """One requirement's verdict; times are seconds (t0 + sample index * ts)."""

    robustness: float
    satisfied: bool
    worst_time: float | None
    first_violation: tuple[float, float] | None
    signal: np.ndarray = field(repr=False)  # rho(requirement formula, k), k = 0..N-1
    worst_index: int | None = None
    first_violation_index: tuple[int, int] | None = None
    # docs/semantics.md, "Beyond the horizon": a requirement judged past the end of its trace
    # (a recording shorter than its windows) holds or fails only if every continuation agrees;
    # ``bounds`` are its least and greatest robustness over the continuations (None: decided
    # by the trace alone) and ``judged_until`` the time of the last sample it is judged on
    verdict: str = ""
    bounds: tuple[float, float] | None = None
    judged_until: float | None = None

    def __post_init__(self) -> None:
        if not self.verdict:
            object.__setattr__(self, "verdict", HOLDS if self.satisfied else FAILS)

    @property
    def inconclusive(self) -> bool:
        return self.verdict == INCONCLUSIVE

    def as_dict(self) -> dict[str, object]:
        """The JSON shape of `stlc monitor --json` (infinities become strings)."""
        out: dict[str, object] = {
            "robustness": _json_float(self.robustness),
            "satisfied": self.satisfied,
            "verdict": self.verdict,
            "worst_time": _json_time(self.worst_time),
            "first_violation": [_json_time(t) for t in self.first_violation] if self.first_violation else None,
        }
        if self.bounds is not None:
            out["robustness_bounds"] = [_json_float(b) for b in self.bounds]
            out["judged_until"] = _json_time(self.judged_until)
        return out


@dataclass(frozen=True, eq=False)
class MonitorResult:
    requirements: dict[str, RequirementResult]
    ts: float
    samples: int
    t0: float = 0.0

    @property
    def satisfied(self) -> bool:
        return all(r.satisfied for r in self.requirements.values())

    @property
    def fails(self) -> bool:
        """Some requirement fails (an inconclusive one neither holds nor fails)."""
        return any(r.verdict == FAILS for r in self.requirements.values())


def _json_time(x: float | None) -> float | None:
    # k * ts carries binary noise (0.30000000000000004); 12 digits are far below any ts.
    return None if x is None else float(f"{x:.12g}")


def _json_float(x: float) -> float | str:
    if np.isfinite(x):
        return float(x)
    return "inf" if x > 0 else "-inf"


def driving(phi: Formula, rho: Mapping[Formula, np.ndarray], n: int) -> tuple[np.ndarray, int, int, bool]:
    """(signal, first sample, last sample, worst-is-max) that decides rho(phi, 0).

    The window may be empty (first > last): an always/eventually whose window starts past
    the end of the trace.
    """
    match phi:
        case And(args) if args:
            values = [rho[a][0] for a in args]
            return driving(args[int(np.argmin(values))], rho, n)
        case Or(args) if args:
            values = [rho[a][0] for a in args]
            return driving(args[int(np.argmax(values))], rho, n)
        case Always(lo, hi, arg) | Eventually(lo, hi, arg):
            last = n - 1 if hi is None else min(hi, n - 1)
            return rho[arg], lo, last, isinstance(phi, Eventually)
        case When(cond, body, supported, _, ref):
            # the body's own window, counted from the trigger (none: the vacuous value at 0)
            tau = int(triggers(rho[cond], supported, ref, n)[0])
            if tau < n and not uses_time(body):  # (with t, rho[body] reads t from the start)
                match body:
                    case Always(lo, hi, arg) | Eventually(lo, hi, arg):
                        last = n - 1 if hi is None else min(tau + hi, n - 1)
                        return rho[arg], tau + lo, last, isinstance(body, Eventually)
                return rho[body], tau, tau, False
    return rho[phi], 0, 0, False


def _first_run(negative: np.ndarray) -> tuple[int, int] | None:
    """(start, end) of the first maximal run of True, inclusive; None if none."""
    hits = np.flatnonzero(negative)
    if hits.size == 0:
        return None
    start = int(hits[0])
    after = np.flatnonzero(~negative[start:])
    end = start + (int(after[0]) - 1 if after.size else negative.shape[0] - start - 1)
    return start, end


def judge(phi: Formula, rho: Mapping[Formula, np.ndarray], n: int, ts: float, t0: float = 0.0) -> RequirementResult:
    """The verdict of one requirement from the signals of its subformulas."""
    top = rho[phi]
    value = float(top[0])
    sig, first, last, is_max = driving(phi, rho, n)
    worst: int | None = None
    run: tuple[int, int] | None = None
    if first <= last:
        window = sig[first : last + 1]
        pick = int(np.argmax(window) if is_max else np.argmin(window))
        if window[pick] == value:
            worst = first + pick
        if value < 0:
            found = _first_run(window < 0)
            if found is not None:
                run = (first + found[0], first + found[1])
    return RequirementResult(
        robustness=value,
        satisfied=bool(value >= 0),
        worst_time=None if worst is None else t0 + worst * ts,
        first_violation=None if run is None else (t0 + run[0] * ts, t0 + run[1] * ts),
        signal=top,
        worst_index=worst,
        first_violation_index=run,
    )


def evaluate(
    spec: CoreSpec,
    signals: Mapping[str, np.ndarray],
    *,
    ts: float | None = None,
    t0: float = 0.0,
    progress: Progress | None = None,
    end: int | None = None,
) -> MonitorResult:
    """Monitor every requirement of ``spec`` on one trace.

    ``ts`` (seconds per sample) only converts sample indices to times; it defaults to
    ``spec.ts``, the step the spec's intervals were lowered with; ``t0`` is the time of
    sample 0 (times reported are t0 + k * ts).

    ``end`` is the sample the trace's own span ends at (docs/semantics.md, "Beyond the
    horizon"): the schedule's horizon T for a prediction simulated past it, the last sample
    (the default) for a recording. Each requirement is judged on 0 .. max(end, its reach):
    on the samples up to there when the trace has them, else with the missing ones unknown
    (verdict ``inconclusive`` unless every continuation agrees).
    """
    step = spec.ts if ts is None else ts
    names: set[str] = set().union(*(reads(r.formula) for r in spec.requirements))
    signals = with_rates(signals, names, step)  # rate(X) of a recorded X: its forward difference
    _, n = check_signals(signals, names)
    last = n - 1 if end is None else min(int(end), n - 1)
    sizes = [sum(1 for _ in subformulas(r.formula)) for r in spec.requirements]
    total = sum(sizes)
    shared = _Shared(progress, total) if progress is not None else None

    def job(i: int, req: Requirement) -> Callable[[], RequirementResult]:
        def judged() -> RequirementResult:
            sub = None if shared is None else shared.part(i)
            stop = judged_end(req.formula, last)
            if stop <= n - 1:  # every sample it is judged on is in the trace
                mine = signals if stop == n - 1 else {k: np.asarray(v)[: stop + 1] for k, v in signals.items()}
                rho = robustness_signals(req.formula, mine, keep=decisive_nodes(req.formula), progress=sub)
                return judge(req.formula, rho, stop + 1, step, t0)
            _check_tail(req, stop - (n - 1), n, step, spec.path)
            return _judge_unknown(req.formula, signals, n, stop, step, t0, sub)
        return judged

    # a long trace's requirements side by side on the CPUs (numpy's loops let go of the GIL)
    workers = cpus() if n >= PARALLEL_SAMPLES else 1
    verdicts = parallel.run_all([job(i, req) for i, req in enumerate(spec.requirements)], workers)
    results = {req.name: v for req, v in zip(spec.requirements, verdicts, strict=True)}
    return MonitorResult(requirements=results, ts=step, samples=n, t0=t0)


def _judge_unknown(phi: Formula, signals: Mapping[str, np.ndarray], n: int, stop: int, ts: float, t0: float,
                   progress: Progress | None) -> RequirementResult:
    """The verdict of a requirement judged on 0..stop of a trace that ends at n - 1 < stop.

    Its robustness on every continuation lies between its values with every unknown
    predicate sample at -inf and at +inf (the semantics is monotone in each predicate value).
    The robustness reported is that of the part seen (windows cut at the end of the trace, as
    for a requirement that fits), kept inside those bounds; worst time and first violation are
    read off the part seen.
    """
    pad = stop - (n - 1)
    keep = decisive_nodes(phi)
    rho = robustness_signals(phi, signals, keep=keep, progress=progress)
    seen = judge(phi, rho, n, ts, t0)
    low = float(robustness_signals(phi, signals, keep=(), pad=pad, fill=-np.inf)[phi][0])
    high = float(robustness_signals(phi, signals, keep=(), pad=pad, fill=np.inf)[phi][0])
    verdict = HOLDS if low >= 0 else FAILS if high < 0 else INCONCLUSIVE
    value = min(max(seen.robustness, low), high)
    return RequirementResult(
        robustness=value,
        satisfied=verdict == HOLDS,
        worst_time=seen.worst_time,
        first_violation=seen.first_violation if verdict == FAILS else None,
        signal=seen.signal,
        worst_index=seen.worst_index,
        first_violation_index=seen.first_violation_index if verdict == FAILS else None,
        verdict=verdict,
        bounds=(low, high),
        judged_until=t0 + stop * ts,
    )


# The unknown samples after a trace a requirement is judged on at most. Each costs what a
# sample of the trace costs, for the least and again for the greatest robustness; a window of
# 1e6 s on a 2 s recording (5e7 samples) took 50 s and 400 MB per subformula before this limit,
# and one of 1e300 s failed inside numpy. No shorter tail is exact: an operator whose window is
# cut at the judged end is vacuous there, so the values near that end differ from the rest.
_LONGEST_TAIL = 1_000_000

# Samples from which the requirements are judged side by side, one thread per CPU (stlc.monitor.parallel):
# below it a thread's start costs more than it saves.
PARALLEL_SAMPLES = 200_000


def _check_tail(req: Requirement, pad: int, n: int, ts: float, path: str | None) -> None:
    """A clear error for a requirement judged `pad` samples past a trace of n, more than the
    larger of the trace and _LONGEST_TAIL."""
    if pad > max(n, _LONGEST_TAIL):
        span = req.span
        where = f"{path or '<spec>'}:{span.line}:{span.col}: " if span is not None and span.line else ""
        raise TraceError(
            f"{where}error: requirement '{req.name}' is judged {pad * ts:.6g} s ({pad:.3g} samples) past the "
            f"trace's end ({n} samples), where every sample is unknown; at most {max(n, _LONGEST_TAIL):.3g} "
            "samples past it can be judged: shorten its windows or give a longer trace (docs/semantics.md section 7)")


class _Shared:
    """Progress of the requirements' subformulas as part of the whole spec's, from any thread."""

    def __init__(self, progress: Progress, total: int) -> None:
        self.progress, self.total = progress, total
        self.done: dict[int, int] = {}
        self.lock = threading.Lock()

    def part(self, i: int) -> Progress:
        def report(done: int, _count: int) -> None:
            with self.lock:
                self.done[i] = done
                self.progress(sum(self.done.values()), self.total)

        return report


def decisive_nodes(phi: Formula) -> set[Formula]:
    """The subformulas ``driving`` may read: and/or chains and one temporal layer below."""
    match phi:
        case And(args) | Or(args):
            return {phi}.union(*(decisive_nodes(a) for a in args))
        case Always(_, _, arg) | Eventually(_, _, arg):
            return {phi, arg}
        case When(cond, body):
            return {phi, cond} | decisive_nodes(body)
    return {phi}
