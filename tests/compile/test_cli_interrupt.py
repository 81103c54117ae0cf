"""Ctrl-C during `stlc compile`: a plain message with what the solve had reached, exit 130,
nothing written; a long solve without --time-limit is told how to stop it with a schedule."""

from __future__ import annotations

from pathlib import Path

from click.testing import CliRunner

import stlc.pipeline.jobs
from stlc.cli import main
from stlc.solve import Progress

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "specs" / "paper.stl")
PLANT = str(ROOT / "plants" / "microgrid.toml")


def interrupted_at(t: float):
    def fake(*args, progress=None, **kw):
        progress(Progress(t, 227.0, 117.4))
        raise KeyboardInterrupt
    return fake


def test_ctrl_c_says_what_was_reached_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(stlc.pipeline.jobs, "compile_schedule", interrupted_at(3.0))
    out = tmp_path / "s.json"
    r = CliRunner().invoke(main, ["compile", SPEC, "--plant", PLANT, "-o", str(out)])
    assert r.exit_code == 130
    assert "interrupted after" in r.stderr and "best cost seen 227, bound 117.4" in r.stderr
    assert "Traceback" not in r.stderr and "Aborted" not in r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []
    assert "no --time-limit" not in r.stderr  # 3 s is not long


def test_a_long_solve_without_time_limit_is_told_how_to_stop(monkeypatch):
    monkeypatch.setattr(stlc.pipeline.jobs, "compile_schedule", interrupted_at(31.0))
    r = CliRunner().invoke(main, ["compile", SPEC, "--plant", PLANT])
    assert "no --time-limit" in r.stderr and "--time-limit S stops it with the best one" in r.stderr
    r = CliRunner().invoke(main, ["compile", SPEC, "--plant", PLANT, "--time-limit", "60"])
    assert r.exit_code == 130 and "no --time-limit" not in r.stderr
