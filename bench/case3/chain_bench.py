"""Side by side: the whole MILP vs settle-chain enumeration (bench/case3/chain.py), same backend.

For each case (spec, eps, horizon) builds the model stlc compiles, solves it once directly
with the backend and once with `solve_by_chain`, and prints status, objective, bound and wall
time of each (single runs; the machine is shared, so read ratios, not absolute figures).

    PYTHONPATH=. python bench/case3/chain_bench.py [--limit S] [--solver highs] [--cases 2:0:4,3:-0.015:2.5,...]

A case is PAPERCASE:EPS:HORIZON with PAPERCASE 1 (paper_no_tls.stl) or 2/3 (paper.stl).
"""

from __future__ import annotations

import argparse
import time

from stlc.dsl import load_spec
from stlc.encode import build_model
from stlc.plant.load import load_plant
from stlc.solve import backend
from chain import find_chain, solve_by_chain  # bench/case3/chain.py

DEFAULT = "2:0:4,3:-0.015:2,3:-0.015:2.5,3:-0.015:3"


def build(case: str):
    which, eps, horizon = case.split(":")
    spec = "specs/paper_no_tls.stl" if which == "1" else "specs/paper.stl"
    plant = load_plant("plants/microgrid.toml", overrides={"schedule.horizon": horizon})
    params = {"eps": eps} if which != "1" else {}
    core = load_spec(spec, ts=plant.ts, params=params, signal_units={n: s.unit for n, s in plant.signals.items()})
    return build_model(core, plant).model


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=float, default=60)
    ap.add_argument("--solver", default="highs")
    ap.add_argument("--cases", default=DEFAULT)
    ap.add_argument("--only", choices=["direct", "chain"])
    a = ap.parse_args()
    be = backend(a.solver)
    print("| case | chain | method | status | objective | bound | wall [s] |")
    print("|---|---|---|---|---|---|---|")
    for case in a.cases.split(","):
        m = build(case)
        n = len(find_chain(m))
        for method in ("direct", "chain"):
            if a.only and method != a.only:
                continue
            t0 = time.perf_counter()
            if method == "direct":
                r = be.solve(m, time_limit_s=a.limit, threads=1, progress=None)
            else:
                r = solve_by_chain(m, be, time_limit_s=a.limit) or be.solve(m, time_limit_s=a.limit, threads=1, progress=None)
            wall = time.perf_counter() - t0
            obj = "-" if r.objective is None else f"{r.objective:.0f}"
            bd = "-" if r.bound is None else f"{r.bound:.1f}"
            print(f"| {case} | {n} | {method} | {r.status.value} | {obj} | {bd} | {wall:.2f} |", flush=True)


if __name__ == "__main__":
    main()
