"""A schedule is reported at its own cost, not at the objective of the solver's incumbent
(which may pay for start-ups the schedule does not make), and disagreements are errors."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from stlc_fixtures import afr_plant, paper_spec

import stlc.pipeline.compiler as compiler
from stlc.errors import SolverError
from stlc.solve import SolveResult, Status, backend


def result(status, objective, bound=100.0):
    return SolveResult(status, "x", np.zeros(1), objective, bound, 1.0)


def test_an_incumbent_with_slack_start_ups_is_reported_at_its_cost():
    res = compiler._true_cost(result(Status.TIMEOUT, 238.0, 120.0), 228.0, "cpsat")
    assert res.objective == 228.0
    assert res.gap == pytest.approx((228.0 - 120.0) / 228.0)


@pytest.mark.parametrize("status,objective,cost", [
    (Status.TIMEOUT, 220.0, 228.0),  # the schedule costs more than the solver says
    (Status.OPTIMAL, 238.0, 228.0),  # a proven optimum that a cheaper reading of it beats
])
def test_disagreements_are_solver_errors(status, objective, cost):
    with pytest.raises(SolverError, match="reported objective"):
        compiler._true_cost(result(status, objective), cost, "x")


class SlackStartups:
    """HiGHS, but the incumbent it hands back pays for one start-up too many and is unproven."""

    def solve(self, model, **kw):
        res = backend("highs").solve(model, **kw)
        return replace(res, status=Status.TIMEOUT, objective=res.objective + 10.0)


def test_compile_reports_the_schedule_cost(monkeypatch):
    spec, plant = paper_spec(tls=False), afr_plant()
    monkeypatch.setattr(compiler, "backend", lambda name: SlackStartups())
    res = compiler.compile_schedule(spec, plant)
    s = res.schedule
    assert s.status == "timeout"
    assert s.objective == s.effort + 10 * s.startups == 87.0
    assert res.solve.objective == 87.0 and s.solver["gap"] == pytest.approx((87.0 - res.solve.bound) / 87.0)
