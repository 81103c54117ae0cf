"""Same fixed-settle subproblem, two representations of the WTG pair, HiGHS via scipy.milp.

(a) n(j) integer in {0,1,2}, start-ups s(j) >= n(j) - n(j-1) (the reduced model);
(b) b1(j), b2(j) binary, b1 >= b2, n = b1 + b2, start-ups per WTG (what stlc builds).
Measures the time to prove "no schedule with cost <= CAP" (or to optimise without a cap).

    PYTHONPATH=. python bench/case3/repr_test.py SETTLE CAP [--horizon H] [--limit S]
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
from submip import solve_fixed  # noqa: E402


def solve_b(case, rows, cap, limit):
    T = case.T
    A = csr_matrix(case.A[rows]); lo = case.lo[rows]
    Z = csr_matrix((T, T)); I = identity(T, format="csr")
    Dm = (I - diags([np.ones(T - 1)], [-1], shape=(T, T))).tocsr()[1:]
    # x = [b1, b2, s1(1..T-1), s2(1..T-1)]
    S = identity(T - 1, format="csr"); ZS = csr_matrix((T - 1, T - 1))
    c = np.r_[np.ones(2 * T), np.full(2 * (T - 1), case.startup)]
    cons = [LinearConstraint(hstack([A, A, csr_matrix((A.shape[0], 2 * (T - 1)))]), lo, np.inf),
            LinearConstraint(hstack([I, -I, csr_matrix((T, 2 * (T - 1)))]), 0, np.inf),
            LinearConstraint(hstack([-Dm, csr_matrix((T - 1, T)), S, ZS]), 0, np.inf),
            LinearConstraint(hstack([csr_matrix((T - 1, T)), -Dm, ZS, S]), 0, np.inf)]
    if cap is not None:
        cons.append(LinearConstraint(c[None, :], -np.inf, cap))
    integ = np.r_[np.ones(2 * T), np.zeros(2 * (T - 1))]
    t0 = time.perf_counter()
    r = milp(c, constraints=cons, integrality=integ, bounds=Bounds(0, 1), options={"time_limit": limit})
    return r.status, r.fun, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("settle"); ap.add_argument("cap")
    ap.add_argument("--horizon"); ap.add_argument("--limit", type=float, default=60)
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    s = None if a.settle == "none" else int(a.settle)
    cap = None if a.cap == "none" else float(a.cap) + 1e-6
    st, obj, bd, n, t = solve_fixed(case, case.rows_for(s), (), a.limit, cap)
    print(f"(a) n integer: status {st} obj {obj} {t:.2f}s")
    st, obj, t = solve_b(case, case.rows_for(s), cap, a.limit)
    print(f"(b) b1>=b2 binaries: status {st} obj {obj} {t:.2f}s")


if __name__ == "__main__":
    main()
