"""Long flat chains: `a and b and ...`, `a or b or ...` and `a + b - c ...` with more than
FLAT_CHAIN operators, found in the parse tree and stored as one flat node each.

The LALR parser builds a chain as a left-deep tree, one level per operator, and every later walk
(fmt, lint, the lowering) would recurse once per level: a generated spec with one term per
turbine of a large farm overflowed the stack, so it was refused as nesting too deeply. Here the
left spine of such a chain becomes one `flat_and` / `flat_or` / `flat_sum` node before the
nesting is counted (a flat chain is one level, its terms one deeper) and before the tree is
turned into the AST (`ast.Chain`, `ast.Sum`). A chain of at most FLAT_CHAIN operators keeps
the binary form it always had, so the AST of every spec that parsed before is unchanged.
Parentheses around the left operand do not end a spine, as they never changed the binary AST
(`(a and b) and c` is `a and b and c`). docs/language.md ("Long chains") states the rule.
"""

from __future__ import annotations

from typing import Any

from lark import Tree

# A run of more than FLAT_CHAIN operators of one family is stored flat. Small enough that a long
# chain under real nesting stays far from the nesting limit (MAX_NESTING counts a binary chain's
# operators one level each), large enough that hand-written specs keep their binary AST.
from stlc.dsl.ast import FLAT_CHAIN

# Parse-tree rule -> the family whose operators chain with it (stl.lark: `+` and `-` are one level).
_FAMILY = {"and_": "and", "or_": "or", "add": "sum", "sub": "sum"}
_FLAT = {"and": "flat_and", "or": "flat_or", "sum": "flat_sum"}


def _spine(head: Tree) -> list[Tree]:  # type: ignore[type-arg]
    """The chain's operator nodes from the head (the last operator) down its left operands."""
    family = _FAMILY[head.data]
    spine = [head]
    node = head.children[0]
    while isinstance(node, Tree) and _FAMILY.get(node.data) == family:
        spine.append(node)
        node = node.children[0]
    return spine


def _flatten(spine: list[Tree]) -> Tree:  # type: ignore[type-arg]
    """One node for the spine: its operands left to right; a sum's also carries each operator
    and each partial sum's meta (the span a binary `+` had, for the carets of E105/E107/E110)."""
    head = spine[0]
    family = _FAMILY[head.data]
    ordered = spine[::-1]  # the first operator first
    operands: list[Any] = [ordered[0].children[0]] + [node.children[-1] for node in ordered]
    if family == "sum":
        steps = tuple(("+" if node.data == "add" else "-", node.meta) for node in ordered)
        return Tree(_FLAT[family], [steps, *operands], meta=head.meta)
    return Tree(_FLAT[family], operands, meta=head.meta)


def flatten_chains(tree: Tree) -> Tree:  # type: ignore[type-arg]
    """The parse tree with every chain of more than FLAT_CHAIN operators made one flat node.
    Iterative, in place: a chain of 10^5 operators is as deep a tree as a recursive walk can't take."""
    stack = [tree]
    while stack:
        node = stack.pop()
        children = node.children
        for i, child in enumerate(children):
            if not isinstance(child, Tree):
                continue
            if child.data in _FAMILY:
                spine = _spine(child)
                if len(spine) > FLAT_CHAIN:
                    child = children[i] = _flatten(spine)
            stack.append(child)
    return tree
