"""`stlc compile --plot`: a figure of the schedule and its response, checked before the solve."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[2]
SPEC1 = str(ROOT / "specs" / "paper_no_tls.stl")
SPEC2 = str(ROOT / "specs" / "paper.stl")
PLANT = str(ROOT / "plants" / "microgrid.toml")
SHORT = ("--set", "schedule.horizon=2.0")


def run(*args):
    return CliRunner().invoke(main, ["compile", *args])


def test_plot_of_the_predicted_response(tmp_path):
    fig = tmp_path / "case1.png"
    r = run(SPEC1, "--plant", PLANT, *SHORT, "--plot", str(fig))
    assert r.exit_code == 0, r.stderr
    data = fig.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000  # a drawn figure, not an empty canvas
    assert "plot written to" in r.stderr


def test_plot_with_verify_and_json_keeps_stdout_json(tmp_path):
    fig = tmp_path / "case1.svg"
    r = run(SPEC1, "--plant", PLANT, *SHORT, "--verify", "afr", "--json", "--plot", str(fig))
    assert r.exit_code == 0, r.stderr
    assert r.stdout.lstrip().startswith("{")
    assert fig.read_text().lstrip().startswith("<?xml") and "</svg>" in fig.read_text()


def test_bad_plot_suffix_is_refused_before_the_solve(tmp_path):
    r = run(SPEC1, "--plant", PLANT, "--plot", str(tmp_path / "fig.jpg"))
    assert r.exit_code == 2 and ".png, .svg or .pdf" in r.stderr
    assert "solving" not in r.stderr


def test_plot_and_output_must_differ(tmp_path):
    same = str(tmp_path / "x.png")
    r = run(SPEC1, "--plant", PLANT, "--plot", same, "-o", same)
    assert r.exit_code == 2 and "different files" in r.stderr


def test_plot_with_emit_is_refused(tmp_path):
    r = run(SPEC1, "--plant", PLANT, "--emit", "milp", "--plot", str(tmp_path / "x.png"))
    assert r.exit_code == 2 and "--plot" in r.stderr


def test_no_plot_without_a_schedule(tmp_path):
    fig = tmp_path / "none.png"
    r = run(SPEC2, "--plant", PLANT, "--set", "eps=-0.2", "--plot", str(fig))
    assert r.exit_code == 1
    assert not fig.exists() and not list(tmp_path.iterdir())
    assert "no plot written" in r.stderr


def test_each_signal_the_spec_reads_gets_a_panel_with_its_limit(tmp_path):
    """A RoCoF limit was judged on the figure's df panel, which showed neither rocof nor 0.9 Hz/s."""
    import matplotlib

    spec = tmp_path / "r.stl"
    spec.write_text("requirement nadir: always df >= -0.7 Hz\nrequirement rocof: always |rocof| <= 0.9 Hz/s\n")
    fig = tmp_path / "r.svg"
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text, so the test can read it
        r = run(str(spec), "--plant", PLANT, "--set", "schedule.horizon=1.0", "--verify", "afr", "--plot", str(fig))
    assert r.exit_code == 0, r.stderr
    svg = fig.read_text()
    assert ">rocof [Hz/s]<" in svg and ">afr rocof<" in svg
    assert ">0.9 Hz/s<" in svg and ">-0.9 Hz/s<" in svg and ">-0.7 Hz<" in svg
