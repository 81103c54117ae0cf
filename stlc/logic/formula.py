"""Discrete-time STL in negation normal form (NNF) with integer step intervals.

Semantics (docs/semantics.md is the full statement), on a trace y(0..N-1):

* ``Pred(terms, const, lags)``: rho(k) = sum(c_i * y_{s_i}(clip(k + d_i, 0, N-1))) + const over
  the terms (s_i, c_i) and their lags d_i (``lags`` is parallel to ``terms``; empty means every
  lag is 0, and all-zero lags are stored as ``()``, so ``Pred(terms, const)`` is the plain,
  unshifted predicate). A negative lag reads the past; before the first sample the first
  value holds, after the last sample the last one (the clipping of windows). Holds iff rho >= 0.
* ``Const(True)`` is +inf, ``Const(False)`` is -inf.
* ``Input(name, lag, value)``: a Boolean input of the plant (a schedule's ``wtg1.on``) read at
  clip(k + lag, 0, N-1); +inf when it equals ``value`` (on for True, off for False), else -inf.
  A hard Boolean fact: it never sets the size of a robustness, only its sign.
* ``Pattern(kind, input, n)``: a rule on a whole Boolean schedule (minimum up or down time,
  at most n start-ups, off for good once off), +inf at every k when it holds, else -inf;
  ``stlc.logic.patterns`` states each rule.
* ``And``/``Or``: min/max over the arguments.
* Future windows ``[lo, hi]`` at k cover k+lo .. min(k+hi, N-1); ``hi=None`` means "to the
  end of the trace". Past windows cover max(k-hi, 0) .. k-lo; ``hi=None`` means "from 0".
* ``Always``/``Historically``: min over the window (+inf if empty);
  ``Eventually``/``Once``: max over the window (-inf if empty).
* ``Until(lo, hi, left, right)``: max over k' in the window of
  min(rho_right(k'), min(rho_left(j) for j in k..k')).
* ``Release`` is the dual of ``Until``: min over k' of max(rho_right(k'), max(rho_left(j), j in k..k')),
  so that rho(not (a U b)) = rho((not a) R (not b)).
* ``Since`` / ``Trigger`` are the past mirror images of ``Until`` / ``Release`` (j in k'..k).

Nodes are frozen and hashable; the span (where in the spec the node came from) is carried
along but ignored by equality, so the encoder can memoise on (formula, k).
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

from stlc.source import Span


class _HashOnce:
    """A slot for a node's hash, outside the dataclass fields (so never pickled: a str hash differs
    between processes): the generated __hash__ walks the whole subtree, and the monitor's and the
    encoder's sets and dicts of subformulas hashed every node again per lookup (a 5,000-operand
    chain: 4.6 M hash calls, 15 of 21 s of its monitor, profiled). _cache_hashes below."""

    __slots__ = ("_hash",)
    _hash: int


@dataclass(frozen=True, slots=True)
class _Node(_HashOnce):
    span: Span | None = field(default=None, compare=False, repr=False, kw_only=True)


@dataclass(frozen=True, slots=True)
class Pred(_Node):
    """Affine predicate sum(c_i * y_i(k + d_i)) + const >= 0 (strict and non-strict share it).

    ``lags[i]`` is the shift d_i of term i in samples (the module docstring says how it is
    clipped); ``()`` means all 0. Equality and hash include the lags.
    """

    terms: tuple[tuple[str, float], ...]
    const: float
    lags: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if not all(math.isfinite(c) for _, c in self.terms) or not math.isfinite(self.const):
            raise ValueError("predicate coefficients must be finite")
        if self.lags:
            if len(self.lags) != len(self.terms):
                raise ValueError(f"lags {self.lags!r} must be one per term ({len(self.terms)} terms)")
            # plain ints (numpy's too; a float is a TypeError), and one spelling of "unshifted"
            # so that equal predicates compare and hash equal
            lags = tuple(operator.index(d) for d in self.lags)
            object.__setattr__(self, "lags", lags if any(lags) else ())

    @property
    def shifted_terms(self) -> tuple[tuple[str, float, int], ...]:
        """(signal, coefficient, lag) of every term; lag 0 when unshifted."""
        lags = self.lags or (0,) * len(self.terms)
        return tuple((s, c, d) for (s, c), d in zip(self.terms, lags))


@dataclass(frozen=True, slots=True)
class Const(_Node):
    value: bool


@dataclass(frozen=True, slots=True)
class Input(_Node):
    """A Boolean input (`wtg1.on`) at lag samples: holds iff it is on (value) / off (not value).

    Robustness +inf when it holds and -inf when not: the input is a schedule's 0/1 decision,
    with no distance to a threshold to measure. On a trace, the input's channel is on where
    its value is >= 0.5.
    """

    name: str
    lag: int = 0
    value: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "lag", operator.index(self.lag))


PATTERN_KINDS = ("min_up", "min_down", "max_starts", "stays_off_after")


@dataclass(frozen=True, slots=True)
class Pattern(_Node):
    """A rule on one Boolean input's whole schedule (stlc.logic.patterns has the definitions).

    ``n`` is the duration in samples (min_up, min_down), the count (max_starts), or None
    (stays_off_after). Its robustness is the same at every k: +inf when the rule holds on
    the trace, -inf when not.
    """

    kind: str
    input: str
    n: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in PATTERN_KINDS:
            raise ValueError(f"unknown pattern {self.kind!r}")
        if (self.n is None) != (self.kind == "stays_off_after") or (self.n is not None and self.n < 0):
            raise ValueError(f"bad argument {self.n!r} for pattern {self.kind}")


@dataclass(frozen=True, slots=True)
class And(_Node):
    args: tuple["Formula", ...]


@dataclass(frozen=True, slots=True)
class Or(_Node):
    args: tuple["Formula", ...]


@dataclass(frozen=True, slots=True)
class _Unary(_Node):
    lo: int
    hi: int | None
    arg: "Formula"

    def __post_init__(self) -> None:
        if self.lo < 0 or (self.hi is not None and self.hi < self.lo):
            raise ValueError(f"bad interval [{self.lo}, {self.hi}]")


@dataclass(frozen=True, slots=True)
class _Binary(_Node):
    lo: int
    hi: int | None
    left: "Formula"
    right: "Formula"

    def __post_init__(self) -> None:
        if self.lo < 0 or (self.hi is not None and self.hi < self.lo):
            raise ValueError(f"bad interval [{self.lo}, {self.hi}]")


@dataclass(frozen=True, slots=True)
class Always(_Unary):
    pass


@dataclass(frozen=True, slots=True)
class Eventually(_Unary):
    pass


@dataclass(frozen=True, slots=True)
class Historically(_Unary):
    pass


@dataclass(frozen=True, slots=True)
class Once(_Unary):
    pass


@dataclass(frozen=True, slots=True)
class Until(_Binary):
    pass


@dataclass(frozen=True, slots=True)
class Release(_Binary):
    pass


@dataclass(frozen=True, slots=True)
class Since(_Binary):
    pass


@dataclass(frozen=True, slots=True)
class Trigger(_Binary):
    pass


@dataclass(frozen=True, slots=True)
class When(_Node):
    """An event trigger (docs/semantics.md, "Event triggers"): ``body`` at the trigger tau(k).

    tau(k) is the first j >= k at which ``cond`` holds (rho >= 0): on the trace itself when
    ``supported``, else on the unsupported trajectory, whose truth values of ``cond`` per
    sample are ``ref`` (bound before solving, stlc.monitor.when.bind_reference; None: the
    trace's own). A supported trigger that never comes falls back to the unsupported one. With
    no trigger the value is +inf when ``vacuous`` (`when`), -inf otherwise (its negation).
    """

    cond: "Formula"
    body: "Formula"
    supported: bool = True
    vacuous: bool = True
    ref: tuple[bool, ...] | None = None


Formula = (Pred | Const | Input | Pattern | And | Or | Always | Eventually | Historically | Once | Until | Release | Since
           | Trigger | When)

FUTURE = (Always, Eventually, Until, Release)
PAST = (Historically, Once, Since, Trigger)


@dataclass(frozen=True, slots=True)
class Requirement:
    """A named top-level formula; it must hold at k = 0."""

    name: str
    formula: Formula
    span: Span | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True, slots=True)
class CoreSpec:
    """A lowered spec: every requirement must hold. ``ts`` is the step the intervals count in."""

    requirements: tuple[Requirement, ...]
    ts: float
    path: str = "<string>"

    def requirement(self, name: str) -> Requirement:
        for req in self.requirements:
            if req.name == name:
                return req
        raise KeyError(name)


def children(phi: Formula) -> tuple[Formula, ...]:
    match phi:
        case Pred() | Const() | Input() | Pattern():
            return ()
        case And(args) | Or(args):
            return args
        case Always(_, _, arg) | Eventually(_, _, arg) | Historically(_, _, arg) | Once(_, _, arg):
            return (arg,)
        case Until(_, _, l, r) | Release(_, _, l, r) | Since(_, _, l, r) | Trigger(_, _, l, r):
            return (l, r)
        case When(cond, body):
            return (cond, body)
    raise TypeError(f"not a formula: {phi!r}")


def subformulas(phi: Formula) -> Iterator[Formula]:
    """Every distinct subformula, children before parents (post-order, deduplicated)."""
    seen: set[Formula] = set()
    stack: list[tuple[Formula, bool]] = [(phi, False)]
    while stack:
        node, expanded = stack.pop()
        if node in seen:
            continue
        if expanded:
            seen.add(node)
            yield node
        else:
            stack.append((node, True))
            stack.extend((c, False) for c in reversed(children(node)) if c not in seen)


# The time term: a predicate term named TIME reads k, the index of the sample it is evaluated at
# (the spec language's `t`, in seconds, is TIME with its coefficient scaled by ts). It is known
# at every step, so no trace or plant supplies it: the monitor adds the column, the encoder adds
# c * k to the constant of each row. No spec or plant name can be spelled "@t".
TIME = "@t"


def signals_of(phi: Formula) -> set[str]:
    """The signals phi reads from a trace or a plant (the time term is not one)."""
    return {name for f in subformulas(phi) if isinstance(f, Pred) for name, _ in f.terms if name != TIME}


def uses_time(phi: Formula) -> bool:
    """Whether a predicate of phi has a time term."""
    return any(name == TIME for f in subformulas(phi) if isinstance(f, Pred) for name, _ in f.terms)


def reads(phi: Formula) -> set[str]:
    """Every name phi reads from a trace: its predicates' signals and its Boolean inputs."""
    return signals_of(phi) | inputs_of(phi)


def inputs_of(phi: Formula) -> set[str]:
    """The Boolean inputs phi reads (`Input` atoms and patterns)."""
    return {f.name if isinstance(f, Input) else f.input for f in subformulas(phi) if isinstance(f, (Input, Pattern))}


def negate(phi: Formula) -> Formula:
    """The NNF of not-phi; robustness is exactly negated."""
    sp = phi.span
    match phi:
        case Pred(terms, const, lags):
            return Pred(tuple((s, -c) for s, c in terms), -const, lags, span=sp)
        case Const(v):
            return Const(not v, span=sp)
        case Input(name, lag, value):
            return Input(name, lag, not value, span=sp)
        case Pattern():
            raise ValueError(f"a pattern ({phi.kind}) has no negation: it is a whole requirement")
        case And(args):
            return Or(tuple(negate(a) for a in args), span=sp)
        case Or(args):
            return And(tuple(negate(a) for a in args), span=sp)
        case Always(lo, hi, a):
            return Eventually(lo, hi, negate(a), span=sp)
        case Eventually(lo, hi, a):
            return Always(lo, hi, negate(a), span=sp)
        case Historically(lo, hi, a):
            return Once(lo, hi, negate(a), span=sp)
        case Once(lo, hi, a):
            return Historically(lo, hi, negate(a), span=sp)
        case Until(lo, hi, l, r):
            return Release(lo, hi, negate(l), negate(r), span=sp)
        case Release(lo, hi, l, r):
            return Until(lo, hi, negate(l), negate(r), span=sp)
        case Since(lo, hi, l, r):
            return Trigger(lo, hi, negate(l), negate(r), span=sp)
        case Trigger(lo, hi, l, r):
            return Since(lo, hi, negate(l), negate(r), span=sp)
        case When(cond, body, supported, vacuous, ref):
            # the trigger is an event, not an obligation: it stays; "not (when c: b)" is "the
            # trigger comes and b fails at it", -inf when it never comes
            return When(cond, negate(body), supported, not vacuous, ref, span=sp)
    raise TypeError(f"not a formula: {phi!r}")


def horizon(phi: Formula) -> int | None:
    """Future steps phi looks ahead of k; None when an unbounded future operator is inside."""
    match phi:
        case Pred(lags=lags):
            return max((0, *lags))  # a shift into the future looks ahead too
        case Const() | Pattern():  # a pattern reads the whole schedule, which is always there
            return 0
        case Input(lag=lag):
            return max(0, lag)
        case And(args) | Or(args):
            hs = [horizon(a) for a in args]
            return None if any(h is None for h in hs) else max(hs)  # type: ignore[type-var]
        case Always(_, hi, a) | Eventually(_, hi, a):
            h = horizon(a)
            return None if hi is None or h is None else hi + h
        case Until(_, hi, l, r) | Release(_, hi, l, r):
            hl, hr = horizon(l), horizon(r)
            return None if hi is None or hl is None or hr is None else hi + max(hl, hr)
        case Historically(_, _, a) | Once(_, _, a):
            return horizon(a)
        case Since(_, _, l, r) | Trigger(_, _, l, r):
            hl, hr = horizon(l), horizon(r)
            return None if hl is None or hr is None else max(hl, hr)
        case When():
            return None  # the trigger is searched for to the end of the trace
    raise TypeError(f"not a formula: {phi!r}")


def _cache_hashes(cls: type) -> None:
    """cls's generated __hash__, computed once per node: the same value, so every set and dict
    of nodes iterates in the same order as before."""
    generated: Callable[[object], int] = cls.__hash__  # type: ignore[assignment]  # the dataclass's

    def __hash__(self: _HashOnce) -> int:
        try:
            return self._hash
        except AttributeError:
            h = generated(self)
            object.__setattr__(self, "_hash", h)
            return h

    cls.__hash__ = __hash__  # type: ignore[method-assign, assignment]


for _cls in (Pred, Const, Input, Pattern, And, Or, Always, Eventually, Historically, Once, Until, Release, Since,
             Trigger, When):
    _cache_hashes(_cls)

