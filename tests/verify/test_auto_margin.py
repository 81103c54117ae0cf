"""The paper's case 2 fails on the nonlinear model; --auto-margin finds a margin that passes.

A short, coarse horizon (2.5 s at 50 ms) keeps each compile well under a second while the
failure is the same one as in the full case: the recovery requirement, by about 5 mHz.
"""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[2]
SHORT = ["--set", "schedule.horizon=2.5", "--set", "schedule.ts=0.05"]


def compile_args(*extra: str) -> list[str]:
    return ["compile", str(ROOT / "specs" / "paper.stl"), "--plant", str(ROOT / "plants" / "microgrid.toml"), *SHORT, *extra]


def test_case_2_fails_on_the_nonlinear_model() -> None:
    r = CliRunner().invoke(main, compile_args("--verify", "nonlinear"))
    assert r.exit_code == 1, r.output
    assert "FAIL" in r.output


def test_auto_margin_finds_a_passing_margin(tmp_path: Path) -> None:
    out = tmp_path / "schedule.json"
    r = CliRunner().invoke(main, compile_args("--verify", "nonlinear", "--auto-margin", "--margin-tol", "2e-3", "-o", str(out)))
    assert r.exit_code == 0, r.output
    assert "smallest passing margin" in r.output
    assert "each compile stops after 60 s" in r.output  # the default per-compile limit is said
    sched = json.loads(out.read_text())
    assert 0.001 < sched["margins"]["recovery"] < 0.02
    assert sched["margins"]["nadir"] == 0.0
    # The schedule it wrote meets the original spec on the nonlinear model.
    v = CliRunner().invoke(main, ["verify", str(out), "--model", "nonlinear", "--json"])
    assert v.exit_code == 0, v.output
    assert json.loads(v.output)["models"]["nonlinear"]["satisfied"] is True


def test_auto_margin_needs_a_single_model() -> None:
    r = CliRunner().invoke(main, compile_args("--auto-margin"))
    assert r.exit_code == 2 and "--verify" in r.output
