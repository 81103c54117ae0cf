"""A number is read as a file or a command line writes it, everywhere: Python's `float` and `int`
also take digit underscores ('1_0' is 10) and non-ASCII digits ('١٠' is 10), and so did the
spec language's numbers, `--set` values and plant key indices, a day's times and CSV cells, and
every numeric CLI option, while the trace readers (tests/monitor/test_number_text.py) refused
them. Each case below was accepted before stlc/numtext.py was shared."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.dsl import lower_text
from stlc.errors import PlantError, SpecError
from stlc.plant.overrides import split_key
from stlc.replay.conditions import parse_conditions
from stlc.replay.errors import ReplayError
from stlc.replay.times import parse_time

ARABIC_HALF = "\u0660.\u0665"  # 0.5 in Arabic-Indic digits


def _diagnostics(text: str, **kw) -> str:
    with pytest.raises(SpecError) as info:
        lower_text(text, ts=0.02, **kw)
    return str(info.value)


def test_a_spec_number_has_ascii_digits():
    assert "unexpected character" in _diagnostics(f"requirement r: always |df| <= {ARABIC_HALF} Hz\n")
    lower_text("requirement r: always |df| <= 0.5 Hz\n", ts=0.02)  # the plain spelling still reads


@pytest.mark.parametrize("value", ["-0.0_15", "-\u0660.\u0660\u0661", "1_0 Hz"])
def test_a_set_param_has_plain_digits(value):
    spec = "param eps = 0.0\nrequirement r: always |df| <= 0.5 Hz + eps\n"
    assert "E107" in _diagnostics(spec, params={"eps": value})


def test_a_plant_key_index_has_ascii_digits():
    with pytest.raises(PlantError, match="malformed key"):
        split_key("wtg[\u0661].support", path="p.toml")
    assert split_key("wtg[1].support", path="p.toml") == [("wtg", 1), ("support", None)]


@pytest.mark.parametrize("text", ["1_0", "\u0664\u0665\u0660", "\u0660\u0667:30"])
def test_a_day_time_has_plain_digits(text):
    assert parse_time(text) is None


def test_a_day_csv_cell_has_plain_digits():
    with pytest.raises(ReplayError, match=r"d\.csv:3:7: error: wind_speed: expected a number, got '1_0'"):
        parse_conditions("time,wind_speed\n00:00,10\n00:10,1_0\n", "d.csv", ("wtg1", "wtg2"))


@pytest.mark.parametrize("args", [
    ["compile", "specs/paper.stl", "--plant", "plants/microgrid.toml", "-o", "x.json", "--time-limit", "1_0"],
    ["compile", "specs/paper.stl", "--plant", "plants/microgrid.toml", "-o", "x.json", "--time-limit", "\u0661\u0660"],
    ["fmt", "specs/paper.stl", "--expand", "--ts", "0.0_2"],
    ["sweep", "show", ".", "--limit", "\u0661"],
])
def test_a_cli_number_has_plain_digits(args):
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, result.output
    assert "is not a number (ASCII digits, no '_')" in result.output
