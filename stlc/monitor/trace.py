"""Recorded traces: read (stlc.monitor.readers, one module per format), mapped onto the spec's
signals (stlc.monitor.channels), checked for uniform sampling, resampled.

Formats: CSV with a header row, .npz, Parquet and Arrow, COMTRADE (.cfg + .dat, or .cff).
docs/traces.md says what each must hold. Errors are TraceErrors that name the file and,
for text formats, the line (1-based, a CSV's header is line 1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from stlc.errors import TraceError
from stlc.logic.names import rate_of
from stlc.monitor import channels as _channels
from stlc.monitor.channels import ChannelMap
from stlc.monitor.readers import read_columns
from stlc.monitor.readers.columns import did_you_mean, listing, where

# A step may differ from the median step by this fraction (CSV exports round times).
UNIFORM_RTOL = 1e-3
# A resampled trace may have this many samples, or ten times the original's if that is more:
# a step far finer than the trace's only interpolates, and 2e9 samples exhaust the memory.
MAX_RESAMPLED = 1_000_000


@dataclass(frozen=True, eq=False)
class Trace:
    """Uniformly sampled signals: sample k is at time t0 + k * ts."""

    signals: dict[str, np.ndarray]
    ts: float
    t0: float
    path: str
    resampled: bool = False
    units: Mapping[str, str] = field(default_factory=dict)
    unusable: Mapping[str, str] = field(default_factory=dict)  # channel -> why it is not among the signals

    @property
    def samples(self) -> int:
        return next(iter(self.signals.values())).shape[0] if self.signals else 0


def read_trace(path: str | Path, *, time_column: str = "t", resample: bool = False, step: float | None = None,
               channels: ChannelMap | None = None) -> Trace:
    """Read a trace file; ``channels`` maps its channels onto signals, ``resample`` interpolates
    a non-uniform trace linearly onto its median step, ``step`` any trace onto t0 + k * step
    (a step that divides the spec's intervals)."""
    p = Path(path)
    cols = _channels.apply(read_columns(p, time_column), channels or ChannelMap())
    if cols.t is None:  # a step stored with the samples
        assert cols.ts is not None
        if step is None:
            return Trace(cols.columns, cols.ts, cols.t0, str(p), units=cols.units, unusable=cols.unusable)
        t = cols.t0 + cols.ts * np.arange(cols.samples)
    else:
        t = cols.t
    trace = _uniform(t, cols.columns, str(p), cols.lines, resample, step, where_path=cols.sample_file)
    if cols.units or cols.unusable:
        trace = Trace(trace.signals, trace.ts, trace.t0, trace.path, trace.resampled, cols.units, cols.unusable)
    return trace


# ---- sampling --------------------------------------------------------------------------


def _uniform(t: np.ndarray, columns: dict[str, np.ndarray], path: str, lines: np.ndarray | range | None, resample: bool,
             step: float | None = None, *, where_path: str | None = None) -> Trace:
    at = where_path or path  # the file the samples are in (a COMTRADE .dat, not its .cfg)
    n = t.shape[0]
    if n == 1:
        raise TraceError(f"{at}: error: the trace has a single sample, so its step is unknown; expected two or more")
    lo, hi, back = _steps(t)
    if back is not None:
        i = back + 1
        raise TraceError(f"{where(at, lines, i)}: error: time {t[i]:g} does not increase (previous sample: {t[i - 1]:g})")
    if step is not None:
        return _onto(t, columns, path, step)
    if hi - lo <= UNIFORM_RTOL * lo:
        # every step is within the tolerance of any value in [lo, hi], the median included:
        # the verdict of the median test below, without its O(n log n) partition
        return Trace(columns, step_of(t), float(t[0]), path)
    dt = np.diff(t)
    h = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - h) > UNIFORM_RTOL * h)
    if off.size == 0:
        return Trace(columns, step_of(t), float(t[0]), path)
    if not resample:
        i = int(off[0]) + 1
        raise TraceError(f"{where(at, lines, i)}: error: non-uniform sampling: step {dt[i - 1]:g} s from t = {t[i - 1]:g} "
                         f"to t = {t[i]:g}, but the median step is {h:g} s (use --resample to interpolate linearly)")
    h = _snap(h, lambda c: abs(c - h) <= UNIFORM_RTOL * h)  # our grid: a round step if one is close
    return _onto(t, columns, path, h)


# Samples per piece of the checks below: 512 KB of float64, within a core's L2 cache. A trace of
# 1e6 samples is 8 MB a column; a pass over it from memory costs 4-5 ms on this machine, and the
# checks made ten such passes (diff, compare, min, max; arange, *, +, -, max, min).
_BLOCK = 1 << 16


def _steps(t: np.ndarray) -> tuple[float, float, int | None]:
    """min and max of diff(t), and the first i with t[i + 1] <= t[i] (None when t increases),
    piece by piece: what np.diff and three passes over it say, in one pass over t."""
    n = t.shape[0]
    lows, highs = [], []
    for i in range(0, n - 1, _BLOCK):
        d = np.subtract(t[i + 1:i + 1 + _BLOCK], t[i:min(i + _BLOCK, n - 1)])
        bad = np.flatnonzero(d <= 0)
        if bad.size:
            return float("nan"), float("nan"), i + int(bad[0])
        lows.append(d.min())
        highs.append(d.max())
    return float(np.min(lows)), float(np.max(highs)), None


