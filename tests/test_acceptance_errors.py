"""Bad and unusual input, command by command, as a demanding user tries it.

Each test is one defect found by hand: the command must end with a clear message (where,
what was expected), the right exit code (2 = bad input), no traceback, and no output file
left behind by a run that failed. Solves use a 2 s horizon at ts = 0.05 s (a second each).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner, Result

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[1]
MICROGRID = ROOT / "plants" / "microgrid.toml"
SIMPLE = "requirement nadir: always |df| <= 0.5 Hz\n"


def run(*args: str) -> Result:
    return CliRunner().invoke(main, [str(a) for a in args])


def assert_clean_failure(r: Result, code: int = 2) -> None:
    """Exit `code` through sys.exit (a traceback would leave another exception), no traceback text."""
    assert r.exit_code == code, r.output
    assert isinstance(r.exception, SystemExit), repr(r.exception)
    assert "Traceback" not in r.output


def _spec(tmp_path: Path, text: str = SIMPLE, name: str = "s.stl") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# ---- stlc monitor: trace files -------------------------------------------------------------


def test_monitor_npy_saved_as_npz_is_bad_input(tmp_path: Path) -> None:
    """np.save (one array, .npy format) under a .npz name: np.load returns an array, not an archive."""
    trace = tmp_path / "trace.npz"
    with trace.open("wb") as fh:
        np.save(fh, np.zeros(5))
    r = run("monitor", _spec(tmp_path), trace)
    assert_clean_failure(r)
    assert f"{trace}: error: not a readable .npz file: a .npy file" in r.stderr
    assert "numpy.savez" in r.stderr  # what was expected


def test_monitor_text_file_named_npz_does_not_talk_about_pickles(tmp_path: Path) -> None:
    trace = tmp_path / "trace.npz"
    trace.write_text("t,df\n0,0\n0.1,0\n", encoding="utf-8")
    r = run("monitor", _spec(tmp_path), trace)
    assert_clean_failure(r)
    assert "not a readable .npz file" in r.stderr and "pickle" not in r.stderr


# ---- plants: a horizon too long to schedule ------------------------------------------------


def test_huge_horizon_is_refused_by_compile_before_any_work(monkeypatch) -> None:
    """A horizon of 1e7 s (5e8 steps): a compile's first array needed 18 GiB, a MemoryError
    traceback. The limit is lowered here so that a regression costs a small solve, not the machine."""
    import stlc.plant.load

    monkeypatch.setattr(stlc.plant.load, "MAX_STEPS", 100)
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, "--set", "schedule.horizon=4.02")
    assert_clean_failure(r)
    assert f"{MICROGRID}: schedule.horizon: error: the horizon 4.02 s at ts = 0.02 s is 201 steps" in r.stderr
    assert "at most 100" in r.stderr and "(from --set schedule.horizon=4.02)" in r.stderr
    assert "solving" not in r.stderr


def test_tiny_ts_is_refused_by_compile() -> None:
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, "--set", "schedule.ts=1e-300")
    assert_clean_failure(r)
    assert "schedule.horizon: error:" in r.stderr and "at most 100000" in r.stderr


def test_long_horizon_still_loads_for_commands_without_step_arrays(tmp_path: Path) -> None:
    """`plant show` computes a long horizon's response without a step array (tests/plant/test_response.py)."""
    r = run("lint", _spec(tmp_path), "--plant", MICROGRID, "--set", "schedule.horizon=1e7")
    assert r.exit_code == 0, r.output


def test_out_of_memory_is_reported_not_a_traceback(monkeypatch) -> None:
    """Whatever the cause, running out of memory ends with a message and exit 3."""
    import stlc.plant.load

    def exhausted(*args: object, **kwargs: object) -> None:
        raise MemoryError

    monkeypatch.setattr(stlc.plant.load, "load_plant", exhausted)
    r = run("plant", "show", MICROGRID)
    assert_clean_failure(r, 3)
    assert "error: out of memory" in r.stderr


