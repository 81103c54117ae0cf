"""What a pipeline job is asked to do: frozen options, and the hooks a caller watches it with.

Options are data (a sweep can pickle them, compare them, print them); hooks are the caller's
callbacks for solver progress, the start of each stage and each margin-search iteration, and
never change what a job computes.
"""

from __future__ import annotations

import difflib
import enum
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from stlc.solve.base import Progress
from stlc.solve.lns import LnsOptions as LnsOptions  # re-exported: the CLI never imports stlc.solve

if TYPE_CHECKING:  # an annotation only: stlc.pipeline.margin is imported by --auto-margin
    from stlc.pipeline.margin import Step

SOLVERS = ("highs", "scip", "cpsat")
MODELS = ("afr", "nonlinear", "both")
# A tightened spec can take a solver minutes to prove optimal; the margin search needs
# schedules, not proofs, so each of its compiles gets this limit unless one is given.
AUTO_MARGIN_TIME_LIMIT_S = 60.0
EXPLAIN_MIN_S = 0.5  # with less of the time limit left, an infeasible spec is not explained


def margins_from_text(values: Sequence[str], requirements: Sequence[str]) -> float | dict[str, float]:
    """`CompileOptions.margins` from `--margin` texts: "R" for every requirement, "NAME=R" for
    one (repeatable; a NAME=R beats the overall R). ValueError, saying which text and why, for
    a number that is not finite, a requirement the spec does not have, or one given twice."""
    overall: float | None = None
    per: dict[str, float] = {}
    for v in values:
        name, eq, num = v.rpartition("=")
        name = name.strip()
        try:
            x = float(num)
        except ValueError:
            raise ValueError(f"expected a number or NAME=NUMBER, got {v!r}") from None
        if not math.isfinite(x):
            raise ValueError(f"expected a finite number, got {v!r}")
        if eq and not name:
            raise ValueError(f"expected NAME=NUMBER, got {v!r} (no requirement name)")
        if eq and name not in requirements:
            hint = difflib.get_close_matches(name, requirements, n=1)
            raise ValueError(f"the spec has no requirement {name!r}" + (f"; did you mean {hint[0]!r}?" if hint else "")
                             + f" (it has {', '.join(requirements)})")
        if (name in per) if eq else (overall is not None):
            raise ValueError(f"{'margin for ' + repr(name) if eq else 'the overall margin'} given twice")
        if eq:
            per[name] = x
        else:
            overall = x
    base = overall or 0.0
    return {r: base for r in requirements} | per if per else base


class Stage(enum.Enum):
    """The stages a job reports to `Hooks.stage` as each one starts."""

    SOLVE = "solve"
    EXPLAIN = "explain"  # the solve was infeasible: looking for the clashing requirements
    VERIFY = "verify"  # the detail is the model's name
    SEARCH = "auto-margin"


