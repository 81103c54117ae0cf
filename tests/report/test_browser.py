"""Each command's --report opened in headless Chromium: it loads with no console error and no
request leaving the file, the verdicts and robustness in the DOM are the command's JSON, and
the screenshot shows a page (not a blank one)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from tests.report.chromium import blank_fraction, chromium_path, open_page

ROOT = Path(__file__).resolve().parents[2]
PLANT = str(ROOT / "plants" / "microgrid.toml")
SPEC1 = str(ROOT / "specs" / "paper_no_tls.stl")
SPEC2 = str(ROOT / "specs" / "paper.stl")
SHORT = ("--set", "schedule.horizon=2.0")

if chromium_path() is None:
    if os.environ.get("CI"):
        raise RuntimeError("chromium is missing: .ci/run installs Debian's chromium package")
    pytest.skip("chromium is not installed", allow_module_level=True)

# What the tests read off the page: one entry per requirement cell, and the banner.
CELLS = """[...document.querySelectorAll('tr[data-requirement]')].flatMap(tr =>
  [...tr.querySelectorAll('td[data-verdict]')].map(td => ({
    requirement: tr.dataset.requirement, model: td.dataset.model, verdict: td.dataset.verdict,
    robustness: tr.querySelector(`td.rob[data-model="${td.dataset.model}"]`)?.dataset.robustness ?? null,
    shown: td.textContent.trim()})))"""
BANNER = "[...document.querySelectorAll('.verdict-box')].map(b => [b.dataset.model, b.dataset.verdict, b.textContent])"
TEXT = "document.body.innerText"
EXPR = {"cells": CELLS, "banner": BANNER, "text": TEXT,
        "svgs": "document.querySelectorAll('figure svg').length",
        "headings": "[...document.querySelectorAll('h1,h2,h3')].map(h => +h.tagName[1])",
        "unlabelled": "[...document.querySelectorAll('svg')].filter(s => !s.getAttribute('aria-label')).length"}


def run(*args: str):
    return CliRunner().invoke(main, list(args))


def _num(x: object) -> float:
    """A robustness as JSON or the page writes it ("inf" and "-inf" are strings in both)."""
    return float(x)  # type: ignore[arg-type]


def _open(path: Path, shot: Path | None = None):
    page = open_page(path, expressions=EXPR, print_a4=True)
    assert page.console_errors == [], page.console_errors
    # The file itself, and inline data (a heat strip is an embedded PNG): nothing that leaves the file.
    assert [u for u in page.requests if not u.startswith("data:")] == [path.resolve().as_uri()], page.requests
    white, colours = blank_fraction(page.screenshot)
    assert white < 0.97 and colours > 50, (white, colours)  # text, tables and plots: not a blank page
    headings = page.values["headings"]
    assert headings[0] == 1 and all(b - a <= 1 for a, b in zip(headings, headings[1:]))
    assert page.values["unlabelled"] == 0
    assert page.narrow_overflow <= 0, page.narrow_overflow  # readable at A4 width: nothing sticks out
    assert page.pdf.startswith(b"%PDF") and 1 <= page.pdf.count(b"/Type /Page\n") + page.pdf.count(b"/Type /Page>") \
        + page.pdf.count(b"/Type /Page/") + page.pdf.count(b"/Type /Page ") <= 30
    if shot is not None:
        shot.write_bytes(page.screenshot)
    return page


def _check(cells: list[dict], expected: dict[str, dict[str, tuple[bool, float]]]) -> None:
    """Every (model, requirement) of the JSON is on the page with the same verdict and robustness."""
    got = {(c["model"], c["requirement"]): c for c in cells}
    want = {(m, r): v for m, reqs in expected.items() for r, v in reqs.items()}
    assert set(got) == set(want)
    for key, (ok, rob) in want.items():
        c = got[key]
        verdict = "inconclusive" if not math.isfinite(rob) else ("holds" if ok else "fails")
        assert c["verdict"] == verdict and c["shown"].endswith(verdict), (key, c)
        assert _num(c["robustness"]) == rob, (key, c)  # exactly: the page carries repr(float)


def test_monitor_report(tmp_path: Path) -> None:
    t = np.arange(300) * 0.02
    df = -0.7 * np.sin(np.pi * t / 6.0)
    trace = tmp_path / "trace.csv"
    trace.write_text("t,df,rocof\n" + "".join(f"{a:.6g},{b:.9g},{c:.9g}\n" for a, b, c in
                                               zip(t, df, np.gradient(df, 0.02))), encoding="utf-8")
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\nrequirement rocof: always |rocof| <= 0.5 Hz/s\n"
                    "requirement late: eventually[8 s, 9 s] df >= 0 Hz\n", encoding="utf-8")
    js = run("monitor", str(spec), str(trace), "--json")
    assert js.exit_code == 1
    data = json.loads(js.stdout)
    report = tmp_path / "m.html"
    r = run("monitor", str(spec), str(trace), "--report", str(report))
    assert r.exit_code == 1 and f"report written to {report}" in r.stderr
    page = _open(report, ROOT / "docs" / "figures" / "report_monitor.png" if os.environ.get("STLC_SHOTS") else None)
    _check(page.values["cells"], {"trace": {k: (v["satisfied"], _num(v["robustness"])) for k, v in data.items()}})
    assert [b[:2] for b in page.values["banner"]] == [["trace", "fails"]]
    text = page.values["text"]
    assert "Failing intervals" in text and "nadir" in text and page.values["svgs"] == 1
    assert "sha256 " + __import__("hashlib").sha256(trace.read_bytes()).hexdigest() in text
    assert f"stlc monitor --report {report} {spec} {trace}" in text


def test_verify_report(tmp_path: Path) -> None:
    schedule = tmp_path / "s.json"
    assert run("compile", SPEC2, "--plant", PLANT, "-o", str(schedule)).exit_code == 0
    js = run("verify", str(schedule), "--json")
    data = json.loads(js.stdout)
    report = tmp_path / "v.html"
    r = run("verify", str(schedule), "--report", str(report))
    assert r.exit_code == js.exit_code
    page = _open(report, ROOT / "docs" / "report.png" if os.environ.get("STLC_SHOTS") else None)
    _check(page.values["cells"], {m: {k: (v["satisfied"], _num(v["robustness"])) for k, v in d["requirements"].items()}
                                  for m, d in data["models"].items()})
    banner = {b[0]: b[1] for b in page.values["banner"]}
    assert banner == {m: ("holds" if d["satisfied"] else "fails") for m, d in data["models"].items()}
    assert page.values["svgs"] == 2  # the schedule strips and the signals


def test_compile_report_with_verify(tmp_path: Path) -> None:
    report = tmp_path / "c.html"
    r = run("compile", SPEC1, "--plant", PLANT, *SHORT, "--verify", "nonlinear", "--json", "--report", str(report))
    assert r.exit_code in (0, 1), r.stderr
    data = json.loads(r.stdout)
    page = _open(report)
    cells = [c for c in page.values["cells"] if c["model"] == "predicted"]
    _check(cells, {"predicted": {k: (v >= data["margins"].get(k, 0.0) - 1e-9, _num(v))
                                 for k, v in data["robustness"].items()}})
    assert {c["model"] for c in page.values["cells"]} == {"predicted", "nonlinear"}
    text = page.values["text"]
    assert "optimal" in text and "variables" in text and "schedule.horizon=2.0" in text


def test_compile_report_of_an_infeasible_spec_says_why(tmp_path: Path) -> None:
    report = tmp_path / "c.html"
    r = run("compile", SPEC2, "--plant", PLANT, "--set", "eps=-0.2", "--report", str(report))
    assert r.exit_code == 1
    page = _open(report)
    assert [b[:2] for b in page.values["banner"]] == [["*", "inconclusive"]]
    text = page.values["text"]
    assert "infeasible" in text and "recovery" in text


def test_the_harness_sees_requests_and_errors(tmp_path: Path) -> None:
    # The checks above must be able to fail: a page that loads a remote image and logs an error.
    bad = tmp_path / "bad.html"
    bad.write_text('<!DOCTYPE html><html><body><h1>x</h1><img src="http://127.0.0.1:9/x.png" alt="">'
                   '<script>console.error("boom")</script></body></html>', encoding="utf-8")
    page = open_page(bad)
    assert "http://127.0.0.1:9/x.png" in page.requests
    assert any("boom" in e for e in page.console_errors)
    white, _ = blank_fraction(page.screenshot)
    assert white > 0.97  # an almost empty page reads as blank
