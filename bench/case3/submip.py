"""HiGHS (scipy.optimize.milp) on pieces of case 3: one settle step, optionally a fixed prefix.

Measures how hard the fixed-settle-step MILP is, and how hard the tail alone is when the
schedule before step k0 is fixed (to a given schedule's prefix).

    PYTHONPATH=. python bench/case3/submip.py SETTLE [--prefix sched.npy K0] [--limit S] [--horizon H] [--ub U] [--save n.npy]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import csr_matrix, diags, hstack, identity, vstack

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402


def solve_fixed(case, rows, prefix=(), limit=60.0, ub=None, verbose=False, presolve=True):
    """min cost with settle rows `rows`, n(0..k0-1) fixed to `prefix`; returns (status, obj, bound, n, t)."""
    T, k0 = case.T, len(prefix)
    A = csr_matrix(case.A[rows])
    lo = case.lo[rows]
    nv = T
    c = np.r_[np.full(T, case.effort), np.zeros(1), np.full(T - 1, case.startup)]
    D = hstack([-(identity(T, format="csr") - diags([np.ones(T - 1)], [-1], shape=(T, T))), identity(T)]).tocsr()[1:]
    cons = [LinearConstraint(hstack([A, csr_matrix((A.shape[0], T))]), lo, np.inf),
            LinearConstraint(D, 0, np.inf)]
    if ub is not None:
        cons.append(LinearConstraint(c[None, :], -np.inf, ub))
    lb = np.zeros(2 * T)
    hb = np.r_[np.full(T, case.cap), np.zeros(1), np.full(T - 1, case.cap)]
    lb[:k0] = prefix
    hb[:k0] = prefix
    integ = np.r_[np.ones(T), np.zeros(T)]
    t0 = time.perf_counter()
    r = milp(c, constraints=cons, integrality=integ, bounds=Bounds(lb, hb),
             options={"time_limit": limit, "disp": verbose, "mip_rel_gap": 1e-9, "presolve": presolve})
    t = time.perf_counter() - t0
    n = None if r.x is None else np.round(r.x[:T]).astype(int)
    bound = getattr(r, "mip_dual_bound", None)
    return r.status, (r.fun if r.x is not None else None), bound, n, t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("settle")
    ap.add_argument("--prefix", nargs=2)
    ap.add_argument("--limit", type=float, default=60)
    ap.add_argument("--horizon")
    ap.add_argument("--ub", type=float)
    ap.add_argument("--save", help="write the schedule n(j) to this .npy")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    s = None if a.settle == "none" else int(a.settle)
    pre = ()
    if a.prefix:
        pre = np.load(a.prefix[0])[: int(a.prefix[1])]
    st, obj, bd, n, t = solve_fixed(case, case.rows_for(s), pre, a.limit, a.ub)
    print(f"settle {s} k0 {len(pre)} status {st} obj {obj} bound {bd} time {t:.2f}s")
    if n is not None:
        print("".join(map(str, n)))
        if a.save:
            np.save(a.save, n)


if __name__ == "__main__":
    main()
