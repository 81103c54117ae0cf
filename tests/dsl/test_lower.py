"""Lowering: params and overrides, units, absolute values, NNF, and whole-sample intervals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from stlc import logic
from stlc.dsl import lower_text
from stlc.errors import SpecError
from stlc.logic import Always, And, Eventually, Or, Pred
from stlc.monitor.reference import robustness

UNITS = {"df": "Hz", "x": "", "y": ""}


def core(text: str, **kw) -> logic.Formula:
    spec = lower_text(text, ts=0.02, signal_units=kw.pop("units", UNITS), **kw)
    return spec.requirements[0].formula


def test_paper_recovery_requirement() -> None:
    text = "param eps = 0\nparam fc = 0.45 Hz + eps\nalways (|df| >= fc -> eventually[0, 1] always |df| <= fc)"
    band = And((Pred((("df", -1.0),), 0.435), Pred((("df", 1.0),), 0.435)))
    got = core(text, params={"eps": "-0.015"})
    assert got == Always(0, None, Or((band, Eventually(0, 50, Always(0, None, band)))))


def test_units_convert_to_the_signals_unit() -> None:
    assert core("df <= 500 mHz") == Pred((("df", -1.0),), 0.5)
    assert core("df <= 0.5", units={"df": "mHz"}) == Pred((("df", -1.0),), 0.5)
    assert core("df <= 0.5 Hz", units={"df": "mHz"}) == Pred((("df", -1.0),), 500.0)
    assert core("always[0, 500 ms] x >= 0") == Always(0, 25, Pred((("x", 1.0),), 0.0))


def test_abs_forms_keep_the_literal_robustness() -> None:
    # 2*|x - 1| >= 1 has robustness 2|x-1| - 1
    f = core("2 * |x - 1| >= 1")
    for v in (-1.0, 0.2, 1.0, 3.0):
        assert robustness(f, {"x": [v]}) == pytest.approx(2 * abs(v - 1) - 1)
    g = core("3 >= |x| * 2")
    for v in (-2.0, 0.0, 1.0):
        assert robustness(g, {"x": [v]}) == pytest.approx(3 - 2 * abs(v))


def test_set_override_recomputes_dependent_params() -> None:
    a = core("param eps = 0\nparam fc = 0.45 + eps\ndf <= fc", params={"eps": -0.015})
    b = core("param eps = 0\nparam fc = 0.45 + eps\ndf <= fc", params={"eps": "-15 mHz"})
    assert a == b == Pred((("df", -1.0),), 0.435)


def test_unknown_override_is_an_error() -> None:
    with pytest.raises(SpecError, match="no param 'epss'"):
        core("param eps = 0\ndf <= eps", params={"epss": "1"})


def test_bound_within_tolerance_of_a_step_rounds() -> None:
    assert core("eventually[0, 0.06000000000000001] x >= 0") == Eventually(0, 3, Pred((("x", 1.0),), 0.0))
    with pytest.raises(SpecError, match="not a whole number of samples"):
        core("eventually[0, 0.0601] x >= 0")


def test_requirement_names() -> None:
    spec = lower_text("requirement nadir: always |df| <= 0.5\nalways x >= 0", ts=0.02)
    assert [r.name for r in spec.requirements] == ["nadir", "always x >= 0"]
    assert spec.requirements[0].span is not None and spec.requirements[0].span.line == 1


ops = st.sampled_from(["always", "eventually", "historically", "once"])
leaf = st.sampled_from(["x >= 0.1", "y < -0.2", "|x - y| <= 0.3", "x + 2 * y > 0", "true", "false"])


@st.composite
def surface(draw: st.DrawFn, depth: int = 3) -> str:
    if depth == 0 or draw(st.booleans()):
        return draw(leaf)
    kind = draw(st.sampled_from(["not", "and", "or", "->", "<->", "temporal", "until", "since"]))
    a = draw(surface(depth - 1))
    if kind == "not":
        return f"not ({a})"
    if kind == "temporal":
        lo = draw(st.integers(0, 3))
        iv = draw(st.sampled_from(["", f"[{lo * 0.02:g}, {(lo + draw(st.integers(0, 3))) * 0.02:g}]"]))
        return f"{draw(ops)}{iv} ({a})"
    b = draw(surface(depth - 1))
    if kind in ("until", "since"):
        return f"({a}) {kind}[0, 0.04] ({b})"
    return f"({a}) {kind} ({b})"


@given(surface(), st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=8))
def test_negation_and_connectives_are_exact(text: str, samples) -> None:
    sig = {"x": np.array([s[0] for s in samples]), "y": np.array([s[1] for s in samples])}
    f, nf = core(text), core(f"not ({text})")
    assert robustness(nf, sig) == -robustness(f, sig)
    g = core(f"({text}) -> x >= 0")
    assert robustness(g, sig) == max(-robustness(f, sig), robustness(core("x >= 0"), sig))
    h = core(f"({text}) <-> x >= 0")
    p, q = robustness(f, sig), robustness(core("x >= 0"), sig)
    assert robustness(h, sig) == max(min(p, q), min(-p, -q))
