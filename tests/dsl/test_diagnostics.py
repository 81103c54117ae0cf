"""Every diagnostic, as the user sees it (golden), and the codes the checks assert on."""

from __future__ import annotations

import pytest

from stlc.dsl.check import lint_text

UNITS = {"df": "Hz", "dPm": "pu", "wtg1.dwr": "pu", "wtg1.dPg": "pu", "x": ""}
INPUTS = frozenset({"wtg1.on"})
BASES = {"dPm": 5.0, "wtg1.dPg": 1.11}  # MW per pu of the pu powers (issue 16 item 4)

# name -> (spec text, expected codes); rendered output is compared with tests/golden/errors/<name>.txt
CASES = {
    "eof_in_paren": ("always (df >= 1", ["E001"]),
    "missing_comparison": ("always df", ["E150"]),  # a signal is no Boolean input (issue 16 item 5)
    "missing_comparison_expr": ("always df + 1", ["E001"]),
    "pattern_nested": ("requirement a: always (df >= 0 -> min_up(wtg1.on, 0.5 s))", ["E151"]),
    "pattern_count": ("requirement a: max_starts(wtg1.on, 1.5)", ["E152"]),
    "pattern_duration": ("requirement a: min_down(wtg1.on, 0.03 s)", ["E104"]),
    "input_is_a_signal": ("requirement a: min_up(df, 0.5 s)", ["E150"]),
    "unknown_input": ("requirement a: always (wtg1.onn -> df >= -1)", ["E101"]),
    "signals_of_two_units": ("always df + dPm <= 1", ["E105"]),
    "power_against_frequency": ("always df <= 1 MW", ["E105"]),
    "power_without_base": ("always wtg1.dwr <= 0.5 MW", ["E105"]),
    "droop_on_wrong_signal": ("always wtg1.dPg >= -20 pu/Hz * dPm", ["E105"]),
    "droop_alone": ("always wtg1.dPg >= -20 pu/Hz", ["E105"]),
    "pu_on_two_bases": ("always dPm + wtg1.dPg <= 0.1", ["W250"]),
    "equals_sign": ("df = 1", ["E001"]),
    "bad_interval_syntax": ("always[0 1] df >= 0", ["E001"]),
    "stray_character": ("df >= 1 $", ["E001"]),
    "misspelt_keyword": ("alway |df| <= 0.5", ["E001"]),
    "misspelt_unit": ("always[0, 500 msec] df <= 0.5 hz", ["E001"]),
    "iff_chain": ("df >= 0 <-> dPm >= 0 <-> x >= 0", ["E001"]),
    "nested_bars": ("|df - |dPm|| >= 1", ["E001"]),
    "sign_after_newline": ("param a = 1\n-df >= 0", ["W201", "E001"][1:]),
    "unknown_signal": ("always |dff| <= 0.5", ["E101"]),
    "undefined_param": ("always[0, tb] df >= 0", ["E102"]),
    "empty_interval": ("eventually[2, 1] df >= 0", ["E103"]),
    "negative_bound": ("always[-1, 1] df >= 0", ["E103"]),
    "not_multiple_of_ts": ("eventually[0, 0.03] df >= 0", ["E104"]),
    "unit_mismatch": ("always df >= -1 MW", ["E105"]),
    "time_bound_with_frequency": ("always[0, 1 Hz] df >= 0", ["E105"]),
    "duplicate_requirement": ("requirement a: df >= -1\nrequirement a: df <= 1", ["E106"]),
    "not_finite": ("always df <= 1e999", ["E107"]),
    "overflow_product": ("always |df| <= 1e308 * 10", ["E107"]),
    "overflow_sum": ("always df <= 1e308 + 1e308", ["E107"]),
    "overflow_param": ("param big = 1e308 * 10\nalways df <= big", ["E107"]),
    "overflow_coefficient": ("always df * 1e200 * 1e200 <= 1", ["E107"]),
    "overflow_difference": ("always 1e308 <= -1e308", ["E107"]),
    "overflow_abs_bound": ("always 2 * |df - 1e308| <= 1e308", ["E107"]),
    "duplicate_param": ("param p = 1\nparam p = 2\ndf <= p", ["E108"]),
    "param_before_definition": ("param a = b\nparam b = 1\ndf <= a", ["E109"]),
    "product_of_signals": ("always df * dPm <= 1", ["E110"]),
    "abs_not_alone": ("always |df| + dPm <= 1", ["E105", "E110"]),  # Hz + pu, too (issue 16 item 4)
    "division_by_zero": ("always df / 0 <= 1", ["E111"]),
    "unused_param": ("param unused = 3\nalways |df| <= 0.5", ["W201"]),
    # judged past the horizon (W202), cut only under an operator without an upper bound (W203)
    "past_horizon": ("eventually[0, 5] df >= 0", ["W202"]),
    "window_past_horizon": ("always (df <= 0 -> eventually[0, 4.5] df >= 0)", ["W202", "W203"]),
    "never_holds": ("always |df| <= -1", ["W204"]),
    "always_holds": ("always |df| >= -1", ["W204"]),
    "no_signal": ("always 1 <= 2", ["W204"]),
    "unbounded_nested": ("always (df <= 0 -> eventually df >= 0)", ["W205"]),
    "shift_not_multiple_of_ts": ("always[0.5 s, 4 s] |df - df(-0.51 s)| <= 0.3 Hz", ["E104"]),
    "shift_of_param": ("param fc = 0.45 Hz\nalways df - fc(-1 s) <= 0", ["E113"]),
    "shift_not_a_time": ("always df(-1 Hz) <= 0.5", ["E105"]),
    "shift_unit_mismatch": ("always df - df(-500 ms) <= 0.1 pu", ["E105"]),
    "inf_lower_bound": ("always[inf, 2] df >= 0", ["E103"]),
    "open_window_past_horizon": ("eventually[5 s, inf) df >= 0", ["W202", "W203"]),
    # judged further than a prediction can be (100,000 steps; here 100,050 at 20 ms)
    "reach_too_far": ("requirement late: always eventually[0, 2001 s] df >= 0", ["E123", "W203"]),
    "edge_without_parens": ("always rise df <= -0.2", ["E001"]),
    "edge_at_top": ("rise(df <= -0.2)", ["W208"]),
    "cycles_without_nominal": ("always[0, 15 cycles] df >= 0", ["E120"]),
    "unknown_setting": ("set roundin = nearest\ndf >= 0", ["E121"]),
    "unknown_rounding": ("set rounding = closest\ndf >= 0", ["E121"]),
    "rounded_bound": ("set rounding = inward\neventually[0.01 s, 0.03] df(-30 ms) >= 0", ["W209", "W209", "W209"]),
    "rounded_empty": ("set rounding = inward\nalways[0.01, 0.03] df >= 0 and eventually[0.01, 0.018] df >= 0",
                      ["W209", "W209", "E103", "W209", "W209"]),
    "when_in_when_condition": ("requirement r: when (when df <= -0.3 Hz: dPm >= 0.1): dPm >= 0.2", ["E130"]),
    "when_under_always": ("always[0, 1 s] (when df <= -0.3 Hz: eventually[0, 1 s] dPm >= 0.1)", ["W230"]),
    "time_shifted": ("always df(-1 s) - t(-1 s) >= 0", ["E122"]),
    "time_in_bound": ("always[0, t] df >= 0", ["E122"]),
    "time_slope_unit": ("always df >= 0.1 Hz * t", ["E105"]),
    "name_then_paren": ("requirement a: df >= -1 Hz + dPm\n(df <= 1)", ["E001"]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_diagnostic(name: str, golden) -> None:
    text, codes = CASES[name]
    report = lint_text(text, path=f"{name}.stl", ts=0.02, horizon_steps=200, signal_units=UNITS, inputs=INPUTS,
                       bases=BASES)
    assert [d.code for d in report.diagnostics] == codes
    rendered = "\n".join(d.render(report.source) for d in report.diagnostics) + "\n"
    golden(f"errors/{name}.txt", rendered)
    # Plain words only: lark's internal token names never reach the user.
    for word in ("LPAR", "RPAR", "__ANON", "$END", "SEMICOLON", "VBAR"):
        assert word not in rendered


def test_cycles_without_a_plant_say_what_was_assumed(golden) -> None:
    report = lint_text("always[0, 15 cycles] df >= 0 and always[0, 3 cycles] df <= 1", path="cycles_assumed.stl")
    assert [d.code for d in report.diagnostics] == ["W210"]  # said once, at the first
    golden("errors/cycles_assumed.txt", "\n".join(d.render(report.source) for d in report.diagnostics) + "\n")


def test_did_you_mean_names_the_closest_signal() -> None:
    report = lint_text("always |wtg1.dw| <= 2", ts=0.02, signal_units=UNITS)
    (d,) = report.diagnostics
    assert d.code == "E101" and "did you mean 'wtg1.dwr'" in " ".join(d.notes)


def test_without_a_plant_names_are_signals_and_units_convert_to_base() -> None:
    report = lint_text("always[0, 500 ms] x <= 500 mHz")
    assert report.diagnostics == ()


def test_errors_are_all_collected() -> None:
    report = lint_text("always |dff| <= 0.5\neventually[0, 0.03] dPmm >= 0", ts=0.02, signal_units=UNITS)
    assert [d.code for d in report.diagnostics] == ["E101", "E104", "E101"]


def test_nearest_bounds_are_shown_without_float_noise() -> None:
    # 3 * 0.3 is 0.8999999999999999 in floating point; the help used to print exactly that.
    report = lint_text("eventually[0, 1] df >= 0", ts=0.3, signal_units=UNITS)
    (d,) = report.diagnostics
    assert d.code == "E104" and d.message == "1 s is not a whole number of samples of 0.3 s"
    assert d.notes[0] == "help: the nearest bounds are 0.9 s and 1.2 s" and "set rounding" in d.notes[1]


@pytest.mark.parametrize("text", ["always df <= 1 and", "always[0, 1 always df <= 1", "df <= 0.5 Hz x", "always (df <= 1",
                                  "requirement line 3: df >= 0"])  # 'line' is a name, not a 'since' typo
def test_no_misspelling_hint_for_keywords_units_or_plain_names(text: str) -> None:
    (d,) = lint_text(text).diagnostics
    assert d.code == "E001" and not any("did you mean" in n or "not a unit" in n for n in d.notes), d.notes


def test_a_bound_that_overflows_the_sample_count_is_e104() -> None:
    (d,) = lint_text("eventually[0, 1] df >= 0", ts=5e-324, signal_units=UNITS).diagnostics
    assert d.code == "E104" and "too many samples" in d.message


def test_did_you_mean_for_short_and_miscased_names() -> None:
    # difflib alone rates `tb` against `ta` at 0.5 and is case-sensitive: both went unsuggested.
    report = lint_text("param ta = 1\nrequirement r: always[0, tb] df >= Ta", ts=0.02, signal_units=UNITS)
    helps = {d.code: d.notes for d in report.diagnostics if d.code in ("E101", "E102")}
    assert "help: did you mean 'ta'?" in helps["E102"] and "help: did you mean 'ta'?" in helps["E101"]
    (d,) = lint_text("param eps = 0\ndf >= eps", params={"Eps": "1"}).diagnostics
    assert d.code == "E102" and d.notes == ("help: did you mean 'eps'?",)


def test_a_requirement_name_with_a_space_says_names_are_one_word() -> None:
    (d,) = lint_text("requirement line 3: df >= 0").diagnostics
    assert d.notes == ("help: a requirement name is one word (letters, digits, _, .), then ':'",)


@pytest.mark.parametrize("typo,keyword", [("adn", "and"), ("untill", "until"), ("histroically", "historically"),
                                          ("nto", "not"), ("snice", "since")])
def test_one_slip_keyword_typos_are_named(typo: str, keyword: str) -> None:
    text = {"adn": "df >= 0 adn df <= 1", "untill": "df >= 0 untill df <= 1", "snice": "df >= 0 snice[0, 1] df <= 1"}.get(
        typo, f"{typo} df >= 0")
    (d,) = lint_text(text).diagnostics
    assert f"help: '{typo}' is read as a signal name; did you mean '{keyword}'?" in d.notes


@pytest.mark.parametrize("name", ["G", "once", "until", "F"])
def test_a_reserved_word_is_not_a_param_name(name: str) -> None:
    # `param G = 1` parsed (the lexer is contextual) and `df >= G` worked, but `G >= df` meant always.
    (d,) = lint_text(f"param {name} = 1\ndf >= {name}").diagnostics
    assert d.code == "E002" and d.message == f"param name '{name}' is a reserved word"


def test_a_unit_clash_caused_by_set_says_so() -> None:
    (d,) = lint_text("param eps = 0\nparam fc = 0.45 Hz + eps\ndf >= fc", params={"eps": "-15ms"}).diagnostics
    assert d.code == "E105" and d.notes == ("note: from --set eps=-15ms",)


def test_a_bad_bound_from_set_says_so() -> None:
    (d,) = lint_text("param ta = 1 s\neventually[0, ta] df >= 0", params={"ta": "-1"}).diagnostics
    assert d.code == "E103" and d.notes == ("note: ta = -1 from --set",)
    (d,) = lint_text("param ta = 1 s\neventually[0, ta] df >= 0", params={"ta": "1Hz"}).diagnostics
    assert d.code == "E105" and d.notes == ("note: ta = 1Hz from --set",)


def test_a_bound_from_set_that_is_not_whole_samples_says_so() -> None:
    (d,) = lint_text("param ta = 1 s\neventually[0, ta] df >= 0", ts=0.02, params={"ta": "15ms"}).diagnostics
    assert d.code == "E104" and d.notes[-1] == "note: ta = 15ms from --set"
    (d,) = lint_text("param a = 0\nparam b = 1\neventually[a, b] df >= 0", params={"a": "2", "b": "1"}).diagnostics
    assert d.code == "E103" and d.notes == ("note: a = 2, b = 1 from --set",)
