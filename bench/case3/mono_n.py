"""The whole case-3 MILP (settle chain included) with the WTG pair as one integer count n(j).

Variables: n(j) integer in {0..2}, start-ups s(j) >= n(j) - n(j-1) (continuous), the settle
literals z(K) binary with z(K) <= z(K+1); the rows and big-Ms are stlc's (bench/case3/problem.py).
Compares with the same model built as stlc does (b1 >= b2 binaries) only through
bench/case3/chain_bench.py --only direct. Run:

    PYTHONPATH=. python bench/case3/mono_n.py [--horizon H] [--limit S] [--eps E]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import csr_matrix, diags, hstack, identity

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon"); ap.add_argument("--limit", type=float, default=60); ap.add_argument("--eps", default="-0.015")
    a = ap.parse_args()
    case = load_case(eps=a.eps, horizon=a.horizon)
    T, R = case.T, len(case.lo)
    zi = {K: i for i, K in enumerate(case.chain)}
    nz = len(case.chain)
    Zc = np.zeros((R, nz)); lo = case.lo.copy()
    for r, lt in enumerate(case.lit):
        if lt is None:
            continue
        K, pos = lt
        if pos:  # z => row: A n - M z >= lo - M
            Zc[r, zi[K]] = -case.bigm[r]; lo[r] -= case.bigm[r]
        else:  # not z => row: A n + M z >= lo
            Zc[r, zi[K]] = case.bigm[r]
    I = identity(T, format="csr")
    Dm = (I - diags([np.ones(T - 1)], [-1], shape=(T, T))).tocsr()[1:]
    # x = [n(0..T-1), s(1..T-1), z]
    c = np.r_[np.full(T, case.effort), np.full(T - 1, case.startup), np.zeros(nz)]
    ch = np.zeros((max(nz - 1, 0), nz))
    for i in range(nz - 1):
        ch[i, i], ch[i, i + 1] = -1, 1
    cons = [LinearConstraint(hstack([csr_matrix(case.A), csr_matrix((R, T - 1)), csr_matrix(Zc)]), lo, np.inf),
            LinearConstraint(hstack([-Dm, identity(T - 1), csr_matrix((T - 1, nz))]), 0, np.inf)]
    if nz > 1:
        cons.append(LinearConstraint(hstack([csr_matrix((nz - 1, 2 * T - 1)), csr_matrix(ch)]), 0, np.inf))
    integ = np.r_[np.ones(T), np.zeros(T - 1), np.ones(nz)]
    ub = np.r_[np.full(T, case.cap), np.full(T - 1, case.cap), np.ones(nz)]
    t0 = time.perf_counter()
    r = milp(c, constraints=cons, integrality=integ, bounds=Bounds(0, ub), options={"time_limit": a.limit, "mip_rel_gap": 1e-9})
    print(f"horizon {a.horizon} eps {a.eps}: status {r.status} obj {r.fun} bound {getattr(r, 'mip_dual_bound', None)} {time.perf_counter()-t0:.2f}s")


if __name__ == "__main__":
    main()
