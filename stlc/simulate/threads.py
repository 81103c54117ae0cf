"""Run the integrator with single-threaded BLAS (best effort, OpenBLAS only).

The stiff solver factorises matrices of size 7 + 10 n (27 for 2 WTGs, 107 for 10) hundreds
of times. OpenBLAS threads such small factorisations over every core, and on a shared machine
the threads spin against other processes: measured here, a 10-WTG run took 2.5 s instead of
0.65 s and twice the CPU. `single_threaded_blas` sets the thread count of every OpenBLAS
already loaded in the process to 1 for the duration of a block and restores it afterwards.
It does nothing where the libraries cannot be found (not Linux, another BLAS); results never
depend on it, only the time.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator
from functools import lru_cache


@lru_cache(maxsize=1)
def _openblas() -> tuple[tuple[object, object], ...]:
    """(set, get) function pairs of the OpenBLAS copies mapped into this process."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower() and ".so" in line}
    except OSError:
        return ()
    found = []
    for path in sorted(p for p in paths if p.startswith("/")):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in ("scipy_openblas", "openblas"):
            for suffix in ("64_", ""):
                setter = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                getter = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                if setter is not None and getter is not None:
                    getter.restype = ctypes.c_int
                    setter.argtypes = [ctypes.c_int]
                    found.append((setter, getter))
                    break
            else:
                continue
            break
    return tuple(found)


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    libs = _openblas()
    before = [get() for _, get in libs]  # type: ignore[operator]
    try:
        for setter, _ in libs:
            setter(1)  # type: ignore[operator]
        yield
    finally:
        for (setter, _), n in zip(libs, before):
            setter(n)  # type: ignore[operator]
