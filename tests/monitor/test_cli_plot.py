"""`stlc monitor --plot`: the figure of a recorded trace against the spec."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.logic.formula import Always, CoreSpec, Pred, Requirement
from stlc.report.plot import envelope, merged_runs, plot_trace

SPEC = "requirement nadir: always |df| <= 0.5 Hz\n"


def write_trace(tmp_path: Path, peak: float) -> Path:
    t = np.arange(300) * 0.02
    df = -peak * np.sin(np.pi * t / 6.0)
    p = tmp_path / "trace.csv"
    p.write_text("t,df\n" + "".join(f"{a:.6g},{b:.9g}\n" for a, b in zip(t, df)), encoding="utf-8")
    return p


def run(*args: object):
    return CliRunner().invoke(main, ["monitor", *map(str, args)])


@pytest.mark.parametrize(("peak", "code"), [(0.3, 0), (0.7, 1)])
def test_plot_is_written_and_the_verdict_is_unchanged(tmp_path: Path, peak: float, code: int) -> None:
    spec = tmp_path / "s.stl"
    spec.write_text(SPEC, encoding="utf-8")
    fig = tmp_path / "fig.png"
    r = run(spec, write_trace(tmp_path, peak), "--plot", fig)
    assert r.exit_code == code, r.output
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"plot written to {fig}" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png", "s.stl", "trace.csv"]  # no temporary file left


def test_a_bad_plot_path_is_refused_before_the_trace_is_judged(tmp_path: Path) -> None:
    spec = tmp_path / "s.stl"
    spec.write_text(SPEC, encoding="utf-8")
    trace = write_trace(tmp_path, 0.3)
    r = run(spec, trace, "--plot", tmp_path / "fig.jpg")
    assert r.exit_code == 2 and "must end in .png, .svg or .pdf" in r.stderr and "nadir" not in r.stdout
    (tmp_path / "file").write_text("x", encoding="utf-8")
    r = run(spec, trace, "--plot", tmp_path / "file" / "fig.png")
    assert r.exit_code == 2 and "is a file, not a folder" in r.stderr and "nadir" not in r.stdout


def test_envelope_keeps_every_extreme_in_order() -> None:
    rng = np.random.default_rng(3)
    y = rng.standard_normal(1_000_003)
    y[777_777] = 9.0  # a spike the figure must show
    t = np.arange(y.size) * 1e-3
    te, ye = envelope(t, y, max_points=2_000)
    assert 1_900 <= len(ye) <= 2_010  # 999 buckets of 1001 samples, two points each, and a tail of 4
    assert ye.max() == 9.0 and ye.min() == y.min()
    assert np.all(np.diff(te) > 0)
    assert np.array_equal(ye, y[np.rint(te / 1e-3).astype(int)])  # real samples, not averages
    short_t, short_y = envelope(t[:50], y[:50])
    assert np.array_equal(short_y, y[:50]) and np.array_equal(short_t, t[:50])


def test_one_panel_per_signal_and_the_rest_named(tmp_path: Path) -> None:
    names = [f"s{i}" for i in range(8)]
    reqs = tuple(Requirement(f"r{i}", Always(0, None, Pred(((n, 1.0),), 1.0))) for i, n in enumerate(names))
    spec = CoreSpec(reqs, 0.1)
    samples = {n: np.linspace(-2.0, 0.0, 20) for n in names}  # s >= -1 fails on the first half
    verdicts = {f"r{i}": (False, 0.0) for i in range(8)}
    fig = tmp_path / "f.svg"
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text, so the test can read it
        left_out = plot_trace(fig, spec, samples, ts=0.1, t0=0.0, verdicts=verdicts)
    assert left_out == ["s6", "s7"]
    svg = fig.read_text(encoding="utf-8")
    assert all(f">{n}<" in svg for n in names[:6]) and ">s6<" not in svg
    assert "r0 fails" in svg and "r0: worst (fails)" in svg


def test_merged_runs_cover_every_failing_sample_and_join_only_close_runs() -> None:
    runs = [(0, 2), (4, 5), (20, 30), (31, 31), (40, 41)]
    assert merged_runs(runs, 2) == [(0, 5), (20, 31), (40, 41)]
    assert merged_runs(runs, 1) == [(0, 2), (4, 5), (20, 31), (40, 41)]
    assert merged_runs([], 5) == []
