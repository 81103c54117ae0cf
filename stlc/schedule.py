"""The compiler's product: a Boolean schedule with its predicted response, as JSON.

`inputs` is keyed by the plant's input names (``wtg1.on``), one 0/1 per step k = 0..T-1;
`signals` holds every plant signal at k = 0..T on the linear model the schedule was made
for; `robustness` is the monitor's value of each requirement on those signals.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stlc.errors import ScheduleError
from stlc.fileio import atomic_write_text

STATUSES = ("optimal", "feasible", "infeasible", "timeout")


@dataclass(frozen=True)
class Schedule:
    status: str
    objective: float | None
    effort: int
    startups: int
    ts: float
    horizon: float
    inputs: dict[str, list[int]]
    signals: dict[str, list[float]]
    robustness: dict[str, float]
    solver: dict[str, Any]
    model: dict[str, int]
    spec: dict[str, Any]
    plant: dict[str, Any]
    margins: dict[str, float]
    owners: dict[str, str] = field(default_factory=dict)  # input -> unit (WTG) name
    mode: str = "min-cost"  # or "max-robustness"

    def matrix(self, names: list[str]) -> np.ndarray:
        """The (m, T) 0/1 array in the order of `names` (the plant's input names)."""
        missing = [n for n in names if n not in self.inputs]
        if missing:
            raise ScheduleError(f"schedule has no input(s) {', '.join(missing)}; it has {', '.join(self.inputs)}")
        return np.array([self.inputs[n] for n in names], dtype=int)

    @property
    def min_robustness(self) -> float | None:
        return min(self.robustness.values()) if self.robustness else None

    def on_intervals(self, ts: float | None = None) -> dict[str, list[tuple[int, int]]]:
        """Per input, the maximal runs of 1 as (first step, last step)."""
        out: dict[str, list[tuple[int, int]]] = {}
        for name, seq in self.inputs.items():
            runs, start = [], None
            for k, v in enumerate(seq + [0]):
                if v and start is None:
                    start = k
                elif not v and start is not None:
                    runs.append((start, k - 1))
                    start = None
            out[name] = runs
        return out


def _json_num(x: float | None) -> float | str | None:
    if x is None:
        return None
    if math.isfinite(x):
        return float(x)
    return "inf" if x > 0 else "-inf"


def to_json(s: Schedule) -> str:
    data = asdict(s)
    data["robustness"] = {k: _json_num(v) for k, v in s.robustness.items()}
    data["solver"] = {k: (_json_num(v) if isinstance(v, float) else v) for k, v in s.solver.items()}
    data["objective"] = _json_num(s.objective)
    return json.dumps(data, indent=1) + "\n"


def write_schedule(path: str | Path, s: Schedule) -> None:
    atomic_write_text(path, to_json(s))


def _num(x: Any) -> float:
    if x == "inf":
        return math.inf
    if x == "-inf":
        return -math.inf
    return float(x)


def read_schedule(path: str | Path) -> Schedule:
    """Read a schedule.json; ScheduleError (with the key path) on anything malformed."""
    p = str(path)
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise ScheduleError(f"{p}:{exc.lineno}:{exc.colno}: error: not valid JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise ScheduleError(f"{p}: error: expected a JSON object (a schedule written by stlc compile)")

    def need(key: str, kind: type | tuple[type, ...]) -> Any:
        if key not in data:
            raise ScheduleError(f"{p}: {key}: error: missing")
        if not isinstance(data[key], kind):
            raise ScheduleError(f"{p}: {key}: error: expected {getattr(kind, '__name__', kind)}, got {type(data[key]).__name__}")
        return data[key]

    status = need("status", str)
    if status not in STATUSES:
        raise ScheduleError(f"{p}: status: error: expected one of {', '.join(STATUSES)}, got {status!r}")
    inputs = need("inputs", dict)
    for name, seq in inputs.items():
        if not isinstance(seq, list) or not all(v in (0, 1) and not isinstance(v, bool) for v in seq):
            raise ScheduleError(f"{p}: inputs.{name}: error: expected a list of 0 and 1")
    ts = need("ts", (int, float))
    if ts <= 0:
        raise ScheduleError(f"{p}: ts: error: expected a positive number of seconds")
    try:
        return Schedule(
            status=status,
            objective=None if data.get("objective") is None else _num(data["objective"]),
            effort=int(need("effort", int)),
            startups=int(need("startups", int)),
            ts=float(ts),
            horizon=float(need("horizon", (int, float))),
            inputs={k: list(v) for k, v in inputs.items()},
            signals={k: [float(x) for x in v] for k, v in need("signals", dict).items()},
            robustness={k: _num(v) for k, v in need("robustness", dict).items()},
            solver=dict(need("solver", dict)),
            model=dict(need("model", dict)),
            spec=dict(need("spec", dict)),
            plant=dict(need("plant", dict)),
            margins={k: float(v) for k, v in need("margins", dict).items()},
            owners=dict(data.get("owners") or {}),
            mode=str(data.get("mode", "min-cost")),
        )
    except (TypeError, ValueError) as exc:
        raise ScheduleError(f"{p}: error: malformed value: {exc}") from None
