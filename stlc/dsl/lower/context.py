"""What every part of the lowering shares: its options, its state while one spec is lowered, its
diagnostics, and the methods the parts (the modules of this package, one construct each) call on each other."""

from __future__ import annotations

import difflib
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from stlc import logic
from stlc.dsl import ast
from stlc.dsl.lower.values import Lin, Quantity, Target
from stlc.dsl.printer import format_number
from stlc.source import NO_SPAN, Diagnostic, Severity, Span


@dataclass
class LowerOptions:
    ts: float | None = None  # None: intervals are checked but not converted (lint without a plant)
    params: Mapping[str, str | float] = field(default_factory=dict)
    signal_units: Mapping[str, str] | None = None  # None: every non-param name is a signal
    signal_bases: Mapping[str, float] = field(default_factory=dict)  # MW per pu of the pu power signals
    horizon_steps: int | None = None  # for the "reaches past the horizon" warning
    inputs: frozenset[str] = frozenset()  # the plant's Boolean inputs (`wtg1.on`): formulas, or 0/1 terms
    f_nominal: float | None = None  # Hz, the plant's nominal frequency: what `cycles` count in
    rounding: str | None = None  # `--rounding`: overrides the spec's `set rounding = ...`
    # (lo, hi) an affine predicate's value takes on the plant, over every schedule and step
    # (`stlc lint --plant`): a deadband wider than its argument's range, a pwl whose kinks are out
    # of reach, are warned about (W213, W214)
    ranges: "Callable[[logic.Pred], tuple[float, float]] | None" = None
    # signals that step when an input switches (a feed-through): their exact rate (the right
    # derivative) does not see the step, which W215 says where a spec takes rate() of one
    feedthrough: frozenset[str] = frozenset()


def _one_edit(a: str, b: str) -> bool:
    """Whether b is a with one character replaced, inserted or deleted."""
    if abs(len(a) - len(b)) > 1 or a == b:
        return False
    if len(a) == len(b):
        return sum(x != y for x, y in zip(a, b)) == 1
    short, long = (a, b) if len(a) < len(b) else (b, a)
    return any(long[:i] + long[i + 1:] == short for i in range(len(long)))


def shown(seconds: float) -> str:
    """A time for a message: 12 significant digits hide float noise (3 * 0.3 is 0.9, not 0.8999...)."""
    return format_number(float(f"{seconds:.12g}"))


