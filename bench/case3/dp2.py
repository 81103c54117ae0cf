"""Exact forward DP with dominance and LP-dual bounds, one settle step of case 3 (research).

Labels after deciding n(0..k-1): (a = n(k-1), profile v = prefix contribution to every open
row, integer cost). Exact pruning rules (all costs are integers here, effort 1, start-up 10):

* a decided row that fails, or an open row that full positive support cannot reach;
* cost + LB > target, with LB a valid bound on the rest: any dual-feasible solution of the
  LP of the rest (its feasible set does not depend on the label) bounds every label at the same
  step, LB = (v - lo) . y + a * y0 + const. Duals are cached per step; the LP is re-solved for
  a label only when the cached duals do not prune it (at most --lp-per-step per step);
* dominance: profiles clipped at the level where a row can no longer fail
  (w = min(v, lo - most negative rest)); A dominates B when w_A >= w_B and
  cost_A + startup * max(0, a_B - a_A) <= cost_B.

    PYTHONPATH=. python bench/case3/dp2.py SETTLE --target 185 [--horizon H]

Prints labels per step, time, and the cheapest schedule with cost <= target (or none: then the
settle step's optimum is > target, a proof).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix, diags, hstack, identity, vstack

sys.path.insert(0, "bench/case3")
from problem import load_case, row_reach  # noqa: E402


class RestLP:
    """LP of the rest from step k: min e n + w s, A_open n >= lo - v, s >= n - n(prev)."""

    def __init__(self, case, A, lo, k, openr):
        self.k = k
        T, cap = case.T, case.cap
        nv = T - k
        self.nv = nv
        Af = A[openr][:, k:]
        self.lo = lo[openr]
        self.R = len(self.lo)
        D = identity(nv, format="csr") - diags([np.ones(nv - 1)], [-1], shape=(nv, nv), format="csr")
        self.first = k > 0
        if not self.first:
            D = D.tolil(); D[0, 0] = 0.0; D = D.tocsr()
        self.Aub = vstack([hstack([-csr_matrix(Af), csr_matrix((self.R, nv))]), hstack([D, -identity(nv)])]).tocsc()
        self.c = np.r_[np.full(nv, case.effort), np.full(nv, case.startup)]
        self.bounds = [(0, cap)] * nv + [(0, None)] * nv
        self.duals = []  # (y_rows, y0, const)

    def solve(self, v, a):
        b = np.r_[v - self.lo, np.zeros(self.nv)]
        if self.first:
            b[self.R] = a
        r = linprog(self.c, A_ub=self.Aub, b_ub=b, bounds=self.bounds, method="highs")
        if r.status == 2:
            return np.inf
        if r.status != 0:
            return 0.0
        y = r.ineqlin.marginals  # <= 0
        wu = r.upper.marginals  # <= 0
        ub = np.array([bb[1] if bb[1] is not None else 0.0 for bb in self.bounds])
        const = float(ub @ wu)
        yr = y[: self.R]
        y0 = y[self.R] if self.first else 0.0
        self.duals.append((yr, y0, const))
        return r.fun

    def cached(self, V, a):
        if not self.duals:
            return np.zeros(len(V))
        Y = np.array([d[0] for d in self.duals])  # (m, R)
        y0 = np.array([d[1] for d in self.duals])
        cs = np.array([d[2] for d in self.duals])
        vals = (V - self.lo) @ Y.T + a[:, None] * y0[None, :] + cs[None, :]
        return vals.max(1)


def dominance_keep(W, a, cost, sw):
    """Indices of labels not dominated (cost-sorted input)."""
    L = len(cost)
    keep = []
    R = W.shape[1]
    screen = np.linspace(0, R - 1, min(R, 12)).astype(int)
    Ws = W[:, screen]
    for i in range(L):
        if keep:
            K = np.asarray(keep)
            cand = (cost[K] + sw * np.maximum(a[i] - a[K], 0) <= cost[i]) & np.all(Ws[K] >= Ws[i], axis=1)
            if cand.any():
                Kc = K[cand]
                if np.all(W[Kc] >= W[i], axis=1).any():
                    continue
        keep.append(i)
    return np.asarray(keep, int)


def lp_prune(lp, Vo, a, cost, limit, lp_per_step):
    """Labels whose cost plus an LP bound on the rest stays <= limit: cached duals first, then
    up to lp_per_step fresh LPs, cheapest labels first. Returns (alive mask, LPs solved)."""
    lb = lp.cached(Vo, a)
    alive = cost + lb <= limit
    solved = 0
    for i in np.argsort(cost + lb):
        if not alive[i]:
            continue
        if solved >= lp_per_step:
            break
        if lp.duals and cost[i] + lp.cached(Vo[i:i + 1], a[i:i + 1])[0] > limit:  # duals added meanwhile
            alive[i] = False
            continue
        solved += 1
        if cost[i] + lp.solve(Vo[i], a[i]) > limit:
            alive[i] = False
    return alive & (cost + lp.cached(Vo, a) <= limit), solved


def dp(case, rows, target, lp_per_step=200, log=True, tol=1e-6):
    A, lo, last, sufpos, sufneg = row_reach(case, rows)
    T, cap, ew, sw = case.T, case.cap, case.effort, case.startup
    R = len(lo)
    v = np.zeros((1, R)); a = np.zeros(1, int); cost = np.zeros(1); hist = np.zeros((1, 0), np.int8)
    t0 = time.perf_counter()
    stats = {"lp": 0, "max_labels": 0}
    for k in range(T):
        parts = []
        for q in range(cap + 1):
            cq = cost + ew * q + (sw * np.maximum(q - a, 0) if k > 0 else 0.0)
            parts.append((v + A[:, k][None, :] * q, np.full(len(a), q), cq, np.c_[hist, np.full(len(a), q, np.int8)]))
        v = np.concatenate([p[0] for p in parts]); a = np.concatenate([p[1] for p in parts])
        cost = np.concatenate([p[2] for p in parts]); hist = np.concatenate([p[3] for p in parts])
        done = last <= k
        openr = ~done
        ok = cost <= target + tol
        ok &= np.all(v[:, done] >= lo[done], axis=1)
        ok &= np.all(v[:, openr] + sufpos[k + 1][openr] >= lo[openr], axis=1)
        v, a, cost, hist = v[ok], a[ok], cost[ok], hist[ok]
        if k + 1 < T and len(cost) and openr.any():
            alive, solved = lp_prune(RestLP(case, A, lo, k + 1, openr), v[:, openr], a, cost, target + tol, lp_per_step)
            stats["lp"] += solved
            v, a, cost, hist = v[alive], a[alive], cost[alive], hist[alive]
        # dominance on clipped open profiles
        thr = lo - sufneg[k + 1]
        W = np.minimum(v[:, openr], thr[openr]) if openr.any() else np.zeros((len(cost), 0))
        order = np.lexsort((-a, cost))
        v, a, cost, hist, W = v[order], a[order], cost[order], hist[order], W[order]
        keep = dominance_keep(W, a, cost, sw)
        v, a, cost, hist = v[keep], a[keep], cost[keep], hist[keep]
        stats["max_labels"] = max(stats["max_labels"], len(cost))
        if log and (k % 10 == 9 or len(cost) == 0):
            print(f"k={k+1} labels={len(cost)} lp={stats['lp']} t={time.perf_counter()-t0:.1f}s", flush=True)
        if len(cost) == 0:
            return None, None, stats
    i = int(np.argmin(cost))
    return float(cost[i]), hist[i].astype(int), stats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("settle")
    ap.add_argument("--target", type=float, required=True)
    ap.add_argument("--horizon")
    ap.add_argument("--lp-per-step", type=int, default=200)
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    s = None if a.settle == "none" else int(a.settle)
    t0 = time.perf_counter()
    best, n, st = dp(case, case.rows_for(s), a.target, a.lp_per_step)
    print("settle", s, "best", best, "time %.2fs" % (time.perf_counter() - t0), st)
    if n is not None:
        print("".join(map(str, n)))


if __name__ == "__main__":
    main()
