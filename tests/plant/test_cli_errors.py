"""Malformed plant files, case by case, through the CLI: exit 2, file and key path, no traceback."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from stlc.cli import main
from tests.plant.helpers import LINEAR, MICROGRID

BASE = MICROGRID.read_text(encoding="utf-8")


def _replace_last(text: str, old: str, new: str) -> str:
    i = text.rindex(old)
    return text[:i] + new + text[i + len(old) :]


def _replace_first(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _single_wtg(text: str) -> str:
    """[wtg] (one table) instead of [[wtg]] (an array of them): the second WTG is cut out."""
    first = text.index("[[wtg]]")
    second = text.index("[[wtg]]", first + 1)
    text = text[:second] + text[text.index("[contingency]") :]
    return text.replace("[[wtg]]", "[wtg]", 1)


# (id, mutation of the paper's file, key path expected in the message, words expected)
CASES = [
    ("unknown-key", lambda t: _replace_first(t, "horizon = 4.0", "horizon = 4.0\nhorizn = 5.0"),
     "schedule.horizn", ["unknown key 'horizn'", "did you mean 'horizon'"]),
    ("unknown-table", lambda t: _replace_first(t, "[objective]", "[objectiv]\nx = 1\n[objective]"),
     "objectiv", ["unknown key 'objectiv'", "did you mean 'objective'"]),
    ("unknown-key-in-wtg", lambda t: _replace_last(t, "support = -0.05", "support = -0.05\nsuport = 1"),
     "wtg[1].suport", ["unknown key", "did you mean 'support'"]),
    ("missing-key", lambda t: _replace_first(t, "H = 4.0 ", "# H removed "),
     "dg.H", ["missing key"]),
    ("missing-table", lambda t: _replace_first(t, "[contingency]\nload_step = 0.7", ""),
     "contingency", ["missing key"]),
    ("wrong-type", lambda t: _replace_last(t, "B = 2.5741", 'B = "abc"'),
     "wtg[1].reduced.B", ["expected a number, got string 'abc'"]),
    ("bool-is-not-a-number", lambda t: _replace_first(t, "support = -0.05", "support = true"),
     "wtg[0].support", ["expected a number, got boolean true"]),
    ("zero-time-constant", lambda t: _replace_first(t, "tau_g = 0.5", "tau_g = 0"),
     "dg.tau_g", ["must be positive"]),
    ("negative-time-constant", lambda t: _replace_first(t, "tau_d = 0.1", "tau_d = -0.1"),
     "dg.tau_d", ["must be positive"]),
    ("zero-ts", lambda t: _replace_first(t, "ts = 0.02", "ts = 0.0"),
     "schedule.ts", ["must be positive"]),
    ("negative-inertia", lambda t: _replace_first(t, "H = 4.0", "H = -4.0"),
     "dg.H", ["must be positive"]),
    ("horizon-not-whole", lambda t: _replace_first(t, "horizon = 4.0", "horizon = 4.01"),
     "schedule.horizon", ["not a whole number of steps", "200.5"]),
    ("nan", lambda t: _replace_last(t, "C = 0.2550", "C = nan"),
     "wtg[1].reduced.C", ["finite", "nan"]),
    ("inf", lambda t: _replace_first(t, "load_step = 0.7", "load_step = inf"),
     "contingency.load_step", ["finite", "inf"]),
    ("bad-kind", lambda t: _replace_first(t, 'kind = "microgrid"', 'kind = "microgird"'),
     "kind", ["expected one of", "did you mean 'microgrid'"]),
    ("wtg-not-array", lambda t: _single_wtg(t), "wtg", ["expected an array of tables", "write [[wtg]]"]),
    ("no-wtg", lambda t: t[: t.index("[[wtg]]")] + t[t.index("[contingency]"):], "wtg",
     ["a microgrid needs at least one [[wtg]]"]),  # was a bare "missing key"
    ("wtg-without-model", lambda t: _replace_last(t, "\n[wtg.reduced]\n", "\n[wtg.reducd]\n"),
     "wtg[1]", ["needs [wtg.reduced]", "did you mean 'reduced'"]),
    ("duplicate-wtg-name", lambda t: _replace_first(t, 'name = "wtg2"', 'name = "wtg1"'),
     "wtg[1].name", ["duplicate WTG name 'wtg1'"]),
    ("bad-toml-syntax", lambda t: _replace_first(t, "H = 4.0", "H = "),
     None, ["invalid TOML"]),
]


def _run(args: list[str]):
    result = CliRunner().invoke(main, args)
    return result, result.output


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_malformed_plant_file(case, tmp_path: Path) -> None:
    _, mutate, key, words = case
    f = tmp_path / "broken.toml"
    f.write_text(mutate(BASE), encoding="utf-8")
    result, text = _run(["plant", "show", str(f)])
    assert result.exit_code == 2, text
    assert "Traceback" not in text
    assert str(f) in text  # names the file
    if key is not None:
        assert f"{f}: {key}: error:" in text
    for w in words:
        assert w in text, (w, text)
    assert result.stdout == ""  # diagnostics go to stderr only


SET_CASES = [
    (["--set", "schedule.horizn=5"], "schedule.horizn", ["unknown key 'horizn'", "did you mean 'horizon'", "--set"]),
    (["--set", "contingency.load_step=abc"], "contingency.load_step", ["expected a number, got string 'abc'", "--set"]),
    (["--set", "schedule.horizon=4.01"], "schedule.horizon", ["not a whole number of steps"]),
    (["--set", "wtg.0.support=-0.04"], "wtg.0.support", ["wtg[0]"]),
    (["--set", "wtg[2].support=-0.04"], "wtg[2].support", ["out of range", "2 entries"]),
    (["--set", "wtg[0].reduced.A=nan"], "wtg[0].reduced.A", ["finite"]),
    (["--set", "dg=3"], "dg", ["not a single value"]),
    (["--set", "trigger.threshold=-1"], "trigger.threshold", ["must be positive"]),
]


@pytest.mark.parametrize("args,key,words", SET_CASES, ids=[c[1] + "-" + str(i) for i, c in enumerate(SET_CASES)])
def test_bad_overrides(args: list[str], key: str, words: list[str]) -> None:
    result, text = _run(["plant", "show", str(MICROGRID), *args])
    assert result.exit_code == 2, text
    assert "Traceback" not in text
    assert f"microgrid.toml: {key}: error:" in text
    for w in words:
        assert w in text, (w, text)


def test_missing_file(tmp_path: Path) -> None:
    result, text = _run(["plant", "show", str(tmp_path / "nope.toml")])
    assert result.exit_code == 2 and "nope.toml" in text and "Traceback" not in text


def test_linear_shape_error_names_the_matrix(tmp_path: Path) -> None:
    f = tmp_path / "lin.toml"
    f.write_text(LINEAR.read_text().replace("[0.0, -2.0]]", "[0.0, -2.0, 1.0]]", 1))
    result, text = _run(["plant", "show", str(f)])
    assert result.exit_code == 2 and "Traceback" not in text
    assert f"{f}: matrices.A: error:" in text and "rows of different lengths" in text


def test_reduce_without_dfig_is_exit_2(tmp_path: Path) -> None:
    i = BASE.find("[nonlinear")
    f = tmp_path / "reduced_only.toml"
    f.write_text(BASE[:i] if i >= 0 else BASE)
    result, text = _run(["plant", "reduce", str(f)])
    assert result.exit_code == 2 and "nothing to reduce" in text and "Traceback" not in text
    result, text = _run(["plant", "reduce", str(LINEAR)])
    assert result.exit_code == 2 and "nothing to reduce" in text


def test_toml_syntax_error_is_located(tmp_path: Path) -> None:
    f = tmp_path / "syntax.toml"
    f.write_text('kind = "linear"\nname = \n', encoding="utf-8")
    result, text = _run(["plant", "show", str(f)])
    assert result.exit_code == 2 and "Traceback" not in text
    assert text.startswith(f"{f}:2:8: error: invalid TOML: ")


def test_toml_syntax_error_shows_the_line_and_a_caret(tmp_path: Path) -> None:
    f = tmp_path / "syntax.toml"
    f.write_text('kind = "linear"\nH = 4.0 4\n', encoding="utf-8")
    result, text = _run(["plant", "show", str(f)])
    assert result.exit_code == 2
    assert f"{f}:2:9: error: invalid TOML: " in text
    assert "     2 | H = 4.0 4\n       |         ^" in text


def test_plant_that_is_not_utf8_names_line_and_column(tmp_path: Path) -> None:
    f = tmp_path / "latin1.toml"
    f.write_bytes('kind = "microgrid"\nname = "caf\u00e9"\n'.encode("latin-1"))
    result, text = _run(["plant", "show", str(f)])
    assert result.exit_code == 2 and "Traceback" not in text
    assert f"{f}:2:12: error: byte 0xe9 is not UTF-8 text" in text