# ---- stlc verify: outputs ------------------------------------------------------------------

FAST = ("--set", "schedule.horizon=2", "--set", "schedule.ts=0.05")


@pytest.fixture(scope="module")
def schedule(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One small solve shared by the verify tests: paper.stl on a 2 s horizon at 0.05 s."""
    out = tmp_path_factory.mktemp("sched") / "schedule.json"
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST, "-o", out)
    assert r.exit_code == 0, r.output
    return out


def test_verify_plot_and_csv_to_the_same_file_is_refused(schedule: Path, tmp_path: Path) -> None:
    """The CSV used to overwrite the figure: same.png held a CSV trace and the run said exit 0."""
    same = tmp_path / "same.png"
    r = run("verify", schedule, "--model", "afr", "--plot", same, "--csv", same)
    assert_clean_failure(r)
    assert "--csv" in r.stderr and "different files" in r.stderr
    assert not same.exists()


def test_verify_plot_and_csv_through_a_symlink_are_the_same_file(schedule: Path, tmp_path: Path) -> None:
    """atomic_open writes what a link points to, so a link to the plot is the plot."""
    (tmp_path / "fig.png").write_bytes(b"old figure")
    (tmp_path / "link.png").symlink_to(tmp_path / "fig.png")
    r = run("verify", schedule, "--model", "afr", "--plot", tmp_path / "fig.png", "--csv", tmp_path / "link.png")
    assert_clean_failure(r)
    assert (tmp_path / "fig.png").read_bytes() == b"old figure"


def test_compile_plot_and_output_through_a_symlink_are_the_same_file(tmp_path: Path) -> None:
    (tmp_path / "out.png").write_bytes(b"old")
    (tmp_path / "link.png").symlink_to(tmp_path / "out.png")
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST,
            "-o", tmp_path / "link.png", "--plot", tmp_path / "out.png")
    assert_clean_failure(r)
    assert "different files" in r.stderr and (tmp_path / "out.png").read_bytes() == b"old"


# ---- stlc compile: a failure after the solve leaves no -o file -----------------------------


def test_compile_verify_model_error_comes_before_the_solve(tmp_path: Path) -> None:
    """A nonlinear model that cannot be initialised was found only after the solve, and the
    failed run (exit 2) had already written -o."""
    out = tmp_path / "out.json"
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST, "-o", out,
            "--verify", "nonlinear", "--set", "nonlinear.network.load_q=40")
    assert_clean_failure(r)
    assert f"{MICROGRID}: nonlinear.network: error:" in r.stderr
    assert "solving" not in r.stderr  # no solve was spent on it
    assert not out.exists()


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux /proc")
def test_compile_output_where_no_file_can_be_created_fails_before_the_solve() -> None:
    """/proc passes os.access (and so does every folder for root), but no file can be created
    there: the run solved, then failed to write (exit 2), and the schedule was lost."""
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST, "-o", "/proc/stlc-out.json")
    assert_clean_failure(r)
    assert "cannot write /proc/stlc-out.json: cannot create a file in /proc" in r.stderr
    assert "solving" not in r.stderr


ROCOF_TRIGGER = ("--set", "trigger.threshold=0.5", "--set", "trigger.signal=rocof")


@pytest.mark.parametrize("command", ["compile", "verify"])
def test_nonlinear_replay_refuses_a_trigger_it_cannot_watch(schedule: Path, command: str) -> None:
    """The nonlinear model's trigger event is on |df|: with the plant's trigger on rocof the two
    models' schedules started at different instants and the replay was judged as if they agreed."""
    if command == "compile":
        r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST, *ROCOF_TRIGGER,
                "--verify", "nonlinear")
    else:
        r = run("verify", schedule, "--plant", MICROGRID, *ROCOF_TRIGGER, "--model", "both")
    assert_clean_failure(r)
    assert f"{MICROGRID}: trigger.signal: error:" in r.stderr and "triggers on |df| only" in r.stderr
    assert "solving" not in r.stderr


