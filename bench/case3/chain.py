"""Exact solve by enumerating a monotone chain of literals (the settle step of a recovery spec).

The encoder writes an unbounded `always` inside a disjunction as a chain of binaries with
rows z(k) => z(k+1) (stlc.encode.stl, monotone structure). Every feasible point of the MILP
sets the chain to 0...0 1...1, so the chain has len(chain) + 1 assignments, and the MILP is
the disjoint union of the subproblems with the chain fixed. A fixed chain turns its enforced
rows into plain rows or vacuous ones, and the subproblem's LP is much tighter (paper case 3:
root LP 107.9 of the whole model against >= 122.1 for every fixed settle step).

`solve_by_chain` solves the subproblems in the order of their LP bound with one shared
incumbent: each gets the row `objective <= incumbent - step` (step = 1 when the objective is
integral on integral points, see `objective_step`), is skipped when its LP already exceeds
that, and so mostly proves infeasibility. The result is optimal when every subproblem ended
optimal or infeasible; otherwise the bound is the smallest bound of the open subproblems.
Exactness: the subproblems partition the feasible set, and a capped subproblem only drops
points that cannot beat the incumbent.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from stlc.milp.ir import Model, Origin, VarKind
from stlc.solve.base import Backend, ProgressFn, SolveResult, Status

MAX_OPTIONS = 64  # more chain assignments than this: not worth enumerating


def find_chain(model: Model) -> list[int]:
    """The longest chain z_1 => z_2 => ... of binaries linked by single implication rows.

    An implication row is `z' >= 1` enforced by the single positive literal z (a clause
    `z => z'`). Only binaries that are not objective variables are used. Returns [] when no
    chain of length >= 2 exists.
    """
    in_obj = set(model.obj_index)
    nxt: dict[int, int] = {}
    prv: dict[int, int] = {}
    for r in model.rows:
        if (len(r.index) == 1 and r.coef == (1.0,) and r.lo == 1.0 and r.hi == math.inf
                and len(r.enforce) == 1 and r.enforce[0][1]):
            z, z2 = r.enforce[0][0], r.index[0]
            if z == z2 or model.vars[z].kind is not VarKind.BINARY or model.vars[z2].kind is not VarKind.BINARY:
                continue
            if z in in_obj or z2 in in_obj or z in nxt or z2 in prv:
                continue
            nxt[z], prv[z2] = z2, z
    best: list[int] = []
    for head in nxt:
        if head in prv:
            continue
        chain, seen = [head], {head}
        while chain[-1] in nxt and nxt[chain[-1]] not in seen:
            chain.append(nxt[chain[-1]])
            seen.add(chain[-1])
        if len(chain) > len(best):
            best = chain
    return best if len(best) >= 2 else []


def objective_step(model: Model) -> float:
    """1.0 when every objective term is an integer coefficient on an integral variable, else 0."""
    for i, c in zip(model.obj_index, model.obj_coef):
        v = model.vars[i]
        integral = v.kind is not VarKind.CONTINUOUS or v.implied_int
        if not integral or float(c) != round(c):
            return 0.0
    return 1.0 if model.obj_index else 0.0


def fixed(model: Model, chain: list[int], first_true: int, cap: float | None) -> Model:
    """A copy with chain[i] = [i >= first_true] and, optionally, objective <= cap."""
    m = Model(name=model.name, vars=list(model.vars), rows=list(model.rows), obj_index=list(model.obj_index),
              obj_coef=list(model.obj_coef), obj_const=model.obj_const, maximize=model.maximize)
    for i, z in enumerate(chain):
        val = 1.0 if i >= first_true else 0.0
        m.vars[z] = replace(m.vars[z], lo=val, hi=val)
    if cap is not None:
        m.add_row("chain.cap", model.obj_index, model.obj_coef, -math.inf, cap - model.obj_const,
                  origin=Origin("chain-cap"))
    return m


def relaxed(model: Model) -> Model:
    m = fixed(model, [], 0, None)
    m.vars = [replace(v, kind=VarKind.CONTINUOUS) for v in m.vars]
    return m


def solve_by_chain(model: Model, solver: Backend, *, time_limit_s: float | None, threads: int = 1,
                   progress: ProgressFn | None = None, chain: list[int] | None = None) -> SolveResult | None:
    """Solve a minimisation MILP by enumerating its chain; None when there is no usable chain."""
    chain = find_chain(model) if chain is None else chain
    if model.maximize or not chain or len(chain) + 1 > MAX_OPTIONS:
        return None
    t0 = time.perf_counter()
    step = objective_step(model)
    gap_abs = 1e-6 if step == 0.0 else step - 1e-6  # how much a new incumbent must improve

    def left() -> float | None:
        return None if time_limit_s is None else max(0.0, time_limit_s - (time.perf_counter() - t0))

    opts = []
    for c in range(len(chain) + 1):
        r = solver.solve(relaxed(fixed(model, chain, c, None)), time_limit_s=left(), threads=threads, progress=None)
        lp = r.objective if r.status is Status.OPTIMAL and r.objective is not None else math.inf
        opts.append((lp, c))
    opts.sort()
    best_val, best_x, open_bounds, detail = math.inf, None, [], []
    for lp, c in opts:
        cap = best_val - gap_abs if math.isfinite(best_val) else None
        if lp == math.inf or (cap is not None and lp > cap + 1e-9):
            continue
        rem = left()
        if rem is not None and rem <= 0.0:
            open_bounds.append(lp)
            continue
        r = solver.solve(fixed(model, chain, c, cap), time_limit_s=rem, threads=threads, progress=progress)
        detail.append(f"{c}:{r.status.value}")
        if r.values is not None and r.objective is not None and r.objective < best_val:
            best_val, best_x = float(r.objective), r.values
        if r.status in (Status.TIMEOUT, Status.FEASIBLE):
            open_bounds.append(r.bound if r.bound is not None else lp)
    elapsed = time.perf_counter() - t0
    if best_x is None:
        status = Status.INFEASIBLE if not open_bounds else Status.TIMEOUT
        return SolveResult(status, solver.name, None, None, min(open_bounds) if open_bounds else None, elapsed,
                           "chain " + " ".join(detail))
    bound = min([best_val] + open_bounds)
    if step:  # an integral objective: a bound rounds up
        bound = min(best_val, math.ceil(bound - 1e-6))
    status = Status.OPTIMAL if not open_bounds else Status.TIMEOUT
    return SolveResult(status, solver.name, np.asarray(best_x), best_val, bound, elapsed, "chain " + " ".join(detail),
                       extra={"chain": len(chain)})
