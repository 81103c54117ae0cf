"""Judging past the end of a trace (docs/semantics.md, "Beyond the horizon", issue 18).

The fast monitor's three-valued verdicts and bounds against the loop reference; the
judged span; and the bounds against actual continuations of the trace.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from stlc.logic.formula import Always, And, Const, CoreSpec, Eventually, Once, Or, Pred, Release, Requirement, Until
from stlc.logic.span import judged_end, reach
from stlc.monitor import evaluate, reference
from stlc.source import Span

from .strategies import formulas, traces

X = Pred((("x", 1.0),), 0.0)


def _spec(phi):
    return CoreSpec((Requirement("r", phi),), ts=0.5)


@settings(max_examples=150, deadline=None)
@given(formulas, traces(max_len=12))
def test_three_valued_verdicts_agree_with_the_loop_reference(phi, trace):
    r = evaluate(_spec(phi), trace).requirements["r"]
    verdict, low, high = reference.verdict(phi, trace)
    assert r.verdict == verdict
    if r.bounds is None:  # judged on the trace alone: decided, and then low = high = rho
        assert reach(phi) <= len(trace["x"]) - 1 and low == high == r.robustness
    else:
        assert r.bounds == (low, high)
        assert low <= r.robustness <= high


@settings(max_examples=60, deadline=None)
@given(formulas, traces(max_len=10), st.data())
def test_every_continuation_lies_within_the_bounds(phi, trace, data):
    """A continuation of the recording to the judged end has its robustness inside the bounds,
    so a decided verdict is the verdict of every continuation."""
    r = evaluate(_spec(phi), trace).requirements["r"]
    n = len(trace["x"])
    stop = judged_end(phi, n - 1)
    more = stop + 1 - n
    ext = {s: np.concatenate([v, np.array(data.draw(st.lists(st.integers(-6, 6).map(float), min_size=more,
                                                              max_size=more)))]) for s, v in trace.items()}
    full = reference.robustness(phi, ext)
    low, high = r.bounds if r.bounds is not None else (r.robustness, r.robustness)
    assert low <= full <= high
    if r.verdict != "inconclusive":
        assert (full >= 0) == (r.verdict == "holds")


def test_a_prediction_is_judged_on_its_tail_and_decided():
    # a prediction simulated past its horizon (T = 3): every sample judged on is known
    x = np.array([1.0, 1.0, 1.0, 1.0, -1.0, 1.0, 1.0])
    spec = CoreSpec((Requirement("late", Always(4, 5, X)), Requirement("bare", Always(0, None, X))), ts=0.5)
    res = evaluate(spec, {"x": x}, end=3).requirements
    assert res["late"].verdict == "fails" and res["late"].worst_time == 2.0 and res["late"].bounds is None
    # an operator without an interval ranges to the end of its judged span: the horizon here
    assert res["bare"].verdict == "holds" and res["bare"].robustness == 1.0
    assert reference.verdict(Always(4, 5, X), {"x": x}, end=3) == ("fails", -1.0, -1.0)


def test_the_judged_span_counts_bounded_windows_in_full():
    assert reach(Always(5, 10, X)) == 10
    assert reach(Eventually(0, 3, Always(2, None, X))) == 5  # without an interval: its lower bound
    assert reach(Pred((("x", 1.0),), 0.0, (4,))) == 4
    assert judged_end(Always(0, 3, X), 200) == 200  # fits: judged as before
    assert judged_end(Always(0, 300, X), 200) == 300


# Windows far longer than the trace (up to 90x), nested: the fast monitor's tail against the
# loop reference's.
_wide = st.builds(lambda lo, w: (lo, None if w is None else lo + w), st.integers(0, 120),
                  st.one_of(st.none(), st.integers(0, 3), st.integers(0, 240)))
_future_leaves = st.one_of(
    st.builds(lambda s, c, d: Pred(((s, 1.0),), c, (d,) if d else ()), st.sampled_from(["x", "y"]),
              st.sampled_from([0.0, 0.5, -1.0]), st.one_of(st.just(0), st.integers(-5, 150))),
    st.builds(Const, st.booleans()))


def _wide_ops(children):
    unary = st.builds(lambda op, iv, a: op(iv[0], iv[1], a), st.sampled_from([Always, Eventually, Once]), _wide,
                      children)
    binary = st.builds(lambda op, iv, a, b: op(iv[0], iv[1], a, b), st.sampled_from([Until, Release]), _wide,
                       children, children)
    nary = st.builds(lambda op, args: op(tuple(args)), st.sampled_from([And, Or]),
                     st.lists(children, min_size=1, max_size=3))
    return st.one_of(unary, binary, nary)


@settings(max_examples=100, deadline=None)
@given(st.recursive(_future_leaves, _wide_ops, max_leaves=4), traces(max_len=4))
def test_wide_windows_on_a_short_trace_agree_with_the_loop_reference(phi, trace):
    r = evaluate(_spec(phi), trace).requirements["r"]
    verdict, low, high = reference.verdict(phi, trace)
    assert r.verdict == verdict
    if r.bounds is not None:
        assert r.bounds == (low, high)


def test_a_requirement_judged_absurdly_far_past_the_trace_is_refused_clearly():
    import pytest

    from stlc.errors import TraceError

    x = {"x": np.array([1.0, 1.0, -1.0, 1.0])}
    for far in (10**302, 50_000_000):  # was: a ValueError inside numpy; 50 s and 400 MB per subformula
        spec = CoreSpec((Requirement("late", Always(0, far, X), span=Span(2, 1, 2, 5, 0, 4)),), ts=0.02, path="s.stl")
        with pytest.raises(TraceError, match=r"^s\.stl:2:1: error: requirement 'late' is judged [0-9.e+]+ s "
                                             r"\([0-9.e+]+ samples\) past the trace's end \(4 samples\)"):
            evaluate(spec, x)
    # up to the limit it is judged, on the whole tail
    near = Always(0, 1_000_003, X)
    r = evaluate(CoreSpec((Requirement("r", near),), ts=0.02), x).requirements["r"]
    assert r.verdict == "fails" and r.bounds == (-np.inf, -1.0)
