"""The rows every part writes: "guards => at least one of these literals" and "not all guards"."""

from __future__ import annotations

import math

from stlc.encode.stl.context import EncoderContext, LitOrConst, _merge_guards
from stlc.logic.formula import Formula
from stlc.milp.ir import Lit


class RowsEncoding(EncoderContext):
    def forbid(self, guards: tuple[Lit, ...], k: int, phi: Formula) -> None:
        """Not all guards may be true (phi is false at k for every schedule)."""
        if not guards:
            self.model.add_row("false", (), (), 1.0, math.inf, origin=self._origin("decided-false", k, phi))
            return
        merged = _merge_guards(guards, [])
        if merged is None:
            return  # the guards never all hold
        guards = merged
        idx = [v for v, _ in guards]
        coef = [1.0 if pos else -1.0 for _, pos in guards]
        negs = sum(1 for _, pos in guards if not pos)
        self.model.add_row("forbid", idx, coef, -math.inf, len(guards) - 1 - negs, origin=self._origin("decided-false", k, phi))

    def clause(self, guards: tuple[Lit, ...], lits: list[Lit], k: int, phi: Formula) -> None:
        """guards => at least one of lits."""
        signs: dict[int, bool] = {}
        for v, pos in lits:  # a literal twice is once; a literal and its negation always hold
            if signs.setdefault(v, pos) is not pos:
                return
        lits = list(signs.items())
        idx = [v for v, _ in lits]
        coef = [1.0 if pos else -1.0 for _, pos in lits]
        negs = sum(1 for _, pos in lits if not pos)
        self.model.add_row("or", idx, coef, 1.0 - negs, math.inf, origin=self._origin("clause", k, phi),
                           enforce=guards, big_m=1.0 if guards else 0.0)

    def _clause_of(self, lits: list[LitOrConst], guards: tuple[Lit, ...], k: int, phi: Formula) -> None:
        """guards => at least one of lits (constants folded)."""
        if any(x is True for x in lits):
            return
        # one literal may stand for several members (an endpoint lookup past the horizon
        # gives the same step to several windows): a row names each variable once
        live: list[Lit] = list(dict.fromkeys(x for x in lits if not isinstance(x, bool)))
        if len({v for v, _ in live}) < len(live):  # z and not z: the clause always holds
            return
        if live:
            self.clause(guards, live, k, phi)
        else:
            self.forbid(guards, k, phi)

    def _require_lits(self, guards: tuple[Lit, ...], items: list[tuple[Formula, int]], k: int, phi: Formula) -> None:
        """guards => every phi_i(k_i), each through its literal."""
        for a, j in items:
            self._clause_of([self.lit(a, j)], guards, k, phi)
