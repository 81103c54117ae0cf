"""The fast monitor against the loop reference, and the semantics' algebraic laws."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

from stlc.errors import TraceError
from stlc.logic.formula import (
    Always,
    And,
    Const,
    Eventually,
    Historically,
    Once,
    Or,
    Pred,
    Release,
    Since,
    Trigger,
    Until,
    negate,
    subformulas,
)
from stlc.monitor import reference, robustness, robustness_signal, robustness_signals

from .strategies import BINARY, UNARY, formulas, traces

X = Pred((("x", 1.0),), 0.0)
Y = Pred((("y", 1.0),), -0.5)


def assert_same(fast: np.ndarray, ref: list[float]) -> None:
    ref_arr = np.array(ref, dtype=float)
    assert fast.shape == ref_arr.shape
    # equal infinities in equal places, finite values within 1e-12
    np.testing.assert_allclose(fast, ref_arr, rtol=0, atol=1e-12)


@given(formulas, traces())
def test_fast_equals_reference(phi, trace):
    assert_same(robustness_signal(phi, trace), reference.robustness_trace(phi, trace))


@settings(max_examples=30)
@given(formulas, traces(max_len=150))
def test_fast_equals_reference_on_longer_traces(phi, trace):
    # windows of up to 33 samples span several kernel blocks here
    assert_same(robustness_signal(phi, trace), reference.robustness_trace(phi, trace))


@given(formulas, traces())
def test_every_subformula_equals_reference(phi, trace):
    rho = robustness_signals(phi, trace)
    assert set(rho) == set(subformulas(phi))
    for psi, sig in rho.items():
        assert_same(sig, reference.robustness_trace(psi, trace))


@given(formulas, traces())
def test_negation_negates_exactly(phi, trace):
    assert np.array_equal(robustness_signal(negate(phi), trace), -robustness_signal(phi, trace))


@pytest.mark.parametrize("op", UNARY + BINARY, ids=lambda op: op.__name__)
@pytest.mark.parametrize("lo", [0, 1, 3, 36, 40])
@pytest.mark.parametrize("width", [0, 1, 2, 3, 4, 5, 7, 8, 13, 35, 36, 37, 60, None])
def test_every_window_shape(op, lo, width):
    """Window widths across the kernels' block and direct-loop boundaries, on N = 37."""
    rng = np.random.default_rng(lo * 100 + (width or 99))
    trace = {"x": rng.normal(size=37), "y": rng.integers(-2, 3, size=37).astype(float)}
    hi = None if width is None else lo + width
    phi = op(lo, hi, X) if op in UNARY else op(lo, hi, X, Y)
    assert_same(robustness_signal(phi, trace), reference.robustness_trace(phi, trace))


@pytest.mark.parametrize("inner", UNARY, ids=lambda op: op.__name__)
@pytest.mark.parametrize("outer", UNARY, ids=lambda op: op.__name__)
@pytest.mark.parametrize("lo, hi", [(0, 0), (0, 5), (2, 9), (3, None), (0, None), (30, 50)])
def test_windows_of_monotone_signals(outer, inner, lo, hi):
    """An unbounded operator's signal is monotone; windows over it take the shortcut."""
    rng = np.random.default_rng(7)
    trace = {"x": rng.normal(size=37)}
    for phi in (outer(lo, hi, inner(1, None, X)), outer(lo, hi, And((inner(0, None, X), inner(2, None, Y))))):
        assert_same(robustness_signal(phi, trace | {"y": -trace["x"]}), reference.robustness_trace(phi, trace | {"y": -trace["x"]}))


def test_empty_windows_give_the_identities():
    trace = {"x": np.array([1.0, -2.0, 3.0])}
    assert robustness_signal(Eventually(3, 5, X), trace).tolist() == [-np.inf] * 3
    assert robustness_signal(Always(5, None, X), trace).tolist() == [np.inf] * 3
    assert robustness_signal(Once(1, 4, X), trace)[0] == -np.inf
    assert robustness_signal(Historically(1, None, X), trace)[0] == np.inf
    assert robustness_signal(Until(3, 4, X, X), trace).tolist() == [-np.inf] * 3
    assert robustness_signal(Release(3, None, X, X), trace).tolist() == [np.inf] * 3
    assert robustness_signal(Since(2, 2, X, X), trace).tolist() == [-np.inf, -np.inf, -2.0]
    assert robustness_signal(Trigger(1, 1, X, X), trace).tolist() == [np.inf, 1.0, 3.0]


def test_windows_truncate_at_the_end_of_the_trace():
    trace = {"x": np.array([1.0, -2.0, 3.0, 0.5])}
    assert robustness_signal(Always(1, 10, X), trace).tolist() == [-2.0, 0.5, 0.5, np.inf]
    assert robustness_signal(Once(0, 2, X), trace).tolist() == [1.0, 1.0, 3.0, 3.0]


def test_until_is_inclusive_of_the_witness_sample():
    # left fails exactly where right holds: min over j in k..k' includes k'.
    trace = {"x": np.array([2.0, -1.0]), "y": np.array([-5.0, 4.5])}
    phi = Until(0, 1, X, Y)  # Y = y - 0.5
    assert robustness_signal(phi, trace).tolist() == [-1.0, -1.0]
    assert robustness_signal(Since(0, 1, X, Y), trace).tolist() == [-5.5, -1.0]


