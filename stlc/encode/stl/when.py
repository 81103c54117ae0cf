"""`when c: body`: the trigger's rows, two-way crossing literals and the first-crossing chain
(the unsupported trigger itself is bound before solving, in stlc.encode.when)."""

from __future__ import annotations

from stlc.encode.analysis import free_reference
from stlc.encode.stl.context import GUARD, EncoderContext, LitOrConst, Target
from stlc.logic.formula import Formula, When, negate
from stlc.logic.when import from_trigger
from stlc.milp.ir import Lit, VarKind


class WhenEncoding(EncoderContext):
    def _imply_when(self, guards: tuple[Lit, ...], phi: When, k: int) -> None:
        """Rows for: all guards true => phi holds at k.

        On the unsupported trajectory (`when unsupported`) the trigger tau(k) is known before solving:
        ``guards => body(tau(k))``, nothing more. On the supported trajectory it depends on the
        schedule, and the encoding must be exact both ways, or the optimiser dodges the obligation
        (by a crossing literal left at 0 while the frequency crosses) or fakes an easier one (a
        literal at 1 where it does not). So each step's crossing literal c_j is two-way:

            c_j => cond(j)   and   not c_j => not cond(j)

        both with the margin GUARD (a condition value the schedule can move to within GUARD of its
        threshold is neither crossed nor not: such schedules are left out, as every predicate row
        leaves out robustness in [margin, margin + GUARD)); a step whose condition the bounds decide
        takes its true value. The first-crossing literals are a chain q_j, "no crossing in k .. j-1":

            guards => q_k,   q_j and not c_j => q_{j+1},   q_j and c_j => body(j),
            q_{T+1} => body(tau_u(k))  (the unsupported trigger; none: vacuous, or false for the dual)

        q is only bounded from below, so after the first crossing a solver is free to set it to 0:
        the feasible schedules are exactly those whose body holds at the first crossing.
        """
        T = self.end  # the end of the requirement's judged span (docs/semantics.md section 7)
        ref = free_reference(self.bounds, phi)
        tau_u = next((j for j in range(k, T + 1) if ref[j]), None)
        g = guards
        if phi.supported:
            for j in range(k, T + 1):
                c = self._crossing(phi.cond, j)
                if c is False:
                    continue
                if c is True:  # the first crossing is here whatever the schedule
                    self.imply(g, from_trigger(phi.body, j), j)
                    return
                self.imply(g + (c,), from_trigger(phi.body, j), j)
                self._count += 1
                q = (self.model.add_var(f"z{self._count}.no_crossing@{j + 1}", VarKind.BINARY), True)
                self.clause(g, [c, q], j, phi)  # q_j and not c_j => q_{j+1}
                g = (q,)
        # no (supported) crossing from k on: the unsupported trigger, else none
        if tau_u is not None:
            self.imply(g, from_trigger(phi.body, tau_u), tau_u)
        elif not phi.vacuous:
            self.forbid(g, k, phi)

    def _crossing(self, cond: Formula, j: int) -> LitOrConst:
        """A literal that is 1 exactly when cond holds at j (both directions), or a constant."""
        key = (self.fid(cond), j, self.end)
        hit = self.crossings.get(key)
        if hit is not None:
            return hit
        L, U = self.bounds.seq(cond)
        out: LitOrConst
        if L[j] >= 0:
            out = True
        elif U[j] < 0:
            out = False
        else:
            saved = self.target
            self.target = Target(GUARD, role="crossing", end=saved.end)  # on the requirement's span
            try:
                z = self.lit(cond, j)
                if z is not True:
                    self.imply(() if z is False else ((z[0], not z[1]),), negate(cond), j)
                out = z
            finally:
                self.target = saved
        self.crossings[key] = out
        return out
