"""A solve within a budget: a short exact search, large-neighbourhood search around its
incumbent, then the exact search again from the best schedule found.

Why: on hard instances (case 3 of the paper, its neighbours) the exact search spends minutes
improving its incumbent while its bound creeps; sub-MILPs that free a few time windows of
the schedule and fix the rest to the incumbent find the near-optimal schedules in seconds
(docs/performance.md, "Case 3 within a budget"). The method only reads the IR and a list of
the schedule's variables per time step, so it is the same for every spec and plant and every
backend (the compiler uses it with HiGHS, the default):

1. the exact search for `first_s` seconds: an easy problem ends here, proven, as before;
2. LNS: each round frees `windows` random windows of steps (together a fraction of the
   horizon that grows when a round proves its neighbourhood has nothing cheaper, and shrinks
   when a round runs out of time), fixes every other step's variables to the incumbent, adds
   the row objective <= incumbent - step, and solves that for at most `sub_s` seconds;
3. the exact search again, with the LNS's best as a solution hint, for the time left.

The bound and the gap are the exact searches' only (a sub-MILP's bound is about its
neighbourhood, not the problem): the larger of the two exact bounds, both valid. A schedule
from a sub-MILP is feasible for the whole model (fixing bounds and adding a row only shrink
the feasible set), and the compiler re-checks it like any other.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from stlc.milp.ir import Hint, Model, Origin, VarKind
from stlc.solve.base import Backend, Progress, ProgressFn, SolveResult, Status


@dataclass(frozen=True)
class LnsOptions:
    """How a min-cost solve spends its budget (docs/performance.md has the measurements).

    `enabled` False is exactly the plain exact search. With a time limit L, the LNS gets
    min(`lns_s`, `share` * (L - `first_s`)) after the first exact search; without one, `lns_s`
    and then the exact search runs to the proof. It ends sooner after `stall_s` without a
    cheaper schedule, or at the first search's bound (then the schedule is optimal).
    """

    enabled: bool = True
    first_s: float = 5.0  # the plain exact search alone first: an easy problem is proven here
    lns_s: float = 30.0  # the longest the LNS runs
    share: float = 0.8  # of the time left after the first search, at most, for the LNS
    stall_s: float = 10.0  # the LNS ends after this long without a cheaper schedule
    sub_s: float = 2.0  # one sub-MILP's limit
    free: float = 0.25  # the fraction of the steps a round frees at first
    windows: int = 2  # the freed steps come in this many windows
    seed: int = 0
    # the durations above are of an idle core; on a loaded machine each is stretched by the
    # load per core (1 to 4x, from the load average): a first search of 5 s wall at load 6
    # on 2 cores is 1.7 s of work, and would stop case 2 (1.5 s idle) before its proof
    pace: float | None = None  # None: from the load average; a number: that stretch

    def __post_init__(self) -> None:
        for name in ("first_s", "lns_s", "sub_s", "stall_s"):
            v = getattr(self, name)
            if not (v >= 0 and math.isfinite(v)):
                raise ValueError(f"{name} must be a finite number of seconds >= 0, got {v}")
        if not 0 < self.share <= 1:
            raise ValueError(f"share must be in (0, 1], got {self.share}")
        if not 0 < self.free <= 1:
            raise ValueError(f"free must be in (0, 1], got {self.free}")
        if self.pace is not None and not 1 <= self.pace <= 100:
            raise ValueError(f"pace must be in [1, 100], got {self.pace}")
        if self.windows < 1:
            raise ValueError(f"windows must be >= 1, got {self.windows}")


FREE_MIN = 0.1  # the freed fraction stays within [FREE_MIN, FREE_MAX]
FREE_MAX = 0.8
FREE_STEP = 0.05


PACE_MAX = 4.0


def load_pace() -> float:
    """How many times longer a CPU-bound second takes here than on an idle core: the load
    average per core, within [1, PACE_MAX] (1 where the platform has no load average)."""
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        return 1.0
    return min(PACE_MAX, max(1.0, load / (os.cpu_count() or 1)))


def stretched(options: LnsOptions) -> LnsOptions:
    """`options` with its durations in wall seconds at the machine's present load."""
    pace = load_pace() if options.pace is None else options.pace
    return replace(options, first_s=options.first_s * pace, sub_s=options.sub_s * pace,
                   stall_s=options.stall_s * pace, pace=pace)


