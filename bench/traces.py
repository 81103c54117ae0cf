"""Benchmark: `stlc monitor` on trace files of 1e3, 1e6 and 1e7 samples, whole process, side by side
with a baseline commit (issue 19, item 2).

    python bench/traces.py                         # against the commit before issue 19
    python bench/traces.py --sizes 1e3,1e6 --repeats 5 --no-large

The same synthetic event (bench/monitor.py's trace: a load-step swing every 20 s) as .npz of
deviations, CSV of deviations (what the baseline reads too), and, this checkout only, CSV and
Parquet of absolute frequency in Hz under a recorder's channel name, and binary COMTRADE, read
with `--signal df=... --nominal df=60`; up to 1e6 rows, also the CSV of deviations ending in two
blank lines, as recorder exports often do. Both specs of bench/monitor.py, `--json`. Wall time and
peak RSS of the process (ru_maxrss of the child), medians of --repeats (1e7: --large-repeats).
Targets: 1e6-sample .npz < 0.08 s beyond the 1e3 run of the same command; 1e6-row CSV < 0.4 s
beyond the 1e3 one (start-up); 1e7 rows < 3 s with peak RSS < 1.2 GB.
"""

from __future__ import annotations

import argparse
import atexit
import datetime
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sidebyside import BASELINE, ROOT, baseline_tree, interleaved, machine, median, prepare, remove_tree  # noqa: E402

TS = 0.02
SPEC = ("requirement recovery: always (|df| >= 0.45 Hz -> eventually[0, 1 s] always |df| <= 0.45 Hz)\n"
        "requirement nadir: always |df| <= 0.5 Hz\n")
MAP = ["--signal", "df=FREQ-1", "--nominal", "df=60"]


