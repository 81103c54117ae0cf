"""Formulas: comparisons to predicates (`|e| <= c` as two), connectives in negation normal form,
temporal operators, rise/fall."""

from __future__ import annotations

import math

from stlc import logic
from stlc.dsl import ast
from stlc.dsl.lower.context import LowerContext
from stlc.dsl.lower.values import Lin, core_pred
from stlc.source import Span


def edge(op: str, phi: logic.Formula, sp: Span) -> logic.Formula:
    """rise(phi) = phi and not phi one sample ago; fall(phi) = not phi and phi one sample ago.

    Before the first sample phi is taken as false (docs/semantics.md, "Edges"): the past window
    [1, 1] is empty at k = 0, so `historically[1, 1]` gives +inf there (rise(phi) at 0 is phi(0))
    and `once[1, 1]` gives -inf (fall is false at 0). Robustness min(rho(k), -rho(k - 1)).
    """
    if op == "rise":
        return logic.And((phi, logic.Historically(1, 1, logic.negate(phi), span=sp)), span=sp)
    return logic.And((logic.negate(phi), logic.Once(1, 1, phi, span=sp)), span=sp)


def _connective(op: str, a: logic.Formula, b: logic.Formula, sp: Span) -> logic.Formula:
    match op:
        case "and":
            return _flat(logic.And, a, b, sp)
        case "or":
            return _flat(logic.Or, a, b, sp)
        case "->":
            return _flat(logic.Or, logic.negate(a), b, sp)
        case "<->":
            both = _flat(logic.And, a, b, sp)
            neither = _flat(logic.And, logic.negate(a), logic.negate(b), sp)
            return logic.Or((both, neither), span=sp)
    raise ValueError(op)


def _flat(cls: type[logic.And] | type[logic.Or], a: logic.Formula, b: logic.Formula, sp: Span) -> logic.Formula:
    args: list[logic.Formula] = []
    for x in (a, b):
        args.extend(x.args if isinstance(x, cls) else (x,))
    return cls(tuple(args), span=sp)


# A chain longer than this (= stlc.dsl.parse_errors.MAX_NESTING: one no spec could hold before
# chains were flat, so no earlier result changes) keeps only the dominant one of its predicates
# that differ in their constant alone.
PRUNED_CHAIN = 200


def dominant(args: list[logic.Formula], *, take_min: bool) -> list[logic.Formula]:
    """args without the predicates another predicate of args with the same terms and shifts
    dominates: of `e + a` and `e + b` (a <= b) an And keeps `e + a`, an Or `e + b`, the first
    of equal ones. Exact: rounding is monotone, so fl(e + a) <= fl(e + b) whatever order e is
    summed in, and min / max of the two is the kept one bit for bit, at every sample, in the
    monitor and the encoder alike. A long chain of per-turbine limits (`wtg1.dwr >= -0.001 and
    wtg1.dwr >= -0.002 and ...`) then costs the MILP one row per step and signal, not per limit."""
    best: dict[tuple[object, ...], logic.Pred] = {}
    for a in args:
        if isinstance(a, logic.Pred):
            key = _group(a)
            kept = best.get(key)
            if kept is None or (a.const < kept.const if take_min else a.const > kept.const):
                best[key] = a
    out: list[logic.Formula] = []
    for a in args:
        if isinstance(a, logic.Pred):
            key = _group(a)
            if best.get(key) is not a:
                continue
            del best[key]  # a is the first of the dominant ones
        out.append(a)
    return out


def _group(p: logic.Pred) -> tuple[object, ...]:
    """Predicates that differ in their constant alone; a constant -0.0 apart from 0.0 (e + 0.0 and
    e - 0.0 differ in the sign of a zero, and only equal constants can tie)."""
    return p.terms, p.lags, p.const == 0.0 and math.copysign(1.0, p.const) < 0


