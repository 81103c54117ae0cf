"""Signals, as docs/cli.md states them: Ctrl-C exits 130 and SIGTERM 143 in every command, with
nothing half-written; a closed stdout pipe exits 141 without a word."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[1]
TRACE = "t,df\n0,0\n0.1,-0.2\n0.2,-0.1\n"


def _ctrl_c(*args: object, **kwargs: object) -> None:
    raise KeyboardInterrupt


def test_ctrl_c_in_monitor_exits_130(tmp_path: Path, monkeypatch) -> None:
    """monitor printed "Aborted!" and exited 1, the code of a requirement that fails."""
    import stlc.cli.monitor

    (tmp_path / "t.csv").write_text(TRACE, encoding="utf-8")
    (tmp_path / "s.stl").write_text("always |df| <= 0.5\n", encoding="utf-8")
    monkeypatch.setattr(stlc.cli.monitor, "_evaluate", _ctrl_c)
    r = CliRunner().invoke(main, ["monitor", str(tmp_path / "s.stl"), str(tmp_path / "t.csv")])
    assert r.exit_code == 130, r.output
    assert "Aborted!" not in r.output and "interrupted" in r.stderr


def test_ctrl_c_in_verify_exits_130(tmp_path: Path, monkeypatch) -> None:
    import stlc.cli.verify

    monkeypatch.setattr(stlc.cli.verify, "read_schedule", _ctrl_c)
    (tmp_path / "s.json").write_text("{}", encoding="utf-8")
    r = CliRunner().invoke(main, ["verify", str(tmp_path / "s.json")])
    assert r.exit_code == 130, r.output
    assert "Aborted!" not in r.output


def test_sigterm_while_writing_leaves_the_old_file_and_exits_143(tmp_path: Path, monkeypatch) -> None:
    """SIGTERM is handled as Ctrl-C is: the temporary file is removed, the target untouched."""
    import stlc.fileio

    spec = tmp_path / "s.stl"
    spec.write_text("always   |df| <= 0.5\n", encoding="utf-8")

    def terminate(fd: int) -> None:
        os.kill(os.getpid(), signal.SIGTERM)

    def unhandled(signum: int, frame: object) -> None:  # what runs if the command installs no handler
        raise RuntimeError("SIGTERM reached the test's handler: the command did not handle it")

    monkeypatch.setattr(stlc.fileio.os, "fsync", terminate)
    previous = signal.signal(signal.SIGTERM, unhandled)
    try:
        r = CliRunner().invoke(main, ["fmt", "--write", str(spec)])
        assert signal.getsignal(signal.SIGTERM) is unhandled  # the command's handler is gone after it
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert r.exit_code == 143, r.output
    assert spec.read_text(encoding="utf-8") == "always   |df| <= 0.5\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.stl"]  # no temporary file left


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX pipes")
@pytest.mark.parametrize("args", [("fmt", "specs/paper.stl"), ("lint", "specs/paper.stl", "--json")])
def test_closed_stdout_pipe_exits_141_quietly(args: tuple[str, ...]) -> None:
    """`stlc fmt spec | head -0`: no BrokenPipeError traceback, no 'error: Broken pipe' (exit 2)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-m", "stlc", *args], cwd=ROOT, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert p.stdout is not None and p.stderr is not None
    p.stdout.close()  # the reader is gone before the first write
    stderr = p.stderr.read().decode()
    assert p.wait(timeout=120) == 141, stderr
    assert stderr == ""


