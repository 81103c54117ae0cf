"""Static facts about every subformula over the whole horizon, before any variable exists.

* `RobustnessBounds`: for each subformula an interval [L(k), U(k)] that contains its
  robustness at step k under *every* schedule, from the predicates' exact intervals
  (stlc.encode.affine) pushed through min/max. A subformula whose interval lies above
  (below) a threshold is decided true (false) for every schedule and is folded away.
* `monotonicity`: whether a subformula's truth value is nondecreasing (UP) or nonincreasing
  (DOWN) in k for every schedule. Unbounded operators make such sequences ("settled from k
  on"); a window over a monotone sequence is decided by one of its endpoints.

Both follow the finite-trace semantics of stlc.logic.formula (windows clipped at T, empty
windows +inf for min-operators and -inf for max-operators).
"""

from __future__ import annotations

import enum

import numpy as np
import numpy.typing as npt

from stlc.encode.affine import PlantAffine
from stlc.logic.formula import (
    Always,
    And,
    Const,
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

Array = npt.NDArray[np.float64]
INF = np.inf


class Mono(enum.Enum):
    CONST = "const"
    UP = "up"  # false ... false true ... true
    DOWN = "down"  # true ... true false ... false
    NONE = "none"


def _join(monos: list[Mono]) -> Mono:
    kinds = {m for m in monos if m is not Mono.CONST}
    if not kinds:
        return Mono.CONST
    if len(kinds) == 1:
        return kinds.pop()
    return Mono.NONE


def monotonicity(phi: Formula, cache: dict[Formula, Mono] | None = None) -> Mono:
    """Monotonicity of phi's truth sequence over k = 0..T (valid for every T)."""
    cache = {} if cache is None else cache
    hit = cache.get(phi)
    if hit is not None:
        return hit
    match phi:
        case Const():
            out = Mono.CONST
        case Pred():
            out = Mono.NONE
        case And(args) | Or(args):
            out = _join([monotonicity(a, cache) for a in args])
        case Always(_, None, _) | Once(_, None, _):
            out = Mono.UP
        case Eventually(_, None, _) | Historically(_, None, _):
            out = Mono.DOWN
        case Always(lo, _, a) | Eventually(lo, _, a) | Historically(lo, _, a) | Once(lo, _, a):
            inner = monotonicity(a, cache)
            # the window's value is an endpoint of a monotone sequence, itself monotone in k;
            # the empty window (+inf for min-operators, -inf for max-operators) at the end of
            # the horizon (future) or at its start (past) keeps the direction only sometimes
            if inner is Mono.CONST:
                out = Mono.CONST if lo == 0 else Mono.NONE
            elif inner is Mono.NONE:
                out = Mono.NONE
            elif isinstance(phi, Always):
                out = Mono.UP if inner is Mono.UP else (Mono.DOWN if lo == 0 else Mono.NONE)
            elif isinstance(phi, Eventually):
                out = Mono.DOWN if inner is Mono.DOWN else (Mono.UP if lo == 0 else Mono.NONE)
            elif isinstance(phi, Historically):
                out = Mono.DOWN if inner is Mono.DOWN else (Mono.UP if lo == 0 else Mono.NONE)
            else:  # Once
                out = Mono.UP if inner is Mono.UP else (Mono.DOWN if lo == 0 else Mono.NONE)
        case _:
            out = Mono.NONE
    cache[phi] = out
    return out


def future_window(k: int, lo: int, hi: int | None, T: int) -> range:
    return range(k + lo, (T if hi is None else min(k + hi, T)) + 1)


def past_window(k: int, lo: int, hi: int | None) -> range:
    return range(0 if hi is None else max(k - hi, 0), k - lo + 1)


def _window_reduce(v: Array, lo: int, hi: int | None, T: int, *, past: bool, use_min: bool) -> Array:
    out = np.full(T + 1, INF if use_min else -INF)
    red = np.minimum if use_min else np.maximum
    if hi is None:
        acc = (np.minimum.accumulate if use_min else np.maximum.accumulate)
        if past:
            pref = acc(v)  # over 0..j
            for k in range(lo, T + 1):
                out[k] = pref[k - lo]
        else:
            suf = acc(v[::-1])[::-1]  # over j..T
            for k in range(0, T + 1 - lo):
                out[k] = suf[k + lo]
        return out
    for d in range(lo, hi + 1):
        if past:
            # k - d >= 0 always inside; k - d < 0 is clipped to 0 (when some part is inside)
            shifted = np.full(T + 1, INF if use_min else -INF)
            for k in range(T + 1):
                j = k - d
                if k - lo < 0:
                    continue
                shifted[k] = v[max(j, 0)]
        else:
            shifted = np.full(T + 1, INF if use_min else -INF)
            if d <= T:
                shifted[: T + 1 - d] = v[d:]
            # windows clipped at T: k + d > T but k + lo <= T sees v[T]
            for k in range(max(0, T + 1 - d), T + 1 - lo):
                shifted[k] = v[T]
        out = red(out, shifted)
    return out


class RobustnessBounds:
    """Per subformula, arrays (L, U) over k = 0..T bounding its robustness for every schedule."""

    def __init__(self, affine: PlantAffine):
        self.affine = affine
        self.T = affine.T
        self._cache: dict[Formula, tuple[Array, Array]] = {}

    def seq(self, phi: Formula) -> tuple[Array, Array]:
        hit = self._cache.get(phi)
        if hit is not None:
            return hit
        T = self.T
        match phi:
            case Const(v):
                val = np.full(T + 1, INF if v else -INF)
                out = (val, val)
            case Pred():
                pr = self.affine.rows(phi)
                out = (pr.lo - pr.dropped, pr.hi + pr.dropped)
            case And(args):
                bs = [self.seq(a) for a in args]
                out = (np.min([b[0] for b in bs], axis=0), np.min([b[1] for b in bs], axis=0))
            case Or(args):
                bs = [self.seq(a) for a in args]
                out = (np.max([b[0] for b in bs], axis=0), np.max([b[1] for b in bs], axis=0))
            case Always(lo, hi, a) | Eventually(lo, hi, a) | Historically(lo, hi, a) | Once(lo, hi, a):
                L, U = self.seq(a)
                past = isinstance(phi, (Historically, Once))
                use_min = isinstance(phi, (Always, Historically))
                out = (
                    _window_reduce(L, lo, hi, T, past=past, use_min=use_min),
                    _window_reduce(U, lo, hi, T, past=past, use_min=use_min),
                )
            case Until() | Release() | Since() | Trigger():
                out = self._binary(phi)
            case _:
                raise TypeError(f"not a formula: {phi!r}")
        self._cache[phi] = out
        return out

    def _binary(self, phi: Formula) -> tuple[Array, Array]:
        T = self.T
        Ll, Ul = self.seq(phi.left)  # type: ignore[union-attr]
        Lr, Ur = self.seq(phi.right)  # type: ignore[union-attr]
        lo, hi = phi.lo, phi.hi  # type: ignore[union-attr]
        until_like = isinstance(phi, (Until, Since))
        past = isinstance(phi, (Since, Trigger))
        outs = []
        for left, right in ((Ll, Lr), (Ul, Ur)):
            res = np.empty(T + 1)
            for k in range(T + 1):
                win = past_window(k, lo, hi) if past else future_window(k, lo, hi, T)
                best = -INF if until_like else INF
                for kp in win:
                    seg = left[kp : k + 1] if past else left[k : kp + 1]
                    if until_like:
                        best = max(best, min(right[kp], seg.min()))
                    else:
                        best = min(best, max(right[kp], seg.max()))
                res[k] = best
            outs.append(res)
        return outs[0], outs[1]
