"""render_html without a browser: self-contained, escaped, every verdict in words and data."""

from __future__ import annotations

import re
from html.parser import HTMLParser

from stlc.report.document import (
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    InputFile,
    Note,
    Report,
    RequirementRow,
    Result,
    Strip,
)
from stlc.report.html import render_html
from stlc.report.html_style import CSP
from stlc.report.html_svg import inline_svg, strip_svg

SPEC = "# a comment <b>\nrequirement a: always |df| <= 0.5 Hz\nrequirement b<script>: always x >= 1\n"


def _report(**kw: object) -> Report:
    a = SPEC.index("requirement a")
    b = SPEC.index("requirement b")
    rows = (RequirementRow("a", SPEC[a:b - 1], 2, a, b - 1,
                           {"afr": Result(0.25, True, 0.5), "nonlinear": Result(-0.0123456789, False, 0.7, (0.6, 0.9))}),
            RequirementRow("b<script>", SPEC[b:-1], 3, b, len(SPEC) - 1,
                           {"afr": Result(float("inf"), True), "nonlinear": Result(1.0, True)}))
    base = dict(command="verify", title="s.json on <grid>", reproduce="stlc verify 's.json' --report r.html",
                version="0.1.0", created="2026-01-01 00:00:00 UTC", cwd="/x",
                inputs=(InputFile("spec", "a&b.stl", "ab" * 32),), sets={"eps": "-0.015"},
                models=("afr", "nonlinear"), requirements=rows, spec_text=SPEC,
                notes=(Note("warning", "W202", "looks <past> the horizon", 3, 5),),
                strips=(Strip("wtg1.on", ((2, 5),), 10),), ts=0.1)
    base.update(kw)
    return Report(**base)  # type: ignore[arg-type]


class _Tags(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.headings: list[int] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))
        if re.fullmatch(r"h[1-6]", tag):
            self.headings.append(int(tag[1]))


def test_page_is_self_contained_and_escaped() -> None:
    page = render_html(_report())
    p = _Tags()
    p.feed(page)
    names = [t for t, _ in p.tags]
    assert "script" not in names and "link" not in names and "img" not in names and "iframe" not in names
    assert not any(k in ("src", "href") and v and not v.startswith("#") for _, a in p.tags for k, v in a.items())
    assert any(t == "meta" and a.get("http-equiv") == "Content-Security-Policy" and a.get("content") == CSP
               for t, a in p.tags)
    assert "&lt;script&gt;" in page and "<script" not in page
    assert "&lt;grid&gt;" in page and "&lt;past&gt;" in page and "a&amp;b.stl" in page


def test_headings_in_order_and_verdicts_in_words_and_data() -> None:
    page = render_html(_report())
    p = _Tags()
    p.feed(page)
    assert p.headings[0] == 1 and all(b - a <= 1 for a, b in zip(p.headings, p.headings[1:]))
    cells = {(a.get("data-model"), a.get("data-verdict")) for t, a in p.tags if t == "td" and "data-verdict" in a}
    assert cells == {("afr", HOLDS), ("nonlinear", FAILS), ("afr", INCONCLUSIVE), ("nonlinear", HOLDS)}
    robs = [a.get("data-robustness") for t, a in p.tags if t == "td" and "data-robustness" in a]
    assert robs == ["0.25", "-0.0123456789", "inf", "1.0"]
    assert "−0.01235" in page and 'title="-0.0123456789"' in page  # rounded to read, exact in the title
    boxes = {a.get("data-model"): a.get("data-verdict") for t, a in p.tags if "verdict-box" in (a.get("class") or "")}
    assert boxes == {"afr": INCONCLUSIVE, "nonlinear": FAILS}  # inf: an empty window, nothing to judge
    assert "nonlinear model: FAILS" in page and "✗" in page


def test_spec_spans_and_inline_diagnostics() -> None:
    page = render_html(_report())
    assert '<mark class="fails" title="a: AFR model: holds; nonlinear model: fails">' in page
    assert "a fails</span>" in page  # the verdict said in words after the span, not only by colour
    w = page.index("W202")
    assert page.rindex('<span class="n">3</span>', 0, w) > page.rindex('<span class="n">2</span>', 0, w)


def test_failed_solve_says_why() -> None:
    page = render_html(_report(models=("predicted",), requirements=(), failure="no schedule: the spec is infeasible",
                               details="nadir clashes with recovery at 0.4 .. 0.9 s", strips=()))
    assert "Inconclusive: no schedule: the spec is infeasible" in page
    assert "nadir clashes with recovery" in page
    assert 'data-overall="inconclusive"' in page


def test_inline_svg_ids_are_unique_per_figure() -> None:
    svg = ('<?xml version="1.0"?>\n<!DOCTYPE svg>\n<svg width="10pt" height="5pt" viewBox="0 0 10 5" '
           'xmlns="http://www.w3.org/2000/svg"><defs><clipPath id="p1"><rect/></clipPath></defs>'
           '<g clip-path="url(#p1)"><use xlink:href="#p1"/></g></svg>')
    a, b = inline_svg(svg, "first", "f1"), inline_svg(svg, "second", "f2")
    assert a.startswith('<svg role="img" aria-label="first"') and "width=" not in a.split(">")[0]
    assert 'id="f1-p1"' in a and "url(#f1-p1)" in a and 'href="#f1-p1"' in a and 'id="f2-p1"' in b


def test_strip_svg_has_a_bar_per_interval() -> None:
    svg = strip_svg((Strip("wtg1.on", ((2, 5), (7, 7)), 10), Strip("wtg2.on", (), 10)), 0.1)
    assert svg.count('fill="#2da44e"') == 2 and "wtg1.on on 0.2 s to 0.6 s" in svg
