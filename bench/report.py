"""Benchmark: size and writing time of `stlc monitor --report` on a long trace.

    python bench/report.py                 # 1e6 samples (the issue's case), a table on stdout
    python bench/report.py --samples 200000

A synthetic PMU-like trace (df: a 0.7 Hz dip with recovery plus noise, rocof its derivative),
as .npz, monitored against a spec with a nadir limit, a RoCoF limit and a recovery band that
fail on many short noisy runs. Timed separately: reading the trace, the monitor itself
(`stlc.monitor.evaluate`), and the report on top of it (`stlc.cli.report.monitor_report`:
failing intervals, statistics, the figure as SVG, rendering and the atomic write). The
issue's bounds: the report < 2 MB, written in < 2 s beyond the monitor.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from stlc.cli.report import monitor_report  # noqa: E402
from stlc.dsl import load_spec  # noqa: E402
from stlc.monitor import evaluate  # noqa: E402
from stlc.monitor.trace import read_trace  # noqa: E402

SPEC = """\
requirement nadir: always |df| <= 0.5 Hz
requirement rocof: always |rocof| <= 1.5 Hz/s
requirement recovery: always (|df| >= 0.45 Hz -> eventually[0, 1 s] always[0, 0.5 s] |df| <= 0.45 Hz)
"""


def make_trace(path: Path, n: int, ts: float) -> None:
    rng = np.random.default_rng(7)
    t = np.arange(n) * ts
    span = t[-1] if n > 1 else 1.0
    dip = -0.7 * np.sin(np.clip(t / (0.3 * span), 0, 1) * np.pi / 2) * np.exp(-np.clip(t - 0.3 * span, 0, None) / (0.2 * span))
    df = dip + 0.02 * rng.standard_normal(n)
    np.savez(path, t=t, df=df, rocof=np.gradient(df, ts))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--ts", type=float, default=0.001)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        trace, spec, out = Path(tmp) / "pmu.npz", Path(tmp) / "spec.stl", Path(tmp) / "report.html"
        make_trace(trace, args.samples, args.ts)
        spec.write_text(SPEC, encoding="utf-8")
        t0 = time.perf_counter()
        data = read_trace(str(trace))
        t_read = time.perf_counter() - t0
        core = load_spec(str(spec), ts=data.ts)
        t0 = time.perf_counter()
        result = evaluate(core, data.signals, ts=data.ts, t0=data.t0)
        t_monitor = time.perf_counter() - t0
        t0, c0 = time.perf_counter(), time.process_time()
        import matplotlib.pyplot  # noqa: F401  (what any figure costs first; timed on its own)

        t_import, c_import = time.perf_counter() - t0, time.process_time() - c0
        t0, c0 = time.perf_counter(), time.process_time()
        monitor_report(str(out), spec_path=str(spec), trace_path=str(trace), core=core, data=data, result=result,
                       params={})
        t_report, c_report = time.perf_counter() - t0, time.process_time() - c0
        size = os.path.getsize(out)
        fails = {n: r.satisfied for n, r in result.requirements.items()}
    print(f"{args.samples} samples at ts = {args.ts:g} s; verdicts {fails}")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print("| read the trace | monitor | import matplotlib (CPU) | report beyond the monitor (CPU) | report size |")
    print("|---:|---:|---:|---:|---:|")
    print(f"| {t_read:.2f} s | {t_monitor:.2f} s | {t_import:.2f} s ({c_import:.2f} s) | {t_report:.2f} s "
          f"({c_report:.2f} s) | {size / 1e6:.2f} MB |")
    # Wall time is what the bound is about; on a loaded machine CPU time says what the work costs.
    ok = size < 2e6 and t_import + t_report < 2.0
    print("within the bounds (< 2 MB, < 2 s)" if ok else "OUTSIDE the bounds (< 2 MB, < 2 s)")


if __name__ == "__main__":
    main()
