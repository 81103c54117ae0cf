"""What every feasible schedule obeys, learnt before the rows: the predicates a requirement asks for
unconditionally (lower bounds that shrink the big-M of guarded rows) and the subformulas its
unconditional rows enforce (their literals are the constant True)."""

from __future__ import annotations

import math

import numpy as np

from stlc.encode.analysis import Mono
from stlc.encode.stl.context import Direction, EncoderContext, Target
from stlc.encode.stl.temporal import expand_binary
from stlc.logic.formula import (
    Always,
    And,
    Eventually,
    Formula,
    Historically,
    Once,
    Or,
    Pred,
    Release,
    Since,
    Trigger,
    Until,
)


def _direction(pred: Pred) -> tuple[Direction | None, float]:
    """Terms (with their lags) divided by their largest |coefficient|, and that divisor (positive)."""
    scale = max((abs(c) for _, c in pred.terms), default=0.0)
    if scale == 0.0:
        return None, 1.0
    return tuple(sorted((s, c / scale, d) for s, c, d in pred.shifted_terms)), scale


class LearnEncoding(EncoderContext):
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
                    direction, scale = self._direction_of(f, key[1])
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

    def _direction_of(self, pred: Pred, fid: int | None = None) -> tuple[Direction | None, float]:
        """`_direction(pred)`, computed once per predicate (`fid`: its id, when known): a window
        visits the same predicate at each of its steps (1,206 calls for 4 predicates on case 1)."""
        k = self.fid(pred) if fid is None else fid
        found = self._directions.get(k)
        if found is None:
            found = self._directions[k] = _direction(pred)
        return found

    def _feasible_floor(self, pred: Pred, k: int) -> float:
        """A lower bound of pred's value at k on the feasible set (-inf if none known)."""
        key, scale = self._direction_of(pred)
        if key is None:
            return -math.inf
        floor = self._floor.get(self._floor_key(pred, key), {}).get(k)
        return -math.inf if floor is None else floor * scale + pred.const
