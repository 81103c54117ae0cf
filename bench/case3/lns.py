"""Window LNS on case 3: polish an incumbent by re-solving one window of steps at a time.

Start from HiGHS's best schedule after --first seconds, then repeatedly free the counts n(j)
in a window [a, a + W) (everything else fixed to the incumbent), solve that small MILP on
stlc's own IR, and keep it when cheaper. Windows slide by W/2 over the horizon; passes repeat
until one brings nothing or --budget seconds are used.

    PYTHONPATH=. python bench/case3/lns.py [--first S] [--width W] [--budget S] [--sub S]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import numpy as np

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402

from stlc.solve import backend  # noqa: E402


def fixed(model, nvars, n, free):
    m = dataclasses.replace(model, vars=list(model.vars))
    for j, v in enumerate(nvars):
        if j not in free:
            m.vars[v] = dataclasses.replace(m.vars[v], lo=float(n[j]), hi=float(n[j]))
    return m


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--first", type=float, default=10)
    ap.add_argument("--width", type=int, default=40)
    ap.add_argument("--budget", type=float, default=60)
    ap.add_argument("--sub", type=float, default=5)
    ap.add_argument("--horizon")
    a = ap.parse_args()
    case = load_case(horizon=a.horizon)
    enc = case.enc
    model = enc.model
    nvars = enc.counts[0][1]
    T = case.T
    hi = backend("highs")
    t0 = time.perf_counter()
    r = hi.solve(model, time_limit_s=a.first, threads=1)
    n = np.round(r.values[nvars]).astype(int)
    best = case.cost(n)
    print(f"first solve: {r.status.value} {r.objective} bound {r.bound} -> cost {best} ({time.perf_counter() - t0:.1f}s)", flush=True)
    improved = True
    while improved and time.perf_counter() - t0 < a.first + a.budget:
        improved = False
        for st in range(0, T - a.width // 2, a.width // 2):
            if time.perf_counter() - t0 > a.first + a.budget:
                break
            free = set(range(st, min(T, st + a.width)))
            sub = hi.solve(fixed(model, nvars, n, free), time_limit_s=a.sub, threads=1)
            if sub.values is None:
                continue
            cand = np.round(sub.values[nvars]).astype(int)
            c = case.cost(cand)
            if c < best - 1e-9:
                n, best, improved = cand, c, True
                print(f"  window [{st}, {st + a.width}): {c} ({sub.status.value}, {sub.time_s:.2f}s) at {time.perf_counter() - t0:.1f}s", flush=True)
    print(f"RESULT cost {best} after {time.perf_counter() - t0:.1f}s")
    print("".join(map(str, n)))


if __name__ == "__main__":
    main()