def test_afr_replay_with_a_rocof_trigger_still_runs(schedule: Path) -> None:
    r = run("verify", schedule, "--plant", MICROGRID, *ROCOF_TRIGGER, "--model", "afr")
    assert r.exit_code in (0, 1) and "Traceback" not in r.output, r.output


def test_compile_failing_after_the_solve_leaves_no_output(tmp_path: Path, monkeypatch) -> None:
    """-o is written once every step asked for has run: a replay that fails (exit 3) leaves
    neither the schedule nor a temporary file, and an older schedule stays as it was."""
    import stlc.pipeline.jobs
    from stlc.errors import SimulationError

    def broken(*args: object, **kwargs: object) -> bool:
        raise SimulationError("nonlinear model: error: integration failed at t = 0.5 s")

    monkeypatch.setattr(stlc.pipeline.jobs, "verify_schedule", broken)
    out = tmp_path / "out.json"
    out.write_text("previous schedule", encoding="utf-8")
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST, "-o", out, "--verify", "nonlinear")
    assert_clean_failure(r, 3)
    assert "integration failed" in r.stderr
    assert out.read_text(encoding="utf-8") == "previous schedule"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.json"]


# ---- --set ---------------------------------------------------------------------------------


@pytest.mark.parametrize("args", [
    ("lint", ROOT / "specs" / "paper.stl", "--set", "eps=-0.01", "--set", "eps=-0.015"),
    ("plant", "show", MICROGRID, "--set", "schedule.horizon=1", "--set", "schedule.horizon=2"),
    ("monitor", ROOT / "specs" / "paper.stl", ROOT / "specs" / "paper.stl", "--set", "ta=1", "--set", "ta = 2"),
], ids=["spec-param", "plant-key", "monitor"])
def test_set_given_twice_is_refused(args: tuple[object, ...]) -> None:
    """The second value silently won: which one did the user mean?"""
    r = run(*args)
    assert_clean_failure(r)
    assert "--set" in r.stderr and "given twice" in r.stderr


# ---- number options: nan and inf ------------------------------------------------------------

TRACE_CSV = "t,df\n0,0\n0.1,0.2\n0.2,0.1\n"


@pytest.mark.parametrize("value", ["nan", "-nan", "inf"])
def test_monitor_step_must_be_finite(tmp_path: Path, value: str) -> None:
    """nan passes click's x > 0 range (every comparison with nan is false): a ValueError traceback."""
    trace = tmp_path / "t.csv"
    trace.write_text(TRACE_CSV, encoding="utf-8")
    r = run("monitor", _spec(tmp_path), trace, "--step", value)
    assert_clean_failure(r)
    assert "--step" in r.stderr and "finite" in r.stderr


@pytest.mark.parametrize("option", ["--time-limit", "--margin-tol"])
@pytest.mark.parametrize("value", ["nan", "inf"])
def test_compile_number_options_must_be_finite(option: str, value: str) -> None:
    """--time-limit nan/inf was a traceback from the solver's timedelta; --margin-tol nan ran a search
    that could never stop on its tolerance. Both are refused before any solve."""
    extra = ("--verify", "afr", "--auto-margin") if option == "--margin-tol" else ()
    r = run("compile", ROOT / "specs" / "paper.stl", "--plant", MICROGRID, *FAST, option, value, *extra)
    assert_clean_failure(r)
    assert option in r.stderr and "finite" in r.stderr
    assert "solving" not in r.stderr


def test_monitor_step_too_fine_for_memory_is_refused(tmp_path: Path) -> None:
    """--step 1e-9 on a 2 s trace asked for 2e9 samples and the process was killed (out of
    memory, exit 137). Here 2e6 samples from 3: past the limit, yet harmless if it came back."""
    trace = tmp_path / "t.csv"
    trace.write_text(TRACE_CSV, encoding="utf-8")
    r = run("monitor", _spec(tmp_path), trace, "--step", "1e-7")
    assert_clean_failure(r)
    assert f"{trace}: error: a step of 1e-07 s makes 2000001 samples" in r.stderr
    assert "at most 1000000" in r.stderr


