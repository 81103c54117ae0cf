"""stlc's MathOpt HiGHS on case 3 at a short horizon, with its 1e-9 feasibility tolerances or looser ones.

Isolates why scipy's HiGHS (default tolerances) solves stlc's own IR ~3x faster
(bench/case3/ir_scipy.py). Run:

    PYTHONPATH=. python bench/case3/tol_test.py HORIZON TOL [--limit S]
"""
from __future__ import annotations

import argparse
import sys
import time

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402

import stlc.solve.mathopt as mo  # noqa: E402
from stlc.solve import backend  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("horizon"); ap.add_argument("tol", type=float); ap.add_argument("--limit", type=float, default=120)
    a = ap.parse_args()
    m = load_case(horizon=a.horizon).enc.model
    mo.FEAS_TOL = a.tol  # read by MathOptBackend.params at solve time
    t0 = time.perf_counter()
    r = backend("highs").solve(m, time_limit_s=a.limit, threads=1, progress=None)
    print(f"horizon {a.horizon} tol {a.tol:g}: {r.status.value} obj {r.objective} bound {r.bound} {time.perf_counter()-t0:.2f}s")


if __name__ == "__main__":
    main()
