"""Settle-step enumeration with HiGHS: each fixed-s* subproblem with a cost cap (cost <= CAP).

For every settle step s* of case 3 (in the order of their root LP), solve the pure linear-row
MILP of that s* with `cost <= CAP` and a per-subproblem time limit; report status, incumbent,
bound and time. An infeasible subproblem proves that no schedule with that settle step costs
<= CAP. Run:

    PYTHONPATH=. python bench/case3/settle_sweep.py CAP [--limit S] [--horizon H]
"""

from __future__ import annotations

import argparse
import sys
import time

sys.path.insert(0, "bench/case3")
from lp_profile import lp_rest  # noqa: E402
from problem import load_case  # noqa: E402
from submip import solve_fixed  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cap", type=float)
    ap.add_argument("--limit", type=float, default=10)
    ap.add_argument("--horizon")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    opts = [(lp_rest(case, case.rows_for(s), []), s) for s in case.settle_options()]
    opts.sort(key=lambda t: t[0])
    t0 = time.perf_counter()
    for lp, s in opts:
        st, obj, bd, n, t = solve_fixed(case, case.rows_for(s), (), a.limit, a.cap + 1e-6)
        print(f"settle {s} rootLP {lp:.2f} status {st} obj {obj} bound {bd} time {t:.2f}s", flush=True)
    print("total %.1fs" % (time.perf_counter() - t0))


if __name__ == "__main__":
    main()
