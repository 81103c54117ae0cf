"""What a plot marks, computed without matplotlib: a signal's threshold levels, the runs where
a requirement fails, a long trace's min/max envelope."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from stlc import logic
from stlc.monitor import robustness_signal

# A panel draws at most this many points; longer traces are reduced to their min/max envelope
# per bucket, so that no extreme (the thing a threshold is about) is dropped.
MAX_POINTS = 20_000


def thresholds(spec: logic.CoreSpec, signal: str = "df") -> list[float]:
    """Levels of the predicates that bound `signal` alone (`|df| <= 0.5` gives -0.5 and 0.5).

    A shifted term (`df(-500 ms) >= -0.3`) bounds the signal at another time, not the curve
    drawn at its own time: it is no threshold line.
    """
    levels: set[float] = set()
    for req in spec.requirements:
        for f in logic.subformulas(req.formula):
            if (isinstance(f, logic.Pred) and len(f.terms) == 1 and not f.lags and f.terms[0][0] == signal
                    and f.terms[0][1] != 0):
                levels.add(round(-f.const / f.terms[0][1], 12))
    return sorted(levels)


def main_signal(spec: logic.CoreSpec, available: Sequence[str], preferred: str = "df") -> str:
    """The signal the top panel shows: `df` on a microgrid, else the first one the spec bounds."""
    if preferred in available:
        return preferred
    for req in spec.requirements:
        for f in logic.subformulas(req.formula):
            if isinstance(f, logic.Pred):
                for name, _ in f.terms:
                    if name in available:
                        return name
    return next(iter(available))


def fails_somewhere(result: Any) -> bool:
    """Whether a requirement's result (a monitor verdict) has samples to shade: it fails with a
    finite robustness. ±inf is an empty window (an eventually past the trace's end gives -inf):
    nothing failed at any sample, and the reports call it inconclusive, not failing."""
    return not result.satisfied and math.isfinite(float(result.robustness))


def violation_bounds(req: logic.Requirement, samples: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """First and last samples (two int arrays) of each run where the requirement's body fails
    (the body of a top-level always; the requirement itself at 0 otherwise). Arrays, not
    tuples: a noisy 1e6-sample trace fails in hundreds of thousands of runs."""
    f = req.formula
    body = f.arg if isinstance(f, logic.Always) else f
    lo = f.lo if isinstance(f, logic.Always) else 0
    rho = robustness_signal(body, samples)
    if not isinstance(f, logic.Always):
        hit = np.array([0] if rho[0] < 0 else [], dtype=np.int64)
        return hit, hit.copy()
    hi = len(rho) - 1 if f.hi is None else min(f.hi, len(rho) - 1)
    bad = np.zeros(len(rho), dtype=bool)
    bad[lo : hi + 1] = rho[lo : hi + 1] < 0
    edges = np.diff(np.concatenate(([False], bad, [False])).astype(np.int8))
    return np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1


def violation_runs(req: logic.Requirement, samples: dict[str, np.ndarray]) -> list[tuple[int, int]]:
    """Sample ranges [i, j] where the requirement's body fails (`violation_bounds` as pairs)."""
    starts, ends = violation_bounds(req, samples)
    return list(zip(starts.tolist(), ends.tolist()))


def merged_bounds(starts: np.ndarray, ends: np.ndarray, gap: int) -> list[tuple[int, int]]:
    """`merged_runs` on arrays, without a Python loop over the runs."""
    if starts.size == 0:
        return []
    keep = np.flatnonzero(starts[1:] - ends[:-1] > gap)  # a gap wide enough ends a merged run
    first = np.concatenate(([0], keep + 1))
    last = np.concatenate((keep, [starts.size - 1]))
    return list(zip(starts[first].tolist(), ends[last].tolist()))


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to at most about `max_points` points that keep every bucket's min and max."""
    n = len(y)
    if n <= max_points:
        return t, y
    width = -(-n // (max_points // 2))
    cut = n - n % width
    yb = y[:cut].reshape(-1, width)
    lo, hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(len(yb))
    idx = np.stack([rows * width + first, rows * width + second], axis=1).ravel()
    idx = np.concatenate([idx, np.arange(cut, n)])
    return t[idx], y[idx]


def merged_runs(runs: Sequence[tuple[int, int]], gap: int) -> list[tuple[int, int]]:
    """Runs [i, j] joined where fewer than `gap` samples separate them: a noisy trace can fail
    in thousands of short runs, which drawn one by one take seconds and look like one band."""
    out: list[tuple[int, int]] = []
    for i, j in runs:
        if out and i - out[-1][1] <= gap:
            out[-1] = (out[-1][0], j)
        else:
            out.append((i, j))
    return out
