"""Where the LP relaxation of case 3 is weak: root LP per settle step, and LP of the remainder.

Measures (1) the LP bound of every fixed-settle-step subproblem, (2) along a given schedule
(an .npy of n(j), e.g. an incumbent), prefix cost + LP bound of the rest for k = 0, 10, ...:
the gap that a time-ordered search with LP bounds would still face at depth k.

    PYTHONPATH=. python bench/case3/lp_profile.py [schedule.npy] [horizon]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix, hstack, vstack, identity, diags

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402


def lp_rest(case, rows, prefix):
    """LP bound of min cost over n(k..T-1) (continuous) given the prefix n(0..k-1)."""
    T, k = case.T, len(prefix)
    A = case.A[rows]
    lo = case.lo[rows] - A[:, :k] @ np.asarray(prefix, float)
    Af = A[:, k:]
    live = np.abs(Af).sum(1) > 0
    if np.any(lo[~live] > 1e-12):
        return np.inf
    Af, lo = Af[live], lo[live]
    nv = T - k
    if nv == 0:
        return 0.0
    # variables: n(k..T-1), s(k..T-1) (s(0) unused when k = 0)
    a = prefix[-1] if k > 0 else None
    c = np.r_[np.full(nv, case.effort), np.full(nv, case.startup)]
    # s(j) - n(j) + n(j-1) >= 0
    D = identity(nv, format="csr") - diags([np.ones(nv - 1)], [-1], shape=(nv, nv), format="csr")
    rhs_s = np.zeros(nv)
    if a is None:
        D = D.tolil(); D[0, 0] = 0.0; D = D.tocsr()  # no start-up at j = 0
    else:
        rhs_s[0] = -a
    Aub = vstack([hstack([-csr_matrix(Af), csr_matrix((len(lo), nv))]), hstack([D, -identity(nv)])])
    bub = np.r_[-lo, -rhs_s]
    bounds = [(0, case.cap)] * nv + [(0, case.cap)] * nv
    if a is None:
        bounds[nv] = (0, 0)
    r = linprog(c, A_ub=Aub, b_ub=bub, bounds=bounds, method="highs")
    return r.fun if r.status == 0 else np.inf


def main():
    sched = np.load(sys.argv[1]) if len(sys.argv) > 1 and sys.argv[1].endswith(".npy") else None
    horizon = sys.argv[2] if len(sys.argv) > 2 else None
    case = load_case(horizon=horizon)
    t0 = time.perf_counter()
    for s in case.settle_options():
        print("settle", s, "root LP %.2f" % lp_rest(case, case.rows_for(s), []))
    print("time %.2fs" % (time.perf_counter() - t0))
    if sched is not None:
        # the settle step this schedule meets: the earliest s whose rows all hold
        val = case.A @ sched
        ok = val >= case.lo - 1e-9
        s_used = next(s for s in case.settle_options() if ok[case.rows_for(s)].all())
        print("schedule cost", case.cost(sched), "settle", s_used)
        rows = case.rows_for(s_used)
        for k in range(0, case.T + 1, 10):
            pre = sched[:k]
            pc = case.cost(pre) if k else 0.0
            print(k, "prefix %.0f  LP rest %.2f  total %.2f" % (pc, lp_rest(case, rows, pre), pc + lp_rest(case, rows, pre)))


if __name__ == "__main__":
    main()
