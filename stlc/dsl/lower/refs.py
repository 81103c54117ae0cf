"""What an expression reads, asked of the surface AST: the names its units see, its param
references, whether it mentions the time term t."""

from __future__ import annotations

from stlc.dsl import ast
from stlc.logic.names import rate_name

TIME_NAME = "t"  # the spec language's time term (seconds since the start of the trace)


def mentions_time(e: ast.Expr) -> bool:
    match e:
        case ast.Ref(name):
            return name == TIME_NAME
        case ast.Neg(arg) | ast.Abs(arg):
            return mentions_time(arg)
        case ast.BinOp(_, left, right):
            return mentions_time(left) or mentions_time(right)
        case ast.Sum(args):
            return any(mentions_time(a) for a in args)
    return False


def ref_nodes(e: ast.Expr) -> list[ast.Ref]:
    match e:
        case ast.Ref():
            return [e]
        case ast.Num() | ast.Shifted():
            return []
        case ast.Neg(arg) | ast.Abs(arg):
            return ref_nodes(arg)
        case ast.BinOp(_, left, right):
            return ref_nodes(left) + ref_nodes(right)
        case ast.Sum(args):
            return [r for a in args for r in ref_nodes(a)]
    return []


def refs(e: ast.Expr) -> list[str]:
    """The names an expression reads, as the units of its value see them: `rate(df)` for a
    rate, `integral(P)` for an integral, none for a pwl (its value is in its breakpoints' unit)."""
    match e:
        case ast.Ref(name) | ast.Shifted(name):
            return [name]
        case ast.Num() | ast.Pwl():
            return []
        case ast.Neg(arg) | ast.Abs(arg):
            return refs(arg)
        case ast.BinOp(_, left, right):
            return refs(left) + refs(right)
        case ast.Sum(args):
            return [n for a in args for n in refs(a)]
        case ast.Call("rate", args):
            return [rate_name(n) for a in args for n in refs(a)]
        case ast.Call(_, args):
            return [n for a in args for n in refs(a)]
        case ast.WindowOp("integral", _, arg):
            return [f"integral({n})" for n in refs(arg)]
        case ast.WindowOp(_, _, arg):
            return refs(arg)
    raise TypeError(e)
