"""Infeasible specs: a minimal clashing subset by deletion filtering, and the clashing steps."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stlc_fixtures import absle, afr_plant

from stlc.dsl import lower_text
from stlc.errors import EncodeError
from stlc.logic.formula import Always, And, CoreSpec, Pred, Requirement
from stlc.monitor import robustness
from stlc.pipeline.compiler import compile_schedule
from stlc.pipeline.explain import explain_infeasible, split_parts
from stlc.solve import Status
from stlc.source import Source, Span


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
    text = ex.render(spec, plant.ts, _source(spec))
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
    text = ex.render(spec, plant.ts, _source(spec))
    assert "with margin 0.3" in text and "the margins make the spec infeasible" in text
    # Without a margin nothing is said about margins.
    never = CoreSpec((Requirement("never", Always(0, None, Pred((("df", 1.0),), -0.1))),), plant.ts)
    plain = explain_infeasible(never, plant)
    assert plain.holds_without_margins is None and "margin" not in plain.render(never, plant.ts, _source(never))


# ---- requirements split into their parts ---------------------------------------------------

NADIR = "requirement nadir: always |df| <= 0.5\n"
LIMIT = "always wtg1.dwr + wtg2.dwr >= -0.01"  # the WTGs may hardly slow down: no support


def _source(spec: CoreSpec) -> Source | None:
    """The spec's text, for the carets (the explainer reads no file)."""
    path = Path(spec.path)
    return Source(path.read_text(encoding="utf-8"), spec.path) if path.is_file() else None


def _spec(tmp_path, text: str, name: str = "band.stl") -> CoreSpec:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return lower_text(text, ts=0.02, path=str(path))


@pytest.fixture(scope="module")
def alone(tmp_path_factory):
    """The clash when the conjunct is a requirement of its own (the unsplit explainer's case)."""
    spec = _spec(tmp_path_factory.mktemp("alone"), NADIR + f"requirement band: {LIMIT}\n")
    return explain_infeasible(spec, afr_plant(horizon=1.0))


def _col(text: str, line: int, what: str) -> int:
    return text.splitlines()[line - 1].index(what) + 1


def test_a_clashing_conjunct_is_reported_with_its_span_and_window(tmp_path, alone):
    plant = afr_plant(horizon=1.0)  # the nadir would come at 1.04 s: the clash is well before
    text = NADIR + f"requirement band: always[0, 1] |wtg1.dwr| <= 2 and {LIMIT}\n"
    spec = _spec(tmp_path, text)
    ex = explain_infeasible(spec, plant)
    assert ex.requirements == ["nadir", "band"]
    rendered = ex.render(spec, plant.ts, _source(spec))
    col = _col(text, 2, LIMIT)
    assert (f"band.stl:2:{col}: error: requirement 'band' cannot hold (its part `{LIMIT}`) "
            "together with 'nadir'") in rendered
    assert "       | " + " " * (col - 1) + "^" * len(LIMIT) + "\n" in rendered
    assert "|wtg1.dwr| <= 2`" not in rendered and rendered.count("error:") == 2
    # The conjunct clashes exactly where it would as a requirement of its own.
    assert alone.windows["band"] == ex.windows["band"]
    assert ex.windows["nadir"] == alone.windows["nadir"]
    a, b = ex.windows["band"]
    assert f"it clashes at step {a} (t = " in rendered if a == b else f"it clashes at steps {a}..{b}" in rendered
    assert [(p.requirement, p.index, p.count, p.window) for p in ex.parts] == [
        ("nadir", 1, 1, ex.windows["nadir"]), ("band", 2, 2, ex.windows["band"])]