def event(n: int) -> np.ndarray:
    rng = np.random.default_rng(0)
    t = np.arange(n) * TS
    phase = t % 20.0
    peaks = 0.40 + 0.12 * rng.random(int(t[-1] // 20.0) + 1)
    swing = -peaks[(t // 20.0).astype(int)] * np.exp(-phase / 2.5) * np.sin(1.6 * phase + 0.4) / np.sin(1.4)
    return swing + 0.004 * rng.standard_normal(n)


def write_csv(path: Path, header: str, t: np.ndarray, y: np.ndarray) -> None:
    """%.10g times and %.9g values (a recorder's digits), in blocks to bound the memory."""
    with path.open("w") as fh:
        fh.write(header + "\n")
        for i in range(0, t.size, 500_000):
            block = np.column_stack([t[i:i + 500_000], y[i:i + 500_000]])
            np.savetxt(fh, block, fmt=["%.10g", "%.9g"], delimiter=",")


def files(tmp: Path, n: int, with_new: bool) -> dict[str, tuple[Path, list[str]]]:
    t = np.arange(n) * TS
    df = event(n)
    out: dict[str, tuple[Path, list[str]]] = {}
    np.savez(tmp / f"d{n}.npz", t=t, df=df)
    out["npz"] = (tmp / f"d{n}.npz", [])
    write_csv(tmp / f"d{n}.csv", "t,df", t, df)
    out["csv"] = (tmp / f"d{n}.csv", [])
    if n <= 10**6:  # a recorder's export often ends in blank lines (the baseline reads it row by row)
        shutil.copyfile(tmp / f"d{n}.csv", tmp / f"blank{n}.csv")
        with (tmp / f"blank{n}.csv").open("a") as fh:
            fh.write("\n\n")
        out["csv, closing blank lines"] = (tmp / f"blank{n}.csv", [])
    if with_new:
        import pyarrow as pa
        import pyarrow.parquet as pq

        sys.path.insert(0, str(ROOT))
        from stlc.monitor.readers import comtrade

        write_csv(tmp / f"hz{n}.csv", "t,FREQ-1", t, 60.0 + df)
        out["csv, Hz, --signal"] = (tmp / f"hz{n}.csv", MAP)
        stamps = np.datetime64("2026-03-01T12:00:00", "ns") + (np.arange(n) * 20_000_000).astype("timedelta64[ns]")
        pq.write_table(pa.table({"t": pa.array(stamps), "FREQ-1": 60.0 + df}), tmp / f"hz{n}.parquet")
        out["parquet, Hz, --signal"] = (tmp / f"hz{n}.parquet", MAP)
        if n <= 10**7:
            comtrade.write(tmp / f"hz{n}.cfg", t, [("FREQ-1", "Hz", 60.0 + df)], file_type="BINARY32")
            out["COMTRADE BINARY32, Hz, --signal"] = (tmp / f"hz{n}.cfg", MAP)
    return out


def files_apart(tmp: Path, n: int) -> dict[str, tuple[Path, list[str]]]:
    """files(), written by a child process: Linux keeps a process's peak RSS across exec, and a
    child's starts at its parent's RSS at the fork, so this process must never hold the 1e7-sample
    arrays (0.3-1 GB) while it spawns the runs it measures."""
    res = subprocess.run([sys.executable, __file__, "--write-files", str(n), str(tmp)], capture_output=True,
                         text=True, check=True)
    return {label: (Path(path), extra) for label, (path, extra) in json.loads(res.stdout).items()}


def own_rss_mb() -> float:
    """This process's resident set now (VmRSS): the least peak RSS a child can report."""
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) / 1024 for line in fh if line.startswith("VmRSS:"))


def main() -> None:
    if sys.argv[1:2] == ["--write-files"]:
        made = files(Path(sys.argv[3]), int(sys.argv[2]), with_new=True)
        print(json.dumps({label: (str(path), extra) for label, (path, extra) in made.items()}))
        return
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", default=BASELINE)
    ap.add_argument("--sizes", default="1e3,1e6,1e7")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--large-repeats", type=int, default=2, help="repeats at 1e7 (the baseline takes ~25 s a run)")
    ap.add_argument("--keep", action="store_true", help="keep the baseline worktree")
    ap.add_argument("--no-bytecode", action="store_true",
                    help="measure without stlc's .pyc files (every run compiles from source; bench/sidebyside.py)")
    args = ap.parse_args()
    trees = {"baseline": baseline_tree(args.baseline), "this": ROOT}
    sizes = [int(float(s)) for s in args.sizes.split(",")]
    tmp = Path(tempfile.mkdtemp(prefix="stlc-traces-"))
    atexit.register(shutil.rmtree, tmp, True)  # the trace files (GBs at 1e7), however the run ends
    spec = tmp / "s.stl"
    spec.write_text(SPEC)
    print(f"# stlc monitor on trace files, {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC; {machine()}")
    print(f"# baseline {args.baseline}; whole process, medians; 'this only' formats the baseline cannot read")
    print(prepare(trees, bytecode=not args.no_bytecode))
    print(f"# peak RSS: of each run (ru_maxrss), at least this process's {own_rss_mb():.0f} MB (Linux counts the "
          "parent's RSS at the fork); the trace files are written by a child process")
    print("| file | samples | baseline wall (s) | this wall (s) | baseline CPU (s) | this CPU (s) | baseline RSS (MB) | this RSS (MB) |")
    print("|---|---|---|---|---|---|---|---|")
    walls: dict[tuple[str, int, str], float] = {}
    rss: dict[tuple[str, int, str], float] = {}
    cpus: dict[tuple[str, int, str], float] = {}
    for n in sizes:
        made = files_apart(tmp, n)
        repeats = args.repeats if n < 10**7 else args.large_repeats
        for label, (path, extra) in made.items():
            which = trees if not extra else {"this": ROOT}
            runs = interleaved(which, ["monitor", str(spec), str(path), "--json", *extra], repeats)
            cells = {name: (median([r.wall for r in rs]), median([r.cpu for r in rs]), max(r.rss_mb for r in rs))
                     for name, rs in runs.items()}
            for name, (w, c, m) in cells.items():
                walls[(label, n, name)] = w
                cpus[(label, n, name)] = c
                rss[(label, n, name)] = m
            base = cells.get("baseline")
            this = cells["this"]
            print(f"| {label} | {n:.0e} | {f'{base[0]:.3f}' if base else 'cannot read'} | {this[0]:.3f} | "
                  f"{f'{base[1]:.3f}' if base else '-'} | {this[1]:.3f} | "
                  f"{f'{base[2]:.0f}' if base else '-'} | {this[2]:.0f} |", flush=True)
        for _, (path, _) in made.items():
            path.unlink()
            for sibling in (path.with_suffix(".dat"),):
                if sibling.exists() and path.suffix == ".cfg":
                    sibling.unlink()
    print()
    for label, target in (("npz", 0.08), ("csv", 0.4), ("csv, Hz, --signal", 0.4), ("csv, closing blank lines", 0.4),
                          ("parquet, Hz, --signal", None),
                          ("COMTRADE BINARY32, Hz, --signal", None)):
        for name in trees:
            if (label, 10**6, name) in walls and (label, 10**3, name) in walls:
                beyond = walls[(label, 10**6, name)] - walls[(label, 10**3, name)]
                beyond_cpu = cpus[(label, 10**6, name)] - cpus[(label, 10**3, name)]
                goal = (f" (target < {target:g} s: wall {'met' if beyond < target else 'NOT met'}, "
                        f"CPU {'met' if beyond_cpu < target else 'NOT met'})" if target and name == "this" else "")
                print(f"* {label}, {name}: 1e6 samples take {beyond:.3f} s wall, {beyond_cpu:.3f} s CPU beyond the "
                      f"1e3 run{goal}")
    for name in trees:
        if ("csv", 10**7, name) in walls:
            key = ("csv", 10**7, name)
            print(f"* csv 1e7 rows, {name}: {walls[key]:.2f} s wall, {cpus[key]:.2f} s CPU, whole process, peak RSS "
                  f"{rss[key]:.0f} MB (targets < 3 s, < 1200 MB)")
    print(f"# load average at the end {os.getloadavg()[0]:.1f}")
    if not args.keep:
        remove_tree(trees["baseline"])


if __name__ == "__main__":
    main()
