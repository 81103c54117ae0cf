"""Infeasible specs: a minimal clashing subset by deletion filtering, and the clashing steps."""

from __future__ import annotations

from stlc.compiler import compile_schedule
from stlc.explain import explain_infeasible
from stlc.logic.formula import Always, CoreSpec, Pred, Requirement
from stlc.solve import Status
from stlc.source import Span
from stlc_fixtures import absle, afr_plant


def test_minimal_subset_and_window():
    plant = afr_plant(horizon=2.0)
    nadir = Requirement("nadir", Always(0, None, absle("df", 0.5)), Span(1, 1, 1, 30))
    # the WTGs may hardly slow down: support is all but forbidden
    still = Requirement("still", Always(0, None, Pred((("wtg1.dwr", 1.0), ("wtg2.dwr", 1.0)), 0.01)), Span(2, 1, 2, 30))
    loose = Requirement("loose", Always(0, None, absle("wtg1.dwr", 2.0)), Span(3, 1, 3, 30))
    spec = CoreSpec((loose, nadir, still), plant.ts, path="clash.stl")
    assert compile_schedule(spec, plant).status is Status.INFEASIBLE
    for alone in (CoreSpec((nadir, loose), plant.ts), CoreSpec((still, loose), plant.ts)):
        assert compile_schedule(alone, plant).status is Status.OPTIMAL
    ex = explain_infeasible(spec, plant)
    assert sorted(ex.requirements) == ["nadir", "still"]
    first, last = ex.windows["nadir"]
    # without support the nadir is at 1.04 s (step 52) and |df| first exceeds 0.5 near 0.6 s:
    # the clash must contain a step where the unsupported frequency is out of bounds
    assert 0 <= first <= last <= 60
    text = ex.render(spec, plant.ts)
    assert "clash.stl:1:1: error: requirement 'nadir' cannot hold together with 'still'" in text
    assert "clashes at step" in text


def test_single_impossible_requirement():
    plant = afr_plant(horizon=2.0)
    spec = CoreSpec((Requirement("never", Always(0, None, Pred((("df", 1.0),), -0.1))),), plant.ts)
    ex = explain_infeasible(spec, plant)
    assert ex.requirements == ["never"]
    assert ex.windows["never"] == (0, 0)  # df(0) = 0 < 0.1 already


def test_a_margin_that_makes_the_spec_infeasible_is_named():
    plant = afr_plant(horizon=2.0)
    nadir = Requirement("nadir", Always(0, None, absle("df", 0.5)), Span(1, 1, 1, 30))
    spec = CoreSpec((nadir,), plant.ts, path="m.stl")
    assert compile_schedule(spec, plant).status is Status.OPTIMAL
    assert compile_schedule(spec, plant, margins=0.3).status is Status.INFEASIBLE
    ex = explain_infeasible(spec, plant, margins=0.3)
    assert ex.requirements == ["nadir"] and ex.margins == {"nadir": 0.3} and ex.holds_without_margins is True
    text = ex.render(spec, plant.ts)
    assert "with margin 0.3" in text and "the margins make the spec infeasible" in text
    # Without a margin nothing is said about margins.
    never = CoreSpec((Requirement("never", Always(0, None, Pred((("df", 1.0),), -0.1))),), plant.ts)
    plain = explain_infeasible(never, plant)
    assert plain.holds_without_margins is None and "margin" not in plain.render(never, plant.ts)
