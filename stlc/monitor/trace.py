"""Recorded traces from CSV or .npz files: parsed, checked for uniform sampling, resampled.

A CSV trace has a header row naming its columns, one of which is the time column (``t``
unless renamed), and one row per sample. An .npz trace holds one 1-D array per column, or,
instead of a time column, a scalar ``ts`` (and optionally ``t0``). Errors are TraceErrors
that name the file and, for CSV, the line (1-based, the header is line 1).
"""

from __future__ import annotations

import csv
import difflib
import io
import math
import re
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from stlc.errors import TraceError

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

    @property
    def samples(self) -> int:
        return next(iter(self.signals.values())).shape[0] if self.signals else 0


def read_trace(path: str | Path, *, time_column: str = "t", resample: bool = False, step: float | None = None) -> Trace:
    """Read a .csv or .npz trace; ``resample`` interpolates a non-uniform one linearly onto its
    median step, ``step`` any trace onto t0 + k * step (a step that divides the spec's intervals)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".csv":
        t, columns, lines = _read_csv(p, time_column)
    elif suffix == ".npz":
        npz = _read_npz(p, time_column)
        if isinstance(npz, Trace):
            if step is None:
                return npz
            t, columns = npz.t0 + npz.ts * np.arange(npz.samples), npz.signals
        else:
            t, columns = npz
        lines = None
    else:
        raise TraceError(f"{p}: error: unknown trace format {p.suffix or '(no extension)'!r}; expected .csv or .npz")
    return _uniform(t, columns, str(p), lines, resample, step)


# ---- CSV -------------------------------------------------------------------------------


def _read_csv(path: Path, time_column: str) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    data = path.read_bytes()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        utf16 = " (it looks like UTF-16: save it as UTF-8)" if data[:2] in (b"\xff\xfe", b"\xfe\xff") else ""
        raise TraceError(f"{path}:{line}: error: byte 0x{data[exc.start]:02x} is not UTF-8 text; "
                         f"expected a text CSV file in UTF-8{utf16}") from None
    if not text.strip():
        raise TraceError(f"{path}: error: the file is empty; expected a header row such as 't,df'")
    if "\n" not in text:
        text = text.replace("\r", "\n")  # classic Mac line ends
    header_line, _, body = text.partition("\n")
    if not header_line.strip():
        raise TraceError(f"{path}:1: error: the first line is blank; expected the header row (such as 't,df') there")
    names = [c.strip() for c in _fields(path, 1, header_line)]
    _check_header(path, names, time_column)
    data, lines = _fast_rows(body, len(names))
    if data is None:
        data, lines = _slow_rows(path, body, names)
    if data.shape[0] == 0:
        raise TraceError(f"{path}:1: error: the trace has a header but no samples")
    columns = {name: np.ascontiguousarray(data[:, i]) for i, name in enumerate(names)}
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise TraceError(f"{path}:{lines[row]}: error: column {names[col]!r} is {data[row, col]}; expected a finite number")
    t = columns.pop(time_column)
    return t, columns, lines


def _fields(path: Path, lineno: int, line: str) -> list[str]:
    try:
        return next(csv.reader([line]))
    except csv.Error as exc:
        what = "a carriage return (\\r) inside the line" if "new-line" in str(exc) else str(exc)
        raise TraceError(f"{path}:{lineno}: error: not a CSV row: {what}; expected one row per line") from None


def _check_header(path: Path, names: list[str], time_column: str) -> None:
    for i, name in enumerate(names):
        if not name:
            raise TraceError(f"{path}:1:{_col_of(names, i)}: error: column {i + 1} of the header has no name")
        if name in names[:i]:
            raise TraceError(f"{path}:1:{_col_of(names, i)}: error: column {name!r} appears twice in the header")
        try:
            float(name)
        except ValueError:
            continue
        raise TraceError(f"{path}:1: error: the first row {','.join(names)!r} looks like data; expected a header row of column names")
    if time_column not in names:
        # A one-column header holding ';' or tabs is a CSV with another separator.
        sep = next((s for s in (";", "\t") if len(names) == 1 and s in names[0]), None)
        hint = f" (fields must be separated by ',', this header uses {sep!r})" if sep else " (use --time-column to name another)"
        if names[0].startswith("#"):
            hint = " (the first line must be the header: remove the comment lines above it)"
        raise TraceError(f"{path}:1: error: no time column {time_column!r}{_did_you_mean(time_column, names)}; "
                         f"the header has {', '.join(names)}{hint}")


def _separator_hint(text: str) -> str:
    """A row of a CSV written with ';' or tabs (a spreadsheet's export in many locales) reads as one field."""
    sep = next((s for s in (";", "\t") if s in text), None)
    return f" (fields must be separated by ',', this line uses {sep!r})" if sep else ""


def _col_of(names: list[str], i: int) -> int:
    return sum(len(n) + 1 for n in names[:i]) + 1


def _fast_rows(body: str, width: int) -> tuple[np.ndarray | None, np.ndarray]:
    """np.loadtxt when every line is a well-formed row (then row i is line i + 2)."""
    if not body.strip():
        return np.empty((0, width)), np.empty(0, dtype=np.int64)
    expected = body.count("\n") + (0 if body.endswith("\n") or not body else 1)
    try:
        data = np.loadtxt(io.StringIO(body), delimiter=",", comments=None, ndmin=2, dtype=np.float64)
    except ValueError:
        return None, np.empty(0, dtype=np.int64)
    if data.shape[0] != expected or (data.size and data.shape[1] != width):
        return None, np.empty(0, dtype=np.int64)
    return data.reshape(-1, width), np.arange(2, data.shape[0] + 2)


def _slow_rows(path: Path, body: str, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Row by row, for the first malformed line's exact position (blank lines are skipped)."""
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, line in enumerate(body.splitlines(), 2):
        if not line.strip():
            continue
        fields = _fields(path, lineno, line)
        if len(fields) != len(names):
            raise TraceError(f"{path}:{lineno}: error: {len(fields)} fields, expected {len(names)} ({', '.join(names)})"
                             + _separator_hint(line))
        row: list[float] = []
        col = 1
        for name, field in zip(names, fields):
            try:
                row.append(float(field))
            except ValueError:
                raise TraceError(f"{path}:{lineno}:{col}: error: {field.strip()!r} in column {name!r} is not a number"
                                 + _separator_hint(field)) from None
            col += len(field) + 1
        rows.append(row)
        lines.append(lineno)
    return np.array(rows, dtype=np.float64).reshape(-1, len(names)), np.array(lines, dtype=np.int64)


# ---- npz -------------------------------------------------------------------------------


_NPZ_EXPECTED = "expected a .npz archive of 1-D arrays, as numpy.savez writes"


def _read_npz(path: Path, time_column: str) -> Trace | tuple[np.ndarray, dict[str, np.ndarray]]:
    _check_zip(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {name: np.asarray(npz[name]) for name in npz.files}
    except (ValueError, OSError, zipfile.BadZipFile, EOFError, NotImplementedError, zlib.error) as exc:
        # NotImplementedError and zlib.error: a damaged zip header or compressed member
        raise TraceError(f"{path}: error: not a readable .npz file ({exc})") from None
    if not arrays:
        raise TraceError(f"{path}: error: the file holds no arrays")
    scalars = {name: arrays.pop(name) for name in ("ts", "t0") if name in arrays and arrays[name].ndim == 0}
    if time_column not in arrays and "ts" in scalars:
        columns = _npz_columns(path, arrays)
        ts = _scalar(path, "ts", scalars["ts"])
        t0 = _scalar(path, "t0", scalars.get("t0", np.float64(0.0)))
        if not ts > 0:
            raise TraceError(f"{path}: error: 'ts' is {ts}; expected a positive step in seconds")
        return Trace(columns, ts, t0, str(path))
    if time_column not in arrays:
        raise TraceError(f"{path}: error: no time array {time_column!r}{_did_you_mean(time_column, list(arrays))}; "
                         f"the file has {', '.join(arrays)} (use --time-column, or store a scalar 'ts')")
    columns = _npz_columns(path, arrays)
    return columns.pop(time_column), columns


def _check_zip(path: Path) -> None:
    """A .npz is a zip file; np.load would read a .npy as one array, and text as a pickle."""
    with path.open("rb") as fh:
        head = fh.read(6)
    if head[:4] in (b"PK\x03\x04", b"PK\x05\x06"):  # a zip's first entry, or an empty zip
        return
    what = ("an empty file" if not head else "a .npy file (one array, as numpy.save writes)"
            if head == b"\x93NUMPY" else "not a zip file")
    raise TraceError(f"{path}: error: not a readable .npz file: {what}; {_NPZ_EXPECTED}")


def _scalar(path: Path, name: str, value: np.ndarray) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TraceError(f"{path}: error: {name!r} is {value!r}; expected a number of seconds") from None
    if not np.isfinite(x):
        raise TraceError(f"{path}: error: {name!r} is {x}; expected a finite number of seconds")
    return x


def _npz_columns(path: Path, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    length = None
    for name, arr in arrays.items():
        if arr.ndim != 1:
            raise TraceError(f"{path}: error: array {name!r} has shape {arr.shape}; expected one dimension")
        if (not np.issubdtype(arr.dtype, np.number) and arr.dtype != bool) or np.iscomplexobj(arr):
            raise TraceError(f"{path}: error: array {name!r} has dtype {arr.dtype}; expected real numbers")
        col = np.ascontiguousarray(arr, dtype=np.float64)
        if length is None:
            length = col.shape[0]
        elif col.shape[0] != length:
            raise TraceError(f"{path}: error: array {name!r} has {col.shape[0]} samples, expected {length}")
        bad = np.flatnonzero(~np.isfinite(col))
        if bad.size:
            raise TraceError(f"{path}: error: array {name!r} is {col[bad[0]]} at sample {bad[0]}; expected finite numbers")
        out[name] = col
    if not length:
        raise TraceError(f"{path}: error: the trace has no samples")
    return out


# ---- sampling --------------------------------------------------------------------------


def _where(path: str, lines: np.ndarray | None, row: int) -> str:
    return f"{path}:{lines[row]}" if lines is not None else f"{path}: sample {row}"


def _uniform(t: np.ndarray, columns: dict[str, np.ndarray], path: str, lines: np.ndarray | None, resample: bool,
             step: float | None = None) -> Trace:
    n = t.shape[0]
    if n == 1:
        raise TraceError(f"{path}: error: the trace has a single sample, so its step is unknown; expected two or more")
    dt = np.diff(t)
    back = np.flatnonzero(dt <= 0)
    if back.size:
        i = int(back[0]) + 1
        raise TraceError(f"{_where(path, lines, i)}: error: time {t[i]:g} does not increase (previous sample: {t[i - 1]:g})")
    if step is not None:
        return _onto(t, columns, path, step)
    h = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt - h) > UNIFORM_RTOL * h)
    if off.size == 0:
        return Trace(columns, step_of(t), float(t[0]), path)
    if not resample:
        i = int(off[0]) + 1
        raise TraceError(f"{_where(path, lines, i)}: error: non-uniform sampling: step {dt[i - 1]:g} s from t = {t[i - 1]:g} "
                         f"to t = {t[i]:g}, but the median step is {h:g} s (use --resample to interpolate linearly)")
    h = _snap(h, lambda c: abs(c - h) <= UNIFORM_RTOL * h)  # our grid: a round step if one is close
    return _onto(t, columns, path, h)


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
    k = np.arange(n)

    def residual(c: float) -> float:
        return float(np.max(np.abs(t - (t0 + k * c))))

    slack = 2 * residual(estimate) + 1e-12 * max(1.0, float(np.max(np.abs(t))))
    last = float(t[-1])
    # the end point first: most candidates fail there, in O(1)
    return _snap(estimate, lambda c: abs(last - (t0 + (n - 1) * c)) <= slack and residual(c) <= slack)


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


_UNIT_SUFFIX = re.compile(r"\s*[\[(][^\])]*[\])]\s*$")  # "df [Hz]", "t (s)": units in a header


def _did_you_mean(name: str, options: list[str]) -> str:
    with_unit = [o for o in options if _UNIT_SUFFIX.sub("", o) == name]
    if with_unit:
        return f" (column {with_unit[0]!r} has a unit in its name: rename it {name!r})"
    folded = {o.lower(): o for o in options}  # a case slip ("dF" for "df") is the commonest typo
    close = difflib.get_close_matches(name.lower(), list(folded), n=1)
    return f" (did you mean {folded[close[0]]!r}?)" if close else ""


def require_signals(trace: Trace, needed: dict[str, str]) -> None:
    """Every signal a requirement names must be a column; ``needed`` maps signal -> user.

    The user is whatever helps find the reference (e.g. "requirement nadir at spec:3:1").
    """
    names = sorted(trace.signals)
    for signal in sorted(needed):
        if signal not in trace.signals:
            raise TraceError(f"{trace.path}: error: signal {signal!r} ({needed[signal]}) is not in the trace"
                             f"{_did_you_mean(signal, names)}; the trace has {', '.join(names) or 'no signals'}")