def test_monitor_resample_with_a_huge_gap_is_refused(tmp_path: Path) -> None:
    """--resample onto the median step (1 ms) across a gap of 1e4 s: 1e7 samples."""
    trace = tmp_path / "t.csv"
    trace.write_text("t,df\n0,0\n0.001,0\n0.002,0\n10000,0\n", encoding="utf-8")
    r = run("monitor", _spec(tmp_path), trace, "--resample")
    assert_clean_failure(r)
    assert "samples" in r.stderr and "at most" in r.stderr


# ---- carets under text with tabs ------------------------------------------------------------


def test_spec_caret_lines_up_under_a_line_with_tabs(tmp_path: Path) -> None:
    """The caret line padded with one space per tab, so it pointed left of the offending text."""
    spec = _spec(tmp_path, "requirement a:\talways\t|foo| <= 0.5 Hz\n")
    r = run("lint", spec, "--plant", MICROGRID)
    assert r.exit_code == 1 and "unknown signal 'foo'" in r.stdout
    lines = r.stdout.splitlines()
    shown = next(line for line in lines if line.lstrip().startswith("1 |"))
    caret = next(line for line in lines if line.strip().startswith("|") and "^" in line)
    assert "\t" not in shown
    assert shown[caret.index("^"):caret.index("^") + 3] == "foo"


def test_plant_toml_caret_lines_up_under_a_line_with_tabs(tmp_path: Path) -> None:
    plant = tmp_path / "p.toml"
    plant.write_text(MICROGRID.read_text(encoding="utf-8").replace("H = 4.0 ", "H =\t\t4.0.0 ", 1), encoding="utf-8")
    r = run("plant", "show", plant)
    assert_clean_failure(r)
    lines = r.stderr.splitlines()
    shown = next(line for line in lines if "| H =" in line)
    caret = next(line for line in lines if line.strip().startswith("|") and "^" in line)
    at = caret.index("^")
    assert "\t" not in shown and shown[at - 3:at + 1] == "4.0."  # tomllib points at the second '.'



# ---- stlc verify: a schedule.json that is not JSON ------------------------------------------


