"""Static facts about every subformula over the whole horizon, before any variable exists.

* `RobustnessBounds`: for each subformula an interval [L(k), U(k)] that contains its
  robustness at step k under *every* schedule, from the predicates' exact intervals
  (stlc.encode.affine) pushed through min/max. A subformula whose interval lies above
  (below) a threshold is decided true (false) for every schedule and is folded away.
* `FormulaIds`: one small integer per distinct subformula, the key of every memo table (a
  formula's own hash walks the whole formula, which made deep nestings quadratic).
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
    children,
    uses_time,
)
from stlc.logic.transform import map_bottom_up
from stlc.logic.when import from_trigger

Array = npt.NDArray[np.float64]
INF = np.inf


class Mono(enum.Enum):
    CONST = "const"
    UP = "up"  # false ... false true ... true
    DOWN = "down"  # true ... true false ... false
    NONE = "none"


def _shape(phi: Formula, kids: tuple[int, ...]) -> tuple[object, ...]:
    """What equality compares (spans excluded), with the children replaced by their ids."""
    match phi:
        case Pred(terms, const, lags):
            return (Pred, terms, const, lags)
        case Const(v):
            return (Const, v)
        case Input(name, lag, value):
            return (Input, name, lag, value)
        case Pattern(kind, name, n):
            return (Pattern, kind, name, n)
        case And() | Or():
            return (type(phi), kids)
        case When(_, _, supported, vacuous, ref):
            return (When, supported, vacuous, ref, kids)
        case _:
            return (type(phi), phi.lo, phi.hi, kids)


class FormulaIds:
    """A small integer for every distinct subformula; equal formulas (spans aside) share one.

    Hashing a frozen formula walks all of it, so a memo table keyed by formulas costs the
    formula's size per look-up: nested 300 deep, the encoder spent 16 of its 20 s in
    `__hash__`. An object is numbered once, by identity, from its children's numbers.
    """

    def __init__(self) -> None:
        self._by_obj: dict[int, int] = {}
        self._by_shape: dict[tuple[object, ...], int] = {}
        self._keep: list[Formula] = []  # numbered objects stay alive, so no id() is reused

    def __call__(self, phi: Formula) -> int:
        hit = self._by_obj.get(id(phi))
        if hit is not None:
            return hit
        stack: list[tuple[Formula, bool]] = [(phi, False)]
        while stack:
            f, ready = stack.pop()
            if id(f) in self._by_obj:
                continue
            kids = children(f)
            if not ready:
                stack.append((f, True))
                stack.extend((c, False) for c in kids if id(c) not in self._by_obj)
                continue
            shape = _shape(f, tuple(self._by_obj[id(c)] for c in kids))
            self._by_obj[id(f)] = self._by_shape.setdefault(shape, len(self._by_shape))
            self._keep.append(f)
        return self._by_obj[id(phi)]


def preds_of(phi: Formula) -> list[Pred]:
    """The distinct predicates of phi, walked by identity (no formula hash: see FormulaIds)."""
    seen: set[int] = set()
    out: dict[Pred, None] = {}
    stack = [phi]
    while stack:
        f = stack.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
        if isinstance(f, Pred):
            out.setdefault(f, None)
        stack.extend(children(f))
    return list(out)


_SAME_KIND = (Always, Eventually, Historically, Once)


def merge_windows(phi: Formula) -> Formula:
    """phi with directly nested windows of one kind merged: `always[a, b] always[c, d] f` is
    `always[a + c, b + d] f` (and so for eventually, historically, once; an unbounded one
    stays unbounded). Exact in the finite-trace semantics: the inner windows of the outer
    window's steps are contiguous and their union, clipped at T (or 0), is the merged window,
    empty exactly when it is; min of mins is the min over the union. A chain of n windows
    is then one operator instead of n levels x T steps of literals and implications."""
    def merged(f: Formula) -> Formula:
        a = f.arg if isinstance(f, _SAME_KIND) else None
        if isinstance(f, _SAME_KIND) and isinstance(a, _SAME_KIND) and type(a) is type(f):
            hi = None if f.hi is None or a.hi is None else f.hi + a.hi
            return type(f)(f.lo + a.lo, hi, a.arg, span=f.span)
        return f

    return map_bottom_up(phi, merged)


def depth(phi: Formula) -> int:
    """The number of nodes on phi's longest root-to-leaf path (without recursion)."""
    best = 0
    stack = [(phi, 1)]
    while stack:
        f, d = stack.pop()
        best = max(best, d)
        stack.extend((c, d + 1) for c in children(f))
    return best


def _join(monos: list[Mono]) -> Mono:
    kinds = {m for m in monos if m is not Mono.CONST}
    if not kinds:
        return Mono.CONST
    if len(kinds) == 1:
        return kinds.pop()
    return Mono.NONE


