"""An exact min-cost solve split along a monotone chain of literals (`stlc compile --split-chain`).

Why: the recovery requirement of the heterogeneous wind farm, `always (|df| >= fc ->
eventually[0, ta] always |df| <= fc)`, is encoded by one chain of literals S(k), "settled from
k on", with rows S(k) => S(k+1) (docs/compiler.md, "Monotone structure"), and the chain's
big-M rows couple it to the shared frequency rows. With the chain fixed to a step, those rows
are plain bounds, which presolve and cuts handle far better than branching on the S(k) one by
one (docs/performance.md, "Heterogeneous wind farms").

The method reads the IR only. A chain is a path of binaries x_1 <= x_2 <= ... <= x_m, each
link a two-term row the STL encoder wrote (`find_chain`; an `eventually` chain runs the other
way and is found the same). In every integral point the chain is a step: the first `p` of its
literals are 0 and the rest 1, for one position p in 0..m. A *piece* [a, b] of positions fixes
x_i = 0 for i < a and x_i = 1 for i >= b (0-based), so the pieces [p, p] partition the
feasible set, and the optimum is the least of theirs. The search is best-first over pieces:

* the whole chain [0, m] is the first piece (the model as it is);
* the piece with the lowest bound is solved for a slice of time, with the incumbent as a
  cutoff (a backend that takes one) and as a hint;
* a piece proven (optimal or infeasible, a cutoff's "nothing cheaper" included) is closed; one
  whose slice ran out is split in two halves that inherit its bound, or, as a single position
  or when its solve gave no bound yet, put back with twice the slice;
* the search ends when no open piece's bound is below the incumbent (proven optimal), when no
  piece is left (infeasible without an incumbent), or at the time limit, with the bound the
  least bound of the open pieces.

Every bound is a bound of a piece of a partition, so the least of them bounds the whole: the
answer is exact like the plain search's, only the order of the work differs. Without a chain
(`find_chain` None) the caller solves plainly.
"""

from __future__ import annotations

import heapq
import math
import time
from collections import defaultdict
from dataclasses import dataclass, replace

from stlc.milp.ir import Hint, Model, Var, VarKind
from stlc.solve.base import Backend, Progress, ProgressFn, SolveResult, Status, relative_gap

MIN_CHAIN = 4  # shorter chains are not worth a split: the plain search branches on them as well
FIRST_PIECES = 16  # the first pass: the chain's positions in this many pieces, each solved once
FIRST_SLICE_S = 2.0  # a piece's first slice; doubled each time a piece is put back
ABS_TOL = 1e-7  # as the MathOpt backends' absolute gap tolerance


@dataclass(frozen=True)
class Chain:
    """Binaries in the order x[vars[0]] <= x[vars[1]] <= ... (each link a row of the model)."""

    vars: tuple[int, ...]
    requirement: str | None  # the requirement whose literals they are

    @property
    def positions(self) -> int:
        return len(self.vars) + 1


def _link(model: Model, idx: tuple[int, ...], coef: tuple[float, ...], lo: float, hi: float) -> tuple[int, int] | None:
    """(q, p) when the linearised row says x_q <= x_p of two binaries (and nothing more)."""
    if len(idx) != 2 or any(model.vars[i].kind is not VarKind.BINARY for i in idx):
        return None
    (i, j), (ci, cj) = idx, coef
    if ci <= 0 < cj:
        (i, ci), (j, cj) = (j, cj), (i, ci)
    if not (ci > 0 > cj) or abs(ci + cj) > 1e-12 * ci:
        return None
    # ci * (x_i - x_j) in [lo, hi], x in {0, 1}: x_i >= x_j is lo == 0 with hi >= ci
    if abs(lo) <= 1e-12 * ci and hi >= ci * (1 - 1e-12):
        return j, i
    if abs(hi) <= 1e-12 * ci and lo <= -ci * (1 - 1e-12):
        return i, j
    return None


def find_chain(model: Model, min_length: int = MIN_CHAIN) -> Chain | None:
    """The longest path of implications x_q <= x_p among binaries that the STL encoder wrote
    (rows with a requirement as their origin), or None when it is shorter than `min_length`."""
    succ: dict[int, set[int]] = defaultdict(set)
    req_of: dict[tuple[int, int], str | None] = {}
    for row in model.rows:
        if row.origin.requirement is None or len(row.index) + len(row.enforce) != 2:
            continue
        link = _link(model, *model.linearised(row))
        if link is not None and link[0] != link[1]:
            succ[link[0]].add(link[1])
            req_of[link] = row.origin.requirement
    if not succ:
        return None
    nodes = set(succ) | {p for ps in succ.values() for p in ps}
    indeg = dict.fromkeys(nodes, 0)
    for ps in succ.values():
        for p in ps:
            indeg[p] += 1
    order = sorted(v for v in nodes if indeg[v] == 0)  # Kahn's order; nodes on a cycle never enter
    for v in order:
        for p in sorted(succ.get(v, ())):
            indeg[p] -= 1
            if indeg[p] == 0:
                order.append(p)
    longest: dict[int, tuple[int, int]] = {}  # node -> (length of the longest path ending here, predecessor)
    for v in order:
        longest.setdefault(v, (1, -1))
        for p in succ.get(v, ()):
            if indeg[p] == 0 and longest.get(p, (0, -1))[0] < longest[v][0] + 1:
                longest[p] = (longest[v][0] + 1, v)
    if not longest:
        return None
    end = max(longest, key=lambda v: (longest[v][0], -v))
    path = [end]
    while longest[path[-1]][1] >= 0:
        path.append(longest[path[-1]][1])
    path.reverse()
    if len(path) < min_length:
        return None
    return Chain(tuple(path), req_of.get((path[0], path[1])))


