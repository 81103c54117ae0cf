"""Benchmark: start-up of the commands, side by side with a baseline commit (issue 19, item 1).

    python bench/startup.py                    # against the commit before issue 19 (bench/sidebyside.py)
    python bench/startup.py --baseline main --repeats 9
    python bench/startup.py --instructions     # also instructions per command (valgrind), which the load does not move

Each command runs as a fresh `python -m stlc` process, alternating between this checkout and a
detached worktree of the baseline, medians of --repeats. Targets: `stlc --help` < 0.25 s,
`stlc monitor` on a 1e3-sample trace < 0.35 s whole process, `stlc compile` of case 1 < 0.5 s
beyond its solve (wall time minus the solver time schedule.json reports). Not a timed test: the
figures move with the machine's load; compare the columns of one run.
"""

from __future__ import annotations

import argparse
import atexit
import datetime
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sidebyside import (  # noqa: E402
    BASELINE,
    ROOT,
    baseline_tree,
    instructions,
    interleaved,
    machine,
    median,
    prepare,
    remove_tree,
)

SPEC = "requirement nadir: always |df| <= 0.5 Hz\nrequirement recovery: always (|df| >= 0.45 Hz -> eventually[0, 1 s] always |df| <= 0.45 Hz)\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", default=BASELINE, help="the commit to compare with (default: %(default)s)")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--keep", action="store_true", help="keep the baseline worktree")
    ap.add_argument("--no-bytecode", action="store_true",
                    help="measure without stlc's .pyc files (every run compiles from source; bench/sidebyside.py)")
    ap.add_argument("--only", default="", help="run the rows whose label holds this text")
    ap.add_argument("--instructions", action="store_true",
                    help="also count each command's instructions under valgrind (one run per tree after a warm one)")
    args = ap.parse_args()
    trees = {"baseline": baseline_tree(args.baseline), "this": ROOT}
    tmp = Path(tempfile.mkdtemp(prefix="stlc-startup-"))
    atexit.register(shutil.rmtree, tmp, True)  # the trace files (GBs at 1e7), however the run ends
    spec = tmp / "s.stl"
    spec.write_text(SPEC)
    t = np.arange(1000) * 0.02
    np.savez(tmp / "t1e3.npz", t=t, df=0.4 * np.exp(-t / 2) * np.sin(3 * t))
    (tmp / "t1e3.csv").write_text("t,df\n" + "".join(f"{a!r},{b!r}\n" for a, b in
                                                       zip(t.tolist(), (0.4 * np.exp(-t / 2) * np.sin(3 * t)).tolist())))
    print(f"# stlc start-up, {datetime.datetime.now(datetime.UTC):%Y-%m-%d %H:%M} UTC; {machine()}")
    print(f"# baseline {args.baseline} ({trees['baseline']}), this checkout {ROOT}; medians of {args.repeats}, "
          "whole process (python -m stlc ...)")
    print(prepare(trees, bytecode=not args.no_bytecode))
    print("| command | target | baseline wall (s) | this wall (s) | baseline CPU (s) | this CPU (s) | ratio (CPU) | target met (wall / CPU) |")
    print("|---|---|---|---|---|---|---|---|")

    def row(label: str, cmd: list[str], target: float | None, over_solve: bool = False) -> None:
        if args.only not in label:
            return
        runs = interleaved(trees, cmd, args.repeats)
        wall, cpu = [], []
        for name in trees:
            # beyond its solve: minus the solver's own time, which the compile report prints
            solve = [_solve_time(r.stderr, r.stdout) if over_solve else 0.0 for r in runs[name]]
            solve_cpu = [_solve_time(r.stderr, r.stdout, cpu=True) if over_solve else 0.0 for r in runs[name]]
            wall.append(median([r.wall - s for r, s in zip(runs[name], solve, strict=True)]))
            cpu.append(median([r.cpu - s for r, s in zip(runs[name], solve_cpu, strict=True)]))
        met = "-" if target is None else f"{'yes' if wall[1] < target else 'no'} / {'yes' if cpu[1] < target else 'no'}"
        print(f"| {label} | {'-' if target is None else f'< {target:g}'} | {wall[0]:.3f} | {wall[1]:.3f} | "
              f"{cpu[0]:.3f} | {cpu[1]:.3f} | {cpu[0] / cpu[1]:.2f}x | {met} |", flush=True)
        if args.instructions and not over_solve:  # a solve's instructions are not subtracted: whole rows only
            counted.append((label, [instructions(tree, cmd) for tree in trees.values()]))

    counted: list[tuple[str, list[float]]] = []

    # what no stlc change can lower: the interpreter, site (and its .pth files) and numpy
    row("`python -c pass` (interpreter floor)", ["-c", "pass"], None)
    row("`python -c 'import numpy'`", ["-c", "import numpy"], None)
    row("`stlc --help`", ["--help"], 0.25)
    row("`stlc lint specs/paper.stl`", ["lint", str(ROOT / "specs" / "paper.stl")], None)
    row("`stlc monitor` 1e3-sample .npz", ["monitor", str(spec), str(tmp / "t1e3.npz"), "--json"], 0.35)
    row("`stlc monitor` 1e3-row .csv", ["monitor", str(spec), str(tmp / "t1e3.csv"), "--json"], 0.35)
    compile_cmd = ["compile", str(ROOT / "specs" / "paper_no_tls.stl"), "--plant", str(ROOT / "plants" / "microgrid.toml"),
                   "-o", str(tmp / "case1.json")]
    row("`stlc compile` case 1, beyond its solve", ["-c", TIMED, json.dumps(compile_cmd)], 0.5, over_solve=True)
    row("`stlc compile` case 1, whole", compile_cmd, None)
    replayed = "`stlc compile` case 1, its solve replayed (beyond its solve)"
    if args.instructions and args.only in replayed:
        # beyond its solve, in instructions: the compile with HiGHS's search replayed (REPLAYED)
        counted.append((replayed,
                        [instructions(tree, ["-c", REPLAYED, json.dumps(compile_cmd), str(tmp / f"solve-{name}.pb")])
                         for name, tree in trees.items()]))
    print(f"# load average at the end {os.getloadavg()[0]:.1f}")
    if counted:
        print("\n| command | baseline instructions (M) | this instructions (M) | ratio |\n|---|---|---|---|")
        for label, (old, new) in counted:
            print(f"| {label} | {old:,.1f} | {new:,.1f} | {old / new:.2f}x |")
    if not args.keep:
        remove_tree(trees["baseline"])