def test_always_is_distributed_over_and(tmp_path, alone):
    plant = afr_plant(horizon=1.0)
    limit = LIMIT.removeprefix("always ")
    text = NADIR + f"requirement band: always (|wtg1.dwr| <= 2 and {limit})\n"
    spec = _spec(tmp_path, text)
    ex = explain_infeasible(spec, plant)
    col = _col(text, 2, limit)
    rendered = ex.render(spec, plant.ts, _source(spec))
    assert (f"band.stl:2:{col}: error: requirement 'band' cannot hold (its part `{LIMIT}`) "
            "together with 'nadir'") in rendered
    assert "       | " + " " * (col - 1) + "^" * len(limit) + "\n" in rendered
    assert ex.windows["band"] == alone.windows["band"]
    assert [(p.requirement, p.index) for p in ex.parts] == [("nadir", 1), ("band", 2)]
    band = spec.requirement("band").formula
    parts = split_parts(spec)
    # |wtg1.dwr| <= 2 stays one part (its two predicates share a span), the limit is the other
    assert [p.formula for p in parts[1:]] == [Always(0, None, And(band.arg.args[:2])),
                                              Always(0, None, band.arg.args[2])]


def test_parts_inherit_their_requirements_margin(tmp_path):
    plant = afr_plant(horizon=2.0)
    # |df| <= 0.5 holds with some schedule, but not with margin 0.3 (see the test above);
    # wtg1.dwr <= 5 holds with margin 0.3 under every schedule (dwr stays near 0).
    text = "requirement band: always wtg1.dwr <= 5 and always |df| <= 0.5\n"
    spec = _spec(tmp_path, text)
    ex = explain_infeasible(spec, plant, margins={"band": 0.3})
    rendered = ex.render(spec, plant.ts, _source(spec))
    assert "(its part `always |df| <= 0.5`) on this plant" in rendered and "with margin 0.3" in rendered
    assert ex.margins == {"band": 0.3} and ex.holds_without_margins is True
    alone_spec = _spec(tmp_path, "requirement band: always |df| <= 0.5\n", "alone.stl")
    alone = explain_infeasible(alone_spec, plant, margins=0.3)
    assert ex.windows["band"] == alone.windows["band"]
    assert [(p.requirement, p.index) for p in ex.parts] == [("band", 2)]
    # margins given for unknown requirements are refused, as by a compile
    with pytest.raises(EncodeError):
        explain_infeasible(spec, plant, margins={"band#2": 0.3})


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=12, max_size=12), st.lists(st.floats(-1, 1), min_size=12, max_size=12))
def test_the_split_is_exact(xs, ys):
    """rho(requirement) = min over its parts, on any trace: each part may keep the margin."""
    text = ("requirement r: always[0.02, 0.1] (x >= 0.1 and (y <= 0.5 and always[0, 0.04] |x - y| <= 1)) "
            "and eventually y >= 0 and always (x <= 0.9 or y <= 0.9)\n")
    spec = lower_text(text, ts=0.02)
    parts = split_parts(spec)
    assert len(parts) == 5 and {p.requirement for p in parts} == {"r"}
    assert len({p.key for p in parts}) == 5 and "r" not in {p.key for p in parts}
    sig = {"x": xs, "y": ys}
    assert robustness(spec.requirements[0].formula, sig) == min(robustness(p.formula, sig) for p in parts)


@pytest.mark.parametrize("formula, texts", [
    ("always[0, 1] x >= 1 and always (y >= 2 && # a comment\n  (x <= 3))",
     ["always[0, 1] x >= 1", "always y >= 2", "always x <= 3"]),
    ("G[0, 1] (x >= 1 and always[0, 1] (y >= 2 and x <= 3))",
     ["G[0, 1] x >= 1", "G[0, 1] always[0, 1] y >= 2", "G[0, 1] always[0, 1] x <= 3"]),
    ("always (|x| <= 1 and y >= 2)", ["always |x| <= 1", "always y >= 2"]),
    # a negation outside a part's text: the text is not the part, so it is not quoted
    ("not (x < 1 or y < 2)", [None, None]),
    ("not eventually (x < 1 or y < 2)", [None, None]),
    ("not (x < 1) and y >= 2", [None, "y >= 2"]),
    ("x >= 1 and not (y < 2)", ["x >= 1", None]),
    ("not (x < 1 -> y < 2)", [None, None]),
    # the lowering flattens a negated `or` into the enclosing `and`: only its own parts go unquoted
    ("always x >= 1 and not (eventually y < 0 or false)", ["always x >= 1", None, None]),
    ("x >= 1 and not (x < 1 or y < 2) and (y >= 2)", ["x >= 1", None, None, "y >= 2"]),
])
def test_a_part_is_quoted_only_as_written(formula, texts):
    text = f"param c = 1\nrequirement r: {formula}\n"
    spec = lower_text(text, ts=0.02)
    parts = split_parts(spec)
    assert [p.text(Source(text)) for p in parts] == texts
    assert [p.label(Source(text)) for p in parts] == [f"`{t}`" if t else f"{i} of {len(texts)}"
                                                      for i, t in enumerate(texts, 1)]


