"""Text -> surface AST. Every failure becomes a SpecError with a span; nothing else escapes."""

from __future__ import annotations  # noqa: I001 (lark_import first)

from stlc.dsl import lark_import  # noqa: F401  (before lark: lark without `regex`)

from typing import Any

from lark import Token, Transformer, v_args
from lark.exceptions import LarkError, UnexpectedInput, VisitError

from stlc.dsl import ast
from stlc.dsl.chains import flatten_chains
from stlc.dsl.grammar import comment_sinks, parser
from stlc.dsl.parse_errors import RESERVED, check_nesting, needs_comparison, syntax_error, too_deep
from stlc.errors import SpecError
from stlc.source import Diagnostic, Severity, Source, Span


def _span(src: Source, meta: Any) -> Span:
    return src.span_at(meta.start_pos, meta.end_pos)


class _Builder(Transformer):  # type: ignore[type-arg]
    """lark tree -> typed nodes; lark Trees never leave this module."""

    def __init__(self, src: Source):
        super().__init__()
        self.src = src

    def _sp(self, meta: Any) -> Span:
        return _span(self.src, meta)

    def _tok(self, tok: Token) -> Span:
        return self.src.span_at(tok.start_pos, tok.end_pos)  # type: ignore[arg-type]

    # statements
    @v_args(meta=True)
    def start(self, meta: Any, items: list[Any]) -> tuple[ast.Statement, ...]:
        return tuple(i for i in items if i is not None)

    @v_args(meta=True)
    def param_def(self, meta: Any, items: list[Any]) -> ast.ParamDef:
        name, value = items
        return ast.ParamDef(str(name), value, self._tok(name), span=self._sp(meta))

    @v_args(meta=True)
    def setting(self, meta: Any, items: list[Any]) -> ast.Setting:
        name, value = items
        return ast.Setting(str(name), str(value), self._tok(name), self._tok(value), span=self._sp(meta))

    @v_args(meta=True)
    def requirement(self, meta: Any, items: list[Any]) -> ast.RequirementDef:
        name, formula = items
        return ast.RequirementDef(str(name), formula, self._tok(name), span=self._sp(meta))

    @v_args(meta=True)
    def bare(self, meta: Any, items: list[Any]) -> ast.BareFormula:
        return ast.BareFormula(items[0], span=items[0].span)

    def empty(self, items: list[Any]) -> None:
        return None

    # formulas
    def _binary(self, op: str, meta: Any, items: list[Any]) -> ast.Binary:
        left, right = items[0], items[-1]
        return ast.Binary(op, left, right, span=self._sp(meta))

    @v_args(meta=True)
    def implies(self, meta: Any, items: list[Any]) -> ast.Binary:
        return self._binary("->", meta, items)

    @v_args(meta=True)
    def iff(self, meta: Any, items: list[Any]) -> ast.Binary:
        return self._binary("<->", meta, items)

    @v_args(meta=True)
    def or_(self, meta: Any, items: list[Any]) -> ast.Binary:
        return self._binary("or", meta, items)

    @v_args(meta=True)
    def and_(self, meta: Any, items: list[Any]) -> ast.Binary:
        return self._binary("and", meta, items)

    @v_args(meta=True)
    def flat_and(self, meta: Any, items: list[Any]) -> ast.Chain:
        return ast.Chain("and", tuple(items), span=self._sp(meta))

    @v_args(meta=True)
    def flat_or(self, meta: Any, items: list[Any]) -> ast.Chain:
        return ast.Chain("or", tuple(items), span=self._sp(meta))

    @v_args(meta=True)
    def when(self, meta: Any, items: list[Any]) -> ast.When:
        return ast.When(items[-2], items[-1], unsupported=len(items) == 3, span=self._sp(meta))

    def when_mode(self, items: list[Any]) -> str:
        return "unsupported"

    def _temporal_binary(self, op: str, meta: Any, items: list[Any]) -> ast.TemporalBinary:
        interval = items[1] if len(items) == 3 else None
        return ast.TemporalBinary(op, interval, items[0], items[-1], span=self._sp(meta))

    @v_args(meta=True)
    def until(self, meta: Any, items: list[Any]) -> ast.TemporalBinary:
        return self._temporal_binary("until", meta, items)

    @v_args(meta=True)
    def since(self, meta: Any, items: list[Any]) -> ast.TemporalBinary:
        return self._temporal_binary("since", meta, items)

    @v_args(meta=True)
    def not_(self, meta: Any, items: list[Any]) -> ast.Not:
        return ast.Not(items[-1], span=self._sp(meta))

    def _temporal(self, op: str, meta: Any, items: list[Any]) -> ast.Temporal:
        interval = items[0] if len(items) == 2 else None
        return ast.Temporal(op, interval, items[-1], span=self._sp(meta))

    @v_args(meta=True)
    def always(self, meta: Any, items: list[Any]) -> ast.Temporal:
        return self._temporal("always", meta, items)

    @v_args(meta=True)
    def eventually(self, meta: Any, items: list[Any]) -> ast.Temporal:
        return self._temporal("eventually", meta, items)

    @v_args(meta=True)
    def historically(self, meta: Any, items: list[Any]) -> ast.Temporal:
        return self._temporal("historically", meta, items)

    @v_args(meta=True)
    def once(self, meta: Any, items: list[Any]) -> ast.Temporal:
        return self._temporal("once", meta, items)

    @v_args(meta=True)
    def true(self, meta: Any, items: list[Any]) -> ast.BoolConst:
        return ast.BoolConst(True, span=self._sp(meta))

    @v_args(meta=True)
    def false(self, meta: Any, items: list[Any]) -> ast.BoolConst:
        return ast.BoolConst(False, span=self._sp(meta))

    @v_args(meta=True)
    def predicate(self, meta: Any, items: list[Any]) -> ast.Compare:
        left, op, right = items
        return ast.Compare(left, str(op), right, span=self._sp(meta))

    @v_args(meta=True)
    def atom(self, meta: Any, items: list[Any]) -> ast.Atom:
        expr = items[0]
        if not isinstance(expr, (ast.Ref, ast.Shifted)):  # only a name can be a Boolean input
            raise needs_comparison(self.src, meta.end_pos)
        return ast.Atom(expr, span=self._sp(meta))

    @v_args(meta=True)
    def pattern(self, meta: Any, items: list[Any]) -> ast.PatternCall:
        name, args = items
        return ast.PatternCall(str(name), tuple(args), span=self._sp(meta))

    def pattern_args(self, items: list[Any]) -> list[Any]:
        return items

    @v_args(meta=True)
    def interval(self, meta: Any, items: list[Any]) -> ast.Interval:
        return ast.Interval(items[0], items[1], span=self._sp(meta))

    @v_args(meta=True)
    def open_interval(self, meta: Any, items: list[Any]) -> ast.Interval:
        return ast.Interval(items[0], None, span=self._sp(meta))

    @v_args(meta=True)
    def rise(self, meta: Any, items: list[Any]) -> ast.Edge:
        return ast.Edge("rise", items[-1], span=self._sp(meta))

    @v_args(meta=True)
    def fall(self, meta: Any, items: list[Any]) -> ast.Edge:
        return ast.Edge("fall", items[-1], span=self._sp(meta))

    @v_args(meta=True)
    def neg_bound(self, meta: Any, items: list[Any]) -> ast.Num:
        return ast.Num(-items[0].value, items[0].unit, span=self._sp(meta))

    @v_args(meta=True)
    def param_ref(self, meta: Any, items: list[Any]) -> ast.Ref:
        return ast.Ref(str(items[0]), span=self._sp(meta))

    # expressions
    @v_args(meta=True)
    def quantity(self, meta: Any, items: list[Any]) -> ast.Num:
        value = float(items[0])
        unit = str(items[1]) if len(items) > 1 else None
        return ast.Num(value, unit, span=self._sp(meta))

    @v_args(meta=True)
    def name(self, meta: Any, items: list[Any]) -> ast.Ref:
        return ast.Ref(str(items[0]), span=self._sp(meta))

    @v_args(meta=True)
    def shifted(self, meta: Any, items: list[Any]) -> ast.Shifted:
        name, (sign, amount, shift_span) = items
        return ast.Shifted(str(name), sign, amount, shift_span, span=self._sp(meta))

    @v_args(meta=True)
    def shift(self, meta: Any, items: list[Any]) -> tuple[int, ast.Num | ast.Ref, Span]:
        return 1, items[-1], self._sp(meta)

    @v_args(meta=True)
    def shift_back(self, meta: Any, items: list[Any]) -> tuple[int, ast.Num | ast.Ref, Span]:
        return -1, items[-1], self._sp(meta)

    def _binop(self, op: str, meta: Any, items: list[Any]) -> ast.BinOp:
        return ast.BinOp(op, items[0], items[1], span=self._sp(meta))

    @v_args(meta=True)
    def add(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("+", meta, items)

    @v_args(meta=True)
    def sub(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("-", meta, items)

    @v_args(meta=True)
    def flat_sum(self, meta: Any, items: list[Any]) -> ast.Sum:
        steps, *args = items  # stlc.dsl.chains: (operator, meta of the partial sum) per operator
        return ast.Sum(tuple(args), tuple(op for op, _ in steps), tuple(self._sp(m) for _, m in steps),
                       span=self._sp(meta))

    @v_args(meta=True)
    def mul(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("*", meta, items)

    @v_args(meta=True)
    def div(self, meta: Any, items: list[Any]) -> ast.BinOp:
        return self._binop("/", meta, items)

    @v_args(meta=True)
    def neg(self, meta: Any, items: list[Any]) -> ast.Neg:
        return ast.Neg(items[0], span=self._sp(meta))

    @v_args(meta=True)
    def abs(self, meta: Any, items: list[Any]) -> ast.Abs:
        return ast.Abs(items[0], span=self._sp(meta))

    def _call(self, fn: str, meta: Any, items: list[Any]) -> ast.Call:
        return ast.Call(fn, tuple(items), span=self._sp(meta))

    @v_args(meta=True)
    def min_(self, meta: Any, items: list[Any]) -> ast.Call:
        return self._call("min", meta, items)

    @v_args(meta=True)
    def max_(self, meta: Any, items: list[Any]) -> ast.Call:
        return self._call("max", meta, items)

    @v_args(meta=True)
    def clamp(self, meta: Any, items: list[Any]) -> ast.Call:
        return self._call("clamp", meta, items)

    @v_args(meta=True)
    def deadband(self, meta: Any, items: list[Any]) -> ast.Call:
        return self._call("deadband", meta, items)

    @v_args(meta=True)
    def rate(self, meta: Any, items: list[Any]) -> ast.Call:
        return self._call("rate", meta, items)

    @v_args(meta=True)
    def breakpoint(self, meta: Any, items: list[Any]) -> ast.Breakpoint:
        return ast.Breakpoint(items[0], items[1], span=self._sp(meta))

    @v_args(meta=True)
    def pwl(self, meta: Any, items: list[Any]) -> ast.Pwl:
        return ast.Pwl(items[0], tuple(items[1:]), span=self._sp(meta))

    @v_args(meta=True)
    def integral(self, meta: Any, items: list[Any]) -> ast.WindowOp:
        return ast.WindowOp("integral", items[0], items[1], span=self._sp(meta))

    @v_args(meta=True)
    def mean(self, meta: Any, items: list[Any]) -> ast.WindowOp:
        return ast.WindowOp("mean", items[0], items[1], span=self._sp(meta))


def _lone_atoms(src: Source, statements: tuple[ast.Statement, ...]) -> None:
    """A statement that is only a name (`alway` before `|df| <= 0.5` on one line, a misspelt
    keyword) reads as a Boolean input: refuse the unnamed ones and those a statement follows on
    the same line without ';', as the parser did before inputs could stand alone."""
    for i, stmt in enumerate(statements):
        formula = stmt.formula if isinstance(stmt, (ast.BareFormula, ast.RequirementDef)) else None
        if not isinstance(formula, ast.Atom):
            continue
        end = formula.span.end
        nxt = statements[i + 1] if i + 1 < len(statements) else None
        same_line = nxt is not None and nxt.span.line == formula.span.end_line and ";" not in src.text[end:nxt.span.start]
        if isinstance(stmt, ast.BareFormula) or same_line:
            raise needs_comparison(src, end)


# The last successful parse: a command reads one spec, and its report, lint and unit labels asked
# for its tree again, a parse each (lark's, ~50 us a token: 2 s a time for a generated spec of
# 5,000 terms). The tree is frozen, so handing out the same one is safe.
_last: list[tuple[str, str, ast.SpecFile]] = []


def parse_spec(text: str, *, path: str = "<string>") -> ast.SpecFile:
    """Parse spec text; raises SpecError (and only SpecError) on any problem."""
    if _last and _last[0][1] == path and _last[0][0] == text:
        return _last[0][2]
    tree = _parse(text, path)
    _last[:] = [(text, path, tree)]
    return tree


def _parse(text: str, path: str) -> ast.SpecFile:
    src = Source(text, path)
    comments: list[ast.Comment] = []

    def keep(tok: Token) -> None:
        comments.append(ast.Comment(str(tok), tok.line or 0, tok.column or 0))

    comment_sinks.append(keep)
    try:
        tree = flatten_chains(parser().parse(text))
        check_nesting(src, tree)
        statements = _Builder(src).transform(tree)
    except UnexpectedInput as exc:
        raise syntax_error(src, exc) from None
    except VisitError as exc:
        if isinstance(exc.orig_exc, SpecError):  # the builder's own E001 (an expression as a formula)
            raise exc.orig_exc from None
        if isinstance(exc.orig_exc, RecursionError):  # lark wraps what a transformer callback raised
            raise too_deep(src, 0, 0) from None
        raise SpecError([Diagnostic(Severity.ERROR, "E001", str(exc.orig_exc), src.span_at(0), path)], src) from None
    except RecursionError:
        raise too_deep(src, 0, 0) from None
    except LarkError as exc:
        raise SpecError([Diagnostic(Severity.ERROR, "E001", f"cannot parse: {type(exc).__name__}", src.span_at(0), path)], src) from None
    finally:
        comment_sinks.pop()
    _lone_atoms(src, statements)
    for stmt in statements:
        if isinstance(stmt, ast.ParamDef) and "." in stmt.name:
            raise SpecError(
                [Diagnostic(Severity.ERROR, "E002", f"param name '{stmt.name}' may not contain '.'", stmt.name_span, path)], src
            )
        if isinstance(stmt, ast.ParamDef) and stmt.name in RESERVED:
            # The lexer is contextual, so `param G = 1` parses, but `G >= 0` would then read as `always`.
            raise SpecError([Diagnostic(Severity.ERROR, "E002", f"param name '{stmt.name}' is a reserved word",
                                        stmt.name_span, path, notes=("help: rename it, e.g. 'G_'",))], src)
    return ast.SpecFile(tuple(statements), path, tuple(comments))