# The command as `python -m stlc` runs it: stlc.__main__.run where the tree has one (the quick
# exit), else the click group itself (an older tree's __main__ runs it at import).
RUN = """
import importlib.util, pathlib
if "def run(" in pathlib.Path(importlib.util.find_spec("stlc.__main__").origin).read_text():
    from stlc.__main__ import run
else:
    from stlc.cli import main as run
run()
"""

# `stlc ARGS` with the backend's solve timed in the process (wall and CPU, all threads), so
# that "beyond its solve" is the process's time minus the solve's in both measures.
TIMED = """
import sys, time, json
try:
    import stlc.pipeline.compiler as compiler
except ModuleNotFoundError:  # the baseline (299a4b2) had it at stlc/compiler.py, calling backend() the same way
    import stlc.compiler as compiler
real = compiler.backend
class Timed:
    def __init__(self, inner):
        self.inner, self.name = inner, inner.name
    def solve(self, *args, **kwargs):
        w, c = time.perf_counter(), time.process_time()
        try:
            return self.inner.solve(*args, **kwargs)
        finally:
            print(f"@@solve {time.perf_counter() - w} {time.process_time() - c}", file=sys.stderr)
compiler.backend = lambda name: Timed(real(name))
sys.argv = ["stlc", *json.loads(sys.argv[1])]
""" + RUN

# `stlc ARGS` with MathOpt's C++ solve recorded at the first run (the warm one) into the file
# sys.argv[2] and replayed from it afterwards: the process runs everything a compile does but
# HiGHS's search (the proto is built, handed over and parsed back), so its instructions are the
# compile's cost beyond its solve, a figure the load does not move. Each tree records its own.
REPLAYED = """
import json, os, sys
from ortools.math_opt import result_pb2
from ortools.math_opt.core.python import solver as core
record, real = sys.argv[2], core.solve
def solve(*args, **kwargs):
    if os.path.exists(record):
        res = result_pb2.SolveResultProto()
        with open(record, "rb") as fh:
            res.ParseFromString(fh.read())
        return res
    res = real(*args, **kwargs)
    with open(record, "wb") as fh:
        fh.write(res.SerializeToString())
    return res
core.solve = solve
sys.argv = ["stlc", *json.loads(sys.argv[1])]
""" + RUN


def _solve_time(stderr: str, stdout: str, cpu: bool = False) -> float:
    """The solve's wall (or CPU) time, as TIMED reports it."""
    import re

    found = re.findall(r"@@solve (\S+) (\S+)", stderr)
    if not found:
        raise SystemExit(f"no solve time in the compile output:\n{stderr[-1000:]}{stdout[-1000:]}")
    return sum(float(c if cpu else w) for w, c in found)


if __name__ == "__main__":
    main()
