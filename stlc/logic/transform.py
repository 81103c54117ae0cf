"""Walks over the core IR children first: a formula rebuilt node by node (`map_bottom_up`), or
folded into a value (`fold_bottom_up`).

One walk for every pass that needs it, iterative because a lowered formula may nest hundreds
deep (past Python's recursion limit), and with each shared subformula visited once (a spec
that names one window in several places lowers to one node, kept shared).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from stlc.logic.formula import (
    Always,
    And,
    Eventually,
    Formula,
    Historically,
    Once,
    Or,
    Release,
    Since,
    Trigger,
    Until,
    When,
    children,
)

T = TypeVar("T")


def _everywhere(f: Formula) -> bool:
    return True


def fold_bottom_up(phi: Formula, node: Callable[[Formula, tuple[T, ...]], T], *,
                   into: Callable[[Formula], bool] = _everywhere) -> T:
    """node(f, the values of f's children) for every subformula f, children first; the value of phi.

    `into(f)` False: the walk does not enter f, which is then folded as a leaf (no values).

    Examples
    --------
    >>> from stlc.logic.formula import Const, Always
    >>> fold_bottom_up(Always(0, 2, Always(1, 3, Const(True))), lambda f, kids: 1 + max(kids, default=0))
    3
    """
    memo: dict[int, T] = {}
    stack: list[tuple[Formula, bool]] = [(phi, False)]
    while stack:
        f, ready = stack.pop()
        if id(f) in memo:
            continue
        kids = children(f) if into(f) else ()
        if not ready:
            stack.append((f, True))
            stack.extend((c, False) for c in kids if id(c) not in memo)
            continue
        memo[id(f)] = node(f, tuple(memo[id(c)] for c in kids))
    return memo[id(phi)]


def map_bottom_up(phi: Formula, fn: Callable[[Formula], Formula], *,
                  into: Callable[[Formula], bool] = _everywhere) -> Formula:
    """phi rebuilt children first: each node with its children already mapped, then passed to fn.

    fn sees a node whose children are the mapped ones (the node itself where none changed), so
    the identity map returns phi, node for node. `into(f)` False: f is not entered, and fn gets
    it as it is.

    Examples
    --------
    >>> from stlc.logic.formula import Pred, Always
    >>> up = lambda f: Pred(f.terms, f.const + 1) if isinstance(f, Pred) else f
    >>> map_bottom_up(Always(0, 2, Pred((("df", 1.0),), 0.5)), up)
    Always(lo=0, hi=2, arg=Pred(terms=(('df', 1.0),), const=1.5, lags=()))
    """
    def node(f: Formula, kids: tuple[Formula, ...]) -> Formula:
        return fn(with_children(f, kids) if kids else f)

    return fold_bottom_up(phi, node, into=into)


def with_children(f: Formula, kids: tuple[Formula, ...]) -> Formula:
    """f with its children replaced by kids, in the order `children` gives them (f itself when
    they are the same objects); every other field, the span included, kept."""
    if all(a is b for a, b in zip(kids, children(f), strict=True)):
        return f
    if isinstance(f, (And, Or)):
        return type(f)(kids, span=f.span)
    if isinstance(f, (Always, Eventually, Historically, Once)):
        return type(f)(f.lo, f.hi, kids[0], span=f.span)
    if isinstance(f, (Until, Release, Since, Trigger)):
        return type(f)(f.lo, f.hi, kids[0], kids[1], span=f.span)
    if isinstance(f, When):
        return When(kids[0], kids[1], f.supported, f.vacuous, f.ref, span=f.span)
    raise TypeError(f"not a formula with children: {f!r}")
