"""A trace shorter than the spec's windows, and a shift past the horizon or the trace (issue 13
item 8): the verdicts are computed as before, with a warning that says what they judge."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[2]
PLANT = str(ROOT / "plants" / "microgrid.toml")
RECOVERY = "requirement recovery: always (|df| >= 0.45 -> eventually[0, 1] always |df| <= 0.45)\n"


def run(*args: str):
    r = CliRunner().invoke(main, list(args))
    assert "Traceback" not in r.output
    return r


def test_a_two_sample_trace_is_warned_shorter_than_the_windows(tmp_path: Path) -> None:
    (tmp_path / "s.stl").write_text("requirement nadir: always |df| <= 0.5\n" + RECOVERY)
    (tmp_path / "t.csv").write_text("t,df\n0,0\n0.02,-0.1\n")
    r = run("monitor", str(tmp_path / "s.stl"), str(tmp_path / "t.csv"))
    # the trace ends before recovery's windows: not decided (docs/semantics.md section 7)
    assert r.exit_code == 1, r.output
    assert "inconclusive" in r.stdout and "FAIL" not in r.stdout
    assert "warning: requirement 'recovery' looks 1 s ahead, past the trace's last sample at 0.02 s" in r.stderr
    assert "[W202]" in r.stderr and "nadir" not in r.stderr.split("warning")[1]  # nadir looks 0 s ahead
    long = tmp_path / "long.csv"
    long.write_text("t,df\n" + "".join(f"{k * 0.02:.2f},0\n" for k in range(60)))
    assert "W202" not in run("monitor", str(tmp_path / "s.stl"), str(long)).stderr  # 1.18 s covers 1 s


def test_a_shift_past_the_trace_is_warned_with_a_caret(tmp_path: Path) -> None:
    (tmp_path / "s.stl").write_text("requirement old: always df(-1e9 s) >= -1\n")
    (tmp_path / "t.csv").write_text("t,df\n0,0\n0.02,-0.1\n")
    r = run("monitor", str(tmp_path / "s.stl"), str(tmp_path / "t.csv"))
    assert r.exit_code == 0
    assert "warning: a shift of 1e+09 s reaches past the trace (2 samples from t = 0 s) [W211]" in r.stderr
    assert "^^^" in r.stderr
    # a look into the past is no look ahead: judged on the trace alone, decided, no W202
    assert "W202" not in r.stderr and "pass" in r.stdout


def test_a_past_window_longer_than_the_trace_is_no_look_ahead(tmp_path: Path) -> None:
    (tmp_path / "s.stl").write_text("requirement held: always once[0, 5 s] df >= -0.05\n")
    (tmp_path / "t.csv").write_text("t,df\n0,0\n0.02,-0.1\n")
    r = run("monitor", str(tmp_path / "s.stl"), str(tmp_path / "t.csv"))
    assert r.exit_code == 0, r.output  # was: W202 'looks 5 s ahead' for a window that looks back
    assert "W202" not in r.stderr and "pass" in r.stdout


def test_compile_and_lint_warn_a_shift_past_the_horizon(tmp_path: Path) -> None:
    spec = tmp_path / "s.stl"
    spec.write_text("requirement old: always df(-1e9 s) >= -1\n")
    for args in (("compile", str(spec), "--plant", PLANT), ("lint", str(spec), "--plant", PLANT)):
        r = run(*args)
        assert r.exit_code == 0, r.output
        assert "past the plant's horizon of 4 s [W211]" in r.stderr + r.stdout
        assert "df(-1e9 s)" in r.stderr + r.stdout and "^^^" in r.stderr + r.stdout
    spec.write_text("requirement rocof: always |df - df(-500 ms)| <= 0.4\n")
    assert "W211" not in run("lint", str(spec), "--plant", PLANT).stdout  # within the horizon
