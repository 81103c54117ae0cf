"""Exact solve by settle-step enumeration: one pure linear-row MILP per s*, shared incumbent.

Settle steps are taken in the order of their root LP. Each subproblem gets the cap
cost <= best - 1 (weights are integers here, so every cost is an integer) and is skipped when
its root LP already exceeds the cap. The result is proven optimal when every subproblem ended
optimal or infeasible; otherwise the valid bound is min(best, bounds of the open subproblems).

    PYTHONPATH=. python bench/case3/settle_solve.py [--horizon H] [--limit S per subproblem]
                                                    [--start-ub U] [--order lp|desc|late]
                                                    [--no-presolve]

--no-presolve is for proofs: the HiGHS in scipy 1.17.1 has the presolve bug of
tests/solve/data/highs_presolve_witness.json (it calls that model infeasible), so an
"infeasible" from a presolved run is not evidence.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

sys.path.insert(0, "bench/case3")
from lp_profile import lp_rest  # noqa: E402
from problem import load_case  # noqa: E402
from submip import solve_fixed  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon")
    ap.add_argument("--limit", type=float, default=60)
    ap.add_argument("--start-ub", type=float, default=math.inf)
    ap.add_argument("--order", default="lp")
    ap.add_argument("--no-presolve", action="store_true")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    assert float(case.effort).is_integer() and float(case.startup).is_integer()
    t0 = time.perf_counter()
    opts = [(lp_rest(case, case.rows_for(s), []), s) for s in case.settle_options()]
    if a.order in ("lp", "desc"):
        opts.sort(key=lambda t: t[0], reverse=a.order == "desc")
    best, best_s, open_bounds = a.start_ub, None, []
    for lp, s in opts:
        cap = best - 1 if math.isfinite(best) else None
        if cap is not None and lp > cap + 1e-6:
            print(f"settle {s}: root LP {lp:.2f} > cap {cap:.0f}, skipped", flush=True)
            continue
        st, obj, bd, n, t = solve_fixed(case, case.rows_for(s), (), a.limit, None if cap is None else cap + 1e-6,
                                       presolve=not a.no_presolve)
        tag = {0: "optimal", 1: "limit", 2: "infeasible"}.get(st, str(st))
        print(f"settle {s}: root LP {lp:.2f} -> {tag} obj {obj} bound {bd} {t:.2f}s", flush=True)
        if obj is not None and obj < best - 1e-6:
            best, best_s = round(obj), s
        if st == 1:
            open_bounds.append(bd if bd is not None else lp)
    total = time.perf_counter() - t0
    bound = min([best] + [math.ceil(b - 1e-6) for b in open_bounds])
    status = "optimal" if not open_bounds else "open"
    print(f"RESULT {status} best {best} (settle {best_s}) bound {bound} total {total:.1f}s")


if __name__ == "__main__":
    main()
