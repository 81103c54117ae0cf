"""Benchmark: the example day (days/example.toml) replayed with 1 and with 2 workers.

    python bench/replay.py                      # both runs, a table on stdout
    python bench/replay.py --workers 2 --day days/example.toml

For each run: the wall time (from the cluster up to the last event back), and the task time
summed over the workers, split into compiles (MILP build + solve), SMA (each plant rebuilt at a
state of the conditions: the DFIG equilibria and the reduction, in compiles and events alike),
nonlinear runs, and the rest (spec/verify bookkeeping, the trigger search); the speed-up is
the 1-worker wall time over the 2-worker one. The machine is shared, so each figure is one
run, not a median: read the ratio with that in mind.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stlc.cli.replay import timing_split  # noqa: E402
from stlc.replay.run import plan, prepare, run_replay  # noqa: E402


def one(day: str, workers: int) -> dict[str, float]:
    inputs = prepare(day)
    t0 = time.perf_counter()
    rep = run_replay(inputs, workers=workers)
    split = timing_split(rep)
    split["total_s"] = time.perf_counter() - t0  # with the cluster's start and stop
    split["compiles"] = plan(inputs).compiles
    split["events"] = len(inputs.events)
    return split


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--day", default=str(ROOT / "days" / "example.toml"))
    ap.add_argument("--workers", type=int, action="append", help="worker counts to run (default: 1 and 2)")
    args = ap.parse_args()
    counts = args.workers or [1, 2]
    print(f"{args.day}; {os.cpu_count()} cores")
    rows = []
    for n in counts:
        s = one(args.day, n)
        rows.append((n, s))
        task = s["task_s"]
        print(f"workers {n}: wall {s['wall_s']:.1f} s ({s['total_s']:.1f} s with the cluster), "
              f"{s['compiles']:.0f} compiles, {s['events']:.0f} events; task time {task:.1f} s: "
              f"compiles {s['compile_s']:.1f} s ({100 * s['compile_s'] / task:.0f} %), "
              f"SMA {s['sma_s']:.1f} s ({100 * s['sma_s'] / task:.0f} %), "
              f"nonlinear {s['nonlinear_s']:.1f} s ({100 * s['nonlinear_s'] / task:.0f} %), "
              f"other {s['other_s']:.1f} s ({100 * s['other_s'] / task:.0f} %)", flush=True)
    if len(rows) >= 2:
        base = rows[0][1]["wall_s"]
        for n, s in rows[1:]:
            print(f"speed-up {rows[0][0]} -> {n} workers: {base / s['wall_s']:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
