"""Piecewise-affine values as min/max trees over affine leaves: `min`, `max`, `clamp`,
`deadband` and `pwl` in predicates, lowered to And/Or of affine predicates.

A predicate `e >= 0` whose `e` is built from affine terms with `+`, scaling, `min` and `max`
has the robustness of e itself. Addition and positive scaling distribute over min and max
(min(a, b) + c = min(a + c, b + c); a negative scale swaps them), so e can always be written
as a tree of `min`/`max` nodes over affine leaves, exactly; then `e >= 0` is the same tree of
And (min) and Or (max) over the leaves' predicates, with identical robustness. The encoder
spends no binary on an And and (n - 1) on an Or of n arguments in positive position
(encode/stl/), so the tree's Or nodes are its cost.

A continuous piecewise-linear function of one argument (`pwl`) is a max of mins of its pieces
(Ovchinnikov's lattice form, exact for any continuous pwl of a scalar; its dual, a min of
maxes, is the same applied to -f). Either form is kept (`Alt`) until the predicate's sign is
known; the cheaper is then taken. A convex f in `P >= f(x)` becomes a pure And: no binaries.

Everything here is pure and generic in the leaf type: a leaf needs `plus` and `scaled`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Generic, Protocol, TypeAlias, TypeVar


class AffineLike(Protocol):
    def plus(self, other: "AffineLike") -> "AffineLike": ...

    def scaled(self, k: float) -> "AffineLike": ...


L = TypeVar("L")

MAX_LEAVES = 4096  # a sum of several shapes multiplies their leaves; past this the lowering refuses


@dataclass(frozen=True)
class Lattice(Generic[L]):
    """min (op "min") or max (op "max") of its arguments."""

    op: str
    args: tuple["Node[L]", ...]


@dataclass(frozen=True)
class Alt(Generic[L]):
    """The same value written in several ways (a pwl's max-min and min-max forms)."""

    forms: tuple["Node[L]", ...]


Node: TypeAlias = "L | Lattice[L] | Alt[L]"


def _flip(op: str) -> str:
    return "max" if op == "min" else "min"


def lattice(op: str, args: Sequence[Node[L]]) -> Node[L]:
    """min/max of args, nested nodes of the same op flattened; one argument is itself."""
    flat: list[Node[L]] = []
    for a in args:
        flat.extend(a.args if isinstance(a, Lattice) and a.op == op else (a,))
    return flat[0] if len(flat) == 1 else Lattice(op, tuple(flat))


def scale(node: Node[L], k: float) -> Node[L]:
    if isinstance(node, Lattice):
        return Lattice(_flip(node.op) if k < 0 else node.op, tuple(scale(a, k) for a in node.args))
    if isinstance(node, Alt):
        return Alt(tuple(scale(f, k) for f in node.forms))
    return node.scaled(k)  # type: ignore[attr-defined,no-any-return]


def add(a: Node[L], b: Node[L]) -> Node[L]:
    """a + b, distributed down to the leaves (exact: + distributes over min and max)."""
    if isinstance(a, Alt):
        return Alt(tuple(add(f, b) for f in a.forms))
    if isinstance(b, Alt):
        return Alt(tuple(add(a, f) for f in b.forms))
    if isinstance(a, Lattice):
        return Lattice(a.op, tuple(add(x, b) for x in a.args))
    if isinstance(b, Lattice):
        return Lattice(b.op, tuple(add(a, y) for y in b.args))
    return a.plus(b)  # type: ignore[attr-defined,no-any-return]


def leaves(node: Node[L]) -> int:
    """Leaves of the cheapest form (what the predicate will have)."""
    if isinstance(node, Alt):
        return min(leaves(f) for f in node.forms)
    if isinstance(node, Lattice):
        return sum(leaves(a) for a in node.args)
    return 1


def size(node: Node[L]) -> int:
    """Leaves of every form: the work of building the node."""
    if isinstance(node, Alt):
        return sum(size(f) for f in node.forms)
    if isinstance(node, Lattice):
        return sum(size(a) for a in node.args)
    return 1


def cost(node: Node[L]) -> tuple[int, int]:
    """(binaries, leaves) of `node >= 0` in positive position, cheapest forms chosen:
    an Or (max) of n arguments takes n - 1 binaries, an And (min) none."""
    if isinstance(node, Alt):
        return min(cost(f) for f in node.forms)
    if isinstance(node, Lattice):
        parts = [cost(a) for a in node.args]
        own = len(node.args) - 1 if node.op == "max" else 0
        return own + sum(p[0] for p in parts), sum(p[1] for p in parts)
    return 0, 1


def cheapest(node: Node[L]) -> Node[L]:
    """The node with every Alt replaced by its cheapest form."""
    if isinstance(node, Alt):
        return cheapest(min(node.forms, key=cost))
    if isinstance(node, Lattice):
        return Lattice(node.op, tuple(cheapest(a) for a in node.args))
    return node


# ---- pwl -----------------------------------------------------------------------------------

Line = tuple[float, float]  # (slope, intercept)


def pwl_lines(xs: Sequence[float], ys: Sequence[float]) -> tuple[list[Line], list[tuple[float, float]]]:
    """The pieces of the pwl through (xs, ys) and their regions; the first and the last
    segment go on beyond the end breakpoints (a flat end segment saturates), and collinear
    neighbours are merged (a breakpoint on a straight line adds no piece)."""
    lines: list[Line] = []
    regions: list[tuple[float, float]] = []
    for i in range(len(xs) - 1):
        s = (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])
        lines.append((s, ys[i] - s * xs[i]))
        regions.append((xs[i], xs[i + 1]))
    regions[0] = (-math.inf, regions[0][1])
    regions[-1] = (regions[-1][0], math.inf)
    merged_l, merged_r = [lines[0]], [regions[0]]
    for ln, rg in zip(lines[1:], regions[1:]):
        s0, s1 = merged_l[-1][0], ln[0]
        if abs(s1 - s0) <= 1e-12 * (abs(s0) + abs(s1)):  # the same line goes on
            merged_r[-1] = (merged_r[-1][0], rg[1])
            continue
        merged_l.append(ln)
        merged_r.append(rg)
    return merged_l, merged_r


