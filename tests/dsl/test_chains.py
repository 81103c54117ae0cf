"""Long flat chains (stlc.dsl.chains): `a and b and ...`, `a or b or ...` and `a + b - ...` with
thousands of operands parse, lint, print and lower, as a generated spec for a large farm has
them; a chain of more than FLAT_CHAIN operators is one flat node that means, prints, lints and
lowers exactly as the left-deep binary tree it replaces; genuine nesting keeps its limit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings

from stlc import logic
from stlc.dsl import ast, lower_text, parse_spec
from stlc.dsl.check import lint_text
from stlc.dsl.lower import LowerOptions, lower_collect, lower_spec
from stlc.dsl.parse_errors import MAX_NESTING
from stlc.dsl.printer import format_formula, format_spec
from stlc.errors import SpecError
from stlc.monitor import reference
from stlc.monitor.semantics import robustness_signal
from tests.dsl.strategies import long_chains

N = ast.FLAT_CHAIN


def _and_terms(n: int, signals: int | None = None) -> list[str]:
    """One limit per turbine (a farm's), or per `signals` turbines in turn (many limits each)."""
    return [f"wtg{i % (signals or n) + 1}.dwr >= -{0.001 * (i + 1):.6g}" for i in range(n)]


def _mixed_terms(n: int) -> list[str]:
    """Each operand with ordinary nesting inside: a window, an absolute value, a negation, a shift."""
    return [f"(eventually[0, 0.04] wtg{i % 7 + 1}.dwr >= -{0.001 * (i + 1):.6g} or not |wtg{i % 3 + 1}.dPg - 0.01| "
            f"<= 0.5 or df(-0.02 s) >= {i}e-3)" for i in range(n)]


def _spec(kind: str, n: int) -> str:
    if kind == "and":
        body = " and ".join(_and_terms(n))
    elif kind == "or":
        body = " or ".join(_and_terms(n))
    elif kind == "mixed":
        body = " and ".join(_mixed_terms(n))
    else:  # a sum, with `-` among the `+`
        body = " + ".join(f"{i % 5 + 1} * wtg{i % 9 + 1}.dwr" if i % 4 else f"0.1 - wtg{i % 9 + 1}.dPg"
                          for i in range(n)) + " >= -1"
    return f"requirement r: always ({body})\n"


def _signals(k: int = 40, n: int = 1000) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    names = [f"wtg{i}.{s}" for i in range(1, n + 1) for s in ("dwr", "dPg")] + ["df"]
    return {name: rng.normal(0.0, 0.01, k) for name in names}


@pytest.mark.parametrize("n", [1000, 5000])
@pytest.mark.parametrize("kind", ["and", "or", "sum", "mixed"])
def test_long_chains_parse_print_lint_and_lower(kind: str, n: int) -> None:
    text = _spec(kind, n)
    spec = parse_spec(text)
    out = format_spec(spec)
    again = parse_spec(out)
    assert again == spec and format_spec(again) == out  # the round trip of `stlc fmt`
    report = lint_text(text, path="farm.stl")
    assert report.errors == 0, [d.message for d in report.diagnostics]
    (req,) = lower_spec(spec, ts=0.02).requirements
    assert isinstance(req.formula, logic.Always)
    inner = req.formula.arg
    if kind == "sum":
        assert isinstance(inner, logic.Pred) and len(inner.terms) == 18  # 9 dwr + 9 dPg, each term once
    else:
        assert isinstance(inner, logic.And if kind != "or" else logic.Or) and len(inner.args) == n


def _binary_fold(f: ast.Formula) -> ast.Formula:
    """The left-deep Binary / BinOp tree a flat node stands for (what the parser built before)."""
    match f:
        case ast.Chain(op, args):
            out = args[0]
            for a in args[1:]:
                out = ast.Binary(op, out, a, span=f.span)
            return out
        case ast.Temporal():
            return ast.Temporal(f.op, f.interval, _binary_fold(f.arg), span=f.span)
        case ast.Not(arg):
            return ast.Not(_binary_fold(arg), span=f.span)
        case ast.Compare(left, op, right):
            return ast.Compare(_fold_expr(left), op, _fold_expr(right), span=f.span)
    return f


def _fold_expr(e: ast.Expr) -> ast.Expr:
    if not isinstance(e, ast.Sum):
        return e
    out = e.args[0]
    for op, a, sp in zip(e.ops, e.args[1:], e.steps):
        out = ast.BinOp(op, out, a, span=sp)
    return out


def _lowered(f: ast.Formula, **opts: object) -> tuple[str, list[object]]:
    spec = ast.SpecFile((ast.RequirementDef("r", f, span=f.span),))
    reqs, diags = lower_collect(spec, LowerOptions(ts=0.02, params={}, **opts))  # type: ignore[arg-type]
    return repr(reqs), diags  # repr: floats bit for bit (0.0 == -0.0, but their reprs differ)


@pytest.mark.parametrize("kind", ["and", "or", "sum", "mixed"])
def test_a_flat_chain_is_its_binary_fold(kind: str) -> None:
    """Just past FLAT_CHAIN (where the binary fold still fits Python's stack): the same text,
    core IR bit for bit (the sum taken left to right), and diagnostics, spans included."""
    text = _spec(kind, N + 40)
    (stmt,) = parse_spec(text).statements
    f = stmt.formula  # type: ignore[union-attr]
    folded = _binary_fold(f)
    assert folded != f  # the parser made the flat node
    assert format_formula(folded) == format_formula(f)
    assert _lowered(f) == _lowered(folded)
    units = {name: "pu" for name in _signals()}
    assert _lowered(f, signal_units=units) == _lowered(folded, signal_units=units)


def test_a_short_chain_keeps_its_binary_ast() -> None:
    """Up to FLAT_CHAIN operators, the AST of every spec that parsed before is unchanged."""
    (stmt,) = parse_spec("requirement r: " + " and ".join(["x >= 1"] * (N + 1))).statements
    f = stmt.formula  # type: ignore[union-attr]
    assert isinstance(f, ast.Binary)
    (stmt,) = parse_spec("requirement r: " + " + ".join(["x"] * (N + 1)) + " >= 1").statements
    assert isinstance(stmt.formula.left, ast.BinOp)  # type: ignore[union-attr]
    (stmt,) = parse_spec("requirement r: " + " and ".join(["x >= 1"] * (N + 2))).statements
    assert isinstance(stmt.formula, ast.Chain) and len(stmt.formula.args) == N + 2  # type: ignore[union-attr]


def test_a_long_sum_adds_left_to_right_bit_for_bit() -> None:
    """Floating-point `+` is not associative: the flat sum's constant is the left fold's."""
    consts = [0.1 * (i % 7) + 1e-17 * i for i in range(3 * N)]
    text = "requirement r: x + " + " + ".join(repr(c) for c in consts) + " >= 0"
    (req,) = lower_text(text, ts=0.02).requirements
    total = 0.0
    for c in consts:
        total += c
    assert isinstance(req.formula, logic.Pred) and req.formula.const.hex() == total.hex()
    assert math.fsum(consts) != total  # the test can tell a reassociated sum


def test_overflow_in_a_long_sum_has_its_caret_on_the_partial_sum() -> None:
    """E107 at the `+` that overflowed, as the binary BinOps had it."""
    terms = ["x"] * 100 + ["1e308"] * 3 + ["x"] * 100
    text = "requirement r: " + " + ".join(terms) + " >= 0\n"
    report = lint_text(text, path="s.stl")
    (d,) = [d for d in report.diagnostics if d.code == "E107"]
    end_of_second = len("requirement r: ") + len(" + ".join(terms[:102]))
    assert d.span.start == len("requirement r: ") and d.span.end == end_of_second


def test_chain_operands_keep_their_own_diagnostics() -> None:
    """Every operand is checked, in order: two unknown names far apart, two carets."""
    terms = ["df >= 0"] * 300
    terms[10], terms[290] = "dff >= 0", "wtg9.dwr >= 0"
    report = lint_text("requirement r: always (" + " and ".join(terms) + ")\n", path="s.stl",
                       signal_units={"df": "Hz"})
    assert [d.code for d in report.diagnostics] == ["E101", "E101"]
    assert report.diagnostics[0].span.col < report.diagnostics[1].span.col


def test_a_pattern_may_stand_in_a_long_top_level_and() -> None:
    terms = [f"min_up(wtg{i}.on, 0.1 s)" for i in range(1, 101)]
    core = lower_text("requirement r: " + " and ".join(terms), ts=0.02)
    assert len(core.requirements[0].formula.args) == 100  # type: ignore[union-attr]
    report = lint_text("requirement r: always (" + " and ".join(terms) + ")", path="s.stl")
    assert {d.code for d in report.diagnostics} == {"E151"}


@pytest.mark.parametrize("kind", ["and", "or", "sum", "mixed"])
def test_monitor_and_reference_agree_on_a_long_chain(kind: str) -> None:
    (req,) = lower_text(_spec(kind, 1000), ts=0.02).requirements
    ys = _signals(12)
    fast = robustness_signal(req.formula, ys)
    assert [float(v) for v in fast[:3]] == [reference.robustness(req.formula, ys, k) for k in range(3)]


@pytest.mark.parametrize("make", [
    lambda n: "not " * n + "df >= 1",  # genuinely deep
    lambda n: "df >= 0 and (" * n + "df >= 1" + ")" * n,  # right-nested: no flat chain
    lambda n: "df >= 0 -> " * n + "df >= 1",  # `->` nests to the right
    lambda n: "always (" * n + " and ".join(["df >= 1"] * 1000) + ")" * n,  # a flat chain, under deep nesting
])
def test_genuine_nesting_is_still_refused_cleanly(make) -> None:  # type: ignore[no-untyped-def]
    report = lint_text("requirement r: " + make(MAX_NESTING + 5) + "\n", path="deep.stl")
    (d,) = report.diagnostics
    assert d.code == "E001" and "nests too deeply" in d.message
    with pytest.raises(SpecError):
        parse_spec("requirement r: " + make(MAX_NESTING + 5))


def test_a_long_chain_under_ordinary_nesting_parses() -> None:
    """A flat chain is one level: under 150 levels of nesting, 5000 operands are fine."""
    text = "requirement r: " + "always (" * 150 + " or ".join(_and_terms(5000)) + ")" * 150
    core = lower_text(text, ts=0.02)
    f = core.requirements[0].formula
    for _ in range(150):
        assert isinstance(f, logic.Always)
        f = f.arg
    assert isinstance(f, logic.Or) and len(f.args) == 5000


@settings(max_examples=40, deadline=None)
@given(long_chains())
def test_round_trip_long_chains(f: ast.Formula) -> None:
    text = f"requirement r: {format_formula(f)}"
    (stmt,) = parse_spec(text).statements
    assert stmt.formula == f  # type: ignore[union-attr]
    assert format_formula(stmt.formula) == format_formula(f)  # type: ignore[union-attr]


def test_the_ast_helpers_give_the_parsers_form() -> None:
    a, b, c = (ast.Compare(ast.Ref(n), ">=", ast.Num(0.0)) for n in "abc")
    assert ast.chain("and", (a, b)) == ast.Binary("and", a, b)
    assert isinstance(ast.chain("or", (a,) * (N + 1)), ast.Binary)  # N operators
    long = ast.chain("or", (a,) * (N + 2))
    assert isinstance(long, ast.Chain) and long.args == (a,) * (N + 2)
    assert ast.chain("or", (long, c)) == ast.Chain("or", (a,) * (N + 2) + (c,))
    x = ast.Ref("x")
    s = ast.sum_chain((x,) * (N + 2), ("+", "-") * ((N + 1) // 2) + ("+",) * ((N + 1) % 2))
    assert isinstance(s, ast.Sum) and len(s.args) == N + 2
    with pytest.raises(ValueError):
        ast.sum_chain((x, x), ("*",))


def test_a_chain_past_the_old_limit_keeps_its_dominant_predicates_only() -> None:
    """Per-turbine limits on few signals: of `wtg1.dwr >= -a` for many a, an `and` keeps the
    tightest, an `or` the loosest; the robustness is that of every operand, bit for bit."""
    from stlc.dsl.lower.formula import PRUNED_CHAIN

    assert PRUNED_CHAIN == MAX_NESTING  # only chains no spec could hold before
    ys = _signals(12, 7)
    for op in ("and", "or"):
        terms = _and_terms(300, signals=7) + ["df >= 0"]
        (req,) = lower_text(f"requirement r: always ({f' {op} '.join(terms)})", ts=0.02).requirements
        inner = req.formula.arg  # type: ignore[attr-defined]
        assert len(inner.args) == 7 + 1  # one per wtgN.dwr, and df >= 0
        limits = [0.001 * (i + 1) for i in range(300) if i % 7 == 0]
        consts = [p.const for p in inner.args if p.terms[0][0] == "wtg1.dwr"]
        assert consts == [max(limits) if op == "or" else min(limits)]
        # the same operands in groups of at most PRUNED_CHAIN: nothing dropped, the same robustness
        grouped = f"{terms[0]} {op} ({f' {op} '.join(terms[1:151])}) {op} ({f' {op} '.join(terms[151:])})"
        (full,) = lower_text(f"requirement r: always ({grouped})", ts=0.02).requirements
        assert len(full.formula.arg.args) == len(terms)  # type: ignore[attr-defined]
        fast, slow = robustness_signal(req.formula, ys), robustness_signal(full.formula, ys)
        assert [v.hex() for v in fast.tolist()] == [v.hex() for v in slow.tolist()]
        assert reference.robustness(req.formula, ys, 3) == reference.robustness(full.formula, ys, 3)
    (short,) = lower_text("requirement r: " + " and ".join(_and_terms(PRUNED_CHAIN + 1, 7)), ts=0.02).requirements
    assert len(short.formula.args) == PRUNED_CHAIN + 1  # type: ignore[attr-defined]  # as before: nothing dropped


def test_dominance_keeps_zeros_of_two_signs_and_the_first_of_equals() -> None:
    from stlc.dsl.lower.formula import dominant

    def p(c: float) -> logic.Pred:
        return logic.Pred((("x", 1.0),), c)

    a, b, z, mz, q = p(1.0), p(2.0), p(0.0), p(-0.0), logic.Pred((("x", 1.0),), 1.0, (1,))
    assert dominant([b, a, p(1.0), q, b], take_min=True) == [a, q]
    assert dominant([b, a, q, p(2.0)], take_min=False) == [b, q]
    kept = dominant([z, mz, p(0.0)], take_min=True)
    assert [math.copysign(1.0, k.const) for k in kept] == [1.0, -1.0]  # type: ignore[union-attr]


def test_the_last_parse_is_handed_out_again() -> None:
    """A command asks for its spec's tree several times (report, lint, units): one parse."""
    text = _spec("and", 300)
    first = parse_spec(text, path="a.stl")
    assert parse_spec(text, path="a.stl") is first
    assert parse_spec(text, path="b.stl") is not first and parse_spec(text, path="b.stl").path == "b.stl"
    with pytest.raises(SpecError):
        parse_spec("requirement r: df >=")
    with pytest.raises(SpecError):  # an error is never remembered as a tree
        parse_spec("requirement r: df >=")
