"""The automatic robust margin: tighten the spec until the nonlinear model meets it.

The paper found its robust factor (eps = -0.015 Hz) by hand. Here the loop is: compile with
per-requirement margins m (every requirement must hold on the AFR prediction with robustness
>= m_r), replay the schedule on the nonlinear model, and

1. **tighten** while some requirement fails there: m_r <- m_r + deficit_r + step, where
   deficit_r = -rho_nonlinear(r) > 0 (the AFR's robustness is about m_r at an optimum, so the
   nonlinear one is about m_r - e_r with e_r the model error; adding the deficit aims at
   e_r). Requirements that pass keep their margin. This stops at the first passing margin,
   or when the tightened problem becomes infeasible (then there is no margin to find).
2. **bisect** between the last failing margins and the first passing ones, along the
   segment joining them, until they are closer than `tol` in every requirement.

The result is the smallest passing margin found, its schedule, and its cost over the
untightened schedule. Model mismatch is not monotone in the schedule, so "smallest" means
smallest on the searched segment, to within `tol`; each iteration is reported.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Generic, TypeVar

C = TypeVar("C")  # what the compile step returns (a schedule and its cost)


class MarginStatus(enum.Enum):
    """How a margin search ended."""

    UNTIGHTENED_PASSES = "passes-without-margin"
    FOUND = "found"
    INFEASIBLE = "infeasible"  # the untightened spec has no schedule
    TIGHTENED_INFEASIBLE = "tightened-infeasible"  # tightening made it infeasible before a pass
    EXHAUSTED = "exhausted"  # no passing margin within max_iter compiles

    @property
    def found(self) -> bool:
        return self in (MarginStatus.UNTIGHTENED_PASSES, MarginStatus.FOUND)


@dataclass(frozen=True)
class Step:
    phase: str  # "start" | "tighten" | "bisect"
    margins: dict[str, float]
    feasible: bool
    objective: float | None
    robustness: dict[str, float]  # on the verifying model; empty when infeasible
    passed: bool
    note: str = ""  # what the compile step says of its result (e.g. optimal, timeout)


@dataclass(frozen=True)
class MarginResult(Generic[C]):
    found: bool
    margins: dict[str, float]  # the smallest passing margins (or the last tried when not found)
    best: C | None  # the compile result at those margins
    base: C | None  # the untightened compile result
    base_objective: float | None
    objective: float | None
    steps: tuple[Step, ...] = field(default=())
    reason: str = ""
    status: MarginStatus = MarginStatus.FOUND

    @property
    def added_cost(self) -> float | None:
        if self.objective is None or self.base_objective is None:
            return None
        return self.objective - self.base_objective


def search_margin(
    requirements: Sequence[str],
    compile_fn: Callable[[dict[str, float]], tuple[C | None, float | None, str]],
    verify_fn: Callable[[C], dict[str, float]],
    *,
    start: dict[str, float] | None = None,
    tol: float = 1e-3,
    step: float | None = None,
    max_iter: int = 20,
    on_step: Callable[[Step], None] | None = None,
) -> MarginResult[C]:
    """Find the smallest per-requirement margins whose schedule passes `verify_fn`.

    `compile_fn(margins)` returns (result, objective, note), with result None when infeasible;
    `verify_fn(result)` returns each requirement's robustness on the verifying model.
    """
    slack = tol if step is None else step
    steps: list[Step] = []

    def attempt(phase: str, margins: dict[str, float]) -> tuple[C | None, float | None, dict[str, float], bool]:
        result, objective, note = compile_fn(dict(margins))
        rho = verify_fn(result) if result is not None else {}
        passed = result is not None and all(rho.get(r, 0.0) >= 0.0 for r in requirements)
        s = Step(phase, dict(margins), result is not None, objective, rho, passed, note)
        steps.append(s)
        if on_step is not None:
            on_step(s)
        return result, objective, rho, passed

    margins = {r: (start or {}).get(r, 0.0) for r in requirements}
    base, base_obj, rho, passed = attempt("start", margins)
    if base is None:
        return MarginResult(False, margins, None, None, None, None, tuple(steps), "the untightened spec is infeasible",
                            MarginStatus.INFEASIBLE)
    if passed:
        return MarginResult(True, margins, base, base, base_obj, base_obj, tuple(steps), "passes without a margin",
                            MarginStatus.UNTIGHTENED_PASSES)

    fail, passing = dict(margins), None
    best, best_obj = None, None
    cur_rho = rho
    while len(steps) < max_iter:
        margins = {r: margins[r] + (max(0.0, -cur_rho.get(r, 0.0)) + slack if cur_rho.get(r, 0.0) < 0 else 0.0)
                   for r in requirements}
        result, obj, cur_rho, passed = attempt("tighten", margins)
        if result is None:
            return MarginResult(False, margins, None, base, base_obj, None, tuple(steps),
                                "the tightened spec became infeasible before the nonlinear model passed",
                                MarginStatus.TIGHTENED_INFEASIBLE)
        if passed:
            passing, best, best_obj = dict(margins), result, obj
            break
        fail = dict(margins)
    if passing is None:
        return MarginResult(False, margins, None, base, base_obj, None, tuple(steps), f"no passing margin in {max_iter} tries",
                            MarginStatus.EXHAUSTED)

    while len(steps) < max_iter and max(passing[r] - fail[r] for r in requirements) > tol:
        mid = {r: 0.5 * (fail[r] + passing[r]) for r in requirements}
        result, obj, _, passed = attempt("bisect", mid)
        if passed:
            passing, best, best_obj = mid, result, obj
        else:
            fail = mid
    return MarginResult(True, passing, best, base, base_obj, best_obj, tuple(steps),
                        f"bracketed to {max(passing[r] - fail[r] for r in requirements):.2g}", MarginStatus.FOUND)