@dataclass(frozen=True)
class CompileOptions:
    """How to compile: the solver and its limits, the margins, the objective, what to add.

    `margins` is one margin for every requirement or a {requirement: margin} mapping (names
    not in the spec are refused by the compile). `verify` names the models ("afr",
    "nonlinear" or "both") a schedule that meets its margins is replayed on; `explain` looks
    for the clashing requirements of an infeasible spec, each check within
    `explain_time_limit_s` (default: a quarter of the time limit, 5 s at least, 7.5 s
    without one).

    `hint` is a schedule to start the search from ({input name: 0/1 per step}, as
    `Schedule.inputs`; say, the schedule in force): every backend takes it as a solution hint
    (HiGHS and SCIP through MathOpt, CP-SAT's AddHint). It is advice only: an input it does
    not name is off, steps past its end are off, and a hint that breaks the spec is dropped by
    the solver. Which schedules are feasible, and so a proven optimum's cost, never depends
    on it; under a time limit it may change which incumbent is returned.

    `lns` is how a min-cost HiGHS solve spends its budget: the exact search as alone, and a
    neighbourhood search in a worker process beside it on the second thread (stlc.solve.lns);
    the cheaper schedule is returned, bound and gap are the exact search's. On by default;
    `LnsOptions(enabled=False)` (`stlc compile --no-lns`) or `threads=1` is the plain exact
    search alone.

    `split_chain` solves a min-cost compile by the exact split along the longest chain of STL
    literals (stlc.solve.split; `stlc compile --split-chain`): one piece of the recovery's
    "settled from step k on" at a time, best bound first, the incumbent as cutoff. The same
    optimum as the plain search; off by default (docs/performance.md, "Heterogeneous wind farms",
    has where it helps). A spec without such a chain is solved plainly.
    """

    solver: str = "highs"
    time_limit_s: float | None = None
    margins: float | Mapping[str, float] = 0.0
    maximize_robustness: bool = False
    cost_cap: float | None = None
    threads: int = 2
    symmetry: bool = True
    tie_break: bool = True  # with maximize_robustness: the cheapest of the most robust schedules
    explain: bool = True
    explain_time_limit_s: float | None = None
    verify: str | None = None
    force: bool = False  # build a model over the size budget (stlc.encode.size) instead of refusing it
    hint: Mapping[str, Sequence[int]] | None = None  # a schedule to warm-start from (docs above)
    lns: LnsOptions = field(default_factory=LnsOptions)
    split_chain: bool = False  # min-cost: the exact split along the recovery's chain (docs above)

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {', '.join(SOLVERS)}, got {self.solver!r}")
        if self.verify is not None and self.verify not in MODELS:
            raise ValueError(f"verify must be one of {', '.join(MODELS)} or None, got {self.verify!r}")
        if self.time_limit_s is not None and not (self.time_limit_s > 0 and math.isfinite(self.time_limit_s)):
            raise ValueError(f"time_limit_s must be a positive number of seconds, got {self.time_limit_s}")
        if self.cost_cap is not None and not self.maximize_robustness:
            raise ValueError("cost_cap needs maximize_robustness")

    @property
    def explain_limit_s(self) -> float:
        if self.explain_time_limit_s is not None:
            return self.explain_time_limit_s
        return max(5.0, (self.time_limit_s or 30.0) / 4)


@dataclass(frozen=True)
class MarginOptions:
    """The automatic robust margin: compile with `compile` (its margins and maximize_robustness
    are the search's to choose), replay on `model`, tighten until it passes, bracket to `tol`.

    Each compile gets `compile.time_limit_s`, or AUTO_MARGIN_TIME_LIMIT_S without one. With
    `compile.verify`, the best schedule is replayed on those models at the end (its
    trajectories, for a plot).
    """

    model: str = "nonlinear"
    tol: float = 1e-3
    max_iter: int = 20
    compile: CompileOptions = field(default_factory=CompileOptions)

    def __post_init__(self) -> None:
        if self.model not in ("afr", "nonlinear"):
            raise ValueError(f"model must be 'afr' or 'nonlinear', got {self.model!r}")
        if self.compile.maximize_robustness:
            raise ValueError("the margin search minimises cost; maximize_robustness does not go with it")
        if not (self.tol > 0 and math.isfinite(self.tol)):
            raise ValueError(f"tol must be positive, got {self.tol}")

    @property
    def time_limit_s(self) -> float:
        return self.compile.time_limit_s if self.compile.time_limit_s is not None else AUTO_MARGIN_TIME_LIMIT_S


@dataclass(frozen=True)
class Hooks:
    """A caller's view of a running job (all optional)."""

    progress: Callable[[Progress], None] | None = None  # the solver's incumbent, bound and time
    stage: Callable[[Stage, str], None] | None = None  # a stage starts (detail: the model, the solver)
    step: Callable[[Step], None] | None = None  # a margin-search iteration ended
    on_build: Callable[[Any], None] | None = None  # the model's predicted size (stlc.encode.SizeEstimate), before the build
    build_progress: Callable[[float], None] | None = None  # the build's fraction done

    def started(self, stage: Stage, detail: str = "") -> None:
        if self.stage is not None:
            self.stage(stage, detail)