class FormulaLowering(LowerContext):
    def _formula(self, f: ast.Formula, *, unbounded_above: bool, top: bool = False) -> logic.Formula | None:
        """`top`: f is the requirement or one of its top-level `and`s, where a pattern may stand."""
        sp = f.span
        match f:
            case ast.Compare():
                return self._predicate(f)
            case ast.Atom(expr):
                return self._atom(expr, sp)
            case ast.PatternCall():
                return self._pattern(f, top)
            case ast.Binary("and", left, right):
                a = self._formula(left, unbounded_above=unbounded_above, top=top)
                b = self._formula(right, unbounded_above=unbounded_above, top=top)
                if a is None or b is None:
                    return None
                return _connective("and", a, b, sp)
            case ast.Chain(op, args):
                return self._chain(op, args, sp, unbounded_above=unbounded_above, top=top and op == "and")
            case ast.BoolConst(value):
                return logic.Const(value, span=sp)
            case ast.Not(arg):
                inner = self._formula(arg, unbounded_above=unbounded_above)
                return None if inner is None else logic.negate(inner)
            case ast.Binary(op, left, right):
                a = self._formula(left, unbounded_above=unbounded_above)
                b = self._formula(right, unbounded_above=unbounded_above)
                if a is None or b is None:
                    return None
                return _connective(op, a, b, sp)
            case ast.Temporal(op, iv, arg):
                lo, hi = self._interval(iv, inside_unbounded=unbounded_above)
                unbounded = (iv is None or iv.hi is None) and op in ast.FUTURE_OPS
                if unbounded and unbounded_above:
                    self.warn("W205", f"'{op}' without an interval inside an unbounded operator ranges to the end "
                              "of the horizon", sp, "note: the verdict then depends on where the horizon ends")
                outer, self._under_window = self._under_window, True
                try:
                    inner = self._formula(arg, unbounded_above=unbounded if op in ast.FUTURE_OPS else unbounded_above)
                finally:
                    self._under_window = outer
                if inner is None or lo is None:
                    return None
                classes: dict[str, type[logic.Always | logic.Eventually | logic.Historically | logic.Once]] = {
                    "always": logic.Always, "eventually": logic.Eventually,
                    "historically": logic.Historically, "once": logic.Once}
                return classes[op](lo, hi, inner, span=sp)
            case ast.TemporalBinary(op, iv, left, right):
                lo, hi = self._interval(iv, inside_unbounded=unbounded_above)
                unbounded = (iv is None or iv.hi is None) and op == "until"
                outer, self._under_window = self._under_window, True
                try:
                    a = self._formula(left, unbounded_above=unbounded_above)
                    b = self._formula(right, unbounded_above=unbounded or unbounded_above)
                finally:
                    self._under_window = outer
                if a is None or b is None or lo is None:
                    return None
                return (logic.Until if op == "until" else logic.Since)(lo, hi, a, b, span=sp)
            case ast.Edge(op, arg):
                inner = self._formula(arg, unbounded_above=unbounded_above)
                return None if inner is None else edge(op, inner, sp)
            case ast.When(cond, body, unsupported):
                return self._when(f, cond, body, unsupported, unbounded_above=unbounded_above)
        raise TypeError(f)

    def _chain(self, op: str, args: tuple[ast.Formula, ...], sp: Span, *, unbounded_above: bool,
               top: bool) -> logic.Formula | None:
        """A long run of `and` / `or` (stlc.dsl.chains): what its left fold of Binary lowers to,
        one And / Or over every operand's conjuncts, in one pass (the fold's re-flattening at each
        operator was quadratic). Every operand is lowered, as the fold's are, for their diagnostics."""
        lowered = [self._formula(a, unbounded_above=unbounded_above, top=top) for a in args]
        cls = logic.And if op == "and" else logic.Or
        flat: list[logic.Formula] = []
        for x in lowered:
            if x is None:
                return None
            flat.extend(x.args if isinstance(x, cls) else (x,))
        if len(args) - 1 > PRUNED_CHAIN:
            flat = dominant(flat, take_min=op == "and")
        return cls(tuple(flat), span=sp)

    def _predicate(self, f: ast.Compare) -> logic.Formula | None:
        target = self._target(f)
        left = self._expr(f.left, allow_signals=True, target=target)
        right = self._expr(f.right, allow_signals=True, target=target)
        if left is not None and right is not None:
            self._check_dims(f, target, (left, right))
        if left is None or right is None:
            return None
        sp = f.span
        diff = self._finite(left.plus(right.scaled(-1.0)) if f.op in (">", ">=") else right.plus(left.scaled(-1.0)),
                            sp, "the difference of the two sides")
        if diff is None:
            return None
        if diff.shape is not None:
            return self._shape_predicate(diff, sp)
        if not diff.absolutes:
            if not diff.coefs:
                holds = "always" if diff.const >= 0 else "never"
                self.warn("W204", f"this comparison has no signal in it, so it {holds} holds", sp)
            return core_pred(diff.coefs, 1.0, diff.const, sp)
        if len(diff.absolutes) > 1 or diff.coefs:
            self.error("E110", "an absolute value |e| can only be compared with a constant", sp,
                       "help: write |e| <= c or |e| >= c, with the signals inside the bars")
            return None
        c, inner = diff.absolutes[0]
        kappa = diff.const
        # c*|e| + kappa >= 0 is max(c*e + kappa, -c*e + kappa) >= 0 when c > 0, and the min when c < 0.
        if self._finite(inner.scaled(c).plus(Lin(const=kappa)), sp, "the comparison's bound") is None or \
                self._finite(inner.scaled(-c).plus(Lin(const=kappa)), sp, "the comparison's bound") is None:
            return None
        plus = core_pred(inner.coefs, c, c * inner.const + kappa, sp)
        minus = core_pred(inner.coefs, -c, -c * inner.const + kappa, sp)
        if c > 0:
            if kappa >= 0:
                self.warn("W204", "an absolute value is never negative, so this always holds", sp)
            return logic.Or((plus, minus), span=sp)
        if kappa < 0:
            self.warn("W204", "an absolute value is never negative, so this can never hold", sp)
        return logic.And((plus, minus), span=sp)
