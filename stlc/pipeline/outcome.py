"""What a pipeline job returns: frozen outcomes with enum statuses, each with `to_json()`.

`CompileOutcome` holds the schedule (or, when there is none, the record `-o` writes and the
explanation of an infeasible spec), the replay on the models asked for and the timings;
`MarginOutcome` the margin search's trace and its best compile; `VerifyOutcome` a replay's
verdicts. None of them holds the MILP, so they are cheap to keep and to send between processes.
"""

from __future__ import annotations

import enum
import json
import math
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

from stlc.pipeline.inputs import Spec
from stlc.pipeline.replay import Verification
from stlc.schedule import Schedule, to_json
from stlc.solve import Status

if TYPE_CHECKING:  # annotations only: explain and margin are imported where they run
    from stlc.pipeline.explain import Explanation
    from stlc.pipeline.margin import MarginStatus, Step


class CompileStatus(enum.Enum):
    """How the solve ended (the schedule.json `status`)."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"  # a schedule, optimality not proven
    TIMEOUT = "timeout"  # the time limit ended the search; `schedule` is the best found, or None
    INFEASIBLE = "infeasible"  # no schedule meets the spec: see `explanation`

    @staticmethod
    def of(status: Status) -> CompileStatus:
        return CompileStatus(status.value)


class VerifyStatus(enum.Enum):
    HOLDS = "holds"  # every requirement on every model
    FAILS = "fails"


@dataclass(frozen=True)
class Timings:
    """Wall time of each stage, in seconds (0 for a stage that did not run)."""

    build_s: float = 0.0  # the MILP
    solve_s: float = 0.0  # the solver (both solves of a tie-break)
    explain_s: float = 0.0
    verify_s: float = 0.0
    total_s: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def _json(data: Any) -> str:
    """Strict JSON: ±inf as "inf"/"-inf" (as schedule.json writes them), nan as null."""
    return json.dumps(_finite(data), indent=1, allow_nan=False) + "\n"


def _finite(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else ("inf" if x > 0 else "-inf")
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    return x


def _schedule_dict(s: Schedule | None) -> Any:
    return None if s is None else json.loads(to_json(s))  # to_json's encoding of inf


@dataclass(frozen=True)
class CompileOutcome:
    status: CompileStatus
    schedule: Schedule | None  # None when the solve found none
    record: Schedule  # what schedule.json records: the schedule, or the outcome without one
    spec: Spec
    model: dict[str, int]  # the MILP's size
    short: dict[str, float] = field(default_factory=dict)  # requirement -> robustness below its margin
    explanation: Explanation | None = None
    verification: Verification | None = None
    timings: Timings = field(default_factory=Timings)

    @property
    def met(self) -> bool:
        """A schedule whose predicted robustness meets every margin (only a max-robustness
        compile returns one that does not: the most robust, still short)."""
        return self.schedule is not None and not self.short

    @property
    def holds(self) -> bool:
        """Met, and holding on every model it was replayed on."""
        return self.met and (self.verification is None or self.verification.holds)

    def explanation_dict(self) -> dict[str, object] | None:
        if self.explanation is None:
            return None
        return self.explanation.as_dict(self.spec.core, self.record.ts, self.spec.source.source)

    def explanation_text(self) -> str:
        if self.explanation is None:
            return ""
        return self.explanation.render(self.spec.core, self.record.ts, self.spec.source.source)

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status.value, "met": self.met, "schedule": _schedule_dict(self.record),
                "short": self.short, "explanation": self.explanation_dict(),
                "verification": None if self.verification is None else self.verification.as_dict(),
                "timings": self.timings.as_dict()}

    def to_json(self) -> str:
        return _json(self.as_dict())


@dataclass(frozen=True)
class MarginOutcome:
    status: MarginStatus
    margins: dict[str, float]  # the smallest passing margins (the last tried when none passed)
    best: CompileOutcome | None  # the compile at those margins
    base: CompileOutcome | None  # the untightened compile
    steps: tuple[Step, ...]
    reason: str
    model: str  # the model the search verified on
    timings: Timings = field(default_factory=Timings)

    @property
    def found(self) -> bool:
        return self.status.found

    @property
    def objective(self) -> float | None:
        return None if self.best is None or self.best.schedule is None else self.best.schedule.objective

    @property
    def base_objective(self) -> float | None:
        return None if self.base is None or self.base.schedule is None else self.base.schedule.objective

    @property
    def added_cost(self) -> float | None:
        if self.objective is None or self.base_objective is None:
            return None
        return self.objective - self.base_objective

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status.value, "found": self.found, "model": self.model, "margins": self.margins,
                "objective": self.objective, "base_objective": self.base_objective, "reason": self.reason,
                "steps": [asdict(s) for s in self.steps],
                "best": None if self.best is None else self.best.as_dict(), "timings": self.timings.as_dict()}

    def to_json(self) -> str:
        return _json(self.as_dict())


@dataclass(frozen=True)
class VerifyOutcome:
    status: VerifyStatus
    verification: Verification
    timings: Timings = field(default_factory=Timings)

    @property
    def holds(self) -> bool:
        return self.status is VerifyStatus.HOLDS

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status.value, **self.verification.as_dict(), "timings": self.timings.as_dict()}

    def to_json(self) -> str:
        return _json(self.as_dict())