def monotonicity(phi: Formula, cache: dict[int, Mono] | None = None, ids: FormulaIds | None = None) -> Mono:
    """Monotonicity of phi's truth sequence over k = 0..T (valid for every T); `cache` is
    keyed by `ids` (children first, without recursion: a formula may nest hundreds deep)."""
    cache = {} if cache is None else cache
    ids = FormulaIds() if ids is None else ids
    stack: list[tuple[Formula, bool]] = [(phi, False)]
    while stack:
        f, ready = stack.pop()
        if ids(f) in cache:
            continue
        if not ready:
            stack.append((f, True))
            stack.extend((c, False) for c in children(f) if ids(c) not in cache)
            continue
        cache[ids(f)] = _mono_node(f, [cache[ids(c)] for c in children(f)])
    return cache[ids(phi)]


def _mono_node(phi: Formula, inner: list[Mono]) -> Mono:
    """phi's monotonicity from its children's."""
    match phi:
        case Const() | Pattern():  # a pattern's verdict is one for the whole schedule
            return Mono.CONST
        case Pred() | Input():
            return Mono.NONE
        case And() | Or():
            return _join(inner)
        case Always(_, None, _) | Once(_, None, _):
            return Mono.UP
        case Eventually(_, None, _) | Historically(_, None, _):
            return Mono.DOWN
        case Always(lo, _, _) | Eventually(lo, _, _) | Historically(lo, _, _) | Once(lo, _, _):
            a = inner[0]
            # the window's value is an endpoint of a monotone sequence, itself monotone in k;
            # the empty window (+inf for min-operators, -inf for max-operators) at the end of
            # the horizon (future) or at its start (past) keeps the direction only sometimes
            if a is Mono.CONST:
                return Mono.CONST if lo == 0 else Mono.NONE
            if a is Mono.NONE:
                return Mono.NONE
            # Always and Once keep UP, Eventually and Historically keep DOWN; the other
            # direction survives only a window starting at 0
            keeps = Mono.UP if isinstance(phi, (Always, Once)) else Mono.DOWN
            return a if a is keeps else (a if lo == 0 else Mono.NONE)
    return Mono.NONE


def future_window(k: int, lo: int, hi: int | None, T: int) -> range:
    return range(k + lo, (T if hi is None else min(k + hi, T)) + 1)


def past_window(k: int, lo: int, hi: int | None) -> range:
    return range(0 if hi is None else max(k - hi, 0), k - lo + 1)


def _sliding(v: Array, w: int, use_min: bool) -> Array:
    """out[i] = min (max) of v[i : i + w], the part past the end of v left out (O(n log w))."""
    red = np.minimum if use_min else np.maximum
    neutral = INF if use_min else -INF
    acc = v.copy()  # acc[i] = reduce of v[i : i + span]
    span = 1
    while 2 * span <= w and span < len(acc):  # a span as long as v already reaches its end
        shifted = np.full_like(acc, neutral)
        shifted[: len(acc) - span] = acc[span:]
        acc = red(acc, shifted)
        span *= 2
    if span < w:  # two overlapping spans cover the window: [i, i + span) and [i + w - span, i + w)
        tail = np.full_like(acc, neutral)
        tail[: max(len(acc) - (w - span), 0)] = acc[w - span:]
        acc = red(acc, tail)
    return acc


def _window_reduce(v: Array, lo: int, hi: int | None, T: int, *, past: bool, use_min: bool) -> Array:
    """Per k = 0..T, min (max) of v over the window of k (clipped to 0..T; empty: +-inf)."""
    neutral = INF if use_min else -INF
    out = np.full(T + 1, neutral)
    if lo > T:
        return out
    if hi is None:
        acc = (np.minimum.accumulate if use_min else np.maximum.accumulate)
        if past:
            out[lo:] = acc(v)[: T + 1 - lo]  # over 0..k-lo
        else:
            out[: T + 1 - lo] = acc(v[::-1])[::-1][lo:]  # over k+lo..T
        return out
    w = hi - lo + 1
    if past:  # over max(k-hi, 0)..k-lo: v with w-1 neutral steps before 0
        padded = np.concatenate([np.full(w - 1, neutral), v])
        out[lo:] = _sliding(padded, w, use_min)[: T + 1 - lo]
    else:  # over k+lo..min(k+hi, T)
        out[: T + 1 - lo] = _sliding(v, w, use_min)[lo:]
    return out


