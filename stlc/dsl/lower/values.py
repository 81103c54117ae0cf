"""The values an expression lowers to: `Lin` (affine terms, |e|, min/max trees, with a unit), the
unit `Target` its constants convert to, a param's `Quantity`; and a `Lin` as a core predicate."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from stlc import logic
from stlc.dsl import shapes
from stlc.source import Span


@dataclass(frozen=True)
class Quantity:
    """A constant in its base unit (s, Hz, MW, pu); dim None is a plain number."""

    value: float
    dim: str | None = None


@dataclass
class Lin:
    """sum(coefs[s, d] * s(k + d)) + const + sum(c * |inner|) + shape while lowering one side of
    a comparison; `shape` is a min/max tree over affine `Lin` leaves (stlc.dsl.shapes)."""

    coefs: dict[tuple[str, int], float] = field(default_factory=dict)
    const: float = 0.0
    dim: str | None = None  # dimension of the constant part
    absolutes: list[tuple[float, "Lin"]] = field(default_factory=list)
    shape: "shapes.Node[Lin] | None" = None
    # terms whose coefficient carried a droop's unit (`-20 pu/Hz * df`): already in the target's unit
    converted: frozenset[tuple[str, int]] = frozenset()

    @property
    def finite(self) -> bool:
        return (math.isfinite(self.const) and all(math.isfinite(c) for c in self.coefs.values())
                and all(math.isfinite(c) and inner.finite for c, inner in self.absolutes)
                and (self.shape is None or _shape_finite(self.shape)))

    @property
    def constant(self) -> bool:
        return not self.coefs and not self.absolutes and self.shape is None

    @property
    def affine(self) -> bool:
        return not self.absolutes and self.shape is None

    def scaled(self, k: float) -> "Lin":
        return Lin({s: k * c for s, c in self.coefs.items()}, k * self.const, self.dim,
                    [(k * c, inner) for c, inner in self.absolutes],
                    None if self.shape is None else shapes.scale(self.shape, k), self.converted)

    def plus(self, other: "Lin") -> "Lin":
        coefs = dict(self.coefs)
        for s, c in other.coefs.items():
            coefs[s] = coefs.get(s, 0.0) + c
        shape = self.shape if other.shape is None else (
            other.shape if self.shape is None else shapes.add(self.shape, other.shape))
        return Lin(coefs, self.const + other.const, self.dim or other.dim, self.absolutes + other.absolutes, shape,
                    self.converted | other.converted)

    def add_in_place(self, other: "Lin") -> bool:
        """`self = self.plus(other)` without copying self (a long sum, stlc.dsl.chains, would copy
        its terms at every `+`): the same additions in the same order, so the same floats. Whether
        the result is finite, given that self and other were (only what other touched can overflow)."""
        coefs = self.coefs
        finite = True
        for s, c in other.coefs.items():
            coefs[s] = v = coefs.get(s, 0.0) + c
            finite = finite and math.isfinite(v)
        self.const = self.const + other.const
        self.dim = self.dim or other.dim
        self.absolutes = self.absolutes + other.absolutes
        if other.shape is not None:
            self.shape = other.shape if self.shape is None else shapes.add(self.shape, other.shape)
        self.converted = self.converted | other.converted
        return finite and math.isfinite(self.const) and (self.shape is None or _shape_finite(self.shape))

    def node(self) -> "shapes.Node[Lin]":
        """The whole value as one min/max tree: absolute values as max(e, -e), the affine part
        added to every leaf."""
        out: shapes.Node[Lin] = Lin(dict(self.coefs), self.const, self.dim)
        for c, inner in self.absolutes:
            inner_node = inner.node()
            out = shapes.add(out, shapes.scale(shapes.lattice("max", [inner_node, shapes.scale(inner_node, -1.0)]), c))
        if self.shape is not None:
            out = shapes.add(out, self.shape)
        return out


def _shape_finite(node: "shapes.Node[Lin]") -> bool:
    if isinstance(node, shapes.Alt):
        return all(_shape_finite(f) for f in node.forms)
    if isinstance(node, shapes.Lattice):
        return all(_shape_finite(a) for a in node.args)
    return node.finite


@dataclass(frozen=True)
class Target:
    """The signal whose unit a predicate's constants convert to."""

    signal: str
    unit: str
    scale: float
    dim: str | None
    slope: bool = False  # the factor of a product with the time term t: a rate of the signal's unit
    base: float | None = None  # MW per pu of the signal (a power in pu), for MW/kW limits


PENDING = "per "  # a droop's number converted to the target's unit per the signal it must multiply


def core_pred(coefs: Mapping[tuple[str, int], float], scale: float, const: float, span: Span) -> logic.Pred:
    """scale * sum(coefs[s, d] * s(k + d)) + const >= 0 as a core predicate (lags () when all 0).

    A term that cancelled (coefficient 0) reads no sample, so its lag is dropped:
    `df(-1 s) - df(-1 s)` lowers as `df - df` does.
    """
    terms: dict[tuple[str, int], float] = {}
    for (s, d), c in coefs.items():
        key = (s, d if c != 0.0 else 0)
        terms[key] = terms.get(key, 0.0) + scale * c
    return logic.Pred(tuple((s, c) for (s, _), c in terms.items()), const, tuple(d for _, d in terms), span=span)
