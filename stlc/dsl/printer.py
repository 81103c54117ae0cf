"""Surface AST -> canonical text, with the fewest parentheses that keep the same AST.

One precedence table drives both formulas and expressions; it mirrors grammar/stl.lark:
a child is parenthesised when its level is lower than the level its position requires.
"""

from __future__ import annotations

import math
import re

from stlc.dsl import ast

# Formula levels, lowest binding first (grammar rules formula, iff, or_, and_, until_, unary, primary).
_IMPLIES, _IFF, _OR, _AND, _UNTIL, _UNARY, _PRIMARY = range(1, 8)
# Expression levels (sum, product, factor, value).
_SUM, _PRODUCT, _FACTOR, _VALUE = range(1, 5)


def format_number(value: float) -> str:
    if math.isfinite(value) and value == int(value) and abs(value) < 1e15:
        return str(int(value))
    text = repr(value)
    return text


def format_num(num: ast.Num) -> str:
    text = format_number(num.value)
    return f"{text} {num.unit}" if num.unit else text


def _interval(iv: ast.Interval | None) -> str:
    if iv is None:
        return ""
    if iv.hi is None:
        return f"[{format_expr(iv.lo)}, inf)"
    return f"[{format_expr(iv.lo)}, {format_expr(iv.hi)}]"


def _expr_level(e: ast.Expr) -> int:
    match e:
        case ast.BinOp(op="+" | "-") | ast.Sum():
            return _SUM
        case ast.BinOp():
            return _PRODUCT
        case ast.Neg():
            return _FACTOR
        case _:
            return _VALUE


def format_expr(e: ast.Expr, level: int = _SUM, in_abs: bool = False) -> str:
    text = _expr(e, in_abs)
    return f"({text})" if _expr_level(e) < level else text


def _expr(e: ast.Expr, in_abs: bool) -> str:
    match e:
        case ast.Num():
            return format_num(e)
        case ast.Ref(name):
            return name
        case ast.Shifted(name, sign, amount):
            shown = format_num(amount) if isinstance(amount, ast.Num) else amount.name
            return f"{name}({'-' if sign < 0 else ''}{shown})"
        case ast.Neg(arg):
            return "-" + format_expr(arg, _FACTOR, in_abs)
        case ast.BinOp(op, left, right):
            right_level = _PRODUCT if op in "+-" else _FACTOR
            left_level = _SUM if op in "+-" else _PRODUCT
            return f"{format_expr(left, left_level, in_abs)} {op} {format_expr(right, right_level, in_abs)}"
        case ast.Sum(args, ops):  # as the BinOps of its left fold print (a long run, stlc.dsl.chains)
            terms = [format_expr(args[0], _SUM, in_abs)]
            terms.extend(f"{op} {format_expr(a, _PRODUCT, in_abs)}" for op, a in zip(ops, args[1:]))
            return " ".join(terms)
        case ast.Abs(arg):
            # `|a - |b||` would lex its end as the `||` operator: nested absolutes use abs().
            return f"abs({format_expr(arg)})" if in_abs else f"|{format_expr(arg, in_abs=True)}|"
        case ast.Call(fn, args):
            return f"{fn}({', '.join(format_expr(a) for a in args)})"
        case ast.Pwl(arg, points):
            shown = ", ".join(f"{format_expr(p.x)}: {format_expr(p.y)}" for p in points)
            return f"pwl({format_expr(arg)}; {shown})"
        case ast.WindowOp(op, iv, arg):
            return f"{op}{_interval(iv)}({format_expr(arg)})"
    raise TypeError(e)


def _level(f: ast.Formula) -> int:
    match f:
        case ast.Binary(op="->") | ast.When():
            return _IMPLIES
        case ast.Binary(op="<->"):
            return _IFF
        case ast.Binary(op="or") | ast.Chain(op="or"):
            return _OR
        case ast.Binary(op="and") | ast.Chain(op="and"):
            return _AND
        case ast.TemporalBinary():
            return _UNTIL
        case ast.Not() | ast.Temporal():
            return _UNARY
        case _:
            return _PRIMARY


def format_formula(f: ast.Formula, level: int = _IMPLIES) -> str:
    text = _formula(f)
    return f"({text})" if _level(f) < level else text


