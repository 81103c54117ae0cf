"""State-space relaxation DP for one settle step of case 3: an integer-aware LOWER bound.

The exact forward DP (bench/case3/dp2.py) keeps labels (a = n(k-1), profile v on the open rows,
integer cost). Here labels that share a key (a, cost, bucket of their profile) are MERGED into
one label with the componentwise maximum profile: every completion of a member is a completion
of the merged label, so the DP's result is a valid lower bound on the settle step's optimum
(the merged profile need not belong to any schedule). Schedules stay integral and start-ups are
counted exactly; only the profile is made optimistic. Pruning (feasibility, LP-dual bounds,
dominance) is the same as in dp2 and valid for any profile.

If the relaxation finds no label with cost <= target, no schedule with that settle step costs
<= target: with target = incumbent - 1 (integer costs), that proves the incumbent optimal.

    PYTHONPATH=. python bench/case3/relaxdp.py SETTLE --target 185 [--delta 0.002] [--horizon H]

delta = bucket width (Hz) of the profile at a few probe rows; delta = inf merges on (a, cost).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

sys.path.insert(0, "bench/case3")
from dp2 import RestLP, dominance_keep, lp_prune  # noqa: E402
from problem import load_case, row_reach  # noqa: E402

ROW_TOL = 1e-9  # the backends' feasibility tolerance: never prune what the MILP accepts


def relax_dp(case, rows, target, delta=0.002, probes=(5, 20, 45, 90), lp_per_step=50, log=True, tol=1e-6):
    A, lo, last, sufpos, sufneg = row_reach(case, rows)
    step = case.step[rows]
    T, cap, ew, sw = case.T, case.cap, case.effort, case.startup
    R = len(lo)
    v = np.zeros((1, R)); a = np.zeros(1, int); cost = np.zeros(1)
    t0 = time.perf_counter()
    stats = {"lp": 0, "max_labels": 0, "merged": 0}
    for k in range(T):
        parts = []
        for q in range(cap + 1):
            cq = cost + ew * q + (sw * np.maximum(q - a, 0) if k > 0 else 0.0)
            parts.append((v + A[:, k][None, :] * q, np.full(len(a), q), cq))
        v = np.concatenate([p[0] for p in parts]); a = np.concatenate([p[1] for p in parts])
        cost = np.concatenate([p[2] for p in parts])
        done = last <= k
        openr = ~done
        ok = cost <= target + tol
        ok &= np.all(v[:, done] >= lo[done] - ROW_TOL, axis=1)
        ok &= np.all(v[:, openr] + sufpos[k + 1][openr] >= lo[openr] - ROW_TOL, axis=1)
        v, a, cost = v[ok], a[ok], cost[ok]
        if k + 1 < T and len(cost) and openr.any():
            alive, solved = lp_prune(RestLP(case, A, lo - ROW_TOL, k + 1, openr), v[:, openr], a, cost,
                                     target + tol, lp_per_step)
            stats["lp"] += solved
            v, a, cost = v[alive], a[alive], cost[alive]
        if len(cost) == 0:
            if log:
                print(f"k={k+1} labels=0 t={time.perf_counter()-t0:.1f}s", flush=True)
            return None, stats
        # merge: key (a, cost, bucket of the profile at probe rows)
        openidx = np.nonzero(openr)[0]
        if np.isfinite(delta) and len(openidx):
            pr = []
            for d in probes:
                want = k + 1 + d
                j = openidx[np.argmin(np.abs(step[openidx] - want))]
                pr.append(j)
            B = np.floor(v[:, pr] / delta).astype(np.int64)
            key = np.c_[a, np.round(cost).astype(np.int64), B]
        else:
            key = np.c_[a, np.round(cost).astype(np.int64)]
        uk, inv = np.unique(key, axis=0, return_inverse=True)
        inv = inv.ravel()
        if len(uk) < len(cost):
            stats["merged"] += len(cost) - len(uk)
            mv = np.full((len(uk), R), -np.inf)
            np.maximum.at(mv, inv, v)
            first = np.zeros(len(uk), int)
            first[inv[::-1]] = np.arange(len(cost))[::-1]
            v, a, cost = mv, a[first], cost[first]
        # dominance
        thr = lo - sufneg[k + 1]
        W = np.minimum(v[:, openr], thr[openr]) if openr.any() else np.zeros((len(cost), 0))
        order = np.lexsort((-a, cost))
        v, a, cost, W = v[order], a[order], cost[order], W[order]
        keep = dominance_keep(W, a, cost, sw)
        v, a, cost = v[keep], a[keep], cost[keep]
        stats["max_labels"] = max(stats["max_labels"], len(cost))
        if log and k % 20 == 19:
            print(f"k={k+1} labels={len(cost)} lp={stats['lp']} min cost={cost.min():.0f} t={time.perf_counter()-t0:.1f}s", flush=True)
    return float(cost.min()), stats


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("settle")
    ap.add_argument("--target", type=float, required=True)
    ap.add_argument("--delta", type=float, default=0.002)
    ap.add_argument("--horizon")
    ap.add_argument("--lp-per-step", type=int, default=50)
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    s = None if a.settle == "none" else int(a.settle)
    t0 = time.perf_counter()
    best, st = relax_dp(case, case.rows_for(s), a.target, a.delta, lp_per_step=a.lp_per_step)
    print("settle", s, "relaxed min", best, "(none <= target: proof)" if best is None else "", "time %.2fs" % (time.perf_counter() - t0), st)


if __name__ == "__main__":
    main()
