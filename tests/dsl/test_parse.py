"""Parse trees: the design's example, precedence, and golden trees of the shipped specs."""

from __future__ import annotations

from pathlib import Path

import pytest

from stlc.dsl import ast, parse_spec
from stlc.dsl.ast import Abs, Binary, BoolConst, Compare, Interval, Not, Num, Ref, Temporal, TemporalBinary

ROOT = Path(__file__).resolve().parents[2]


def formula(text: str) -> ast.Formula:
    (stmt,) = parse_spec(text).statements
    assert isinstance(stmt, ast.BareFormula)
    return stmt.formula


def test_design_example_parses_exactly_as_written() -> None:
    f = formula("always (|df|>=0.45 -> eventually[0,1] always |df|<=0.45)")
    assert f == Temporal(
        "always",
        None,
        Binary(
            "->",
            Compare(Abs(Ref("df")), ">=", Num(0.45)),
            Temporal("eventually", Interval(Num(0.0), Num(1.0)), Temporal("always", None, Compare(Abs(Ref("df")), "<=", Num(0.45)))),
        ),
    )


a, b, c = (Compare(Ref(n), ">=", Num(1.0)) for n in "abc")


@pytest.mark.parametrize(
    "text, expected",
    [
        ("a >= 1 -> b >= 1 -> c >= 1", Binary("->", a, Binary("->", b, c))),  # right-associative
        ("a >= 1 or b >= 1 and c >= 1", Binary("or", a, Binary("and", b, c))),
        ("a >= 1 and b >= 1 or c >= 1", Binary("or", Binary("and", a, b), c)),
        ("a >= 1 or b >= 1 -> c >= 1", Binary("->", Binary("or", a, b), c)),
        ("a >= 1 <-> b >= 1 -> c >= 1", Binary("->", Binary("<->", a, b), c)),
        ("not a >= 1 and b >= 1", Binary("and", Not(a), b)),
        ("always a >= 1 and b >= 1", Binary("and", Temporal("always", None, a), b)),
        ("G F a >= 1", Temporal("always", None, Temporal("eventually", None, a))),
        ("a >= 1 U b >= 1 and c >= 1", Binary("and", TemporalBinary("until", None, a, b), c)),
        ("a >= 1 until b >= 1 until c >= 1", TemporalBinary("until", None, a, TemporalBinary("until", None, b, c))),
        ("always a >= 1 until b >= 1", TemporalBinary("until", None, Temporal("always", None, a), b)),
        ("a >= 1 since[0, 2 s] b >= 1", TemporalBinary("since", Interval(Num(0.0), Num(2.0, "s")), a, b)),
        ("historically[0, ta] once a >= 1", Temporal("historically", Interval(Num(0.0), Ref("ta")), Temporal("once", None, a))),
        ("!(a >= 1) && b >= 1 || c >= 1", Binary("or", Binary("and", Not(a), b), c)),
        ("true or false", Binary("or", BoolConst(True), BoolConst(False))),
    ],
)
def test_precedence(text: str, expected: ast.Formula) -> None:
    assert formula(text) == expected


def test_expressions_units_and_dotted_names() -> None:
    f = formula("2 * wtg1.dPg - -x / 4 + abs(y) < 500 mHz")
    assert f == Compare(
        ast.BinOp("+", ast.BinOp("-", ast.BinOp("*", Num(2.0), Ref("wtg1.dPg")), ast.BinOp("/", ast.Neg(Ref("x")), Num(4.0))), Abs(Ref("y"))),
        "<",
        Num(500.0, "mHz"),
    )


def test_formula_may_span_lines_and_statements_need_no_separator() -> None:
    spec = parse_spec("param eps = 0 # c\nrequirement r: always (\n  df >= eps\n)\ndf <= 1\n")
    kinds = [type(s).__name__ for s in spec.statements]
    assert kinds == ["ParamDef", "RequirementDef", "BareFormula"]
    assert spec.statements[1].span.line == 2 and spec.statements[1].span.end_line == 4
    assert [c.text for c in spec.comments] == ["# c"]


def test_spans_point_at_the_source() -> None:
    (stmt,) = parse_spec("x >= 1\n").statements
    assert isinstance(stmt, ast.BareFormula) and isinstance(stmt.formula, Compare)
    rhs = stmt.formula.right
    assert (rhs.span.line, rhs.span.col, rhs.span.end_col) == (1, 6, 7)


def test_names_that_start_with_keywords_are_names() -> None:
    assert formula("always_on >= 1") == Compare(Ref("always_on"), ">=", Num(1.0))


@pytest.mark.parametrize("path", sorted((ROOT / "specs").glob("*.stl")), ids=lambda p: p.name)
def test_shipped_specs_golden_tree(path: Path, golden) -> None:
    spec = parse_spec(path.read_text(), path=path.name)
    golden(f"parse/{path.stem}.txt", "\n".join(repr(s) for s in spec.statements) + "\n")
