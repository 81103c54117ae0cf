"""`stlc fmt --expand`: each schedule pattern replaced by the STL formula it abbreviates.

`min_up(u, D)`, `min_down(u, D)` and `stays_off_after(u)` are STL over the input's atoms
(stlc.logic.patterns); the one-sample shift `u(-ts)` needs the sample time, which the plant (or
`--ts`) gives. `max_starts` counts, which STL cannot: it stays as written. The expansion means
what the pattern means (tests/dsl/test_expand.py monitors both); the compiler encodes the
pattern by its own rows, not through this text.
"""

from __future__ import annotations

from dataclasses import replace

from stlc.dsl import ast
from stlc.errors import SpecError
from stlc.source import Diagnostic, Severity


def expand_patterns(spec: ast.SpecFile, ts: float) -> ast.SpecFile:
    """The spec with every expandable pattern call replaced by its STL (SpecError E152 for a
    duration that is not a number or a param name, which an interval bound must be)."""
    return replace(spec, statements=tuple(_statement(s, ts, spec.path) for s in spec.statements))


def _statement(s: ast.Statement, ts: float, path: str) -> ast.Statement:
    if isinstance(s, (ast.RequirementDef, ast.BareFormula)):
        return replace(s, formula=_formula(s.formula, ts, path))
    return s


def _formula(f: ast.Formula, ts: float, path: str) -> ast.Formula:
    match f:
        case ast.PatternCall():
            return _expand(f, ts, path)
        case ast.Binary("and", left, right):
            return replace(f, left=_formula(left, ts, path), right=_formula(right, ts, path))
        case ast.Chain("and", args):
            return replace(f, args=tuple(_formula(a, ts, path) for a in args))
    return f  # patterns stand only at the top and in its `and`s (E151 elsewhere)


def _expand(p: ast.PatternCall, ts: float, path: str) -> ast.Formula:
    if p.name == "max_starts" or not p.args or not isinstance(p.args[0], ast.Ref):
        return p
    name = p.args[0].name
    on, off = ast.Atom(ast.Ref(name)), ast.Not(ast.Atom(ast.Ref(name)))
    before = ast.Atom(ast.Shifted(name, -1, ast.Num(ts, "s")))
    if p.name == "stays_off_after":
        return ast.Temporal("always", None, ast.Binary("->", ast.Binary("and", off, before), ast.Temporal("always", None, off)))
    if len(p.args) != 2:
        return p
    d = p.args[1]
    if not isinstance(d, (ast.Num, ast.Ref)):
        raise SpecError([Diagnostic(Severity.ERROR, "E152", f"--expand: the duration of {p.name} must be a number or "
                                    "a param name, as an interval bound", d.span, path)])
    window = ast.Interval(ast.Num(0.0), d)
    if p.name == "min_up":
        stay = ast.Temporal("always", window, on)
        first = ast.Binary("->", on, stay)
        later = ast.Temporal("always", None, ast.Binary("->", ast.Binary("and", on, ast.Not(before)), stay))
        return ast.Binary("and", first, later)
    stay_off = ast.Temporal("always", window, off)
    return ast.Temporal("always", None, ast.Binary("->", ast.Binary("and", off, before), stay_off))
