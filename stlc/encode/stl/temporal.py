"""The temporal operators: unbounded ones as chains of literals ("settled from k on"), wide bounded
windows through block literals, and Until/Release/Since/Trigger rewritten with unary operators."""

from __future__ import annotations

from stlc.encode.analysis import future_window, past_window
from stlc.encode.stl.context import EncoderContext, LitOrConst, _neg
from stlc.logic.formula import (
    Always,
    And,
    Const,
    Eventually,
    Formula,
    Historically,
    Once,
    Or,
    Release,
    Since,
    Until,
)
from stlc.milp.ir import Lit, VarKind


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


class TemporalEncoding(EncoderContext):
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