def _above(a: Line, b: Line, region: tuple[float, float], tol: float) -> bool:
    """Whether line a >= line b on the whole region (within tol at its finite ends)."""
    ds, dc = a[0] - b[0], a[1] - b[1]
    lo, hi = region
    for x in (lo, hi):
        if math.isfinite(x) and ds * x + dc < -tol:
            return False
    if lo == -math.inf and ds > 0:  # a - b falls without bound to the left
        return False
    if hi == math.inf and ds < 0:
        return False
    return True


def _minimal(sets: list[frozenset[int]]) -> list[frozenset[int]]:
    """Drop repeated sets and supersets: in a max of mins, a min over more terms never wins."""
    uniq = sorted(set(sets), key=lambda s: (len(s), sorted(s)))
    out: list[frozenset[int]] = []
    for s in uniq:
        if not any(t <= s for t in out):
            out.append(s)
    return out


def _factor(sets: list[frozenset[int]], leaf: Callable[[int], Node[L]], inner: str, outer: str) -> Node[L]:
    """outer over sets of inner over members, with members common to several sets taken out
    (min(c, a) max min(c, b) = min(c, max(a, b))): fewer leaves, fewer binaries."""
    sets = _minimal(sets)
    if len(sets) == 1:
        return lattice(inner, [leaf(j) for j in sorted(sets[0])])
    common = frozenset.intersection(*sets)
    if common:
        rest = _factor([s - common for s in sets], leaf, inner, outer)
        return lattice(inner, [*(leaf(j) for j in sorted(common)), rest])
    counts: dict[int, int] = {}
    for s in sets:
        for j in s:
            counts[j] = counts.get(j, 0) + 1
    best = max(sorted(counts), key=lambda j: counts[j])
    if counts[best] == 1:
        return lattice(outer, [lattice(inner, [leaf(j) for j in sorted(s)]) for s in sets])
    with_ = [s for s in sets if best in s]
    without = [s for s in sets if best not in s]
    group = _factor(with_, leaf, inner, outer)
    return lattice(outer, [group, _factor(without, leaf, inner, outer)])


def _max_min_sets(lines: list[Line], regions: list[tuple[float, float]], tol: float) -> list[frozenset[int]]:
    """Ovchinnikov: f = max_i min_{j in S_i} l_j with S_i = {j : l_j >= l_i on region i}."""
    return [frozenset(j for j, lj in enumerate(lines) if j == i or _above(lj, li, regions[i], tol))
            for i, li in enumerate(lines)]


def pwl_node(xs: Sequence[float], ys: Sequence[float], piece: Callable[[float, float], L]) -> Node[L]:
    """The pwl through (xs, ys) (xs strictly increasing, end segments extended) as a tree
    over `piece(slope, intercept)` leaves: both lattice forms, or the one form of a convex or
    concave curve (a max, or a min, of its pieces)."""
    lines, regions = pwl_lines(xs, ys)
    if len(lines) == 1:
        return piece(*lines[0])
    tol = 1e-9 * (1.0 + max(abs(y) for y in ys))
    slopes = [s for s, _ in lines]
    if all(b >= a for a, b in zip(slopes, slopes[1:])):  # convex: every piece is below f
        return lattice("max", [piece(*ln) for ln in lines])
    if all(b <= a for a, b in zip(slopes, slopes[1:])):  # concave
        return lattice("min", [piece(*ln) for ln in lines])
    leaf = lambda j: piece(*lines[j])  # noqa: E731
    max_min = _factor(_max_min_sets(lines, regions, tol), leaf, "min", "max")
    negated = [(-s, -c) for s, c in lines]
    # min-max of f: the max-min form of -f, negated (the leaves are f's own pieces)
    min_max = _factor(_max_min_sets(negated, regions, tol), leaf, "max", "min")
    return Alt((max_min, min_max))


def evaluate(node: Node[L], value: Callable[[L], float]) -> float:
    """The value of a tree whose leaves `value` evaluates (for tests and constant folding)."""
    if isinstance(node, Alt):
        return evaluate(node.forms[0], value)
    if isinstance(node, Lattice):
        vals = [evaluate(a, value) for a in node.args]
        return min(vals) if node.op == "min" else max(vals)
    return value(node)


def pwl_value(xs: Sequence[float], ys: Sequence[float], x: float) -> float:
    """f(x) by interpolation, the end segments extended: the definition the lattice forms are
    tested against."""
    i = 0
    while i < len(xs) - 2 and x > xs[i + 1]:
        i += 1
    return float(ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i]))
