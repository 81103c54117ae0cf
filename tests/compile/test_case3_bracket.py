"""Case 3 (paper.stl with eps = -0.015) cannot be proven optimal in CI time; its optimum, 185,
was proved offline (86 minutes of settle-step enumeration, bench/case3/README.md). These tests
hold every part of the pipeline to it: the monitor accepts the 185 schedule, the MILP accepts
it at exactly that cost, no backend reports a lower bound above 185 (a wrong encoding or a
wrong solver bound would) nor a schedule below it."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from stlc_fixtures import afr_plant, paper_spec

from stlc.encode import build_model
from stlc.monitor import evaluate
from stlc.pipeline.compiler import compile_schedule
from stlc.plant.model import simulate
from stlc.solve import Status, backend

BEST_KNOWN = 185.0  # the optimum
COUNTS = np.array([int(c) for c in (Path(__file__).parent / "data" / "case3_185.txt").read_text().strip()])


@pytest.fixture(scope="module")
def setting():
    return paper_spec(eps=-0.015), afr_plant()


def layered(counts: np.ndarray, m: int) -> np.ndarray:
    """WTG r is on when the count exceeds r (the compiler's reading of counts)."""
    return np.array([(counts > r).astype(int) for r in range(m)])


def test_best_known_schedule_meets_the_spec_at_its_cost(setting):
    spec, plant = setting
    b = layered(COUNTS, len(plant.inputs))
    _, sig = simulate(plant, b)
    mon = evaluate(spec, sig, ts=plant.ts)
    assert all(r.robustness >= 0 for r in mon.requirements.values()), mon.requirements
    startups = int(np.maximum(np.diff(b, axis=1), 0).sum())
    assert b.sum() + 10 * startups == BEST_KNOWN


def test_milp_accepts_the_best_known_schedule(setting):
    spec, plant = setting
    enc = build_model(spec, plant)
    assert len(enc.counts) == 1  # the two WTGs are one counted group
    m = enc.model
    for j, v in enumerate(enc.counts[0][1]):
        m.vars[v] = dataclasses.replace(m.vars[v], lo=float(COUNTS[j]), hi=float(COUNTS[j]))
    res = backend("highs").solve(m, time_limit_s=60, threads=1)
    assert res.status is Status.OPTIMAL, res.detail
    assert res.objective == pytest.approx(BEST_KNOWN, abs=1e-6)


@pytest.mark.parametrize("solver", ["highs", "scip"])
def test_no_backend_bounds_above_the_best_known(setting, solver):
    spec, plant = setting
    res = compile_schedule(spec, plant, solver=solver, time_limit_s=8)
    assert res.status in (Status.TIMEOUT, Status.OPTIMAL, Status.FEASIBLE), res.status
    assert res.solve.bound is not None and res.solve.bound <= BEST_KNOWN + 1e-6
    if res.schedule is not None:
        assert res.schedule.objective >= max(res.solve.bound, BEST_KNOWN) - 1e-6
        assert min(res.schedule.robustness.values()) >= 0


def test_cpsat_bounds_at_the_best_known_in_a_window(setting):
    """CP-SAT on case 3 with the counts of the 185 schedule fixed outside steps 10..49 (the first
    rise of the support, around the nadir): that restriction's optimum is 185 too (it holds the
    185 schedule, and nothing of the whole problem is cheaper), so a CP-SAT translation that cut
    the 185 schedule off, or let a cheaper one in, fails here. On the whole problem CP-SAT gave
    no bound at all within 8 s at load 7 (its presolve alone took longer); the window is proven
    in about 2 s of CPU."""
    spec, plant = setting
    enc = build_model(spec, plant)
    m = enc.model
    for j, v in enumerate(enc.counts[0][1]):
        if not 10 <= j < 50:
            m.vars[v] = dataclasses.replace(m.vars[v], lo=float(COUNTS[j]), hi=float(COUNTS[j]))
    res = backend("cpsat").solve(m, time_limit_s=60, threads=1)
    assert res.status is Status.OPTIMAL, res.detail
    assert res.bound is not None and res.bound <= BEST_KNOWN + 1e-6
    assert res.objective == pytest.approx(BEST_KNOWN, abs=1e-6)