def objective_step(model: Model) -> float:
    """The least improvement worth a round: 1 when every objective term is an integral
    multiple of an integer variable (costs of start-ups and efforts in whole units), so the
    next better schedule costs at least 1 less; otherwise a relative 1e-6."""
    integral = all(float(c).is_integer() and (model.vars[i].kind is not VarKind.CONTINUOUS or model.vars[i].implied_int)
                   for i, c in zip(model.obj_index, model.obj_coef))
    return 1.0 if integral and float(model.obj_const).is_integer() else 0.0


def improves(model: Model, new: float, old: float) -> bool:
    step = objective_step(model)
    tol = 1e-6 * max(1.0, abs(old))
    return new <= old - step + tol if step else new < old - tol


def neighbourhood(model: Model, steps: Sequence[Sequence[int]], values: np.ndarray, free: set[int],
                  cutoff: float) -> Model:
    """`model` with every step outside `free` fixed to `values` and the objective <= `cutoff`."""
    sub = replace(model, vars=list(model.vars), rows=list(model.rows), obj_index=list(model.obj_index),
                  obj_coef=list(model.obj_coef))
    for j, idx in enumerate(steps):
        if j in free:
            continue
        for i in idx:
            v = sub.vars[i]
            x = min(max(float(round(values[i])), v.lo), v.hi)
            sub.vars[i] = replace(v, lo=x, hi=x)
    sub.add_row("lns.cutoff", model.obj_index, model.obj_coef, hi=cutoff - model.obj_const, origin=Origin("lns-cutoff"))
    return sub


def around_switches(steps: Sequence[Sequence[int]], values: np.ndarray, reach: int) -> set[int]:
    """The steps within `reach` of a step where the schedule changes: every on-period's edges
    may move (a shift of the whole pattern's phase), its inside and the off-periods stay."""
    T = len(steps)
    at = [tuple(round(float(values[i])) for i in idx) for idx in steps]
    out: set[int] = set()
    for j in range(1, T):
        if at[j] != at[j - 1]:
            out.update(range(max(0, j - reach), min(T, j + reach)))
    return out


def pick_windows(rng: np.random.Generator, T: int, fraction: float, windows: int) -> set[int]:
    """`windows` random windows of steps, together about `fraction` of 0..T-1."""
    width = max(1, round(fraction * T / windows))
    out: set[int] = set()
    for _ in range(windows):
        start = int(rng.integers(0, max(1, T - width + 1)))
        out.update(range(start, min(T, start + width)))
    return out


@dataclass(frozen=True)
class Polished:
    """What the neighbourhood search ended with: the best full assignment and its objective."""

    values: np.ndarray
    objective: float
    rounds: int
    improvements: int


def polish(solver: Backend, model: Model, steps: Sequence[Sequence[int]], values: np.ndarray, objective: float, *,
           end: float | None, options: LnsOptions, threads: int = 1, max_rounds: int | None = None,
           on_improve: Callable[[float], None] | None = None, target: float | None = None) -> Polished:
    """Neighbourhood search from the feasible assignment `values` (of cost `objective`) until
    time.perf_counter() passes `end` or `max_rounds` rounds are done (one of them must be
    given). Every round's schedule is feasible for `model`; the result is never dearer than
    the start. With `end` None each sub-MILP runs to its end (`options.sub_s` is a limit
    only under a clock). It stops early at an objective <= `target` (a proven bound: nothing
    cheaper exists)."""
    if end is None and max_rounds is None:
        raise ValueError("polish needs an end time or a number of rounds")
    rng = np.random.default_rng(options.seed)
    T = len(steps)
    fraction = options.free
    rounds = improved = 0
    step = objective_step(model)
    last_better = time.perf_counter()
    while ((max_rounds is None or rounds < max_rounds) and (end is None or time.perf_counter() < end - 0.05)
           and (target is None or objective > target + 1e-6 * max(1.0, abs(target)))
           and (end is None or time.perf_counter() - last_better < options.stall_s)):
        rounds += 1
        # every other round moves the edges of the on-periods instead of re-planning windows:
        # a cheaper schedule often has the same periods at another phase (bench/case3/README.md)
        edges = around_switches(steps, values, int(rng.integers(2, 7))) if rounds % 2 == 0 else set()
        free = edges if 0 < len(edges) < T else pick_windows(rng, T, fraction, options.windows)
        cut = objective - (step or 1e-6 * max(1.0, abs(objective)))
        sub = neighbourhood(model, steps, values, free, cut + 1e-6 * max(1.0, abs(cut)))
        limit = None if end is None else min(options.sub_s, end - time.perf_counter())
        res = solver.solve(sub, time_limit_s=limit, threads=threads, progress=None)
        if res.values is not None and res.objective is not None and improves(model, res.objective, objective):
            values, objective = res.values, res.objective
            improved += 1
            last_better = time.perf_counter()
            if on_improve is not None:
                on_improve(objective)
        elif res.status in (Status.OPTIMAL, Status.INFEASIBLE):  # nothing cheaper here: look wider
            fraction = min(FREE_MAX, fraction + FREE_STEP)
        else:  # out of time in the neighbourhood: look narrower
            fraction = max(FREE_MIN, fraction - FREE_STEP)
    return Polished(values, objective, rounds, improved)


