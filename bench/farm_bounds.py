"""Why the heterogeneous farm is hard to prove (issue 19 item 3): bounds of relaxations, no timing.

    python bench/farm_bounds.py                       # 5 WTGs: root LP, LP per settle step, DW bound
    python bench/farm_bounds.py --sizes 5,10 --no-dw  # the LP figures alone (a few minutes at 10)

Every figure is a bound of the farm's MILP (bench/farm.py builds the same model), so it does not
depend on the load:

* **root LP**: the MILP with every integrality dropped (HiGHS simplex through scipy);
* **LP per settle step**: the recovery requirement `always (|df| >= fc -> eventually[0, ta]
  always |df| <= fc)` is encoded by one monotone chain of literals S(k), "settled from k on"
  (docs/compiler.md, "Monotone structure"). Fixing the chain to a step function at s*
  (S(k) = [k >= s*]) and solving the LP gives LP(s*); the minimum over s* is the bound of the
  chain's convex hull with everything else relaxed;
* **Dantzig-Wolfe bound**: each WTG's own rows (its rotor limit, its start-up rows) are replaced
  by the convex hull of its feasible 0/1 schedules (column generation, a small MILP per WTG as
  pricing, solved to optimality; symmetry rows dropped, a relaxation). This is the bound of any
  per-WTG strengthening: valid inequalities from one WTG's rows, a formulation by on-intervals,
  minimum-run or start-up cuts, branch-and-price's root.

A valid per-WTG cut can raise the root bound at most to the DW bound.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, linprog, milp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # this checkout's stlc

from stlc.dsl import lower_text  # noqa: E402
from stlc.encode import build_model  # noqa: E402
from stlc.encode.build import Encoding  # noqa: E402
from stlc.milp.ir import Model  # noqa: E402
from stlc.plant.farm import farm_plant, farm_spec  # noqa: E402
from stlc.plant.load import loads_plant  # noqa: E402

CHAIN = re.compile(r"z\d+\.always@(\d+)$")  # the encoder's literal of an unbounded `always` at step k


def objective(model: Model) -> np.ndarray:
    c = np.zeros(len(model.vars))
    for i, w in zip(model.obj_index, model.obj_coef):
        c[i] += w
    return c


def lp_bound(model: Model, fixed: dict[int, float] | None = None) -> float:
    """The LP relaxation's optimum, some variables fixed; inf when infeasible."""
    r_ids: list[int] = []
    c_ids: list[int] = []
    vals: list[float] = []
    lo: list[float] = []
    hi: list[float] = []
    for k, row in enumerate(model.rows):
        idx, coef, a, b = model.linearised(row)
        r_ids += [k] * len(idx)
        c_ids += idx
        vals += coef
        lo.append(a)
        hi.append(b)
    A = sp.csr_matrix((vals, (r_ids, c_ids)), shape=(len(model.rows), len(model.vars)))
    lo_a, hi_a = np.array(lo), np.array(hi)
    up, down = np.isfinite(hi_a), np.isfinite(lo_a)
    bounds = [(v.lo, v.hi) for v in model.vars]
    for i, x in (fixed or {}).items():
        bounds[i] = (x, x)
    res = linprog(objective(model), A_ub=sp.vstack([A[up], -A[down]]), b_ub=np.concatenate([hi_a[up], -lo_a[down]]),
                  bounds=bounds, method="highs")
    return float(res.fun) if res.status == 0 else math.inf


def chain(model: Model) -> dict[int, int]:
    """The recovery chain's literals: variable -> step."""
    lits = {v for r in model.rows if r.origin.requirement == "recovery" for v, _ in r.enforce}
    out = {}
    for v in lits:
        m = CHAIN.match(model.vars[v].name)
        if m:
            out[v] = int(m.group(1))
    return out


def settle_profile(model: Model, every: int) -> list[tuple[int, float]]:
    lits = chain(model)
    if not lits:
        return []
    steps = sorted(set(lits.values()))
    grid = list(range(steps[0], steps[-1] + 2, every))
    if grid[-1] != steps[-1] + 1:
        grid.append(steps[-1] + 1)  # never settled within the chain
    return [(s, lp_bound(model, {v: float(k >= s) for v, k in lits.items()})) for s in grid]