def _onto(t: np.ndarray, columns: dict[str, np.ndarray], path: str, h: float) -> Trace:
    """Linear interpolation onto t0 + k h, k = 0 .. floor((t_last - t0) / h)."""
    span = float(t[-1]) - float(t[0])
    steps = span / h * (1 + 1e-12)
    if steps < 1:
        raise TraceError(f"{path}: error: a step of {h:g} s is longer than the trace ({span:g} s)")
    limit = max(MAX_RESAMPLED, 10 * t.shape[0])
    if not np.floor(steps) + 1 <= limit:  # also a step so small that span / h overflows
        made = np.floor(steps) + 1
        shown = f"{made:.0f}" if made < 1e15 else f"{made:.3g}"
        least = span / (limit - 1)
        unit = 10.0 ** (math.floor(math.log10(least)) - 2)
        raise TraceError(f"{path}: error: a step of {h:g} s makes {shown} samples of the trace's {span:g} s "
                         f"(it has {t.shape[0]}); at most {limit} (a step of at least {math.ceil(least / unit) * unit:.3g} s)")
    count = int(np.floor(steps)) + 1
    grid = float(t[0]) + h * np.arange(count)
    grid[-1] = min(grid[-1], float(t[-1]))
    return Trace({name: np.interp(grid, t, y) for name, y in columns.items()}, h, float(t[0]), path, resampled=True)


def step_of(t: np.ndarray) -> float:
    """The step of uniformly sampled times, snapped to a round value when the times allow.

    The plain estimate (t[-1] - t[0]) / (N - 1) inherits the rounding of exported times
    (a 60 frames/s PMU export printed to 6 decimals gives 0.0166666668), while the spec's
    intervals must come out as whole numbers of steps. So the step is 1/f for a whole rate
    f in Hz, or else the decimal with the fewest significant digits, provided t0 + k * step
    fits the times as well as the estimate does (twice its largest residual, plus 1e-12 of
    the largest time); the estimate itself otherwise.
    """
    n = t.shape[0]
    t0 = float(t[0])
    estimate = (float(t[-1]) - t0) / (n - 1)

    def residual(c: float) -> float:
        highs, lows = [], []
        for i in range(0, n, _BLOCK):  # in pieces that stay in the cache: one pass over t in memory
            buf = np.arange(i, min(i + _BLOCK, n), dtype=np.float64)
            buf *= c
            buf += t0
            np.subtract(t[i:i + _BLOCK], buf, out=buf)
            highs.append(buf.max())
            lows.append(buf.min())
        return float(max(np.max(highs), -np.min(lows)))  # NaN propagates as through one array

    base = residual(estimate)
    slack = 2 * base + 1e-12 * max(1.0, abs(t0), abs(float(t[-1])))  # t increases: its extremes are its ends
    last = float(t[-1])

    def fits(c: float) -> bool:
        if abs(last - (t0 + (n - 1) * c)) > slack:  # the end point first: most candidates fail there, in O(1)
            return False
        # residual(c) <= residual(estimate) + (n - 1) |c - estimate|: no pass needed when that fits
        return base + (n - 1) * abs(c - estimate) <= slack or residual(c) <= slack

    return _snap(estimate, fits)


def _snap(x: float, fits) -> float:  # type: ignore[no-untyped-def]
    """1/round(1/x) if it fits, else the shortest decimal near x that fits, else x."""
    inverse = 1.0 / x
    rate = round(inverse) if np.isfinite(inverse) else 0  # a subnormal step has no rate
    if rate >= 1 and fits(1.0 / rate):
        return 1.0 / rate
    for digits in range(1, 16):
        c = float(f"{x:.{digits}g}")
        if c > 0 and fits(c):
            return c
    return x


def require_signals(trace: Trace, needed: dict[str, str]) -> None:
    """Every signal a requirement names must be a column; ``needed`` maps signal -> user.

    The user is whatever helps find the reference (e.g. "requirement nadir at spec:3:1").
    """
    names = sorted(trace.signals)
    for wanted in sorted(needed):
        signal = wanted
        while signal not in trace.signals and rate_of(signal) is not None:
            signal = rate_of(signal)  # type: ignore[assignment]  # rate(X) of a recording: X's forward difference
        if signal in trace.signals:
            continue
        if signal != wanted:
            needed = {**needed, signal: f"in {wanted}, {needed[wanted]}"}
        if signal in trace.unusable:
            raise TraceError(f"{trace.path}: error: signal {signal!r} ({needed[signal]}) {trace.unusable[signal]}, "
                             "so it cannot be monitored")
        raise TraceError(f"{trace.path}: error: signal {signal!r} ({needed[signal]}) is not in the trace"
                         f"{did_you_mean(signal, names + list(trace.unusable))}; "
                         f"the trace has {listing(names, trace.units, trace.unusable)}"
                         f" (--signal {signal}=CHANNEL reads it from another channel)")
