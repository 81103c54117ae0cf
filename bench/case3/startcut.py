"""Start-up cover cuts on one settle step of case 3: how far do they lift the LP bound?

For a window [a, b], every schedule has n(a-1) + sum_{j=a..b} s(j) an integer (s the
start-ups): it is on when the window opens, or it starts up inside it. Its LP minimum
v (subject to all rows, the cuts so far, and cost <= UB) rounds up to a valid cut
n(a-1) + sum s >= ceil(v) for every schedule of cost <= UB. Same for sum_{j=a..b} n(j).
Rounds repeat until no cut is added; the LP bound of min cost is printed after each.

    PYTHONPATH=. python bench/case3/startcut.py SETTLE --ub U [--lengths 10,20,30,45] [--rounds R]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix, diags, hstack, identity, vstack

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402


def build(case, rows):
    """LP in x = [n(0..T-1), s(0..T-1)] as A_ub x <= b_ub; s(0) fixed to 0."""
    T = case.T
    A = csr_matrix(case.A[rows])
    D = identity(T, format="csr") - diags([np.ones(T - 1)], [-1], shape=(T, T), format="csr")
    Aub = vstack([hstack([-A, csr_matrix((A.shape[0], T))]), hstack([D, -identity(T)])]).tocsr()
    bub = np.r_[-case.lo[rows], np.zeros(T)]
    c = np.r_[np.full(T, case.effort), np.full(T, case.startup)]
    bounds = [(0, case.cap)] * T + [(0, 0)] + [(0, case.cap)] * (T - 1)
    return c, Aub, bub, bounds


def lp(obj, Aub, bub, bounds):
    r = linprog(obj, A_ub=Aub, b_ub=bub, bounds=bounds, method="highs")
    return r.fun if r.status == 0 else math.inf


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("settle")
    ap.add_argument("--ub", type=float, required=True)
    ap.add_argument("--lengths", default="10,20,30,45")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--horizon")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    T = case.T
    s = None if a.settle == "none" else int(a.settle)
    c, Aub, bub, bounds = build(case, case.rows_for(s))
    cuts_A, cuts_b = [], []
    lengths = [int(x) for x in a.lengths.split(",")]
    t0 = time.perf_counter()
    print(f"settle {s}: LP {lp(c, Aub, bub, bounds):.2f}", flush=True)
    for rnd in range(a.rounds):
        added = 0
        for L in lengths:
            for st in range(1, T - L + 1):
                cur_A = vstack([Aub, csr_matrix(c[None, :])] + ([csr_matrix(np.array(cuts_A))] if cuts_A else []))
                cur_b = np.r_[bub, a.ub, cuts_b]
                for kind in ("start", "effort"):
                    w = np.zeros(2 * T)
                    if kind == "start":
                        w[st - 1] = 1.0
                        w[T + st:T + st + L] = 1.0
                    else:
                        w[st:st + L] = 1.0
                    v = lp(w, cur_A, cur_b, bounds)
                    if v == math.inf:
                        print(f"  LP with cost <= {a.ub} infeasible: no schedule that cheap ({time.perf_counter() - t0:.1f}s)")
                        return
                    need = math.ceil(v - 1e-7)
                    # the cut only helps if the LP optimum of the cost violates it; cheap test: is need > v?
                    if need > v + 1e-7:
                        cuts_A.append(-w)
                        cuts_b.append(-need)
                        added += 1
        base = lp(c, vstack([Aub] + ([csr_matrix(np.array(cuts_A))] if cuts_A else [])), np.r_[bub, cuts_b], bounds)
        print(f"round {rnd + 1}: {added} cuts (total {len(cuts_A)}), LP {base:.2f}, {time.perf_counter() - t0:.1f}s", flush=True)
        if not added:
            break


if __name__ == "__main__":
    main()