class LowerContext(ABC):
    """The state of one lowering and its diagnostics; `stlc.dsl.lower._Lowerer` is this with every part."""

    def __init__(self, spec: ast.SpecFile, opts: LowerOptions):
        self.spec = spec
        self.opts = opts
        self.path = spec.path
        self.diags: list[Diagnostic] = []
        self.params: dict[str, Quantity] = {}
        self.param_spans: dict[str, Span] = {}
        self.used_params: set[str] = set()
        # each param's first definition, asked of every name (a list scan made 3,000 statements 13 s)
        self.param_defs: dict[str, ast.ParamDef] = {}
        for stmt in spec.statements:
            if isinstance(stmt, ast.ParamDef):
                self.param_defs.setdefault(stmt.name, stmt)
        self.rounding = "strict"
        self._assumed_f = False  # W210 said once
        self._under_window = False  # lowering the operand of a temporal operator (W230)
        self._warned_time = False  # W211 said once
        self._in_when_body = False  # lowering a `when` body (where t counts from the trigger)

    def error(self, code: str, message: str, span: Span = NO_SPAN, *notes: str) -> None:
        self.diags.append(Diagnostic(Severity.ERROR, code, message, span, self.path, notes=tuple(notes)))

    def warn(self, code: str, message: str, span: Span = NO_SPAN, *notes: str) -> None:
        self.diags.append(Diagnostic(Severity.WARNING, code, message, span, self.path, notes=tuple(notes)))

    def _suggest(self, name: str, candidates: list[str]) -> tuple[str, ...]:
        # Case-folded (`Ta` for `ta`), and one edit away for the short names difflib rates
        # too low (`tb` for `ta` scores 0.5).
        folded = {c.lower(): c for c in candidates}
        close = difflib.get_close_matches(name.lower(), list(folded), n=1, cutoff=0.6)
        if not close:
            close = [c for c in folded if _one_edit(name.lower(), c)][:1]
        return (f"help: did you mean '{folded[close[0]]}'?",) if close else ()

    # What the parts call on each other, by the module that defines it: _Lowerer (stlc.dsl.lower) is
    # every part at once, and abstractmethod makes it fail at once if one of these is missing.

    # expr.py
    @abstractmethod
    def _expr(self, e: ast.Expr, *, allow_signals: bool, target: "Target | None" = None) -> Lin | None: ...

    @abstractmethod
    def _finite(self, lin: Lin | None, span: Span, what: str = "this expression") -> Lin | None: ...

    @abstractmethod
    def _ref(self, e: ast.Ref, allow_signals: bool, target: "Target | None") -> Lin | None: ...

    # units.py
    @abstractmethod
    def _scale(self, unit: str | None, span: Span) -> float | None: ...

    @abstractmethod
    def _in_target(self, base: float, dim: str | None, span: Span, target: "Target | None") -> Lin: ...

    @abstractmethod
    def _droop(self, den: str, out: Lin, e: ast.BinOp) -> Lin: ...

    @abstractmethod
    def _check_dims(self, f: ast.Compare, target: "Target | None", sides: tuple[Lin, ...]) -> None: ...

    @abstractmethod
    def _target(self, f: ast.Compare) -> "Target | None": ...

    @abstractmethod
    def _target_of(self, refs: list[str]) -> "Target | None": ...

    # time.py
    @abstractmethod
    def _lag(self, e: ast.Shifted) -> int | None: ...

    @abstractmethod
    def _interval(self, iv: ast.Interval | None, *, inside_unbounded: bool = False) -> tuple[int | None, int | None]: ...

    @abstractmethod
    def _from_set(self, *bounds: ast.Num | ast.Ref) -> tuple[str, ...]: ...

    @abstractmethod
    def _time(self, bound: ast.Num | ast.Ref, what: str) -> float | None: ...

    @abstractmethod
    def _steps(self, seconds: float, span: Span, ts: float, *notes: str, what: str = "bounds",
               role: str = "lo") -> int | None: ...

    # params.py
    @abstractmethod
    def _constant(self, e: ast.Expr) -> Quantity | None: ...

    # shapes.py
    @abstractmethod
    def _call(self, e: ast.Call, fn: str, args: tuple[ast.Expr, ...], allow_signals: bool,
              target: "Target | None") -> Lin | None: ...

    @abstractmethod
    def _pwl(self, e: ast.Pwl, allow_signals: bool, target: "Target | None") -> Lin | None: ...

    @abstractmethod
    def _shape_predicate(self, diff: Lin, sp: Span) -> logic.Formula | None: ...

    # calculus.py
    @abstractmethod
    def _window(self, e: ast.WindowOp, allow_signals: bool) -> Lin | None: ...

    @abstractmethod
    def _rate(self, e: ast.Call, arg_expr: ast.Expr, allow_signals: bool) -> Lin | None: ...

    # formula.py
    @abstractmethod
    def _formula(self, f: ast.Formula, *, unbounded_above: bool, top: bool = False) -> logic.Formula | None: ...

    # when.py
    @abstractmethod
    def _when(self, f: ast.When, cond: ast.Formula, body: ast.Formula, unsupported: bool, *,
              unbounded_above: bool) -> logic.Formula | None: ...

    # patterns.py
    @abstractmethod
    def _atom(self, expr: ast.Ref | ast.Shifted, sp: Span) -> logic.Formula | None: ...

    @abstractmethod
    def _pattern(self, f: ast.PatternCall, top: bool) -> logic.Formula | None: ...