def test_predicates_are_affine_and_constants_infinite():
    trace = {"x": np.array([1.0, 2.0]), "y": np.array([10.0, 20.0])}
    phi = Pred((("x", 2.0), ("y", -0.5)), 3.0)
    assert robustness_signal(phi, trace).tolist() == [0.0, -3.0]
    assert robustness_signal(Const(True), trace).tolist() == [np.inf, np.inf]
    assert robustness_signal(And((Const(False), X)), trace).tolist() == [-np.inf, -np.inf]
    assert robustness_signal(Or(()), trace).tolist() == [-np.inf, -np.inf]
    assert robustness(Eventually(0, None, X), trace) == 2.0


def test_shifted_terms_clip_at_both_ends_of_the_trace():
    trace = {"x": np.array([1.0, -2.0, 3.0, 0.5])}
    past = Pred((("x", 1.0),), 0.0, (-1,))  # x(k - 1); x(0) before the trace
    future = Pred((("x", 1.0),), 0.0, (2,))  # x(k + 2); x(N-1) after it
    rate = Pred((("x", 1.0), ("x", -1.0)), 0.0, (0, -1))  # x(k) - x(k - 1)
    far = Pred((("x", 2.0),), 1.0, (-9,))  # past the start at every k
    cases = [(past, [1.0, 1.0, -2.0, 3.0]), (future, [3.0, 0.5, 0.5, 0.5]),
             (rate, [0.0, -3.0, 5.0, -2.5]), (far, [3.0, 3.0, 3.0, 3.0])]
    for phi, expected in cases:
        assert robustness_signal(phi, trace).tolist() == expected
        assert reference.robustness_trace(phi, trace) == expected
        assert robustness_signal(negate(phi), trace).tolist() == [-v for v in expected]


def test_lags_are_part_of_a_predicates_identity():
    assert Pred((("x", 1.0),), 0.0, (0,)) == X and hash(Pred((("x", 1.0),), 0.0, (0,))) == hash(X)
    assert Pred((("x", 1.0),), 0.0, (-1,)) != X
    assert Pred((("x", 1.0),), 0.0, (-1,)) != Pred((("x", 1.0),), 0.0, (1,))
    assert Pred((("x", 1.0),), 0.0, (np.int64(-1),)) == Pred((("x", 1.0),), 0.0, (-1,))
    with pytest.raises(ValueError):
        Pred((("x", 1.0),), 0.0, (1, 2))
    with pytest.raises(TypeError):
        Pred((("x", 1.0),), 0.0, (0.5,))


def test_only_the_root_is_kept_on_request():
    trace = {"x": np.arange(5.0)}
    phi = Always(0, 2, Eventually(1, 1, X))
    assert set(robustness_signals(phi, trace, keep=())) == {phi}


def test_shared_subformulas_are_computed_once():
    calls = []
    trace = {"x": np.arange(6.0)}
    inner = Eventually(0, 2, X)
    phi = And((Always(0, 1, inner), Once(0, 1, inner)))
    robustness_signals(phi, trace, progress=lambda done, total: calls.append(total))
    assert calls[-1] == 5  # X, inner, Always, Once, And


def test_bad_signals_are_trace_errors():
    with pytest.raises(TraceError, match="did you mean 'x'"):
        robustness_signal(Pred((("xx", 1.0),), 0.0), {"x": np.zeros(3)})
    with pytest.raises(TraceError, match="3 samples, expected 2"):
        robustness_signal(And((X, Y)), {"x": np.zeros(2), "y": np.zeros(3)})
    with pytest.raises(TraceError, match="NaN at sample 1"):
        robustness_signal(X, {"x": np.array([0.0, np.nan])})
    with pytest.raises(TraceError, match="no samples"):
        robustness_signal(X, {"x": np.zeros(0)})


@given(formulas, traces())
def test_signals_never_alias_each_other_or_the_trace(phi, trace):
    rho = robustness_signals(phi, trace)
    arrays = list(rho.values()) + list(trace.values())
    for i, a in enumerate(arrays):
        assert not any(np.shares_memory(a, b) for b in arrays[i + 1 :])
    root = robustness_signal(phi, trace)
    assert not any(np.shares_memory(root, y) for y in trace.values())


@pytest.mark.parametrize(
    "phi, expected",
    [
        (Always(1, 10, X), [-2.0, 0.5, 0.5, np.inf]),
        (Eventually(0, 1, X), [1.0, 3.0, 3.0, 0.5]),
        (Once(0, 2, X), [1.0, 1.0, 3.0, 3.0]),
        (Historically(1, 1, X), [np.inf, 1.0, -2.0, 3.0]),
        (Eventually(5, 6, X), [-np.inf] * 4),
        (Release(0, 1, X, Pred((("x", -1.0),), 0.0)), [1.0, 2.0, 3.0, 0.5]),
    ],
)
def test_the_worked_examples_of_docs_semantics(phi, expected):
    trace = {"x": np.array([1.0, -2.0, 3.0, 0.5])}
    assert robustness_signal(phi, trace).tolist() == expected
    assert reference.robustness_trace(phi, trace) == expected
