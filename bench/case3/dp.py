"""Exact forward DP over time with dominance for one settle step of case 3 (research version).

Labels after deciding n(0..k-1): (n(k-1), profile v = prefix contribution to every row not yet
decided, cost). Label A dominates B when v_A >= v_B on every open row and
cost_A + startup * max(0, n_B(k-1) - n_A(k-1)) <= cost_B: any completion of B is then a
completion of A that costs no more. Pruning: rows that even full support cannot satisfy, and
cost + lower bound >= incumbent (lower bound: 0, or the LP of the rest when --lp).

    PYTHONPATH=. python bench/case3/dp.py SETTLE --ub 194 [--prefix sched.npy K0] [--horizon H]

Prints the number of labels per step and the time; the optimum found (or "no schedule below ub").
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402


def dp(case, rows, ub, prefix=(), lp_bound=None, log=True, max_labels=2_000_000):
    A = case.A[rows]
    lo = case.lo[rows]
    T, cap, ew, sw = case.T, case.cap, case.effort, case.startup
    R = len(lo)
    # row r is decided once every column with a nonzero coefficient is fixed
    nz = np.abs(A) > 0
    last = np.where(nz.any(1), T - 1 - np.argmax(nz[:, ::-1], axis=1), -1)  # last column used
    # max further positive contribution of columns >= k, per row: suffix sums
    pos = np.maximum(A, 0) * cap
    sufpos = np.zeros((T + 1, R))
    sufpos[:T] = np.cumsum(pos[:, ::-1], axis=1)[:, ::-1].T
    # labels: arrays
    v = np.zeros((1, R))
    a = np.zeros(1, int)
    cost = np.zeros(1)
    hist = np.zeros((1, 0), np.int8)
    k0 = len(prefix)
    counts = []
    t0 = time.perf_counter()
    for k in range(T):
        forced = prefix[k] if k < k0 else None
        choices = [forced] if forced is not None else range(cap + 1)
        nv, na, nc, nh = [], [], [], []
        for q in choices:
            vq = v + A[:, k][None, :] * q
            cq = cost + ew * q + (sw * np.maximum(q - a, 0) if k > 0 else 0.0)
            nv.append(vq); na.append(np.full(len(a), q)); nc.append(cq); nh.append(np.c_[hist, np.full(len(a), q, np.int8)])
        v = np.concatenate(nv); a = np.concatenate(na); cost = np.concatenate(nc); hist = np.concatenate(nh)
        # feasibility: decided rows must hold; open rows must be reachable
        done = last <= k
        ok = np.all((v[:, done] >= lo[done]), axis=1)
        ok &= np.all(v[:, ~done] + sufpos[k + 1][~done] >= lo[~done], axis=1)
        ok &= cost < ub
        if lp_bound is not None and k + 1 < T:
            lb = lp_bound(k + 1, v, a)
            ok &= cost + lb < ub - 1e-9
        v, a, cost, hist = v[ok], a[ok], cost[ok], hist[ok]
        # dominance on open rows, in cost order
        openr = ~done
        order = np.argsort(cost, kind="stable")
        v, a, cost, hist = v[order], a[order], cost[order], hist[order]
        keep = np.zeros(len(cost), bool)
        vo = v[:, openr]
        kept_idx = []
        for i in range(len(cost)):
            if kept_idx:
                K = np.asarray(kept_idx)
                dom = (cost[K] + sw * np.maximum(a[i] - a[K], 0) <= cost[i]) & np.all(vo[K] >= vo[i], axis=1)
                if dom.any():
                    continue
            kept_idx.append(i)
            keep[i] = True
            if len(kept_idx) > max_labels:
                raise RuntimeError("too many labels")
        v, a, cost, hist = v[keep], a[keep], cost[keep], hist[keep]
        counts.append(len(cost))
        if log and (k % 10 == 9 or len(cost) == 0):
            print(f"k={k+1} labels={len(cost)} t={time.perf_counter()-t0:.1f}s", flush=True)
        if len(cost) == 0:
            return None, None, counts
    i = int(np.argmin(cost))
    return float(cost[i]), hist[i].astype(int), counts


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("settle")
    ap.add_argument("--ub", type=float, required=True)
    ap.add_argument("--prefix", nargs=2)
    ap.add_argument("--horizon")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    s = None if a.settle == "none" else int(a.settle)
    pre = () if not a.prefix else np.load(a.prefix[0])[: int(a.prefix[1])]
    t0 = time.perf_counter()
    best, n, counts = dp(case, case.rows_for(s), a.ub + 1e-9, pre)
    print("best", best, "time %.2fs" % (time.perf_counter() - t0), "max labels", max(counts))
    if n is not None:
        print("".join(map(str, n)))


if __name__ == "__main__":
    main()
