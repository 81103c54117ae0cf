"""Benchmark: stlc's robustness monitor against RTAMT's discrete-time offline monitor.

    python bench/monitor.py                       # 1e3 .. 1e7 samples, RTAMT up to 1e6
    python bench/monitor.py --sizes 1e3,1e4 --rtamt-max 1e4 --no-cli --no-rss

Both specs of the issue (and a bounded until) at ts = 0.02 s, on the same synthetic frequency traces (repeated
load-step responses with measurement noise). For each size: the median wall time of stlc
and of RTAMT (when `import rtamt` works; `pip install rtamt`, the `bench` extra), a check
that both give the same robustness (the whole signal up to 1e5 samples, rho at 0 above),
the throughput ratio, stlc's peak traced memory (tracemalloc: the monitor's own arrays)
and, in a fresh process, the peak RSS while monitoring (interpreter, imports and the trace
included). The plain loop reference
(stlc.monitor.reference) is timed on small traces for a second ratio. Finally the CLI,
`python -m stlc monitor`, on a 1e6-sample .npz (wall time including interpreter start).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

from stlc.dsl import lower_text
from stlc.logic.formula import Formula
from stlc.monitor import reference, robustness_signal

TS = 0.02
SPECS = {
    "recovery": (
        "always (|df| >= 0.45 -> eventually[0, 1 s] always |df| <= 0.45)",
        "always((abs(df) >= 0.45) -> (eventually[0:1](always(abs(df) <= 0.45))))",
    ),
    "nadir": ("always |df| <= 0.5", "always(abs(df) <= 0.5)"),
    # RTAMT's until excludes the witness sample from the left operand (docs/semantics.md),
    # so stlc's `l until r` is RTAMT's `l until (l and r)`.
    "until": (
        "|df| <= 0.5 until[0, 1 s] |df| <= 0.1",
        "(abs(df) <= 0.5) until[0:1] ((abs(df) <= 0.5) and (abs(df) <= 0.1))",
    ),
}
# RTAMT's bounded until is O(n * w^2) (w = 51 samples here): only on small traces.
RTAMT_CAP = {"until": 10**4}


def trace(n: int, seed: int = 0) -> np.ndarray:
    """A load step every 20 s: a damped swing whose peak varies around the 0.45 Hz band."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * TS
    phase = t % 20.0
    peaks = 0.40 + 0.12 * rng.random(int(t[-1] // 20.0) + 1)
    swing = -peaks[(t // 20.0).astype(int)] * np.exp(-phase / 2.5) * np.sin(1.6 * phase + 0.4) / np.sin(1.4)
    return swing + 0.004 * rng.standard_normal(n)


def formula(name: str) -> Formula:
    return lower_text(f"requirement {name}: {SPECS[name][0]}", ts=TS).requirements[0].formula


def median_time(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    times, value = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), value


def rtamt_monitor(name: str) -> Callable[[np.ndarray], np.ndarray] | None:
    try:
        import rtamt  # type: ignore[import-not-found]
    except ImportError:
        return None

    def run(df: np.ndarray) -> np.ndarray:
        spec = rtamt.StlDiscreteTimeOfflineSpecification()
        spec.declare_var("df", "float")
        spec.set_sampling_period(int(round(TS * 1000)), "ms", 0.1)
        spec.spec = SPECS[name][1]
        spec.parse()
        t = (np.arange(df.size) * TS).tolist()
        return np.array([v for _, v in spec.evaluate({"time": t, "df": df.tolist()})])

    return run


def peak_rss_mb(name: str, n: int) -> float:
    """Peak RSS (VmHWM) of a fresh process while it monitors an n-sample trace (MB).

    The trace is built first and the high-water mark reset (clear_refs 5) before the
    monitor runs, so the figure is the interpreter, the trace and the monitor's own peak,
    not the synthetic trace's construction. VmHWM rather than ru_maxrss: Linux carries
    ru_maxrss over from the forked parent.
    """
    code = (
        "import sys; sys.path.insert(0, 'bench'); import monitor as b; "
        f"from stlc.monitor import robustness_signal; df = b.trace({n}); phi = b.formula({name!r}); "
        "open('/proc/self/clear_refs', 'w').write('5'); "
        "robustness_signal(phi, {'df': df}); "
        "print([l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')][0])"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=_root())
    return int(res.stdout.strip()) / 1024


def _root() -> Path:
    return Path(__file__).resolve().parents[1]


def bench_cli(n: int, repeats: int) -> tuple[float, float, float]:
    """Median wall times on an n-sample .npz: `python -m stlc monitor`, `python -m stlc
    --help` (interpreter and import start-up), and the command in-process (CliRunner)."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "paper.stl"
        spec.write_text("".join(f"requirement {k}: {SPECS[k][0]}\n" for k in ("recovery", "nadir")))
        npz = Path(tmp) / "trace.npz"
        np.savez(npz, t=np.arange(n) * TS, df=trace(n))
        cmd = [sys.executable, "-m", "stlc", "monitor", str(spec), str(npz), "--json"]
        run = lambda: subprocess.run(cmd, capture_output=True, text=True, cwd=_root())  # noqa: E731
        elapsed, res = median_time(run, repeats)
        if res.returncode not in (0, 1):  # type: ignore[union-attr]
            raise SystemExit(f"stlc monitor failed: {res.stderr}")  # type: ignore[union-attr]
        startup, _ = median_time(lambda: subprocess.run([sys.executable, "-m", "stlc", "--help"], capture_output=True), repeats)
        from click.testing import CliRunner

        from stlc.cli import main as cli

        args = ["monitor", str(spec), str(npz), "--json"]
        inproc, _ = median_time(lambda: CliRunner().invoke(cli, args), repeats)
    return elapsed, startup, inproc


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="1e3,1e4,1e5,1e6,1e7")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rtamt-max", type=float, default=1e6, help="largest size RTAMT runs on")
    ap.add_argument("--reference-max", type=float, default=2e3, help="largest size the loop reference runs on")
    ap.add_argument("--no-cli", action="store_true")
    ap.add_argument("--no-rss", action="store_true")
    args = ap.parse_args()
    sizes = [int(float(s)) for s in args.sizes.split(",")]

    print(f"# stlc monitor benchmark, {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC")
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
          f"numpy {np.__version__}, {platform.system()} {platform.release()}, "
          f"load average {os.getloadavg()[0]:.2f} (the machine is shared: compare columns of one run)")
    rt_ok = rtamt_monitor("nadir") is not None
    if not rt_ok:
        print("# rtamt is not importable: measuring stlc and the loop reference only")
    header = ("spec", "samples", "stlc median s", "stlc Msamples/s", "rtamt s", "ratio", "same rho",
              "reference s", "ratio ref", "traced MB", "peak RSS MB")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for n in sizes:
        df = trace(n)
        for name in SPECS:
            phi = formula(name)
            repeats = args.repeats if n < 10**7 else max(1, min(args.repeats, 3))
            t_stlc, sig = median_time(lambda: robustness_signal(phi, {"df": df}), repeats)
            tracemalloc.start()
            robustness_signal(phi, {"df": df})
            traced = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
            cells = [name, f"{n:.0e}", f"{t_stlc:.4f}", f"{n / t_stlc / 1e6:.1f}"]
            run_rt = rtamt_monitor(name) if n <= min(args.rtamt_max, RTAMT_CAP.get(name, n)) else None
            if run_rt is not None:
                t_rt, rt_sig = median_time(lambda: run_rt(df), 1 if n >= 10**5 else 3)
                same = (np.array_equal(rt_sig, sig) if n <= 10**5 else rt_sig[0] == sig[0])  # type: ignore[index]
                if not same:
                    raise SystemExit(f"robustness differs on {name}, n = {n}: rtamt {rt_sig[0]} vs stlc {sig[0]}")  # type: ignore[index]
                cells += [f"{t_rt:.3f}", f"{t_rt / t_stlc:.0f}x", "yes"]
            else:
                cells += ["-", "-", "-"]
            if n <= args.reference_max:
                t_ref, ref = median_time(lambda: reference.robustness_trace(phi, {"df": df}), 1)
                if abs(ref[0] - sig[0]) > 1e-12:  # type: ignore[index]
                    raise SystemExit(f"reference differs on {name}, n = {n}")
                cells += [f"{t_ref:.3f}", f"{t_ref / t_stlc:.0f}x"]
            else:
                cells += ["-", "-"]
            cells += [f"{traced:.1f}", "-" if args.no_rss else f"{peak_rss_mb(name, n):.0f}"]
            print("| " + " | ".join(cells) + " |", flush=True)
    if not args.no_cli:
        cli, startup, inproc = bench_cli(10**6, 3)
        print(f"\n`python -m stlc monitor` (both specs, --json) on a 1e6-sample .npz: median {cli:.3f} s; "
              f"`python -m stlc --help` (start-up and imports): {startup:.3f} s; the command in-process: {inproc:.3f} s")
    print(f"# peak RSS of this process (trace, RTAMT lists and all): "
          f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB; load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
