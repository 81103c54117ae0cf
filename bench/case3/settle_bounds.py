"""Per-settle-step HiGHS bounds for case 3 (no cost cap): incumbent and dual bound per s*.

min over s* of the dual bounds is a valid global lower bound (each schedule has exactly one
settle step); compare with the single MILP's bound at the same total time.

    PYTHONPATH=. python bench/case3/settle_bounds.py [--limit S] [--only 73,74,...] [--horizon H]
"""

from __future__ import annotations

import argparse
import sys
import time

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402
from submip import solve_fixed  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=float, default=20)
    ap.add_argument("--only")
    ap.add_argument("--horizon")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    opts = case.settle_options()
    if a.only:
        want = {None if x == "none" else int(x) for x in a.only.split(",")}
        opts = [s for s in opts if s in want]
    t0 = time.perf_counter()
    for s in opts:
        st, obj, bd, n, t = solve_fixed(case, case.rows_for(s), (), a.limit, None)
        print(f"settle {s} status {st} obj {obj} bound {bd} time {t:.2f}s", flush=True)
        if n is not None:
            print("   ", "".join(map(str, n)), flush=True)
    print("total %.1fs" % (time.perf_counter() - t0))


if __name__ == "__main__":
    main()
