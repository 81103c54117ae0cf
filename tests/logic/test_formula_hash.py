"""Core nodes hash once (stlc.logic.formula._cache_hashes): the value the dataclass would give,
kept in a slot outside the fields, so equality, pickling and replace() are as before."""

from __future__ import annotations

import dataclasses
import pickle

from stlc.logic.formula import Always, And, Or, Pred, Until


def test_the_hash_is_the_generated_one_and_is_not_pickled() -> None:
    p = Pred((("x", 1.0), ("y", -2.0)), 0.5, (1, 0))
    f = Always(0, 3, Or((And((p, Pred((("y", 2.0),), 1.0))), Until(1, None, p, p))))
    assert hash(p) == hash((p.terms, p.const, p.lags))  # the frozen dataclass's: a tuple of the compared fields
    assert hash(f) == hash((f.lo, f.hi, f.arg)) and hash(f) == hash(f)
    state = pickle.dumps(f)
    assert b"_hash" not in state  # a str's hash differs between processes: never carried over
    g = pickle.loads(state)
    assert g == f and hash(g) == hash(f)
    h = dataclasses.replace(f, lo=1)
    assert h != f and hash(h) == hash((1, 3, f.arg))
    assert [x.name for x in dataclasses.fields(f)] == ["span", "lo", "hi", "arg"]


def test_a_wide_node_hashes_its_operands_once() -> None:
    calls = 0
    generated = Pred.__hash__

    class Counting(Pred):
        __slots__ = ()

        def __hash__(self) -> int:
            nonlocal calls
            calls += 1
            return generated(self)

    wide = And(tuple(Counting((("x", 1.0),), float(i)) for i in range(1000)))
    for _ in range(5):
        hash(Always(0, 1, wide))
    assert calls == 1000  # each operand once, not once per lookup of its parent
