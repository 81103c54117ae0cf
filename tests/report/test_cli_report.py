"""--report on the command line: checked before any work, written atomically, exit codes unchanged."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main

SPEC = "requirement nadir: always |df| <= 0.5 Hz\n"


def _inputs(tmp_path: Path, peak: float = 0.7) -> tuple[Path, Path]:
    t = np.arange(200) * 0.02
    trace = tmp_path / "trace.csv"
    trace.write_text("t,df\n" + "".join(f"{a:.6g},{-peak * np.sin(a):.9g}\n" for a in t), encoding="utf-8")
    spec = tmp_path / "s.stl"
    spec.write_text(SPEC, encoding="utf-8")
    return spec, trace


def run(*args: object):
    return CliRunner().invoke(main, ["monitor", *map(str, args)])


@pytest.mark.parametrize(("peak", "code"), [(0.3, 0), (0.7, 1)])
def test_report_keeps_the_exit_code_and_leaves_no_temporary(tmp_path: Path, peak: float, code: int) -> None:
    spec, trace = _inputs(tmp_path, peak)
    r = run(spec, trace, "--report", tmp_path / "r.html")
    assert r.exit_code == code, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html", "s.stl", "trace.csv"]
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert f'data-verdict="{"holds" if code == 0 else "fails"}"' in page


def test_bad_report_paths_are_refused_before_any_work(tmp_path: Path) -> None:
    spec, trace = _inputs(tmp_path)
    for args, words in (((tmp_path / "r.txt",), "must end in .html"),
                        ((tmp_path / "file" / "r.html",), "is a file, not a folder"),
                        ((tmp_path / "same.html", "--plot", tmp_path / "link.png"), "different files"),
                        ((spec.with_suffix(".html"),), None)):
        if words is None:  # the spec itself, named .html: an input of the command
            spec.rename(spec.with_suffix(".html"))
            r = run(spec.with_suffix(".html"), trace, "--report", spec.with_suffix(".html"))
            assert r.exit_code == 2 and "is an input of this command" in r.stderr
            continue
        if len(args) > 1:  # the plot is a link to the report: atomic writes follow links
            (tmp_path / "link.png").symlink_to(tmp_path / "same.html")
        if "file" in str(args[0]):
            (tmp_path / "file").write_text("x", encoding="utf-8")
        r = run(spec, trace, "--report", *args)
        assert r.exit_code == 2 and words in r.stderr, r.stderr
        assert "nadir" not in r.stdout  # refused before the trace was judged


def test_a_failed_write_leaves_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    spec, trace = _inputs(tmp_path)
    import stlc.report.html as html

    def boom(_: object) -> str:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(html, "render_html", boom)
    (tmp_path / "r.html").write_text("old", encoding="utf-8")
    r = run(spec, trace, "--report", tmp_path / "r.html")
    assert r.exit_code == 2 and "cannot write" in r.stderr and "Traceback" not in r.output
    assert (tmp_path / "r.html").read_text(encoding="utf-8") == "old"  # the old report is untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html", "s.stl", "trace.csv"]


def test_auto_margin_report_has_the_search_trace(tmp_path: Path) -> None:
    from html.parser import HTMLParser

    root = Path(__file__).resolve().parents[2]
    report = tmp_path / "r.html"
    r = CliRunner().invoke(main, ["compile", str(root / "specs" / "paper.stl"), "--plant",
                                  str(root / "plants" / "microgrid.toml"), "--set", "schedule.horizon=2.5", "--set",
                                  "schedule.ts=0.05", "--verify", "nonlinear", "--auto-margin", "--margin-tol", "2e-3",
                                  "--report", str(report)])
    assert r.exit_code == 0, r.output
    page = report.read_text(encoding="utf-8")
    assert "Margin search" in page and "Smallest passing margins found" in page

    class Rows(HTMLParser):
        rows = 0
        inside = False

        def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
            if tag == "h2" and ("id", "h-margin") in attrs:
                self.inside = True
            elif tag == "tr" and self.inside:
                self.rows += 1
            elif tag == "h2":
                self.inside = False

    p = Rows()
    p.feed(page)
    iterations = r.output.count("iteration ")
    assert iterations >= 2 and p.rows == iterations + 1  # a header row, then one per iteration
    # the passing schedule holds on the nonlinear model, and the report says so
    assert 'data-model="nonlinear" data-verdict="holds"' in page