def _formula(f: ast.Formula) -> str:
    match f:
        case ast.Compare(left, op, right):
            return f"{format_expr(left)} {op} {format_expr(right)}"
        case ast.BoolConst(value):
            return "true" if value else "false"
        case ast.Atom(expr):
            return format_expr(expr)
        case ast.PatternCall(name, args):
            return f"{name}({', '.join(format_expr(a) for a in args)})"
        case ast.Not(arg):
            return f"not {format_formula(arg, _UNARY)}"
        case ast.Temporal(op, iv, arg):
            return f"{op}{_interval(iv)} {format_formula(arg, _UNARY)}"
        case ast.Edge(op, arg):
            return f"{op}({format_formula(arg)})"
        case ast.TemporalBinary(op, iv, left, right):
            return f"{format_formula(left, _UNARY)} {op}{_interval(iv)} {format_formula(right, _UNTIL)}"
        case ast.Binary("->", left, right):
            return f"{format_formula(left, _IFF)} -> {format_formula(right, _IMPLIES)}"
        case ast.When(cond, body, unsupported):
            # a `when` in the condition would end at the outer one's ':': parenthesised
            shown = f"({_formula(cond)})" if isinstance(cond, ast.When) else format_formula(cond)
            return f"when {'unsupported ' if unsupported else ''}{shown}: {format_formula(body)}"
        case ast.Binary("<->", left, right):
            return f"{format_formula(left, _OR)} <-> {format_formula(right, _OR)}"
        case ast.Binary("or", left, right):
            return f"{format_formula(left, _OR)} or {format_formula(right, _AND)}"
        case ast.Binary("and", left, right):
            return f"{format_formula(left, _AND)} and {format_formula(right, _UNTIL)}"
        case ast.Chain(op, args):  # as the Binary nodes of its left fold print (a long run, stlc.dsl.chains)
            first, rest = (_OR, _AND) if op == "or" else (_AND, _UNTIL)
            return f" {op} ".join([format_formula(args[0], first), *(format_formula(a, rest) for a in args[1:])])
    raise TypeError(f)


def format_statement(s: ast.Statement) -> str:
    match s:
        case ast.ParamDef(name, value):
            return f"param {name} = {format_expr(value)}"
        case ast.Setting(name, value):
            return f"set {name} = {value}"
        case ast.RequirementDef(name, formula):
            return f"requirement {name}: {format_formula(formula)}"
        case ast.BareFormula(formula):
            return format_formula(formula)
    raise TypeError(s)


def _needs_separator(text: str, following: str) -> bool:
    return following[:1] in "+-" or (following[:1] == "(" and _ENDS_IN_WORD.search(text) is not None)


_ENDS_IN_WORD = re.compile(r"[A-Za-z0-9_.]$")


def format_spec(spec: ast.SpecFile) -> str:
    """The canonical text of a spec: one statement a line; comments and paragraph breaks kept.

    A comment inside a multi-line statement moves to the line above it; a comment after the
    end of a statement stays at the end of its line.
    """
    # Items in source order: (first line, last line, text). Trailing comments join their statement.
    items: list[tuple[int, int, str]] = []
    comments = sorted(spec.comments, key=lambda c: (c.line, c.col))
    used: set[int] = set()
    texts = [format_statement(stmt) for stmt in spec.statements]
    for i, stmt in enumerate(spec.statements):
        start, end = stmt.span.line, stmt.span.end_line
        # Newlines are not separators: a statement followed by one starting with a sign
        # would read as a subtraction, and a name followed by '(' as a shift, so such a
        # statement gets an explicit ';'.
        text = texts[i] + (";" if i + 1 < len(texts) and _needs_separator(texts[i], texts[i + 1]) else "")
        for j, c in enumerate(comments):
            if c.line == end and c.col >= stmt.span.end_col:
                text += "  " + c.text.rstrip()
                used.add(j)
            elif start <= c.line <= end:
                items.append((start, start, c.text.rstrip()))
                used.add(j)
        items.append((start, end, text))
    items.extend((c.line, c.line, c.text.rstrip()) for i, c in enumerate(comments) if i not in used)
    items.sort(key=lambda it: it[0])
    lines: list[str] = []
    prev_end = None
    for start, end, text in items:
        if prev_end is not None and start > prev_end + 1:
            lines.append("")
        lines.append(text)
        prev_end = max(end, prev_end or 0)
    return "\n".join(lines) + "\n" if lines else ""
