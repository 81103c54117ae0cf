"""Benchmark: `stlc sweep` throughput with 1 and 2 workers, the per-point cost, the scheduler's overhead.

    python bench/sweep.py                       # a table on stdout
    python bench/sweep.py --points 12 --trivial 2000

1. Throughput: the same sweep (the paper's spec on plants/microgrid_dfig.toml, whose WTG models
   come from the SMA reduction at load time, a 2 s horizon, load steps from 0.30 MW up, verified
   on the nonlinear model) run by `stlc.sweep.run.run_sweep` into a fresh folder on a LocalCluster
   of 1 and of 2 workers. Wall time from the first task submitted to the last row written (the
   cluster's start is timed apart); points per minute and their ratio.
2. Per-point cost split: the medians of the rows' own timings: plant (load + SMA), spec
   (lowering), build (encoding), solve, verify (nonlinear replay), and the whole point.
3. The scheduler's overhead per task: `--trivial` tasks that return at once, submitted and
   gathered on the 2-worker cluster (wall / tasks), and the driver's cost of writing one
   row as its own Parquet part file.
4. The wall time of a 10,000-point study on a 64-worker cluster at the measured per-point cost:
   points x cost / 64 for the work, plus points x (per-task overhead + row write) for the
   scheduler and the driver, which each handle every task in turn.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stlc.sweep import loads_sweep  # noqa: E402
from stlc.sweep.file import SweepFile  # noqa: E402
from stlc.sweep.point import requirement_names  # noqa: E402
from stlc.sweep.run import run_sweep  # noqa: E402
from stlc.sweep.store import read_table, schema, write_row  # noqa: E402

SPLIT = ("load_s", "spec_s", "build_s", "solve_s", "verify_s", "total_s")
LABELS = {"load_s": "plant + SMA", "spec_s": "spec", "build_s": "build", "solve_s": "solve",
          "verify_s": "verify (nonlinear)", "total_s": "whole point"}


def the_sweep(points: int) -> SweepFile:
    steps = ", ".join(f"{0.30 + 0.01 * i:.2f}" for i in range(points))
    return loads_sweep(f"""
spec = "{ROOT / 'specs' / 'paper.stl'}"
plant = "{ROOT / 'plants' / 'microgrid_dfig.toml'}"
[set]
schedule.horizon = 2.0
[options]
time_limit = 120
verify = "nonlinear"
[[axis]]
key = "contingency.load_step"
values = [{steps}]
""", path=str(ROOT / "bench" / "sweep.toml"))


def throughput(sweep: SweepFile, workers: int) -> tuple[float, float, list[dict]]:
    """(wall s of the points, cluster start s, rows) of one run into a fresh folder."""
    with tempfile.TemporaryDirectory() as tmp:
        marks: dict[str, float] = {"t0": time.perf_counter()}
        run = run_sweep(sweep, Path(tmp) / "out", workers=workers,
                        on_start=lambda *_: marks.setdefault("up", time.perf_counter()))
        assert run.computed == sweep.n_points and run.failed == 0, run
        rows = read_table(Path(tmp) / "out").to_pylist()
    return run.wall_s, marks["up"] - marks["t0"], rows


def _noop(i: int) -> int:
    return i


def scheduler_overhead(n: int, workers: int = 2) -> float:
    """Seconds per trivial task, submitted and gathered on a LocalCluster of `workers` processes."""
    import logging

    from distributed import Client, LocalCluster, wait

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        wait([client.submit(_noop, -1 - i, pure=False) for i in range(workers * 4)])  # warm
        t = time.perf_counter()
        futures = [client.submit(_noop, i, pure=False) for i in range(n)]
        wait(futures)
        elapsed = time.perf_counter() - t
        assert client.gather(futures[-1]) == n - 1
    return elapsed / n


def row_write_cost(sweep: SweepFile, row: dict, n: int = 200) -> float:
    sch = schema(sweep, requirement_names(sweep))
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        for i in range(n):
            write_row(tmp, {**row, "key": f"k{i}"}, sch)
        return (time.perf_counter() - t) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=12)
    ap.add_argument("--trivial", type=int, default=2000)
    ap.add_argument("--study", type=int, default=10_000)
    ap.add_argument("--cluster", type=int, default=64)
    args = ap.parse_args()
    sweep = the_sweep(args.points)
    print(f"# bench/sweep.py, {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC, {platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}, load average at start "
          f"{os.getloadavg()[0]:.1f}")
    print(f"sweep: {sweep.n_points} points (paper spec, plants/microgrid_dfig.toml, 2 s horizon, "
          "verified on the nonlinear model)\n")
    results = {}
    for w in (1, 2):
        wall, up, rows = throughput(sweep, w)
        results[w] = (wall, up, rows)
        print(f"{w} worker{'s' if w > 1 else ' '}: {wall:6.1f} s for {len(rows)} points = "
              f"{60 * len(rows) / wall:5.1f} points/min (cluster start {up:.1f} s)")
    ratio = results[1][0] / results[2][0]
    print(f"ratio 2 workers / 1 worker: {ratio:.2f}x\n")
    rows = results[1][2]  # one worker: the per-point costs without a second point beside it
    print("| part of a point (1 worker) | median [s] | share |")
    print("|---|---|---|")
    med = {k: statistics.median(r[k] for r in rows if r.get(k) is not None) for k in SPLIT}
    for k in SPLIT:
        print(f"| {LABELS[k]} | {med[k]:.3f} | {100 * med[k] / med['total_s']:.0f} % |")
    rows2 = results[2][2]
    med2 = statistics.median(r["total_s"] for r in rows2)
    print(f"\nwhole point with 2 workers side by side: median {med2:.3f} s")
    overhead = scheduler_overhead(args.trivial)
    write = row_write_cost(sweep, rows[0])
    print(f"scheduler overhead: {1e3 * overhead:.2f} ms per trivial task ({args.trivial} tasks, 2 workers)")
    print(f"driver: {1e3 * write:.2f} ms to write one row as a Parquet part file")
    per_point = med["total_s"]
    work = args.study * per_point / args.cluster
    serial = args.study * (overhead + write)
    print(f"\n{args.study} points on {args.cluster} workers at {per_point:.2f} s a point: "
          f"{work / 60:.1f} min of work per worker + {serial / 60:.2f} min of scheduler and driver "
          f"= {(max(work, serial)) / 60:.1f} min (the driver's writes overlap the work; their sum bounds it below)")


if __name__ == "__main__":
    main()