def piece(model: Model, chain: Chain, a: int, b: int) -> Model:
    """The model with the chain fixed outside positions a..b: x = 0 before a, 1 from b on."""
    fixed = {v: 0.0 for v in chain.vars[:a]} | {v: 1.0 for v in chain.vars[b:]}
    out: list[Var] = list(model.vars)
    for v, x in fixed.items():
        var = out[v]
        out[v] = replace(var, lo=max(var.lo, x), hi=min(var.hi, x)) if var.lo <= x <= var.hi else \
            replace(var, lo=1.0, hi=0.0)  # outside its bounds: the piece is empty
    return replace(model, vars=out)


def first_pieces(positions: int, n: int) -> list[tuple[int, int]]:
    """Positions 0..positions-1 cut into at most `n` pieces of consecutive positions, as even as can be."""
    n = max(1, min(n, positions))
    cuts = [round(k * positions / n) for k in range(n + 1)]
    return [(cuts[k], cuts[k + 1] - 1) for k in range(n)]


@dataclass(order=True)
class _Piece:
    bound: float
    a: int
    b: int
    slice_s: float = FIRST_SLICE_S


def solve_split(solver: Backend, model: Model, chain: Chain, *, time_limit_s: float | None, threads: int,
                progress: ProgressFn | None, hint: Hint | None = None,
                first_slice_s: float = FIRST_SLICE_S, first_pieces_n: int = FIRST_PIECES) -> SolveResult:
    """The optimum of `model` by the best-first search over pieces of `chain` (module docstring)."""
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + time_limit_s
    sense = -1.0 if model.maximize else 1.0  # bounds and incumbents below are in minimisation terms
    best: SolveResult | None = None
    best_obj = math.inf
    heap = [_Piece(-math.inf, a, b, first_slice_s) for a, b in first_pieces(chain.positions, first_pieces_n)]
    solved = closed = 0
    cutoff_ok = getattr(solver, "takes_cutoff", False) and not model.maximize

    def pruned(bound: float) -> bool:  # within the MathOpt backends' gap tolerances of the incumbent
        return best is not None and bound >= best_obj - (ABS_TOL + 1e-9 * abs(best_obj))

    while heap and not pruned(heap[0].bound):
        left = None if deadline is None else deadline - time.perf_counter()
        if left is not None and left <= 0:
            break
        pc = heapq.heappop(heap)
        sub = piece(model, chain, pc.a, pc.b)
        if any(v.lo > v.hi for v in sub.vars):
            closed += 1
            continue
        limit = pc.slice_s if left is None else min(pc.slice_s, left)
        start = None
        if best is not None and best.values is not None:
            start = Hint(tuple(range(len(model.vars))), tuple(float(x) for x in best.values)).valid_for(sub)
        elif hint:
            start = hint.valid_for(sub)
        extra = {"cutoff": sense * best_obj} if cutoff_ok and best is not None else {}
        res = solver.solve(sub, time_limit_s=limit, threads=threads, progress=None, hint=start, **extra)
        solved += 1
        if res.values is not None and res.objective is not None and sense * res.objective < best_obj:
            best, best_obj = res, sense * res.objective
        if res.status in (Status.OPTIMAL, Status.INFEASIBLE):
            closed += 1
        else:
            got = pc.bound if res.bound is None else max(pc.bound, sense * res.bound)
            if res.bound is not None and pc.b > pc.a:
                mid = (pc.a + pc.b) // 2
                heapq.heappush(heap, _Piece(got, pc.a, mid, first_slice_s))
                heapq.heappush(heap, _Piece(got, mid + 1, pc.b, first_slice_s))
            else:
                heapq.heappush(heap, _Piece(got, pc.a, pc.b, 2 * pc.slice_s))
        if progress is not None:
            low = min([p.bound for p in heap] + [best_obj])
            progress(Progress(time.perf_counter() - t0, None if best is None else sense * best_obj,
                              None if not math.isfinite(low) else sense * low))
    elapsed = time.perf_counter() - t0
    open_bounds = [p.bound for p in heap if not pruned(p.bound)]
    info = {"chain": len(chain.vars), "requirement": chain.requirement, "solves": solved, "closed": closed,
            "open": len(open_bounds)}
    what = (f"split on the {len(chain.vars)}-literal chain of {chain.requirement or 'a requirement'}: "
            f"{solved} piece solves, {len(open_bounds)} pieces open")
    if not open_bounds:
        if best is None:
            return SolveResult(Status.INFEASIBLE, solver.name, None, None, None, elapsed, what, {"split": info})
        return SolveResult(Status.OPTIMAL, solver.name, best.values, best.objective, best.objective, elapsed, what,
                           {"split": info})
    low = min(open_bounds + [best_obj])
    bound: float | None = None if not math.isfinite(low) else sense * low
    obj = None if best is None else best.objective
    if obj is not None and bound is not None and relative_gap(obj, bound) == 0.0:
        return SolveResult(Status.OPTIMAL, solver.name, best.values if best else None, obj, bound, elapsed, what,
                           {"split": info})
    return SolveResult(Status.TIMEOUT, solver.name, None if best is None else best.values, obj, bound, elapsed, what,
                       {"split": info})