def test_sigterm_during_a_compile_solve_exits_143_in_process(tmp_path: Path, monkeypatch) -> None:
    """compile's own Ctrl-C handler (what the solve had reached) took SIGTERM for SIGINT: 130."""
    import stlc.pipeline.jobs
    from stlc.solve import Progress

    def solving(*args: object, progress=None, **kw: object) -> None:
        progress(Progress(2.0, 227.0, 117.4))
        os.kill(os.getpid(), signal.SIGTERM)
        raise AssertionError("SIGTERM did not stop the solve")

    monkeypatch.setattr(stlc.pipeline.jobs, "compile_schedule", solving)
    out = tmp_path / "s.json"
    r = CliRunner().invoke(main, ["compile", str(ROOT / "specs" / "paper.stl"), "--plant",
                                  str(ROOT / "plants" / "microgrid.toml"), "-o", str(out)])
    assert r.exit_code == 143, r.output
    assert "terminated after" in r.stderr and "best cost seen 227" in r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigterm_during_a_real_solve_exits_143(tmp_path: Path) -> None:
    """The issue's reproduction: `kill -TERM` while HiGHS solves case 3 (which runs for minutes)."""
    out = tmp_path / "s.json"
    cmd = [sys.executable, "-m", "stlc", "compile", "specs/paper.stl", "--plant", "plants/microgrid.toml",
           "--set", "eps=-0.015", "--time-limit", "600", "-o", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        seen = ""
        while "solving" not in seen:  # the solve has started (the model is built)
            line = proc.stderr.readline()
            assert line, f"compile ended before its solve: {seen}"
            seen += line
        proc.send_signal(signal.SIGTERM)
        _, rest = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 143, seen + rest
    assert "terminated after" in rest and "Traceback" not in rest
    assert list(tmp_path.iterdir()) == []


@pytest.fixture
def python_ctrl_c():  # type: ignore[no-untyped-def]
    """Python's own Ctrl-C handler for the test, the one before it back after: a process started
    in the background by a shell (`cmd &`, nohup, some CI runners) inherits SIGINT ignored, and
    Python then leaves it ignored (the suite hung here, run that way)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def _signal_during(monkeypatch, owner: object, name: str, sig: int) -> None:
    """`sig` to this process 2 s into the native call owner.name, the solver's search."""
    import threading

    real = getattr(owner, name)

    def call_then_signal(*args: object, **kwargs: object):  # type: ignore[no-untyped-def]
        threading.Timer(2.0, os.kill, (os.getpid(), sig)).start()
        return real(*args, **kwargs)

    monkeypatch.setattr(owner, name, call_then_signal)


def _case3(solver: str):  # type: ignore[no-untyped-def]
    from stlc.pipeline import CompileOptions, compile, load_plant, load_spec
    from stlc.pipeline.options import LnsOptions

    plant = load_plant(ROOT / "plants" / "microgrid.toml")
    spec = load_spec(ROOT / "specs" / "paper.stl", plant, params={"eps": -0.015})
    return lambda: compile(spec, plant, CompileOptions(time_limit_s=600, solver=solver, lns=LnsOptions(enabled=False)))


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_reaches_a_highs_solve_the_api_shows_no_progress_of(monkeypatch, python_ctrl_c) -> None:
    """Without a progress callback HiGHS had no log callback, the one place Python runs a signal's
    handler during its search, so Ctrl-C in a notebook waited for the time limit (600 s here)."""
    import time

    from ortools.math_opt.core.python import solver as core_solver

    _signal_during(monkeypatch, core_solver, "solve", signal.SIGINT)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        _case3("highs")()
    assert time.monotonic() - t0 < 120


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_a_cpsat_search(monkeypatch, python_ctrl_c, sig: int) -> None:
    """CP-SAT took SIGINT for the end of its time (a schedule of status timeout, exit 1), and in
    C++ it never ran Python's SIGTERM handler before its time limit (600 s here)."""
    import time

    from ortools.sat.python import cp_model

    class Terminated(KeyboardInterrupt):
        pass

    def on_term(*_args: object) -> None:
        raise Terminated

    previous = signal.signal(signal.SIGTERM, on_term)  # as stlc.cli.signals does for a command
    try:
        _signal_during(monkeypatch, cp_model.CpSolver, "Solve", sig)
        t0 = time.monotonic()
        with pytest.raises(Terminated if sig == signal.SIGTERM else KeyboardInterrupt):
            _case3("cpsat")()
        assert time.monotonic() - t0 < 120
    finally:
        signal.signal(signal.SIGTERM, previous)
