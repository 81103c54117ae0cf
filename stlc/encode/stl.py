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
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from stlc.encode.affine import PlantAffine
from stlc.encode.analysis import Mono, RobustnessBounds, free_reference, future_window, monotonicity, past_window
from stlc.encode.patterns import PatternRows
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
    negate,
)
from stlc.logic.when import from_trigger
from stlc.milp.ir import Lit, Model, Origin, VarKind
from stlc.source import Span

LitOrConst = Lit | bool
# A predicate's terms (signal, coefficient, lag) scaled to a largest |coefficient| of 1.
Direction = tuple[tuple[str, float, int], ...]

# A bounded window wider than this many steps is encoded through block literals
# (`StlEncoder._window_blocks`): O(1) rows per step, however wide. Narrower windows keep one
# row, or one clause member, per element (no extra binaries).
WIDE_WINDOW = 8
TICK = 4096  # units of work (encoder calls, row coefficients) between two looks at the clock


# Every predicate is required to exceed its margin by GUARD in the MILP, so that a solver's
# feasibility tolerance (set to 1e-9 in the backends) can never turn a schedule whose true
# robustness is below the margin into a "feasible" one. Schedules with robustness in
# [margin, margin + GUARD) are the only ones the MILP does not see.
GUARD = 1e-6


class DeadlinePassed(Exception):
    """The encoder passed its deadline; build_model turns it into BuildTimeout with what was built."""


@dataclass(frozen=True)
class Target:
    """Predicates must reach `margin` (+ the robustness variable r, when maximising it)."""

    margin: float
    rvar: int | None = None
    r_lo: float = 0.0
    r_hi: float = 0.0
    role: str = ""  # "crossing": a `when` condition's literals (encode.when), never shared with a requirement's
    end: int | None = None  # the last step of the requirement's judged span (None: the horizon T)

    @property
    def lo(self) -> float:
        return self.margin + (self.r_lo if self.rvar is not None else 0.0)

    @property
    def hi(self) -> float:
        return self.margin + (self.r_hi if self.rvar is not None else 0.0)


def _direction(pred: Pred) -> tuple[Direction | None, float]:
    """Terms (with their lags) divided by their largest |coefficient|, and that divisor (positive)."""
    scale = max((abs(c) for _, c in pred.terms), default=0.0)
    if scale == 0.0:
        return None, 1.0
    return tuple(sorted((s, c / scale, d) for s, c, d in pred.shifted_terms)), scale


def _neg(lit: Lit) -> Lit:
    return (lit[0], not lit[1])


def _merge_guards(guards: tuple[Lit, ...], extra: list[Lit]) -> tuple[Lit, ...] | None:
    """guards and extra as one conjunction without repeats; None when it asks a variable to be
    both 1 and 0 (inputs' literals are shared binaries, so that can happen)."""
    seen: dict[int, bool] = {}
    for v, pos in (*guards, *extra):
        if seen.setdefault(v, pos) != pos:
            return None
    return tuple(seen.items())


def expand_binary(phi: Formula, k: int, T: int) -> Formula:
    """Until/Release/Since/Trigger at step k rewritten with unary operators (same robustness)."""
    sp = phi.span
    lo, hi, l, r = phi.lo, phi.hi, phi.left, phi.right  # type: ignore[union-attr]
    if isinstance(phi, (Until, Release)):
        ds = [kp - k for kp in future_window(k, lo, hi, T)]
        def ahead(d: int) -> Formula:  # r at k + d
            return Eventually(d, d, r, span=sp)
        if isinstance(phi, Until):
            return Or(tuple(And((ahead(d), Always(0, d, l, span=sp)), span=sp) for d in ds), span=sp) if ds else Const(False, span=sp)
        return And(tuple(Or((ahead(d), Eventually(0, d, l, span=sp)), span=sp) for d in ds), span=sp) if ds else Const(True, span=sp)
    ds = [k - kp for kp in past_window(k, lo, hi)]

    def back(d: int) -> Formula:  # r at k - d
        return Once(d, d, r, span=sp)
    if isinstance(phi, Since):
        return Or(tuple(And((back(d), Historically(0, d, l, span=sp)), span=sp) for d in ds), span=sp) if ds else Const(False, span=sp)
    return And(tuple(Or((back(d), Once(0, d, l, span=sp)), span=sp) for d in ds), span=sp) if ds else Const(True, span=sp)


