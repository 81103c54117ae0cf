"""The surface AST: what the user wrote (seconds, units, `->`, params), with source spans.

Nodes are frozen; the span is excluded from equality so that parse(fmt(s)) == parse(s).
Binary connectives stay binary (as parsed), so the printer can restore the user's grouping;
only a run of more than FLAT_CHAIN same operators is one flat `Chain` or `Sum` (stlc.dsl.chains).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from stlc.source import NO_SPAN, Span


@dataclass(frozen=True, slots=True)
class _Node:
    span: Span = field(default=NO_SPAN, compare=False, repr=False, kw_only=True)


# ---- expressions --------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Num(_Node):
    value: float
    unit: str | None = None


@dataclass(frozen=True, slots=True)
class Ref(_Node):
    """A name: a param, or (in a predicate) a signal such as `df` or `wtg1.dwr`."""

    name: str


@dataclass(frozen=True, slots=True)
class Shifted(_Node):
    """A signal read at another time, `df(-500 ms)`: `sign` * `amount` from now (-1 is the past).

    `amount` is a time or a param name as written; `+0.2 s` and `0.2 s` are the same node.
    """

    name: str
    sign: int  # +1 or -1
    amount: "Num | Ref"
    shift_span: Span = field(default=NO_SPAN, compare=False, repr=False)  # the sign and the amount


@dataclass(frozen=True, slots=True)
class Neg(_Node):
    arg: "Expr"


@dataclass(frozen=True, slots=True)
class BinOp(_Node):
    op: str  # one of + - * /
    left: "Expr"
    right: "Expr"


@dataclass(frozen=True, slots=True)
class Abs(_Node):
    arg: "Expr"


@dataclass(frozen=True, slots=True)
class Call(_Node):
    """A function of expressions: `min`/`max` (two or more args), `clamp(e, lo, hi)`,
    `deadband(e, w)` and `rate(e)` (one arg)."""

    fn: str  # one of min max clamp deadband rate
    args: tuple["Expr", ...]


@dataclass(frozen=True, slots=True)
class Breakpoint(_Node):
    x: "Expr"
    y: "Expr"


@dataclass(frozen=True, slots=True)
class Pwl(_Node):
    """`pwl(arg; x0: y0, x1: y1, ...)`: piecewise linear in arg through the breakpoints, the
    first and last segments extended beyond them (a flat end segment saturates)."""

    arg: "Expr"
    points: tuple[Breakpoint, ...]


@dataclass(frozen=True, slots=True)
class WindowOp(_Node):
    """`integral[a, b](e)` or `mean[a, b](e)`: over t+a .. t+b (a, b may be negative)."""

    op: str  # integral | mean
    interval: "Interval"
    arg: "Expr"


@dataclass(frozen=True, slots=True)
class Sum(_Node):
    """`a + b - c ...` written as one run of more than FLAT_CHAIN (stlc.dsl.chains) `+`/`-`: the
    left fold of BinOp(ops[i], ..., args[i + 1]) over args, kept flat so that no pass recurses
    once per term. Same meaning, lint and fmt as that fold; the sum is still taken left to right.

    `steps[i]` is the span of the partial sum up to args[i + 1] (a binary `+`'s own span, where
    its carets point).
    """

    args: tuple["Expr", ...]
    ops: tuple[str, ...]  # + or -, one per args[1:]
    steps: tuple[Span, ...] = field(default=(), compare=False, repr=False)


Expr = Num | Ref | Shifted | Neg | BinOp | Abs | Call | Pwl | WindowOp | Sum


# ---- formulas -----------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Interval(_Node):
    """`[lo, hi]`; hi None is `[lo, inf)`: the window runs to the end of the trace (or from its start)."""

    lo: Num | Ref
    hi: Num | Ref | None


@dataclass(frozen=True, slots=True)
class Compare(_Node):
    left: Expr
    op: str  # one of < <= > >=
    right: Expr


@dataclass(frozen=True, slots=True)
class BoolConst(_Node):
    value: bool


@dataclass(frozen=True, slots=True)
class Not(_Node):
    arg: "Formula"


@dataclass(frozen=True, slots=True)
class Binary(_Node):
    op: str  # one of and or -> <->
    left: "Formula"
    right: "Formula"


@dataclass(frozen=True, slots=True)
class Chain(_Node):
    """`a and b and ...` / `a or b or ...` written as one run of more than FLAT_CHAIN
    (stlc.dsl.chains) operators: the left fold of Binary(op) over args, kept flat so that no
    pass recurses once per operator. Same meaning, lint, fmt and core IR as that fold."""

    op: str  # and | or
    args: tuple["Formula", ...]


@dataclass(frozen=True, slots=True)
class Temporal(_Node):
    op: str  # one of always eventually historically once
    interval: Interval | None
    arg: "Formula"


@dataclass(frozen=True, slots=True)
class TemporalBinary(_Node):
    op: str  # until | since
    interval: Interval | None
    left: "Formula"
    right: "Formula"


@dataclass(frozen=True, slots=True)
class Edge(_Node):
    """`rise(phi)` / `fall(phi)`: true at the sample at which phi becomes true / false."""

    op: str  # rise | fall
    arg: "Formula"


@dataclass(frozen=True, slots=True)
class When(_Node):
    """`when [unsupported] cond: body`: body must hold at the first sample where cond holds
    (docs/language.md, "Event triggers"); `unsupported` finds that sample on the unsupported
    trajectory instead of the supported one."""

    cond: "Formula"
    body: "Formula"
    unsupported: bool = False



@dataclass(frozen=True, slots=True)
class Atom(_Node):
    """A Boolean input of the plant standing as a formula: `wtg1.on`, `wtg1.on(-20 ms)`."""

    expr: Ref | Shifted


@dataclass(frozen=True, slots=True)
class PatternCall(_Node):
    """A named rule on a Boolean input's schedule: `min_up(wtg1.on, 0.5 s)` (stlc.logic.patterns).

    `args` are as written: the input first, then a time (min_up, min_down) or a count (max_starts).
    """

    name: str  # one of stlc.logic.PATTERN_KINDS
    args: tuple[Expr, ...]


Formula = Compare | BoolConst | Not | Binary | Chain | Temporal | TemporalBinary | Edge | When | Atom | PatternCall

FUTURE_OPS = frozenset({"always", "eventually", "until"})
PAST_OPS = frozenset({"historically", "once", "since"})


# ---- statements ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class ParamDef(_Node):
    name: str
    value: Expr
    name_span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class Setting(_Node):
    """`set NAME = VALUE`: a spec-wide setting (today `rounding`), wherever it stands in the file."""

    name: str
    value: str
    name_span: Span = field(default=NO_SPAN, compare=False, repr=False)
    value_span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class RequirementDef(_Node):
    name: str
    formula: Formula
    name_span: Span = field(default=NO_SPAN, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class BareFormula(_Node):
    formula: Formula


Statement = ParamDef | Setting | RequirementDef | BareFormula


@dataclass(frozen=True, slots=True)
class Comment:
    text: str
    line: int
    col: int


@dataclass(frozen=True, slots=True)
class SpecFile:
    statements: tuple[Statement, ...]
    path: str = field(default="<string>", compare=False)
    comments: tuple[Comment, ...] = field(default=(), compare=False, repr=False)


# ---- chains -------------------------------------------------------------------------------

# A run of more than this many operators of one kind (`and`, `or`, `+`/`-`) parses as one flat
# `Chain` or `Sum` (stlc.dsl.chains); a shorter one is the left-deep Binary / BinOp it always was.
FLAT_CHAIN = 64


def chain(op: str, args: tuple[Formula, ...], *, span: Span = NO_SPAN) -> Formula:
    """`args[0] op args[1] op ...` in the form the parser gives it: the left-deep Binary for at
    most FLAT_CHAIN operators, else one flat Chain (whose first operand is never itself a chain
    of `op`: the parser reads `(a and b) and c` as `a and b and c`)."""
    flat: list[Formula] = []
    for i, a in enumerate(args):
        if i == 0:
            flat.extend(_left_spine(op, a))
        else:
            flat.append(a)
    if len(flat) < 2:
        raise ValueError("a chain needs two operands or more")
    if len(flat) - 1 > FLAT_CHAIN:
        return Chain(op, tuple(flat), span=span)
    out = flat[0]
    for a in flat[1:]:
        out = Binary(op, out, a, span=span)
    return out


def _left_spine(op: str, f: Formula) -> list[Formula]:
    out: list[Formula] = []
    while True:
        if isinstance(f, Chain) and f.op == op:
            out[:0] = f.args[1:]
            f = f.args[0]
        elif isinstance(f, Binary) and f.op == op:
            out.insert(0, f.right)
            f = f.left
        else:
            return [f, *out]


def sum_chain(args: tuple[Expr, ...], ops: tuple[str, ...], *, span: Span = NO_SPAN) -> Expr:
    """`args[0] ops[0] args[1] ...` as the parser gives it: left-deep BinOps for at most
    FLAT_CHAIN operators, else one flat Sum (a left operand that is a sum is taken apart, as
    the parser reads `(a + b) - c` as `a + b - c`)."""
    if len(ops) != len(args) - 1 or not ops or any(op not in ("+", "-") for op in ops):
        raise ValueError("a sum needs one + or - between each two of two operands or more")
    first, first_ops = args[0], list[str]()
    rest: list[Expr] = []
    while True:
        if isinstance(first, Sum):
            rest[:0], first_ops[:0] = first.args[1:], first.ops
            first = first.args[0]
        elif isinstance(first, BinOp) and first.op in ("+", "-"):
            rest.insert(0, first.right)
            first_ops.insert(0, first.op)
            first = first.left
        else:
            break
    flat, all_ops = (first, *rest, *args[1:]), (*first_ops, *ops)
    if len(all_ops) > FLAT_CHAIN:
        return Sum(flat, all_ops, span=span)
    out = flat[0]
    for op, a in zip(all_ops, flat[1:]):
        out = BinOp(op, out, a, span=span)
    return out
