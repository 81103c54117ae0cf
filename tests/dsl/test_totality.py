"""Whatever text is given, parsing (and lowering) gives a result or a SpecError, nothing else."""

from __future__ import annotations

from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from stlc.dsl import lower_text, parse_spec
from stlc.errors import SpecError
from tests.dsl.strategies import ALPHABET, TOKENS

ROOT = Path(__file__).resolve().parents[2]
SEEDS = [p.read_text() for p in sorted((ROOT / "specs").glob("*.stl"))]


def parses_or_spec_error(text: str) -> None:
    try:
        parse_spec(text, path="fuzz.stl")
    except SpecError as exc:
        assert exc.diagnostics and all(d.span.line >= 0 for d in exc.diagnostics)
        assert "fuzz.stl" in str(exc)
    try:
        lower_text(text, ts=0.02, path="fuzz.stl", signal_units={"df": "Hz", "x": ""})
    except SpecError:
        pass


random_text = st.lists(st.one_of(st.text(ALPHABET, max_size=6), st.sampled_from(TOKENS)), max_size=25).map(" ".join)


@given(random_text)
def test_random_token_soup(text: str) -> None:
    parses_or_spec_error(text)


@given(st.text(max_size=60))
def test_any_unicode(text: str) -> None:
    parses_or_spec_error(text)


@st.composite
def mutated(draw: st.DrawFn) -> str:
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 8)))
        text = text[:i] + draw(st.one_of(st.text(ALPHABET, max_size=3), st.sampled_from(TOKENS))) + text[j:]
    return text


@given(mutated())
def test_mutated_specs(text: str) -> None:
    parses_or_spec_error(text)


def test_deep_nesting_is_an_error_not_a_crash() -> None:
    parses_or_spec_error("(" * 5000 + "x >= 1" + ")" * 5000)
    parses_or_spec_error("not " * 3000 + "x >= 1")
