"""STL -> MILP rows, one direction only: a literal z (or a guard) *implies* the subformula.

The spec is in negation normal form and every requirement must hold, so every subformula
occurs in positive position: it suffices to add rows "guards => phi(k)". If the MILP is
feasible the requirement holds; conversely, for any schedule meeting the spec, setting each
literal to the truth value of its subformula satisfies every row. No reverse implications,
no binaries for conjunctions, none for predicates the interval bounds decide.

Main moves:
* `imply(guards, phi, k)`: add rows so that (all guards true) => phi holds at k. A
  conjunction distributes; a disjunction takes literals for all but one argument and implies
  the last one under the extra guards "those literals are false".
* `lit(phi, k)`: a memoised binary z with z => phi(k) (or True/False when decided).
  Unbounded Always/Eventually/Historically/Once become chains ("settled from k on"),
  O(1) rows per step; windows over monotone sequences are endpoint lookups.

This module holds the entry point and the implication by connective; the rest is in the modules
of this package (`context`, `rows`, `predicates`, `learn`, `temporal`, `literals`, `when`;
docs/architecture.md), all methods of one `StlEncoder` that share `context.EncoderContext`.
"""

from __future__ import annotations

from stlc.encode.analysis import future_window
from stlc.encode.stl.context import GUARD, TICK, DeadlinePassed, Direction, LitOrConst, Target, _merge_guards, _neg
from stlc.encode.stl.learn import LearnEncoding, _direction
from stlc.encode.stl.literals import LiteralEncoding
from stlc.encode.stl.predicates import PredicateRows
from stlc.encode.stl.rows import RowsEncoding
from stlc.encode.stl.temporal import TemporalEncoding, expand_binary
from stlc.encode.stl.when import WhenEncoding
from stlc.errors import EncodeError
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
)
from stlc.milp.ir import Lit
from stlc.source import Span

__all__ = ["GUARD", "TICK", "WIDE_WINDOW", "Always", "DeadlinePassed", "Direction", "Eventually", "Historically",
           "Input", "LitOrConst", "Pattern", "Pred", "Release", "StlEncoder", "Target", "Trigger", "Until",
           "_direction", "expand_binary"]

# A bounded window wider than this many steps is encoded through block literals
# (`StlEncoder._window_blocks`): O(1) rows per step, however wide. Narrower windows keep one
# row, or one clause member, per element (no extra binaries).
WIDE_WINDOW = 8


class StlEncoder(WhenEncoding, LiteralEncoding, TemporalEncoding, LearnEncoding, PredicateRows, RowsEncoding):
    """Appends the rows of requirements to a Model whose first m*T variables are the b_i(j)."""

    # -- entry point -------------------------------------------------------------------
    def require(self, name: str, phi: Formula, target: Target, span: Span | None = None, steps: set[int] | None = None) -> None:
        """Requirement `name` must hold at k = 0; `steps` restricts a top-level Always (explain)."""
        self.requirement, self.req_span, self.target = name, span, target
        if steps is not None and isinstance(phi, Always):
            for j in future_window(0, phi.lo, phi.hi, self.end):
                if j in steps:
                    self.imply((), phi.arg, j)
            return
        self.imply((), phi, 0)

    def imply(self, guards: tuple[Lit, ...], phi: Formula, k: int) -> None:
        self.tick()
        fid = self.fid(phi)
        # a plain predicate's row at k is the same whatever span it is judged in: one row
        # for every requirement that asks for it (a long window next to a short one)
        unshifted = isinstance(phi, Pred) and not phi.lags
        key = (self._spanless if unshifted else self.target, guards, fid, k)
        if key in self._done:
            return
        if guards and (self.target, fid, k) in self._forced:
            return  # phi(k) holds on every feasible schedule (its rows are unconditional)
        self._done.add(key)
        st = self.static(phi, k)
        if st is True:
            return
        if st is False:
            self.forbid(guards, k, phi)
            return
        match phi:
            case Pred():
                self.pred_row(guards, phi, k)
            case Input():  # its own binary (not `lit`, which takes a forced input as settled)
                self.clause(guards, [self._input_lit(phi, k)], k, phi)
            case Pattern():
                if guards:  # the lowering keeps patterns at the top (E151)
                    raise EncodeError(f"{phi.kind}({phi.input}, ...) under a condition: a pattern is a whole requirement")
                self.patterns.add(phi, self.requirement, phi.span or self.req_span)
            case And(args):
                for a in args:
                    self.imply(guards, a, k)
            case Or(args):
                self.imply_any(guards, [(a, k) for a in args], k, phi)
            case Always(_, hi, a) | Historically(_, hi, a):
                win = self._window(phi, k)
                end = self._endpoint(phi, a, win)
                if end is not None:
                    self.imply(guards, a, end)
                elif guards and hi is None and len(win) > 1:
                    self._guard_to(guards, phi, k)
                elif guards and hi is not None and len(win) > WIDE_WINDOW:
                    self._window_blocks(guards, phi, a, win, k)
                elif guards and not isinstance(a, (Pred, Const)):
                    # through a's literals, shared by every guard: implying a compound `a`
                    # under each guard would copy its rows once per window it is in, and
                    # nested windows would multiply those copies level by level
                    self._require_lits(guards, [(a, j) for j in win], k, phi)
                else:
                    for j in self._tail_open(a, win, True):
                        self.imply(guards, a, j)
            case Eventually(_, hi, a) | Once(_, hi, a):
                win = self._window(phi, k)
                end = self._endpoint(phi, a, win)
                if end is not None:
                    self.imply(guards, a, end)
                elif guards and hi is None and len(win) > 1:
                    # the chain literal; never unguarded, where phi may be "forced" and its
                    # literal the constant True (see learn_forced)
                    self._guard_to(guards, phi, k)
                elif hi is not None and len(win) > WIDE_WINDOW and self._live_count(a, win) > 1:
                    # (one live element: imply_any implies it directly, as learn_forced assumes)
                    self._window_blocks(guards, phi, a, win, k)
                else:
                    self.imply_any(guards, [(a, j) for j in win], k, phi)
            case Until() | Release() | Since() | Trigger():
                self.imply(guards, expand_binary(phi, k, self.end), k)
            case When():
                self._imply_when(guards, phi, k)
            case _:
                raise TypeError(f"cannot encode {phi!r}")

    def imply_any(self, guards: tuple[Lit, ...], items: list[tuple[Formula, int]], k: int, phi: Formula) -> None:
        """guards => at least one of phi_i(k_i)."""
        live = []
        for a, j in items:
            st = self.static(a, j)
            if st is True:
                return
            if st is None:
                live.append((a, j))
        if not live:
            self.forbid(guards, k, phi)
            return
        if len(live) == 1:
            self.imply(guards, *live[0])
            return
        t = self.target
        fresh = [it for it in live if (t, self.fid(it[0]), it[1]) not in self._lit]
        cheap = [it for it in fresh if isinstance(it[0], (Pred, And))]
        if not cheap:
            # every member by its literal: implying a compound member under these guards
            # would encode it again for each disjunction it is in (nested windows: per level)
            self._clause_of([self.lit(a, j) for a, j in live], guards, k, phi)
            return
        direct = cheap[0]
        extra = []
        for it in live:
            if it is direct:
                continue
            z = self.lit(*it)
            if z is True:
                return
            if z is not False:
                extra.append(_neg(z))
        merged = _merge_guards(guards, extra)
        if merged is not None:  # None: the guards contradict (an input both on and off)
            self.imply(merged, *direct)
