"""logic/transform.py: the one bottom-up walk that rebuilds (map) or folds the core IR."""

from __future__ import annotations

import typing

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from stlc.dsl import LowerOptions, lower_collect
from stlc.logic.formula import (
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Historically,
    Input,
    Once,
    Or,
    Pattern,
    Pred,
    Release,
    Since,
    Trigger,
    Until,
    When,
    children,
)
from stlc.logic.transform import fold_bottom_up, map_bottom_up, with_children
from stlc.source import Severity
from tests.dsl.strategies import spec_files
from tests.monitor.strategies import formulas as core_formulas

P = Pred((("x", 1.0),), 0.5)
Q = Pred((("y", -1.0),), 1.0, (2,))


def every_kind() -> Formula:
    """One node of each of the IR's kinds."""
    leaves = And((P, Const(True), Input("u", 1, False)))
    timed = Or((Always(0, 2, leaves), Eventually(1, None, Q), Historically(0, 1, Q), Once(2, 3, P)))
    binary = And((Until(0, 3, P, Q), Release(1, 2, Q, P), Since(0, None, P, Q), Trigger(0, 1, Q, P)))
    return And((When(timed, binary, False, True, (True, False)), Pattern("min_up", "u", 3)))


def recursive_map(phi: Formula, fn: typing.Callable[[Formula], Formula]) -> Formula:
    """The plain recursive rebuild the iterative walk must agree with."""
    kids = tuple(recursive_map(c, fn) for c in children(phi))
    return fn(with_children(phi, kids) if kids else phi)


def bump(f: Formula) -> Formula:
    return Pred(f.terms, f.const + 1.0, f.lags, span=f.span) if isinstance(f, Pred) else f


with_whens = st.one_of(core_formulas, st.builds(lambda c, b: When(c, b), core_formulas, core_formulas))


def test_identity_map_returns_the_same_tree() -> None:
    phi = every_kind()
    out = map_bottom_up(phi, lambda f: f)
    assert out is phi
    assert out == phi


def test_every_node_kind_is_visited() -> None:
    seen: list[type] = []
    map_bottom_up(every_kind(), lambda f: seen.append(type(f)) or f)
    assert set(seen) == set(typing.get_args(Formula))


def test_children_are_mapped_before_their_parent() -> None:
    order: list[Formula] = []
    phi = Always(0, 1, And((P, Q)))
    map_bottom_up(phi, lambda f: order.append(f) or f)
    assert order.index(P) < order.index(And((P, Q))) < order.index(phi)
    assert order.index(Q) < order.index(And((P, Q)))


def test_rebuilt_nodes_keep_their_fields() -> None:
    phi = every_kind()
    out = map_bottom_up(phi, bump)
    assert out == recursive_map(phi, bump)
    when = out.args[0]
    assert isinstance(when, When) and (when.supported, when.vacuous, when.ref) == (False, True, (True, False))
    assert out.args[0].cond.args[1] == Eventually(1, None, Pred((("y", -1.0),), 2.0, (2,)))


def test_a_shared_subformula_is_mapped_once() -> None:
    shared = Always(0, 3, P)
    phi = Or((And((shared, Q)), Eventually(0, 2, shared)))
    calls: list[Formula] = []
    out = map_bottom_up(phi, lambda f: calls.append(f) or bump(f))
    assert len(calls) == 6  # P, shared, Q, the And, the Eventually, the Or: shared and P once
    assert out.args[0].args[0] is out.args[1].arg


def test_into_stops_the_walk() -> None:
    inner = When(P, Q)
    phi = And((P, inner))
    out = map_bottom_up(phi, bump, into=lambda f: not isinstance(f, When))
    assert out == And((bump(P), inner))
    assert out.args[1] is inner


def test_deep_nesting_needs_no_recursion() -> None:
    phi: Formula = P
    for _ in range(5000):
        phi = Always(0, 1, phi)
    assert fold_bottom_up(phi, lambda f, kids: 1 + max(kids, default=0)) == 5001
    out = map_bottom_up(phi, bump)
    while isinstance(out, Always):
        out = out.arg
    assert out == bump(P)


def test_fold_gives_each_node_its_childrens_values() -> None:
    size = fold_bottom_up(every_kind(), lambda f, kids: 1 + sum(kids))  # a shared node counts where it stands
    assert size == _count(every_kind())


def _count(phi: Formula) -> int:
    return 1 + sum(_count(c) for c in children(phi))


def test_with_children_refuses_a_leaf_given_children() -> None:
    with pytest.raises(ValueError):
        with_children(P, (Q,))


@settings(max_examples=60, deadline=None, derandomize=True)
@given(with_whens)
def test_map_agrees_with_the_recursive_rebuild(phi: Formula) -> None:
    assert map_bottom_up(phi, lambda f: f) is phi
    assert map_bottom_up(phi, bump) == recursive_map(phi, bump)


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.filter_too_much])
@given(spec_files)
def test_lowered_specs_map_to_themselves_and_back(spec) -> None:
    reqs, diags = lower_collect(spec, LowerOptions(ts=0.02))
    assume(reqs and not any(d.severity is Severity.ERROR for d in diags))
    for r in reqs:
        assert map_bottom_up(r.formula, lambda f: f) is r.formula

        def rename(to: str, f: Formula) -> Formula:
            return Pred(tuple((s + to if to else s[:-2], c) for s, c in f.terms), f.const, f.lags) \
                if isinstance(f, Pred) else f

        there = map_bottom_up(r.formula, lambda f: rename("@a", f))
        assert there == recursive_map(r.formula, lambda f: rename("@a", f))
        assert map_bottom_up(there, lambda f: rename("", f)) == r.formula
