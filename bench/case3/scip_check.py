"""Cross-check settle-step cap proofs of case 3 with SCIP (a second, independent MILP solver).

Builds each fixed-settle-step subproblem of `problem.py` (counts n(j) in 0..2, start-ups s(j),
cost <= CAP) as a stlc IR model and asks SCIP through stlc's MathOpt backend.

    PYTHONPATH=. python bench/case3/scip_check.py CAP SETTLE... [--limit S]   (SETTLE: a step or none)
"""

from __future__ import annotations

import argparse
import math
import sys

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402

from stlc.milp import Model, Origin, VarKind  # noqa: E402
from stlc.solve import backend  # noqa: E402


def subproblem(case, rows, cap: float) -> Model:
    T = case.T
    m = Model(name="case3-settle")
    n = [m.add_var(f"n[{j}]", VarKind.INTEGER, 0, case.cap) for j in range(T)]
    s = [m.add_var(f"s[{j}]", VarKind.CONTINUOUS, 0, case.cap) for j in range(1, T)]
    o = Origin("check")
    for a, lo in zip(case.A[rows], case.lo[rows]):
        idx = [j for j in range(T) if a[j] != 0]
        m.add_row("row", [n[j] for j in idx], [a[j] for j in idx], lo, math.inf, origin=o)
    for j in range(1, T):  # s(j) >= n(j) - n(j-1)
        m.add_row("start", [s[j - 1], n[j], n[j - 1]], [1.0, -1.0, 1.0], 0.0, math.inf, origin=o)
    m.add_row("cap", n + s, [case.effort] * T + [case.startup] * (T - 1), -math.inf, cap, origin=o)
    for v, c in zip(n + s, [case.effort] * T + [case.startup] * (T - 1)):
        m.add_objective(v, c)
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cap", type=float)
    ap.add_argument("settle", nargs="+")
    ap.add_argument("--limit", type=float, default=300)
    a = ap.parse_args()
    case = load_case()
    for st in a.settle:
        s = None if st == "none" else int(st)
        r = backend("scip").solve(subproblem(case, case.rows_for(s), a.cap + 1e-6), time_limit_s=a.limit, threads=1)
        print(f"settle {s}: scip {r.status.value} obj {r.objective} bound {r.bound} {r.time_s:.1f}s", flush=True)


if __name__ == "__main__":
    main()
