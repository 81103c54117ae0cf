"""Literals: a memoised binary z with z => phi(k), or True/False when phi(k) is decided; an input's
literal is its own binary b(j)."""

from __future__ import annotations

from stlc.encode.stl.context import EncoderContext, LitOrConst
from stlc.encode.stl.temporal import expand_binary
from stlc.errors import EncodeError
from stlc.logic.formula import (
    Always,
    And,
    Eventually,
    Formula,
    Historically,
    Input,
    Once,
    Or,
    Release,
    Since,
    Trigger,
    Until,
)
from stlc.milp.ir import Lit


class LiteralEncoding(EncoderContext):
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
