"""stlc's own IR (b1 >= b2 binaries, n(j) aggregated, per-WTG start-ups) solved by scipy's HiGHS.

The same-solver control for bench/case3/mono_n.py: every row linearised with its big-M
(`Model.linearised`), integrality as the IR says, solved with scipy.optimize.milp.

    PYTHONPATH=. python bench/case3/ir_scipy.py [--horizon H] [--limit S] [--eps E] [--n-integer]

--n-integer also declares the aggregated counts n(j) integer (b's kept).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_matrix

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402

from stlc.milp.ir import VarKind  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--horizon"); ap.add_argument("--limit", type=float, default=60); ap.add_argument("--eps", default="-0.015")
    ap.add_argument("--n-integer", action="store_true")
    a = ap.parse_args()
    m = load_case(eps=a.eps, horizon=a.horizon).enc.model
    nv = len(m.vars)
    r_i, c_i, v_i, lo, hi = [], [], [], [], []
    for rid, row in enumerate(m.rows):
        idx, coef, l, h = m.linearised(row)
        r_i += [rid] * len(idx); c_i += list(idx); v_i += list(coef); lo.append(l); hi.append(h)
    A = coo_matrix((v_i, (r_i, c_i)), shape=(len(m.rows), nv)).tocsr()
    c = np.zeros(nv)
    for i, w in zip(m.obj_index, m.obj_coef):
        c[i] += w
    integ = np.array([0 if v.kind is VarKind.CONTINUOUS and not (a.n_integer and v.name.startswith("n0[")) else 1 for v in m.vars])
    t0 = time.perf_counter()
    r = milp(c, constraints=[LinearConstraint(A, lo, hi)], integrality=integ,
             bounds=Bounds([v.lo for v in m.vars], [v.hi for v in m.vars]), options={"time_limit": a.limit, "mip_rel_gap": 1e-9})
    print(f"horizon {a.horizon} eps {a.eps} n-integer {a.n_integer}: status {r.status} obj {r.fun} "
          f"bound {getattr(r, 'mip_dual_bound', None)} {time.perf_counter()-t0:.2f}s")


if __name__ == "__main__":
    main()