class RobustnessBounds:
    """Per subformula, arrays (L, U) over k = 0..T bounding its robustness for every schedule.

    With ``free``, a predicate's interval is its value under the all-off schedule (L = U):
    min/max of point intervals is exact, so L is then the robustness on the unsupported
    trajectory (what a `when unsupported` trigger is read from).

    `end` (default the horizon T) is the last step of the judged span the bounds are for
    (stlc.logic.span; at most the affine responses' E): the trace's end in every window.
    """

    def __init__(self, affine: PlantAffine, ids: FormulaIds | None = None, *, free: bool = False,
                 end: int | None = None):
        self.affine = affine
        self.free = free
        self.T = affine.T if end is None else int(end)
        if self.T > affine.E:
            raise ValueError(f"bounds to step {self.T}, but the responses stop at {affine.E}")
        self.ids = FormulaIds() if ids is None else ids
        self._cache: dict[int, tuple[Array, Array]] = {}
        self._free: RobustnessBounds | None = None

    def free_twin(self) -> "RobustnessBounds":
        """The same bounds on the unsupported trajectory alone (shared formula ids)."""
        if self._free is None:
            self._free = RobustnessBounds(self.affine, self.ids, free=True, end=self.T)
        return self._free

    def seq(self, phi: Formula) -> tuple[Array, Array]:
        fid = self.ids(phi)
        hit = self._cache.get(fid)
        if hit is not None:
            return hit
        # children first, without recursion: a formula may nest hundreds deep
        stack: list[tuple[Formula, bool]] = [(phi, False)]
        while stack:
            f, ready = stack.pop()
            fi = self.ids(f)
            if fi in self._cache:
                continue
            if not ready:
                stack.append((f, True))
                stack.extend((c, False) for c in children(f) if self.ids(c) not in self._cache)
                continue
            self._cache[fi] = self._node(f)
        return self._cache[fid]

    def _node(self, phi: Formula) -> tuple[Array, Array]:
        """phi's bounds from its children's (already cached)."""
        T = self.T
        match phi:
            case Const(v):
                val = np.full(T + 1, INF if v else -INF)
                return val, val
            case Pred():
                pr = self.affine.rows(phi, self.T)
                n = T + 1
                if self.free:
                    return pr.free[:n], pr.free[:n]
                return pr.lo[:n] - pr.dropped[:n], pr.hi[:n] + pr.dropped[:n]
            case Input(_, lag, value):
                # set by the binaries, except where it reads past the sample at the horizon:
                # there every input is off (plant.model.extended_schedule); a read past the
                # span's end is of its last sample, as every signal's (monitor.semantics)
                lo, hi = np.full(T + 1, -INF), np.full(T + 1, INF)
                off = np.minimum(np.arange(T + 1) + lag, T) > self.affine.T
                lo[off] = hi[off] = -INF if value else INF
                return lo, hi
            case Pattern():  # +-inf, set by the binaries: never decided in advance
                return np.full(T + 1, -INF), np.full(T + 1, INF)
            case And(args):
                bs = [self.seq(a) for a in args]
                return np.min([b[0] for b in bs], axis=0), np.min([b[1] for b in bs], axis=0)
            case Or(args):
                bs = [self.seq(a) for a in args]
                return np.max([b[0] for b in bs], axis=0), np.max([b[1] for b in bs], axis=0)
            case Always(lo, hi, a) | Eventually(lo, hi, a) | Historically(lo, hi, a) | Once(lo, hi, a):
                L, U = self.seq(a)
                past = isinstance(phi, (Historically, Once))
                use_min = isinstance(phi, (Always, Historically))
                return (_window_reduce(L, lo, hi, T, past=past, use_min=use_min),
                        _window_reduce(U, lo, hi, T, past=past, use_min=use_min))
            case Until() | Release() | Since() | Trigger():
                return self._binary(phi)
            case When():
                return self._when(phi)
        raise TypeError(f"not a formula: {phi!r}")

    def _when(self, phi: When) -> tuple[Array, Array]:
        """Over every possible trigger: the supported one may be any step j >= k where the
        condition can hold up to the first where it must, or (when it need not come) the
        unsupported one, or none (the vacuous value)."""
        T = self.T
        Lc, Uc = self.seq(phi.cond)
        Lb, Ub = self.seq(phi.body)
        if uses_time(phi.body):  # t counts from the trigger: each step's bound is its own body's
            Lb, Ub = Lb.copy(), Ub.copy()
            for j in range(1, T + 1):
                lo_j, hi_j = self.seq(from_trigger(phi.body, j))
                Lb[j], Ub[j] = lo_j[j], hi_j[j]
        ref = free_reference(self, phi)
        vac = INF if phi.vacuous else -INF
        nxt = T + 1  # the unsupported trigger from k on
        outs = (np.empty(T + 1), np.empty(T + 1))
        lo_acc, hi_acc, sure = INF, -INF, False  # over the possible supported triggers from k
        for k in range(T, -1, -1):
            if ref[k]:
                nxt = k
            fb_lo, fb_hi = (Lb[nxt], Ub[nxt]) if nxt <= T else (vac, vac)
            if not phi.supported:
                outs[0][k], outs[1][k] = fb_lo, fb_hi
                continue
            if Lc[k] >= 0:
                lo_acc, hi_acc, sure = Lb[k], Ub[k], True
            elif Uc[k] >= 0:
                lo_acc, hi_acc = min(lo_acc, Lb[k]), max(hi_acc, Ub[k])
            outs[0][k] = lo_acc if sure else min(lo_acc, fb_lo)
            outs[1][k] = hi_acc if sure else max(hi_acc, fb_hi)
        return outs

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


def free_reference(bounds: RobustnessBounds, phi: When) -> tuple[bool, ...]:
    """Whether phi's condition holds on the plant's unsupported trajectory, per step 0..T.

    Always computed from the plant's free response, never read from ``phi.ref``: a spec bound
    for one scenario's trajectory may be encoded on another's (stlc.encode.when binds it)."""
    free = bounds if bounds.free else bounds.free_twin()
    return tuple(bool(v >= 0) for v in free.seq(phi.cond)[0])
