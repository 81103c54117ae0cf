"""--time-limit bounds the whole compile, a model over the size budget is refused up front, and
the command says "building" while it builds (issue 13, item 4).

No test here times anything against a clock (bench/compile.py --limits measures the wall
time): each one checks what happens when the limit has already run out, or that a refusal
comes before any build.
"""

from __future__ import annotations

import time
from pathlib import Path
from unittest.mock import patch

from click.testing import CliRunner

from stlc.cli import main
from stlc.dsl import lower_text
from stlc.encode import build_model, size
from stlc.logic.formula import Always, CoreSpec, Pred, Requirement
from stlc.pipeline.compiler import compile_schedule
from stlc.pipeline.explain import explain_infeasible
from stlc.plant.load import load_plant
from stlc.solve import Status, backend

ROOT = Path(__file__).resolve().parents[2]
PLANT = str(ROOT / "plants" / "microgrid.toml")
PAPER = str(ROOT / "specs" / "paper.stl")
NO_TLS = str(ROOT / "specs" / "paper_no_tls.stl")
ALTERNATING = "requirement a: always[0,1] eventually[0,1] always[0,1] eventually[0,1] df >= -0.49\n"


def run(*args: str):
    return CliRunner().invoke(main, ["compile", *args])


def test_a_fine_sample_time_is_refused_before_the_build(tmp_path):
    """`--set schedule.ts=0.001 --time-limit 10` built for 45 s and solved for 36 s; now it is
    refused from its predicted size, with the numbers and what to change, and writes nothing."""
    out = tmp_path / "s.json"
    with patch("stlc.pipeline.compiler.build_model", side_effect=AssertionError("built")):
        r = run(PAPER, "--plant", PLANT, "--set", "schedule.ts=0.001", "--time-limit", "10", "-o", str(out))
    assert r.exit_code == 2, r.output
    assert "too large to build" in r.stderr and "T = 4,000 steps x 2 inputs" in r.stderr
    assert "--set schedule.ts=" in r.stderr and "--force" in r.stderr and "Traceback" not in r.output
    assert "building the model" not in r.stderr and not out.exists()


def test_a_long_horizon_is_refused_before_the_build():
    """`--set schedule.horizon=400` (20,000 steps) had not finished building after 300 s."""
    r = run(PAPER, "--plant", PLANT, "--set", "schedule.horizon=400", "--time-limit", "10")
    assert r.exit_code == 2, r.output
    assert "T = 20,000 steps" in r.stderr and "nonzeros" in r.stderr


def test_emit_milp_is_refused_too():
    r = run(PAPER, "--plant", PLANT, "--set", "schedule.ts=0.001", "--emit", "milp")
    assert r.exit_code == 2 and "too large to build" in r.stderr and r.stdout == ""


def test_force_builds_over_the_budget_after_a_warning():
    with patch.object(size, "BUDGET_NONZEROS", 1000):
        refused = run(NO_TLS, "--plant", PLANT)
        forced = run(NO_TLS, "--plant", PLANT, "--force")
    assert refused.exit_code == 2 and "too large to build" in refused.stderr
    assert forced.exit_code == 0, forced.output
    assert "warning: the model is over the size budget (nonzeros" in forced.stderr


def test_building_is_said_before_solving():
    """"highs: solving ..." was printed before the model was built."""
    r = run(NO_TLS, "--plant", PLANT)
    assert r.exit_code == 0, r.output
    build, solve = r.stderr.find("building the model: about"), r.stderr.find("highs: solving")
    assert 0 <= build < solve, r.stderr


def test_a_limit_that_ends_in_the_build_stops_it_without_a_solve():
    p = load_plant(PLANT)
    spec = lower_text(ALTERNATING, ts=p.ts, path="<alternating>")
    called = []
    with patch("stlc.solve.mathopt.MathOptBackend.solve", side_effect=lambda *a, **k: called.append(1)):
        res = compile_schedule(spec, p, time_limit_s=1e-3, started_at=time.perf_counter() - 1.0)
    assert res.status is Status.TIMEOUT and res.schedule is None and not called
    assert "ended the build" in res.solve.detail
    full = build_model(spec, p).model
    assert len(res.encoding.model.rows) < len(full.rows)


def test_the_cli_says_the_build_took_the_limit(tmp_path):
    """A limit that has run out by the time the build starts (loading takes more than 1 ms):
    the build stops at its first look at the clock, exit 1, and -o records the timeout."""
    spec = tmp_path / "alt.stl"
    spec.write_text(ALTERNATING)
    out = tmp_path / "s.json"
    r = run(str(spec), "--plant", PLANT, "--time-limit", "0.001", "-o", str(out))
    assert r.exit_code == 1, r.output
    assert "ended the build, before any solve" in r.stderr and "highs: solving" not in r.stderr
    assert '"status": "timeout"' in out.read_text()


def test_handing_the_model_over_counts_against_the_limit():
    p = load_plant(PLANT)
    model = build_model(CoreSpec((Requirement("a", Always(0, None, Pred((("df", 1.0),), 0.5))),), p.ts), p).model
    for name in ("highs", "scip", "cpsat"):
        res = backend(name).solve(model, time_limit_s=1e-9, threads=1, progress=None)
        assert res.status is Status.TIMEOUT and res.values is None, name
        assert "before the solver started" in res.detail


def test_an_explanation_stops_at_the_deadline():
    p = load_plant(PLANT)
    spec = lower_text("requirement a: always df >= 0.6\nrequirement b: always df <= 0.5\n", ts=p.ts, path="<x>")
    ex = explain_infeasible(spec, p, time_limit_s=10.0, deadline=time.perf_counter() - 1.0)
    assert ex.checks == 0  # every check undecided: both requirements kept
    assert ex.requirements == ["a", "b"]


def test_a_time_limit_of_centuries_is_no_limit():
    # `--time-limit 1e308` was an OverflowError traceback from the protobuf Duration (HiGHS, SCIP)
    from stlc.solve.mathopt import NO_LIMIT_S

    for name in ("highs", "scip"):
        b = backend(name)
        assert not b.params(1e308, 1, False).HasField("time_limit")
        assert not b.params(NO_LIMIT_S, 1, False).HasField("time_limit")
        assert b.params(30.0, 1, False).time_limit.seconds == 30
    r = run(NO_TLS, "--plant", PLANT, "--time-limit", "1e308", "--json")
    assert r.exit_code == 0, r.output
    assert '"status": "optimal"' in r.output