def test_what_cannot_be_pointed_at_is_not_split():
    # |x| <= 1 lowers to two predicates with one span; an `and` without spans (made by hand)
    # and `not (a <-> b)` give nothing to point at either.
    spec = lower_text("requirement r: always |x| <= 1\nrequirement s: not (x < 1 <-> y < 2)\n", ts=0.02)
    assert [(p.key, p.count) for p in split_parts(spec)] == [("r", 1), ("s", 1)]
    hand = CoreSpec((Requirement("n", Always(0, None, absle("df", 0.5))),), 0.02)
    assert [(p.key, p.formula) for p in split_parts(hand)] == [("n", hand.requirements[0].formula)]


def test_part_names_cannot_take_a_users_name():
    # '#' cannot be written in a name of the language, but a spec made by hand may use it
    p1 = Pred((("x", 1.0),), -1.0, span=Span(1, 1, 1, 5, 0, 4))
    p2 = Pred((("y", 1.0),), -2.0, span=Span(1, 10, 1, 15, 9, 14))
    spec = CoreSpec((Requirement("r#1", Pred((("x", 1.0),), 0.0)), Requirement("r", And((p1, p2)))), 0.02)
    keys = [p.key for p in split_parts(spec)]
    assert keys[0] == "r#1" and len(set(keys)) == 3 and keys[1].startswith("r#1")


def test_cli_points_at_the_clashing_conjunct(tmp_path):
    from click.testing import CliRunner

    from stlc.cli import main

    plant = Path(__file__).resolve().parents[2] / "plants" / "microgrid.toml"
    limits = ("wtg1.dwr >= -0.01", "wtg2.dwr >= -0.01")  # either WTG alone cannot hold the nadir
    text = ("requirement nadir: always |df| <= 0.5 Hz\n"
            f"requirement band: always[0, 1] |wtg1.dwr| <= 2 and always ({limits[0]} and {limits[1]})\n")
    spec = tmp_path / "band.stl"
    spec.write_text(text, encoding="utf-8")
    r = CliRunner().invoke(main, ["compile", str(spec), "--plant", str(plant), "--set", "schedule.horizon=1", "--json"])
    assert r.exit_code == 1, r.stderr
    # Either WTG's limit alone clashes with the nadir; deletion filtering keeps one of them.
    (limit,) = [w for w in limits if f"error: requirement 'band' cannot hold (its part `always {w}`) "
                "together with 'nadir'" in r.stderr]
    col = _col(text, 2, limit)
    line = text.splitlines()[1]
    assert f"{spec}:2:{col}: error: requirement 'band'" in r.stderr
    assert f"   2 | {line}\n       | {' ' * (col - 1)}{'^' * len(limit)}\n       = it clashes at step" in r.stderr
    data = json.loads(r.stdout)
    assert data["status"] == "infeasible" and data["requirements"] == ["nadir", "band"]
    (band,) = [p for p in data["parts"] if p["requirement"] == "band"]
    assert band["text"] == f"always {limit}" and (band["part"], band["of"]) == (2 + limits.index(limit), 3)
    assert (band["line"], band["col"], band["end_col"]) == (2, col, col + len(limit))
    assert band["window"] == data["windows"]["band"] and len(band["window_s"]) == 2