def dw_bound(enc: Encoding, plant_inputs: list[str], time_cap: float) -> tuple[float, float, int]:
    """(best Lagrangian bound, last master value, columns): column generation with one block per
    WTG (its b's and start-up variables, its own rows); the literals stay in the master."""
    model, T = enc.model, enc.T
    uvars: list[list[int]] = []
    unit_of: dict[int, int] = {}
    for i, name in enumerate(plant_inputs):
        vs = [enc.b_vars[i * T + j] for j in range(T)] + [enc.s_vars[(name, t)] for t in range(1, T)]
        uvars.append(vs)
        unit_of.update({v: i for v in vs})
    nv, nu = len(model.vars), len(uvars)
    c = objective(model)
    own: list[list[tuple[tuple[int, ...], tuple[float, ...], float, float]]] = [[] for _ in uvars]
    up_rows: list[dict[int, float]] = []
    up_rhs: list[float] = []
    for row in model.rows:
        if row.origin.rule.startswith("symmetry"):
            continue  # dropping valid rows: still a lower bound
        idx, coef, lo, hi = model.linearised(row)
        units = {unit_of.get(v, -1) for v in idx}
        if len(units) == 1 and -1 not in units:
            own[units.pop()].append((idx, coef, lo, hi))
            continue
        d = dict(zip(idx, coef))
        if math.isfinite(hi):
            up_rows.append(d)
            up_rhs.append(hi)
        if math.isfinite(lo):
            up_rows.append({k: -x for k, x in d.items()})
            up_rhs.append(-lo)
    other = [v for v in range(nv) if v not in unit_of]
    R = len(up_rows)

    def block(cols: list[int]) -> np.ndarray:
        pos = {v: k for k, v in enumerate(cols)}
        M = np.zeros((R, len(cols)))
        for r, d in enumerate(up_rows):
            for v, x in d.items():
                if v in pos:
                    M[r, pos[v]] = x
        return M

    Au = [block(vs) for vs in uvars]
    Ao = block(other)
    cu = [c[vs] for vs in uvars]
    pricing = []
    for i, vs in enumerate(uvars):
        pos = {v: k for k, v in enumerate(vs)}
        rr, cc, xx, lo_r, hi_r = [], [], [], [], []
        for k, (idx, coef, lo, hi) in enumerate(own[i]):
            rr += [k] * len(idx)
            cc += [pos[v] for v in idx]
            xx += coef
            lo_r.append(lo)
            hi_r.append(hi)
        A = sp.csr_matrix((xx, (rr, cc)), shape=(len(own[i]), len(vs)))
        lb = np.array([model.vars[v].lo for v in vs])
        ub = np.array([model.vars[v].hi for v in vs])
        pricing.append((LinearConstraint(A, lo_r, hi_r), np.array([1] * T + [0] * (T - 1)), Bounds(lb, ub)))
    cols: list[list[np.ndarray]] = [[np.zeros(len(vs))] for vs in uvars]  # every WTG off
    penalty = 1e3  # on the coupling rows' slacks: the first masters are infeasible without them
    start = time.perf_counter()
    best, master = -math.inf, math.nan
    while True:
        X = [np.array(cs).T for cs in cols]
        A_ub = np.hstack([Au[i] @ X[i] for i in range(nu)] + [Ao, -np.eye(R)])
        cost = np.concatenate([cu[i] @ X[i] for i in range(nu)] + [np.zeros(len(other)), np.full(R, penalty)])
        counts = [x.shape[1] for x in X]
        A_eq = np.zeros((nu, A_ub.shape[1]))
        off = 0
        for i, k in enumerate(counts):
            A_eq[i, off:off + k] = 1.0
            off += k
        bounds = [(0.0, None)] * sum(counts) + [(model.vars[v].lo, model.vars[v].hi) for v in other] + [(0.0, None)] * R
        res = linprog(cost, A_ub=A_ub, b_ub=np.array(up_rhs), A_eq=A_eq, b_eq=np.ones(nu), bounds=bounds, method="highs")
        y, mu = res.ineqlin.marginals, res.eqlin.marginals
        master, reduced, added = float(res.fun), 0.0, 0
        for i in range(nu):
            cons, integ, bd = pricing[i]
            r = milp(cu[i] - Au[i].T @ y, constraints=[cons], integrality=integ, bounds=bd,
                     options={"mip_rel_gap": 1e-9, "time_limit": 60.0})
            if r.x is None:
                raise SystemExit(f"pricing of WTG {i + 1} failed: {r.message}")
            rc = float(r.fun) - float(mu[i])
            # the pricing's own bound when it stopped at its limit: the Lagrangian bound stays valid
            floor = getattr(r, "mip_dual_bound", None)
            reduced += min(0.0, (float(r.fun) if floor is None or not math.isfinite(floor) else float(floor)) - float(mu[i]))
            if rc < -1e-7:
                x = r.x.copy()
                x[:T] = np.round(x[:T])
                cols[i].append(x)
                added += 1
        best = max(best, master + reduced)  # Lagrangian bound: valid at every iteration
        if added == 0 or time.perf_counter() - start > time_cap:
            return best, master, sum(len(cs) for cs in cols)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="5")
    ap.add_argument("--every", type=int, default=4, help="settle steps sampled every this many steps")
    ap.add_argument("--no-dw", action="store_true", help="skip the Dantzig-Wolfe bound")
    ap.add_argument("--dw-cap", type=float, default=1200.0, help="column generation's time cap [s]")
    args = ap.parse_args()
    for n in [int(s) for s in args.sizes.split(",") if s.strip()]:
        plant = loads_plant(farm_plant(n))
        spec = lower_text(farm_spec(n), ts=plant.ts)
        enc = build_model(spec, plant)
        t = time.perf_counter()
        root = lp_bound(enc.model)
        print(f"{n} WTGs: root LP {root:.2f} ({time.perf_counter() - t:.1f} s)", flush=True)
        no_rec = build_model(spec, plant, only={r.name for r in spec.requirements if r.name != "recovery"})
        print(f"{n} WTGs: root LP without the recovery requirement {lp_bound(no_rec.model):.2f}", flush=True)
        prof = settle_profile(enc.model, args.every)
        for s, v in prof:
            print(f"  settled from step {s}: LP {v:.2f}", flush=True)
        if prof:
            s, v = min(prof, key=lambda sv: sv[1])
            print(f"{n} WTGs: least LP over the settle steps {v:.2f} (at step {s})", flush=True)
        if not args.no_dw:
            t = time.perf_counter()
            best, master, ncols = dw_bound(enc, [u.name for u in plant.inputs], args.dw_cap)
            print(f"{n} WTGs: Dantzig-Wolfe bound {best:.2f} (last master {master:.2f}, {ncols} columns, "
                  f"{time.perf_counter() - t:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