def solve_within_budget(solver: Backend, model: Model, steps: Sequence[Sequence[int]], *,
                        time_limit_s: float | None, threads: int, progress: ProgressFn | None,
                        hint: Hint | None, options: LnsOptions) -> SolveResult:
    """Minimise `model` as `solver.solve` does, spending the budget as the module docstring says.

    `steps[j]` are the variables of the schedule at step j (the binaries and counts), the
    unit a neighbourhood frees or fixes. The result's status, bound and gap are the exact
    searches'; its schedule is the cheapest of all the searches found."""
    if not options.enabled or model.maximize or not steps:
        return solver.solve(model, time_limit_s=time_limit_s, threads=threads, progress=progress, hint=hint)
    options = stretched(options)
    t0 = time.perf_counter()
    deadline = None if time_limit_s is None else t0 + time_limit_s

    def left() -> float | None:
        return None if deadline is None else deadline - time.perf_counter()

    seen: list[float | None] = [None, None]  # the best incumbent and bound reported so far

    def report(time_s: float, incumbent: float | None, bound: float | None) -> None:
        if progress is None:
            return
        if incumbent is not None:
            seen[0] = incumbent if seen[0] is None else min(seen[0], incumbent)
        if bound is not None:
            seen[1] = bound if seen[1] is None else max(seen[1], bound)
        progress(Progress(time_s, seen[0], seen[1]))

    def shifted() -> ProgressFn | None:
        offset = time.perf_counter() - t0
        return None if progress is None else (lambda p: report(offset + p.time_s, p.incumbent, p.bound))

    first_limit = options.first_s if time_limit_s is None else min(options.first_s, time_limit_s)
    first = solver.solve(model, time_limit_s=first_limit, threads=threads, progress=shifted(), hint=hint)
    lt = left()
    out_of_time = lt is not None and lt <= 0.05
    if first.status in (Status.OPTIMAL, Status.INFEASIBLE) or out_of_time:
        return first
    if first.values is None or first.objective is None:  # nothing to search around: the exact search alone
        rest = solver.solve(model, time_limit_s=lt, threads=threads, progress=shifted(), hint=hint)
        return replace(rest, time_s=time.perf_counter() - t0, bound=_max_bound(first.bound, rest.bound))
    budget = options.lns_s if lt is None else min(options.lns_s, options.share * lt)
    floor = None if first.bound is None else (math.ceil(first.bound - 1e-6) if objective_step(model) else first.bound)
    done = polish(solver, model, steps, first.values, first.objective, end=time.perf_counter() + budget,
                  options=options, threads=threads, target=floor,
                  on_improve=lambda c: report(time.perf_counter() - t0, c, first.bound))
    note = f"LNS: {done.rounds} rounds, {done.improvements} better, {first.objective:g} -> {done.objective:g}"
    extra: dict[str, object] = {"lns_rounds": done.rounds, "lns_improvements": done.improvements}
    lt = left()
    if lt is not None and lt <= 0.05:
        return SolveResult(Status.TIMEOUT, first.solver, done.values, done.objective, first.bound,
                           time.perf_counter() - t0, f"{first.detail}; {note}".strip("; "), extra)
    start = Hint(tuple(range(len(model.vars))), tuple(float(x) for x in done.values))
    last = solver.solve(model, time_limit_s=lt, threads=threads, progress=shifted(), hint=start)
    values, objective = done.values, done.objective
    if last.values is not None and last.objective is not None and last.objective < objective:
        values, objective = last.values, last.objective
    status = last.status
    if status is Status.INFEASIBLE:  # cannot be: the hint is a feasible schedule of this model
        status = Status.FEASIBLE
    return SolveResult(status, last.solver, values, objective, _max_bound(first.bound, last.bound),
                       time.perf_counter() - t0, f"{last.detail}; {note}".strip("; "), {**last.extra, **extra})


def _max_bound(a: float | None, b: float | None) -> float | None:
    if a is None:
        return b
    return a if b is None else max(a, b)
