"""The compiler's product: a Boolean schedule with its predicted response, as JSON.

`inputs` is keyed by the plant's input names (``wtg1.on``), one 0/1 per step k = 0..T-1;
`signals` holds every plant signal at k = 0..T on the linear model the schedule was made
for; `robustness` is the monitor's value of each requirement on those signals.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from stlc.errors import ScheduleError
from stlc.fileio import atomic_write_text
from stlc.source import caret_excerpt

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
        return {name: true_runs(seq) for name, seq in self.inputs.items()}


def true_runs(mask: Any) -> list[tuple[int, int]]:
    """The maximal runs of true (nonzero) entries of a 1-d sequence, as (first, last) index."""
    m = np.asarray(mask, dtype=bool).ravel()
    edges = np.diff(np.concatenate(([False], m, [False])).astype(np.int8))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends)]


def _json_num(x: float | None) -> float | str | None:
    if x is None:
        return None
    if math.isfinite(x):
        return float(x)
    return "inf" if x > 0 else "-inf"


def to_json(s: Schedule) -> str:
    # the fields as they are, not asdict's deep copy of every list of samples (half of the time
    # this takes): nothing here is changed, and json.dumps reads them the same
    data = {f.name: getattr(s, f.name) for f in fields(s)}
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


class _Reader:
    """Checks one parsed schedule tree; every failure is `file: key.path: error: expected ...`."""

    def __init__(self, path: str, data: dict[str, Any]):
        self.path = path
        self.data = data

    def fail(self, key: str, what: str) -> ScheduleError:
        return ScheduleError(f"{self.path}: {key}: error: {what}")

    @staticmethod
    def _kind(v: Any) -> str:
        # JSON's names, not Python's: the user wrote JSON.
        if v is None:
            return "null"
        if isinstance(v, bool):
            return "a boolean"
        if isinstance(v, (int, float)):
            return "a number"
        if isinstance(v, str):
            return "a string"
        if isinstance(v, list):
            return "a list"
        return "an object"

    def get(self, key: str, *, optional: bool = False, default: Any = None) -> Any:
        if key not in self.data:
            if optional:
                return default
            raise self.fail(key, "missing")
        return self.data[key]

    def number(self, key: str, v: Any, *, positive: bool = False, infinite_ok: bool = False) -> float:
        """A JSON number (never a boolean); "inf"/"-inf" strings where `infinite_ok`."""
        if infinite_ok and v in ("inf", "-inf"):
            return _num(v)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            extra = ' or "inf"/"-inf"' if infinite_ok else ""
            raise self.fail(key, f"expected a number{extra}, got {self._kind(v)} {json.dumps(v)[:40]}")
        x = float(v)
        # json.loads accepts NaN and Infinity; neither is a valid time or cost.
        if math.isnan(x) or (math.isinf(x) and not infinite_ok):
            raise self.fail(key, f"expected a finite number, got {v}")
        if positive and not x > 0:
            raise self.fail(key, f"expected a positive number of seconds, got {v:g}")
        return x

    def integer(self, key: str, v: Any) -> int:
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise self.fail(key, f"expected a non-negative integer, got {self._kind(v)} {json.dumps(v)[:40]}")
        return v

    def string(self, key: str, v: Any) -> str:
        if not isinstance(v, str):
            raise self.fail(key, f"expected a string, got {self._kind(v)} {json.dumps(v)[:40]}")
        return v

    def obj(self, key: str, v: Any) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise self.fail(key, f"expected an object, got {self._kind(v)}")
        return v

    def number_map(self, key: str, *, infinite_ok: bool = False) -> dict[str, float]:
        return {k: self.number(f"{key}.{k}", v, infinite_ok=infinite_ok)
                for k, v in self.obj(key, self.get(key)).items()}

    def inputs(self) -> dict[str, list[int]]:
        out = {}
        for name, seq in self.obj("inputs", self.get("inputs")).items():
            if not isinstance(seq, list) or not all(v in (0, 1) and not isinstance(v, bool) for v in seq):
                raise self.fail(f"inputs.{name}", "expected a list of 0 and 1")
            out[name] = list(seq)
        return out

    def signals(self) -> dict[str, list[float]]:
        out = {}
        for name, seq in self.obj("signals", self.get("signals")).items():
            if not isinstance(seq, list):
                raise self.fail(f"signals.{name}", f"expected a list of numbers, got {self._kind(seq)}")
            out[name] = [self.number(f"signals.{name}[{i}]", v) for i, v in enumerate(seq)]
        return out

    def source(self, key: str, table: str) -> dict[str, Any]:
        """`spec` / `plant`: where the schedule came from; `verify` reads path, sha256, params/overrides."""
        d = dict(self.obj(key, self.get(key)))
        for sub in ("path", "sha256", "abspath"):
            if d.get(sub) is not None:
                self.string(f"{key}.{sub}", d[sub])
        if d.get(table) is not None:
            for k, v in self.obj(f"{key}.{table}", d[table]).items():
                if isinstance(v, (dict, list)) or v is None:
                    raise self.fail(f"{key}.{table}.{k}", f"expected a string or a number, got {self._kind(v)}")
        return d


def read_schedule(path: str | Path) -> Schedule:
    """Read a schedule.json; ScheduleError (`file: key.path: error: ...`) on anything malformed."""
    p = str(path)
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScheduleError(f"{p}: error: not UTF-8 text (byte {exc.start}); expected a schedule.json "
                            "written by stlc compile") from None
    if not text.strip():
        raise ScheduleError(f"{p}: error: the file is empty; expected a schedule.json written by stlc compile")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        lineno, colno, msg = exc.lineno, exc.colno, exc.msg
        if exc.pos >= len(text.rstrip()):  # a cut file: point just past its last text
            lineno = text.rstrip().count("\n") + 1
            colno = len(text.rstrip().rsplit("\n", 1)[-1]) + 1
            msg += " (the file ends here: cut short?)"
        raise ScheduleError(f"{p}:{lineno}:{colno}: error: not valid JSON: {msg}"
                            + caret_excerpt(lineno, text.splitlines()[lineno - 1], colno)) from None
    except RecursionError:  # json's decoder recurses once per '[' or '{'
        raise ScheduleError(f"{p}: error: the JSON nests too deeply (arrays or objects inside one another "
                            "hundreds of times); expected a schedule.json written by stlc compile") from None
    if not isinstance(data, dict):
        raise ScheduleError(f"{p}: error: expected a JSON object (a schedule written by stlc compile)")
    r = _Reader(p, data)
    status = r.string("status", r.get("status"))
    if status not in STATUSES:
        raise r.fail("status", f"expected one of {', '.join(STATUSES)}, got {status!r}")
    objective = r.get("objective", optional=True)
    owners = r.obj("owners", r.get("owners", optional=True, default={}))
    return Schedule(
        status=status,
        objective=None if objective is None else r.number("objective", objective, infinite_ok=True),
        effort=r.integer("effort", r.get("effort")),
        startups=r.integer("startups", r.get("startups")),
        ts=r.number("ts", r.get("ts"), positive=True),
        horizon=r.number("horizon", r.get("horizon"), positive=True),
        inputs=r.inputs(),
        signals=r.signals(),
        robustness=r.number_map("robustness", infinite_ok=True),
        solver=dict(r.obj("solver", r.get("solver"))),
        model=dict(r.obj("model", r.get("model"))),
        spec=r.source("spec", "params"),
        plant=r.source("plant", "overrides"),
        margins=r.number_map("margins"),
        owners={k: r.string(f"owners.{k}", v) for k, v in owners.items()},
        mode=r.string("mode", r.get("mode", optional=True, default="min-cost")),
    )
