""".npz traces: one 1-D array per column, and a time array or a scalar step ``ts`` (and ``t0``)."""

from __future__ import annotations

import zipfile
import zlib
from pathlib import Path

import numpy as np

from stlc.errors import TraceError
from stlc.monitor.readers.columns import Columns, did_you_mean

_EXPECTED = "expected a .npz archive of 1-D arrays, as numpy.savez writes"


def read(path: Path, time_column: str) -> Columns:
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
        columns = _columns(path, arrays)
        ts = _scalar(path, "ts", scalars["ts"])
        t0 = _scalar(path, "t0", scalars.get("t0", np.array(0.0)))
        if not ts > 0:
            raise TraceError(f"{path}: error: 'ts' is {ts}; expected a positive step in seconds")
        return Columns(str(path), columns, None, ts=ts, t0=t0)
    if time_column not in arrays:
        raise TraceError(f"{path}: error: no time array {time_column!r}{did_you_mean(time_column, list(arrays))}; "
                         f"the file has {', '.join(arrays)} (use --time-column, or store a scalar 'ts')")
    columns = _columns(path, arrays)
    return Columns(str(path), columns, columns.pop(time_column))


def _check_zip(path: Path) -> None:
    """A .npz is a zip file; np.load would read a .npy as one array, and text as a pickle."""
    with path.open("rb") as fh:
        head = fh.read(6)
    if head[:4] in (b"PK\x03\x04", b"PK\x05\x06"):  # a zip's first entry, or an empty zip
        return
    what = ("an empty file" if not head else "a .npy file (one array, as numpy.save writes)"
            if head == b"\x93NUMPY" else "not a zip file")
    raise TraceError(f"{path}: error: not a readable .npz file: {what}; {_EXPECTED}")


def _scalar(path: Path, name: str, value: np.ndarray) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise TraceError(f"{path}: error: {name!r} is {value!r}; expected a number of seconds") from None
    if not np.isfinite(x):
        raise TraceError(f"{path}: error: {name!r} is {x}; expected a finite number of seconds")
    return x


def _columns(path: Path, arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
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
        if not np.isfinite(col).all():  # one pass; the position only when there is something to report
            bad = np.flatnonzero(~np.isfinite(col))
            raise TraceError(f"{path}: error: array {name!r} is {col[bad[0]]} at sample {bad[0]}; expected finite numbers")
        out[name] = col
    if not length:
        raise TraceError(f"{path}: error: the trace has no samples")
    return out