def test_truncated_schedule_shows_the_line_and_a_caret(schedule: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.json"
    text = schedule.read_text(encoding="utf-8")
    cut.write_text(text[: text.index('"signals"')] + '"signals": {"df": [0.1, 0.2,\n', encoding="utf-8")
    r = run("verify", cut)
    assert_clean_failure(r)
    lines = r.stderr.splitlines()
    assert lines[0].startswith(f"{cut}:") and "not valid JSON" in lines[0]
    assert any(line.lstrip().endswith('"signals": {"df": [0.1, 0.2,') for line in lines)
    assert any(line.strip().startswith("|") and line.rstrip().endswith("^") for line in lines)


def test_empty_schedule_says_it_is_empty(tmp_path: Path) -> None:
    empty = tmp_path / "empty.json"
    empty.write_text("", encoding="utf-8")
    r = run("verify", empty)
    assert_clean_failure(r)
    assert f"{empty}: error: the file is empty" in r.stderr and "stlc compile" in r.stderr


# ---- spec diagnostics that pointed the wrong way ---------------------------------------------


def test_unit_after_a_param_name_says_where_the_unit_goes(tmp_path: Path) -> None:
    """`x Hz` read as `x` then a new formula `Hz`: the error said only that a comparison was missing."""
    spec = _spec(tmp_path, "param x = 0.5\nrequirement a: always |df| <= x Hz\n")
    r = run("lint", spec)
    assert r.exit_code == 1 and "Traceback" not in r.output
    assert f"{spec}:2:" in r.stdout
    assert "help: a unit follows a number, not the name 'x'" in r.stdout
    assert "param x = 0.5 Hz" in r.stdout


def test_spec_with_a_byte_order_mark_is_read(tmp_path: Path) -> None:
    """Editors on Windows save UTF-8 with a BOM; it was 'unexpected character' at 1:1."""
    spec = tmp_path / "bom.stl"
    spec.write_bytes(b"\xef\xbb\xbf" + SIMPLE.encode())
    r = run("lint", spec, "--plant", MICROGRID)
    assert r.exit_code == 0, r.output
    assert f"{spec}: ok" in r.stdout


def test_too_deep_a_spec_says_what_to_do(tmp_path: Path) -> None:
    """1000 levels of nesting overflowed the parser's recursion ('cannot parse: RecursionError').
    (A flat 1000-term conjunction is one level since long chains are flat nodes: tests/dsl/test_chains.py.)"""
    spec = _spec(tmp_path, "requirement a: " + "|df| <= 0.5 Hz and (" * 999 + "|df| <= 0.5 Hz" + ")" * 999 + "\n")
    r = run("fmt", spec)
    assert_clean_failure(r)
    assert "RecursionError" not in r.stderr
    assert "nests too deeply" in r.stderr and "split" in r.stderr


def test_plant_with_a_byte_order_mark_is_read(tmp_path: Path) -> None:
    plant = tmp_path / "bom.toml"
    plant.write_bytes(b"\xef\xbb\xbf" + MICROGRID.read_bytes())
    r = run("lint", _spec(tmp_path), "--plant", plant)
    assert r.exit_code == 0, r.output


def test_plant_with_a_bom_and_a_bad_byte_points_at_the_byte(tmp_path: Path) -> None:
    plant = tmp_path / "bom.toml"
    plant.write_bytes(b"\xef\xbb\xbf" + b'kind = "linear"\nname = "\xff"\n')
    r = run("plant", "show", plant)
    assert_clean_failure(r)
    assert f"{plant}:2:9: error: byte 0xff is not UTF-8 text" in r.stderr


# ---- input paths the OS refuses -------------------------------------------------------------


def _os_refused_paths(tmp_path: Path) -> dict[str, Path]:
    (tmp_path / "file").write_text("x", encoding="utf-8")
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    return {"under-a-file": tmp_path / "file" / "x", "symlink-loop": tmp_path / "loop1",
            "name-too-long": tmp_path / ("a" * 300)}


@pytest.mark.parametrize("case", ["under-a-file", "symlink-loop", "name-too-long"])
@pytest.mark.parametrize("command", ["lint", "fmt", "monitor", "verify"])
def test_unreadable_input_path_is_bad_input(tmp_path: Path, command: str, case: str) -> None:
    """NotADirectoryError, ELOOP and ENAMETOOLONG were tracebacks (only three OSErrors were caught)."""
    path = _os_refused_paths(tmp_path)[case]
    args = {"lint": ("lint", path), "fmt": ("fmt", path), "verify": ("verify", path),
            "monitor": ("monitor", _spec(tmp_path), Path(f"{path}.csv") if case != "symlink-loop" else path)}[command]
    r = run(*args)
    assert_clean_failure(r)
    assert ": error: " in r.stderr


# ---- output paths ---------------------------------------------------------------------------


def test_output_path_ending_in_a_slash_is_a_folder_not_a_file(schedule: Path, tmp_path: Path) -> None:
    """`--csv out/` wrote a file named `out`: a trailing slash names a folder."""
    r = run("verify", schedule, "--model", "afr", "--csv", f"{tmp_path / 'out'}/")
    assert_clean_failure(r)
    assert "--csv" in r.stderr and "folder" in r.stderr
    assert not (tmp_path / "out").exists()


def test_monitor_csv_starting_with_a_blank_line(tmp_path: Path) -> None:
    """An IndexError traceback: the blank first line gave a header of no columns."""
    trace = tmp_path / "t.csv"
    trace.write_text("\n" + TRACE_CSV, encoding="utf-8")
    r = run("monitor", _spec(tmp_path), trace)
    assert_clean_failure(r)
    assert f"{trace}:1: error: the first line is blank" in r.stderr and "header" in r.stderr


# ---- issue 13: hostile input --------------------------------------------------------------

OVERFLOWS = {
    "product": "requirement a: always |df| <= 1e308 * 10\n",
    "sum": "requirement a: always |df| <= 1e308 + 1e308\n",
    "param": "param x = 1e308*10\nrequirement a: always |df| <= x\n",
    "coefficient": "requirement a: always df*1e200*1e200 <= 1\n",
}


@pytest.mark.parametrize("case", sorted(OVERFLOWS))
@pytest.mark.parametrize("command", ["lint", "compile", "monitor"])
def test_overflowing_constant_is_a_diagnostic_with_a_caret(tmp_path: Path, command: str, case: str) -> None:
    """`1e308 * 10` is inf in floating point: a ValueError traceback from the core IR, exit 1."""
    spec = _spec(tmp_path, OVERFLOWS[case])
    trace = tmp_path / "t.csv"
    trace.write_text(TRACE_CSV, encoding="utf-8")
    args = {"lint": ("lint", spec, "--plant", MICROGRID),
            "compile": ("compile", spec, "--plant", MICROGRID, *FAST, "-o", tmp_path / "out.json"),
            "monitor": ("monitor", spec, trace)}[command]
    r = run(*args)
    assert_clean_failure(r, 1 if command == "lint" else 2)
    assert "overflows" in r.output and "[E107]" in r.output and "^" in r.output
    assert not (tmp_path / "out.json").exists()


def test_schedule_of_deeply_nested_json_is_bad_input(tmp_path: Path) -> None:
    """`[` x 2000: a RecursionError traceback from json's decoder in stlc verify."""
    for i, text in enumerate(("[" * 2000, '{"a": ' * 2000)):
        path = tmp_path / f"deep{i}.json"
        path.write_text(text, encoding="utf-8")
        r = run("verify", path)
        assert_clean_failure(r)
        assert f"{path}: error: the JSON nests too deeply" in r.stderr


def test_plant_of_deeply_nested_toml_is_bad_input(tmp_path: Path) -> None:
    plant = tmp_path / "deep.toml"
    plant.write_text('kind = "linear"\nx = ' + "[" * 2000 + "\n", encoding="utf-8")
    r = run("plant", "show", plant)
    assert_clean_failure(r)
    assert f"{plant}: error: invalid TOML: arrays or inline tables nest too deeply" in r.stderr


DEEP_ALWAYS = "requirement a: " + "always[0, 0.02] " * 600 + "df >= -1\n"


@pytest.mark.parametrize("command", ["lint", "fmt", "monitor", "compile"])
def test_deeply_nested_temporal_operators_get_the_nesting_help(tmp_path: Path, command: str) -> None:
    """600 nested `always` leaked "maximum recursion depth exceeded while calling a Python object
    [E001]"; `and` chains got the proper help."""
    spec = _spec(tmp_path, DEEP_ALWAYS)
    trace = tmp_path / "t.csv"
    trace.write_text(TRACE_CSV, encoding="utf-8")
    args = {"lint": ("lint", spec), "fmt": ("fmt", spec), "monitor": ("monitor", spec, trace),
            "compile": ("compile", spec, "--plant", MICROGRID, *FAST)}[command]
    r = run(*args)
    assert_clean_failure(r, 1 if command == "lint" else 2)
    assert "recursion" not in r.output
    assert "nests too deeply" in r.output and "split the formula" in r.output
    assert f"{spec}:1:" in r.output and "^" in r.output


def test_error_excerpt_of_a_huge_line_is_a_window_around_the_caret(tmp_path: Path) -> None:
    """A 960 KB one-line spec printed a 960,042-character line under its error."""
    body = " and ".join(["|df| <= 0.5 Hz"] * 150)
    spec = _spec(tmp_path, "requirement a: " + " " * 960_000 + body + " and |dff| <= 1\n")
    r = run("lint", spec, "--plant", MICROGRID)
    assert_clean_failure(r, 1)
    assert len(r.output) < 2000
    line, caret = [x for x in r.output.splitlines() if x.startswith(("     1 |", "       | "))][:2]
    assert line.endswith("|dff| <= 1") and line[len("     1 | "):].startswith("...")
    assert line[caret.index("^")] + line[caret.index("^") + 1: caret.rindex("^") + 1] == "dff"


def test_json_error_excerpt_of_a_huge_line_is_a_window_around_the_caret(tmp_path: Path) -> None:
    path = tmp_path / "min.json"
    path.write_text('{"status": "optimal", "x": [' + "1, " * 300_000 + "1,]}", encoding="utf-8")
    r = run("verify", path)
    assert_clean_failure(r)
    assert len(r.stderr) < 1000 and "not valid JSON" in r.stderr
    line, caret = r.stderr.splitlines()[-2:]
    assert line[caret.index("^")] == "]" and "..." in line


@pytest.mark.parametrize(("text", "where"), [("t,df\n0;0\n0.1;0.2\n", ":2: error: 1 fields"),
                                             ("t,df\n0,0\n0.1\t0.2\n", ":3: error: 1 fields")])
def test_monitor_rows_with_another_separator_say_so(tmp_path: Path, text: str, where: str) -> None:
    """Only a header with ';' got the separator hint; a row with it was '1 fields, expected 2'."""
    trace = tmp_path / "t.csv"
    trace.write_text(text, encoding="utf-8")
    r = run("monitor", _spec(tmp_path), trace)
    assert_clean_failure(r)
    assert where in r.stderr and "fields must be separated by ','" in r.stderr


def _special_output(tmp_path: Path, kind: str) -> Path:
    """A FIFO, a folder or a character device (a copy of /dev/null's node, made here: the code
    before the fix replaced the device it was given, and the real /dev/null is everyone's)."""
    path = tmp_path / kind
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    else:
        try:
            os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        except (PermissionError, AttributeError):
            pytest.skip("making a device node needs root")
    return path


@pytest.mark.parametrize("kind", ["fifo", "folder", "device"])
def test_compile_output_onto_a_non_regular_file_is_refused_before_the_solve(tmp_path: Path, kind: str) -> None:
    """`-o f` onto a FIFO (or a character device) replaced it with JSON and exited 0."""
    target = _special_output(tmp_path, kind)
    before = os.stat(target).st_mode
    r = run("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", MICROGRID, *FAST, "-o", target)
    assert_clean_failure(r)
    # click's own check (dir_okay=False) catches a folder first.
    assert ("is a directory" if kind == "folder" else "only a regular file is replaced") in r.stderr
    assert "solving" not in r.stderr and os.stat(target).st_mode == before


def test_fmt_write_on_a_read_only_spec_is_refused(tmp_path: Path) -> None:
    """`fmt --write` on a mode-0444 file rewrote it and exited 0."""
    spec = _spec(tmp_path, "always   |df| <= 0.5\n")
    spec.chmod(0o444)
    r = run("fmt", "--write", spec)
    assert_clean_failure(r)
    assert f"{spec}: error: cannot write: the file is read-only" in r.stderr
    assert spec.read_text() == "always   |df| <= 0.5\n"


def test_missing_output_folders_are_created_and_said(schedule: Path, tmp_path: Path) -> None:
    """`--plot /missing/x.png` and `-o newdir/sub/x.json` created the folders without a word."""
    csv = tmp_path / "new" / "sub" / "trace.csv"
    r = run("verify", schedule, "--model", "afr", "--csv", csv)
    assert r.exit_code == 0, r.output
    assert csv.is_file()
    assert f"created folder {tmp_path / 'new'} (for {csv})" in r.stderr
    assert f"created folder {tmp_path / 'new' / 'sub'} (for {csv})" in r.stderr