class StlEncoder:
    """Appends the rows of requirements to a Model whose first m*T variables are the b_i(j)."""

    def __init__(self, model: Model, affine: PlantAffine, bounds: RobustnessBounds, b_vars: list[int]):
        self.model = model
        self.affine = affine
        self.bounds = bounds
        self.T = affine.T  # the schedule's steps (b(j), j < T); windows end at self.end
        self.end = bounds.T
        self.by_end: dict[int, RobustnessBounds] = {bounds.T: bounds}
        self.b_vars = b_vars
        self.x_vars: list[list[int]] | None = None  # x(k) variables for k = 1..T, if any
        # aggregated groups: input -> (members, N(j) variables); rows then see n(j) = sum b_i(j)
        self.agg: dict[int, tuple[tuple[int, ...], list[int]]] = {}
        self._n_var: np.ndarray | None = None  # _count_vars, once agg is complete
        # Every memo below is keyed by formula ids (analysis.FormulaIds), not by formulas
        self.fid = bounds.ids
        self._mono: dict[int, Mono] = {}
        self._lit: dict[tuple[Target, int, int], LitOrConst] = {}
        self._done: set[tuple[Target, tuple[Lit, ...], int, int]] = set()  # (target, guards, id, k) already implied
        self._forced: set[tuple[Target, int, int]] = set()  # hold on every feasible schedule
        self.requirement: str | None = None
        self.req_span: Span | None = None
        self._target = self._spanless = Target(0.0)
        self._count = 0
        self.used_preds: set[Pred] = set()  # predicates that produced at least one row
        # lower bounds every feasible schedule obeys, from unconditional predicate rows:
        # normalised terms -> per-step lower bound of sum(c * y) (see `learn_unconditional`)
        self._floor: dict[tuple[object, ...], dict[int, float]] = {}  # by _floor_key
        self._learnt: set[tuple[Target, int, int]] = set()  # visited by learn_unconditional
        # per unbounded Always/Historically, the step whose window was walked furthest (_uncovered)
        self._learnt_span: dict[tuple[Target, int], int] = {}
        self._forced_span: dict[tuple[Target, int], int] = {}
        self._blocks: dict[tuple[Target, int, int, bool, bool, int], LitOrConst] = {}  # (target, id, w, min?, suffix?, j) -> block literal
        self.crossings: dict[tuple[int, int, int], LitOrConst] = {}  # (condition id, k, span end) -> two-way literal (encode.when)
        self.deadline: float | None = None  # time.perf_counter() value the build must end by
        self.on_tick: Callable[[], None] | None = None  # called every TICK units of work (progress)
        self._ticks = 0
        self.work = 0  # encoder calls and row coefficients so far: the build's cost, deterministic
        names = [u.name for u in affine.plant.inputs]
        self.patterns = PatternRows(model, {n: b_vars[i * self.T:(i + 1) * self.T] for i, n in enumerate(names)},
                                    self.T)

    @property
    def target(self) -> Target:
        return self._target

    @target.setter
    def target(self, t: Target) -> None:
        """Each requirement is judged on its own span (stlc.logic.span): windows end at its
        last step, and its bounds are those of that span (the memos are keyed by target)."""
        self._target = t
        self._spanless = t if t.end is None else dataclasses.replace(t, end=None)
        self.end = self.T if t.end is None else t.end
        self.bounds = self.bounds_at(self.end)

    def bounds_at(self, end: int) -> RobustnessBounds:
        hit = self.by_end.get(end)
        if hit is None:
            hit = self.by_end[end] = RobustnessBounds(self.affine, self.fid, end=end)
        return hit

    # -- time ------------------------------------------------------------------------------
    def tick(self, cost: int = 1) -> None:
        """Every TICK units of work (a call, or a row's coefficients): past the deadline, stop
        the build (DeadlinePassed); report progress."""
        self.work += cost
        self._ticks += cost
        if self._ticks < TICK:
            return
        self._ticks = 0
        now = time.perf_counter()
        if self.deadline is not None and now > self.deadline:
            raise DeadlinePassed(f"building the model passed the time limit ({len(self.model.rows):,} rows so far)")
        if self.on_tick is not None:
            self.on_tick()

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

    def learn_unconditional(self, phi: Formula, target: Target, k: int = 0) -> None:
        """Record the predicates phi requires unconditionally (conjunctive context only).

        If every feasible schedule has p(k) >= t, then any predicate with proportional terms
        is bounded below on the feasible set, which shrinks the big-M of its guarded rows
        (the rows only have to be vacuous on feasible schedules).
        """
        self.target = target
        stack = [(phi, k)]
        while stack:  # each (subformula, step) once: nested windows revisit the same steps
            self.tick()
            f, j = stack.pop()
            key = (target, self.fid(f), j)
            if key in self._learnt:
                continue
            self._learnt.add(key)
            match f:
                case Pred(const=const):
                    direction, scale = _direction(f)
                    if direction is not None:
                        floor = (target.lo - const) / scale
                        per_k = self._floor.setdefault(self._floor_key(f, direction), {})
                        per_k[j] = max(per_k.get(j, -math.inf), floor)
                case And(args):
                    stack.extend((a, j) for a in args)
                case Always(_, _, a) | Historically(_, _, a):
                    stack.extend((a, i) for i in self._tail_open(a, self._uncovered(f, j, self._window(f, j),
                                                                                     self._learnt_span), True))

    def learn_forced(self, phi: Formula, target: Target, k: int = 0) -> None:
        """Mark the subformulas that the unconditional rows of a requirement will enforce.

        This follows exactly the decomposition `imply((), phi, k)` takes: conjunctions,
        window elements (or the deciding endpoint), and disjunctions with one undecided
        argument. Such a subformula holds on every feasible schedule, so a literal for it is
        the constant True and an implication of it is vacuous.
        """
        self.target = target
        stack = [(phi, k)]
        while stack:
            self.tick()
            f, j = stack.pop()
            key = (target, self.fid(f), j)
            if key in self._forced or self.static(f, j) is not None:
                continue
            self._forced.add(key)
            mono = self.mono(f)  # a monotone truth sequence that holds at j holds beyond it
            if mono is Mono.UP and j + 1 <= self.end:
                stack.append((f, j + 1))
            elif mono is Mono.DOWN and j - 1 >= 0:
                stack.append((f, j - 1))
            match f:
                case And(args):
                    stack.extend((a, j) for a in args)
                case Or(args):
                    live = [a for a in args if self.static(a, j) is not False]
                    if len(live) == 1:
                        stack.append((live[0], j))
                case Always(_, _, a) | Historically(_, _, a):
                    win = self._window(f, j)
                    end = self._endpoint(f, a, win)
                    stack.extend([(a, end)] if end is not None else
                                 [(a, i) for i in self._tail_open(a, self._uncovered(f, j, win, self._forced_span),
                                                                  False)])
                case Eventually(_, _, a) | Once(_, _, a):
                    win = self._window(f, j)
                    end = self._endpoint(f, a, win)
                    live_w = [i for i in win if self.static(a, i) is not False] if end is None else [end]
                    if len(live_w) == 1:
                        stack.append((a, live_w[0]))
                case Until() | Release() | Since() | Trigger():
                    stack.append((expand_binary(f, j, self.end), j))

    def _tail_open(self, a: Formula, win: range, keep_false: bool) -> range | list[int]:
        """The steps of `win` a walk over a's window must visit: past the horizon the steps
        where a is decided true (and, unless `keep_false`, false) are left out, so a window that
        reaches far past the settling time costs its open steps, not its length. Exactly the
        steps the walk would have done nothing at (no row, no literal, no floor beyond what
        the bounds give); the horizon's own steps are walked as before."""
        if len(win) == 0 or win[-1] <= self.T:
            return win
        L, U = self.bounds.seq(a)
        past = np.arange(max(win.start, self.T + 1), win.stop)
        t = self.target
        open_ = (L[past] < t.hi) if keep_false else ((L[past] < t.hi) & (U[past] >= t.lo))
        head = range(win.start, min(win.stop, self.T + 1))
        return [*head, *past[open_].tolist()]

    def _uncovered(self, f: Formula, j: int, win: range, spans: dict[tuple[Target, int], int]) -> range:
        """The part of f's window at j that no earlier step of f has covered, for an
        unbounded f (a window to T, or from 0, holds the later, or earlier, steps' ones):
        walking f at every step would push O(T) elements T times."""
        if f.hi is not None:  # type: ignore[union-attr]
            return win
        key = (self.target, self.fid(f))
        seen = spans.get(key)
        lo = f.lo  # type: ignore[union-attr]
        if isinstance(f, (Always, Eventually)):  # [j + lo, T]: covered from min(seen) + lo on
            spans[key] = j if seen is None else min(seen, j)
            return win if seen is None else range(win.start, min(win.stop, seen + lo))
        spans[key] = j if seen is None else max(seen, j)  # [0, j - lo]: covered to max(seen) - lo
        return win if seen is None else range(max(win.start, seen - lo + 1), win.stop)

    def _floor_key(self, pred: Pred, direction: tuple[object, ...]) -> tuple[object, ...]:
        """A shifted predicate's value at k depends on where its lags are clipped (the span's end)."""
        return (direction, self.end) if pred.lags else direction

    def _feasible_floor(self, pred: Pred, k: int) -> float:
        """A lower bound of pred's value at k on the feasible set (-inf if none known)."""
        key, scale = _direction(pred)
        if key is None:
            return -math.inf
        floor = self._floor.get(self._floor_key(pred, key), {}).get(k)
        return -math.inf if floor is None else floor * scale + pred.const

    # -- facts ---------------------------------------------------------------------------
    def static(self, phi: Formula, k: int) -> bool | None:
        L, U = self.bounds.seq(phi)
        if L[k] >= self.target.hi:
            return True
        if U[k] < self.target.lo:
            return False
        return None

    def mono(self, phi: Formula) -> Mono:
        hit = self._mono.get(self.fid(phi))
        return hit if hit is not None else monotonicity(phi, self._mono, self.fid)

    def _origin(self, rule: str, k: int, phi: Formula | None = None) -> Origin:
        span = phi.span if phi is not None and phi.span is not None else self.req_span
        return Origin(rule, self.requirement, k, span)

    def _new_binary(self, phi: Formula, k: int) -> int:
        self._count += 1
        tag = type(phi).__name__.lower()
        return self.model.add_var(f"z{self._count}.{tag}@{k}", VarKind.BINARY)

    # -- rows ----------------------------------------------------------------------------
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

    def _state_row(self, pred: Pred, k: int) -> tuple[list[int], list[float], float]:
        """The predicate over state variables x(k) and the feed-through inputs."""
        pr = self.affine.rows(pred)
        T = self.T
        index: list[int] = []
        coefs: list[float] = []
        c0 = pr.const + pr.tcoef * k  # the time term (TIME reads k)
        if k == 0:
            c0 += float(pr.cx @ self.affine.x_free[0])
        else:
            for s, c in enumerate(pr.cx):
                if c != 0.0:
                    index.append(self.x_vars[k - 1][s])  # type: ignore[index]
                    coefs.append(float(c))
        j = min(k, T - 1)
        for i, c in enumerate(pr.du * self.affine.mags):
            if c != 0.0:
                index.append(self.b_vars[i * T + j])
                coefs.append(float(c))
        return index, coefs, c0

    def _aggregate(self, idx: npt.NDArray[np.intp], coef: npt.NDArray[np.float64]) -> tuple[list[int], list[float], float]:
        """Replace the b_i(j) of an aggregated group by n(j) with the members' mean coefficient;
        the members' coefficients agree to 1e-12 (checked), their spread is returned so the
        row can be tightened by it.

        Vectorised (a row at step k has m*k coefficients), with the loop's order and sums:
        the plain b's first as given, then each n(j) where its first member appears."""
        flat = np.asarray(idx, dtype=np.int64)
        c = np.asarray(coef, dtype=float)
        n_var = self._count_vars()  # flat b index -> its n(j) variable, or -1
        var = n_var[flat]
        plain = var < 0
        index = [self.b_vars[f] for f in flat[plain].tolist()]
        coefs = c[plain].tolist()
        if plain.all():
            return index, coefs, 0.0
        pv, pc = var[~plain], c[~plain]
        keys, first, inv = np.unique(pv, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")  # n(j) in order of first appearance
        sums = np.bincount(inv, weights=pc, minlength=len(keys))  # sequential, in appearance order
        counts = np.bincount(inv, minlength=len(keys))
        means = sums / counts
        devs = np.bincount(inv, weights=np.abs(pc - means[inv]), minlength=len(keys))
        index += keys[order].tolist()
        coefs += means[order].tolist()
        return index, coefs, float(sum(devs[order].tolist()))

    def _count_vars(self) -> np.ndarray:
        """Per flat b index i*T + j: the n(j) variable of i's counted group, or -1."""
        if self._n_var is None or len(self._n_var) != len(self.b_vars):
            T = self.T
            out = np.full(len(self.b_vars), -1, dtype=np.int64)
            for i, (_, nvars) in self.agg.items():
                out[i * T:(i + 1) * T] = nvars
            self._n_var = out
        return self._n_var

    def pred_row(self, guards: tuple[Lit, ...], pred: Pred, k: int) -> None:
        t = self.target
        pr = self.affine.rows(pred, self.end)
        # a shifted one reads other steps, and past the horizon there are no state variables: b rows
        if self.x_vars is not None and not pred.lags and k <= self.T:
            index, coefs, c0 = self._state_row(pred, k)
            drop = 0.0
        else:
            idx, coef, c0 = self.affine.row(pred, k, self.end)
            drop = float(pr.dropped[k])
            if self.agg:
                index, coefs, dev = self._aggregate(idx, coef)
                drop += dev
            else:
                index = [self.b_vars[i] for i in idx]
                coefs = list(coef)
        rhs = t.margin - c0 + drop
        emin = float(pr.lo[k]) - c0
        if guards:  # vacuous on the feasible set is enough
            fv = self._feasible_floor(pred, k)
            if t.rvar is None and fv - 2 * drop >= t.margin - 1e-12:
                return  # implied by the unconditional rows on every feasible schedule
            emin = max(emin, fv - c0 - drop - 1e-9)
        self.used_preds.add(pred)
        if t.rvar is not None:
            index.append(t.rvar)
            coefs.append(-1.0)
            emin -= t.r_hi
        big_m = max(0.0, rhs - emin) if guards else 0.0
        self.tick(len(index))
        self.model.add_row("pred", index, coefs, rhs, math.inf, origin=self._origin("pred", k, pred),
                           enforce=guards, big_m=big_m)

    # -- implication ---------------------------------------------------------------------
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

    def _live_count(self, a: Formula, win: range) -> int:
        """How many window elements of a are undecided (0 if one is decided true)."""
        L, U = self.bounds.seq(a)
        sl = slice(win[0], win[-1] + 1)
        if (L[sl] >= self.target.hi).any():
            return 0
        return int((U[sl] >= self.target.lo).sum())

    def _window_blocks(self, guards: tuple[Lit, ...], phi: Formula, a: Formula, win: range, k: int) -> None:
        """guards => phi(k) for a wide bounded window, through block literals of a.

        a's steps 0..T are cut into blocks as long as phi's full window, w = hi - lo + 1. A
        window then is a suffix of one block ([s, block end]) and a prefix of the next
        ([block start, e]), or one of them alone when it is a whole block or clipped at 0 or
        T. `_block_lit` gives one literal per block suffix and prefix with O(1) rows per step,
        shared by every window of that width over a (future or past, at any k): phi at k is
        one or two clause rows however wide the window, instead of one row per element.
        """
        is_min = isinstance(phi, (Always, Historically))
        w = phi.hi - phi.lo + 1  # type: ignore[union-attr,operator]
        s, e = win[0], win[-1]
        if s // w != e // w:
            parts = [self._block_lit(a, w, is_min, s, suffix=True), self._block_lit(a, w, is_min, e, suffix=False)]
        elif s % w == 0:
            parts = [self._block_lit(a, w, is_min, e, suffix=False)]
        else:  # clipped at T: [s, T] is the suffix of s's block
            parts = [self._block_lit(a, w, is_min, s, suffix=True)]
        if is_min:
            for x in parts:
                self._clause_of([x], guards, k, phi)
        else:
            self._clause_of(parts, guards, k, phi)

    def _block_lit(self, a: Formula, w: int, is_min: bool, j: int, *, suffix: bool) -> LitOrConst:
        """z => a on every step (is_min) or on some step of [j, end of j's block] (suffix) or
        of [start of j's block, j] (prefix); block b is steps b*w .. b*w + w - 1, cut at T.

        Built like `_chain`, from the block's end back to j: z(i) => a(i) and z(next), or
        a(i) or z(next), where next = i + 1 (suffix) or i - 1 (prefix) inside the block.
        """
        t, fid = self.target, self.fid(a)
        step = 1 if suffix else -1
        end = min(j // w * w + w - 1, self.end) if suffix else j // w * w
        tag = ("all" if is_min else "any") + ("_to_end" if suffix else "_from_start")
        memo = self._blocks
        far = j
        while far != end and (t, fid, w, is_min, suffix, far + step) not in memo:
            far += step
        for i in range(far, j - step, -step):
            key = (t, fid, w, is_min, suffix, i)
            if key in memo:
                continue
            nxt = memo[(t, fid, w, is_min, suffix, i + step)] if i != end else None
            st = self.static(a, i)
            out: LitOrConst
            if is_min:
                if st is False or nxt is False:
                    out = False
                elif st is True:
                    out = True if nxt is None else nxt
                else:
                    self._count += 1
                    z = (self.model.add_var(f"z{self._count}.{tag}@{i}", VarKind.BINARY), True)
                    self.imply((z,), a, i)
                    if nxt is not None and nxt is not True:
                        self.clause((z,), [nxt], i, a)
                    out = z
            elif st is True or nxt is True:
                out = True
            elif st is False:
                out = False if nxt is None else nxt
            else:
                self._count += 1
                z = (self.model.add_var(f"z{self._count}.{tag}@{i}", VarKind.BINARY), True)
                self.imply((z,) if nxt is None or nxt is False else (z, _neg(nxt)), a, i)
                out = z
            memo[key] = out
        return memo[(t, fid, w, is_min, suffix, j)]

    def _guard_to(self, guards: tuple[Lit, ...], phi: Formula, k: int) -> None:
        z = self.lit(phi, k)
        if z is True:
            return
        if z is False:
            self.forbid(guards, k, phi)
            return
        self.clause(guards, [z], k, phi)

    def _window(self, phi: Always | Eventually | Historically | Once, k: int) -> range:
        """The steps phi's window covers at k (clipped to 0..T)."""
        if isinstance(phi, (Always, Eventually)):
            return future_window(k, phi.lo, phi.hi, self.end)
        return past_window(k, phi.lo, phi.hi)

    def _endpoint(self, phi: Formula, a: Formula, win: range) -> int | None:
        """The one window element that decides phi when a's truth sequence is monotone."""
        if len(win) == 0:
            return None
        if len(win) == 1:
            return win[0]
        mono = self.mono(a)
        if mono is Mono.NONE:
            return None
        use_min = isinstance(phi, (Always, Historically))
        first = (mono is Mono.UP) == use_min or mono is Mono.CONST
        return win[0] if first else win[-1]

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

    # -- literals --------------------------------------------------------------------------
    def lit(self, phi: Formula, k: int) -> LitOrConst:
        key = (self.target, self.fid(phi), k)
        hit = self._lit.get(key)
        if hit is not None:
            return hit
        st = self.static(phi, k)
        if st is not None:
            self._lit[key] = st
            return st
        if key in self._forced:
            self._lit[key] = True
            return True
        out: LitOrConst
        match phi:
            case Input():
                out = self._input_lit(phi, k)
            case Always(lo, None, a) | Eventually(lo, None, a) | Historically(lo, None, a) | Once(lo, None, a):
                out = self._chain(phi, lo, a, k)
            case Always(_, _, a) | Eventually(_, _, a) | Historically(_, _, a) | Once(_, _, a):
                win = self._window(phi, k)
                end = self._endpoint(phi, a, win)
                out = self.lit(a, end) if end is not None else self._fresh(phi, k)
            case Or(args) | And(args):
                live = [a for a in args if self.static(a, k) is None]
                out = self.lit(live[0], k) if len(live) == 1 else self._fresh(phi, k)
            case Until() | Release() | Since() | Trigger():
                out = self.lit(expand_binary(phi, k, self.end), k)
            case _:
                out = self._fresh(phi, k)
        self._lit[key] = out
        return out

    def _input_lit(self, phi: Input, k: int) -> Lit:
        """The input's own binary at clip(k + lag, 0, T) (at T the last step's is held): the
        literal of `wtg1.on` is b(j) itself, of `not wtg1.on` its complement, with no row.
        Past T the input is off, which the bounds decide before a literal is asked for."""
        i = self.affine.input_index.get(phi.name)
        if i is None:
            known = ", ".join(u.name for u in self.affine.plant.inputs)
            raise EncodeError(f"{phi.name!r} is not an input of plant {self.affine.plant.name!r} (it has: {known})")
        at = min(k + phi.lag, self.end)  # past the span's end, its last sample (as the monitor)
        if at > self.T:
            raise EncodeError(f"input {phi.name!r} read past the horizon at step {at}, where it is off")
        j = min(max(at, 0), self.T - 1)
        var = self.b_vars[i * self.T + j]
        if var < 0:
            raise EncodeError(f"input {phi.name!r} is counted with identical units and has no binary of its own")
        return (var, phi.value)

    def _fresh(self, phi: Formula, k: int) -> Lit:
        z = (self._new_binary(phi, k), True)
        self._lit[(self.target, self.fid(phi), k)] = z
        self.imply((z,), phi, k)
        return z

    def _chain(self, phi: Formula, lo: int, a: Formula, k: int) -> LitOrConst:
        """The literals of an unbounded operator from k outward, one per step.

        Going outward means k+1, k+2, ... for the future operators and k-1, k-2, ... for the
        past ones; z(k) => a(k +- lo) and z(next) (Always, Historically), or a(k +- lo) or
        z(next) (Eventually, Once). The chain stops at the first step that already has a
        literal, or where the window becomes empty, and is built from there back to k.
        """
        t, fid = self.target, self.fid(phi)
        step = 1 if isinstance(phi, (Always, Eventually)) else -1
        end = self.end - lo if step == 1 else lo  # the outermost step with a nonempty window
        far = k
        while (far + step - end) * step <= 0 and (t, fid, far + step) not in self._lit:
            far += step
        is_min = isinstance(phi, (Always, Historically))
        for kk in range(far, k - step, -step):
            key = (t, fid, kk)
            st = True if key in self._forced else self.static(phi, kk)
            if st is not None:
                self._lit[key] = st
                continue
            z = (self._new_binary(phi, kk), True)
            self._lit[key] = z
            # beyond the last nonempty window the operator is its empty-window value
            nxt: LitOrConst = self._lit[(t, fid, kk + step)] if (kk + step - end) * step <= 0 else is_min
            if is_min:
                self.imply((z,), a, kk + step * lo)
                if nxt is False:
                    self.forbid((z,), kk, phi)
                elif nxt is not True:
                    self.clause((z,), [nxt], kk, phi)
            elif nxt is False:
                self.imply((z,), a, kk + step * lo)
            elif nxt is not True:
                self.imply((z, _neg(nxt)), a, kk + step * lo)
        return self._lit[(t, fid, k)]
