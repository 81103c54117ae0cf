"""The nesting limit: every construct at MAX_NESTING parses and goes through every later walk
(lowering, fmt, the monitor); one level more is a clean E001 with a caret, never a RecursionError."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from stlc.dsl import lower_text, parse_spec
from stlc.dsl.check import lint_text
from stlc.dsl.parse_errors import MAX_NESTING
from stlc.dsl.printer import format_spec
from stlc.errors import SpecError
from stlc.monitor import evaluate

CONSTRUCTS: dict[str, Callable[[int], str]] = {
    "always": lambda n: "always[0, 0.02] " * n + "df >= -1",
    "until": lambda n: "df >= -1 until[0, 0.02] " * n + "df >= -1",
    "not": lambda n: "not " * n + "df >= 1",
    "neg": lambda n: "-" * n + "df >= -1",
    # a flat run of `and` or `+` has no such limit (tests/dsl/test_chains.py); nested, they do
    "and": lambda n: "df >= -1 and (" * n + "df >= -1" + ")" * n,
    "implies": lambda n: " -> ".join(["df >= -1"] * n),
    "sum": lambda n: "df + (" * n + "df" + ")" * n + " >= -1000",
    "product": lambda n: "df" + " * 1" * n + " >= -1",
}


def _parses(text: str) -> bool:
    try:
        parse_spec(text)
    except SpecError:
        return False
    return True


def _deepest(make: Callable[[int], str]) -> int:
    """The largest n whose spec the limit lets through (bisection: the limit is on tree depth)."""
    lo, hi = MAX_NESTING - 20, MAX_NESTING + 5
    while lo < hi:
        mid = (lo + hi + 1) // 2
        lo, hi = (mid, hi) if _parses("requirement a: " + make(mid)) else (lo, mid - 1)
    return lo


@pytest.mark.parametrize("name", sorted(CONSTRUCTS))
def test_at_the_limit_every_walk_works_and_past_it_is_a_clean_error(name: str) -> None:
    make = CONSTRUCTS[name]
    n = _deepest(make)
    assert MAX_NESTING - 10 <= n <= MAX_NESTING  # the limit counts operators, not some multiple of them
    text = "requirement a: " + make(n) + "\n"
    spec = parse_spec(text)
    assert parse_spec(format_spec(spec)) is not None  # fmt prints it, and what it prints parses
    core = lower_text(text, ts=0.02)
    t = np.arange(5) * 0.02
    evaluate(core, {"df": np.zeros_like(t)}, ts=0.02, t0=0.0)
    report = lint_text("requirement a: " + make(n + 1) + "\n", path="deep.stl")
    (d,) = report.diagnostics
    assert d.code == "E001" and "nests too deeply" in d.message and d.span.line == 1 and d.span.col > 1
    assert "split the formula" in " ".join(d.notes)
    assert "^" in d.render(report.source)


def test_parentheses_do_not_count_as_nesting() -> None:
    """A parenthesis is no node of the tree: 5000 of them parse, lower and print."""
    text = "requirement a: " + "(" * 5000 + "df >= -1" + ")" * 5000 + "\n"
    assert format_spec(parse_spec(text)) == "requirement a: df >= -1\n"
    lower_text(text, ts=0.02)
